// The studio's panes: the left and right columns' widths and the split of each column (shape over
// colour, the result on the plane over the light), set by dragging the splitters between them (or
// with the arrow keys on a focused splitter; a double click puts one back) and kept in
// localStorage, so the artist's arrangement survives a reload. The page itself never scrolls:
// every area of the paper's Figure 3 stays on screen, and a panel whose tools need more room
// scrolls inside itself.
//
// The 2D canvases (shape, colour, light) draw at their size on screen in CSS pixels, so a larger
// pane is a sharper one, not a blurred one. (Not times devicePixelRatio: the areas draw their
// lines and labels in canvas pixels, which would then shrink on a high-density screen.)
import { store, stored } from './ui.js';

/** The localStorage key of the pane sizes. */
export const LAYOUT_STORAGE = 'glint-layout';

const MIN_SIDE = 220;    // px: the narrowest a side column gets
const MIN_MIDDLE = 280;  // px: the narrowest the 3D view gets
const SPLIT_MIN = 15, SPLIT_MAX = 85;  // percent of a column for its upper panel

function clamp(v, lo, hi) { return Math.min(hi, Math.max(lo, v)); }

export class Layout {
  constructor(root = document) {
    this.$ = (id) => root.getElementById(id);
    this.studio = this.$('studio');
    this.sizes = {};
    try { this.sizes = JSON.parse(stored(LAYOUT_STORAGE) || '{}') || {}; } catch { this.sizes = {}; }
    this.apply();
    this.column('split-left-width', 'leftWidth', 'left-column', +1);
    this.column('split-right-width', 'rightWidth', 'side-panel', -1);
    this.split('split-left', 'leftSplit', 'shape-panel', 'colour-panel', 'left-column');
    this.split('split-right', 'rightSplit', 'plane-panel', 'light-panel', 'side-panel');
    // A narrower window may leave a stored width too wide: shown narrower, kept as it was.
    window.addEventListener('resize', () => this.apply());
  }

  save() { store(LAYOUT_STORAGE, JSON.stringify(this.sizes)); }

  /** The widest a side column may be with the other one (and the drawer, when open) as it is. */
  maxWidth(name) {
    // The drawer's column (js/drawer.js: its rail, or the drawer itself when open) and its margin.
    const edge = ['drawer', 'drawer-rail'].map((id) => this.$(id)?.getBoundingClientRect().width ?? 0).reduce((a, b) => a + b, 0);
    const total = this.studio.clientWidth - 12 - 16 - (edge ? edge + 6 : 0);  // padding and the two splitters
    const other = name === 'leftWidth' ? this.$('side-panel') : this.$('left-column');
    return Math.max(MIN_SIDE, total - MIN_MIDDLE - other.getBoundingClientRect().width);
  }

  apply() {
    const s = this.sizes;
    for (const [name, prop] of [['leftWidth', '--left-width'], ['rightWidth', '--right-width']]) {
      if (Number.isFinite(s[name])) this.studio.style.setProperty(prop, `${Math.round(clamp(s[name], MIN_SIDE, this.maxWidth(name)))}px`);
      else this.studio.style.removeProperty(prop);
    }
    for (const [name, top, bottom, bar] of [['leftSplit', 'shape-panel', 'colour-panel', 'split-left'], ['rightSplit', 'plane-panel', 'light-panel', 'split-right']]) {
      const v = Number.isFinite(s[name]) ? clamp(s[name], SPLIT_MIN, SPLIT_MAX) : null;
      this.$(top).style.flexGrow = v === null ? '' : String(v);
      this.$(bottom).style.flexGrow = v === null ? '' : String(100 - v);
      const shown = v ?? this.splitNow(top, bottom);
      this.$(bar).setAttribute('aria-valuenow', String(Math.round(shown)));
    }
    for (const [name, col, bar] of [['leftWidth', 'left-column', 'split-left-width'], ['rightWidth', 'side-panel', 'split-right-width']])
      this.$(bar).setAttribute('aria-valuenow', String(Math.round(this.$(col).getBoundingClientRect().width)));
  }

  /** The share of its column the upper panel has now, in percent. */
  splitNow(top, bottom) {
    const a = this.$(top).getBoundingClientRect().height, b = this.$(bottom).getBoundingClientRect().height;
    return a + b > 0 ? (100 * a) / (a + b) : 50;
  }

  /** A vertical splitter that sets a side column's width; `sign` +1 when the column is left of it. */
  column(barId, name, colId, sign) {
    const bar = this.$(barId);
    const set = (px) => { this.sizes[name] = Math.round(clamp(px, MIN_SIDE, this.maxWidth(name))); this.apply(); };
    this.drag(bar, (start) => {
      const width = this.$(colId).getBoundingClientRect().width;
      return (e) => set(width + sign * (e.clientX - start.clientX));
    });
    bar.addEventListener('keydown', (e) => {
      const step = { ArrowLeft: -20, ArrowRight: 20 }[e.key];
      if (step === undefined) return;
      e.preventDefault();
      set(this.$(colId).getBoundingClientRect().width + sign * step);
      this.save();
    });
    bar.addEventListener('dblclick', () => { delete this.sizes[name]; this.apply(); this.save(); });
  }

  /** A horizontal splitter between two panels of a column: the upper one's share, in percent. */
  split(barId, name, topId, bottomId, colId) {
    const bar = this.$(barId);
    const set = (v) => { this.sizes[name] = Math.round(clamp(v, SPLIT_MIN, SPLIT_MAX) * 10) / 10; this.apply(); };
    this.drag(bar, (start) => {
      const top = this.$(topId).getBoundingClientRect().height;
      const both = top + this.$(bottomId).getBoundingClientRect().height;
      return (e) => set((100 * (top + e.clientY - start.clientY)) / Math.max(1, both));
    });
    bar.addEventListener('keydown', (e) => {
      const step = { ArrowUp: -5, ArrowDown: 5 }[e.key];
      if (step === undefined) return;
      e.preventDefault();
      set(this.splitNow(topId, bottomId) + step);
      this.save();
    });
    bar.addEventListener('dblclick', () => { delete this.sizes[name]; this.apply(); this.save(); });
    void colId;
  }

  drag(bar, begin) {
    bar.addEventListener('pointerdown', (e) => {
      e.preventDefault();
      bar.setPointerCapture(e.pointerId);
      bar.classList.add('dragging');
      const move = begin(e);
      const onMove = (ev) => move(ev);
      const onUp = () => {
        bar.classList.remove('dragging');
        bar.removeEventListener('pointermove', onMove);
        bar.removeEventListener('pointerup', onUp);
        bar.removeEventListener('pointercancel', onUp);
        this.save();
      };
      bar.addEventListener('pointermove', onMove);
      bar.addEventListener('pointerup', onUp);
      bar.addEventListener('pointercancel', onUp);
    });
  }
}

/** Keeps a 2D canvas's pixels at its size on screen (a square) and redraws its area when that changes. */
export function trackCanvasSize(canvas, area) {
  const fit = () => {
    const r = canvas.getBoundingClientRect();
    const side = Math.max(64, Math.min(2048, Math.round(Math.min(r.width, r.height))));
    if (!r.width || (canvas.width === side && canvas.height === side)) return;
    canvas.width = canvas.height = side;
    area.draw();
  };
  new ResizeObserver(fit).observe(canvas);
  fit();
}
