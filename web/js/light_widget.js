// The light widget: the hemisphere of light directions in the local frame (T, B, N), seen from
// above N (orthographic: a direction (x, y, z) sits at (x, y) in the unit disk). Keys of the
// configurations are dots, each with its name ("key N" when it has none; the one this page has
// selected ringed), the current light a sun.
// Dragging moves the light; double-clicking away from the keys adds a key there; clicking a key
// selects its configuration for this page only (others see it in presence); Shift- or Alt-dragging a key (edit mode) moves it, live: its
// set-key-direction ops stream while the button is down (js/op_stream.js, one `drag` id), so the
// views follow the key and one undo takes the whole drag back (docs/protocol.md, "Drags").
import { OpStream } from './op_stream.js';

export class LightWidget {
  constructor(canvas, studio) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.studio = studio;
    this.drag = null;
    // The key being moved ({key, at}), drawn where the pointer put it until the drag's last op
    // is answered (the mirror has it then).
    this.movingKey = null;
    canvas.addEventListener('pointerdown', (e) => this.down(e));
    canvas.addEventListener('pointermove', (e) => this.move(e));
    canvas.addEventListener('pointerup', (e) => this.up(e));
    canvas.addEventListener('keydown', (e) => this.key(e));
    canvas.addEventListener('dblclick', (e) => this.doubleClick(e));
  }

  /**
   * A double click away from the keys adds a key there (as "Add key" does, with its choice of
   * copy, blank or default): the first click of it already moved the light there.
   */
  doubleClick(e) {
    if (!this.studio.canEdit) return;
    const p = this.toDisk(e);
    if (this.keyAt(p) >= 0) return;  // on a key the clicks selected it
    e.preventDefault();
    this.studio.setLight(LightWidget.direction(p));
    this.studio.addKey();
  }

  /** Canvas pixel -> unit-disk point, clamped inside the disk. */
  toDisk(e) {
    const r = this.canvas.getBoundingClientRect();
    const x = ((e.clientX - r.left) / r.width) * 2 - 1;
    const y = 1 - ((e.clientY - r.top) / r.height) * 2;
    const len = Math.hypot(x, y) / 0.9;
    const s = len > 1 ? 1 / len : 1;
    return [(x / 0.9) * s, (y / 0.9) * s];
  }

  static direction([x, y]) {
    const z = Math.sqrt(Math.max(0, 1 - x * x - y * y));
    // Keep a sliver above the horizon so that the light stays a valid key and light.
    return z < 0.02 ? [x * 0.9998, y * 0.9998, 0.02] : [x, y, z];
  }

  keyAt(p) {
    const configs = this.studio.mirror.doc?.highlight.configs ?? [];
    let best = -1, bestD = 0.08;
    configs.forEach((c, k) => {
      const d = Math.hypot(c.key[0] - p[0], c.key[1] - p[1]);
      if (d < bestD) { best = k; bestD = d; }
    });
    return best;
  }

  down(e) {
    this.canvas.setPointerCapture(e.pointerId);
    const p = this.toDisk(e);
    const key = this.keyAt(p);
    if (key >= 0 && (e.shiftKey || e.altKey) && this.studio.canEdit) {
      this.drag = { kind: 'key', key, stream: new OpStream((op, drag) => this.studio.edit(op, { drag })) };
    }
    else if (key >= 0 && !e.ctrlKey) this.drag = { kind: 'maybe-select', key, start: p };
    else { this.drag = { kind: 'light' }; this.studio.setLight(LightWidget.direction(p)); }
  }

  move(e) {
    if (!this.drag) return;
    const p = this.toDisk(e);
    if (this.drag.kind === 'maybe-select' && Math.hypot(p[0] - this.drag.start[0], p[1] - this.drag.start[1]) > 0.03)
      this.drag = { kind: 'light' };
    if (this.drag.kind === 'light') this.studio.setLight(LightWidget.direction(p));
    if (this.drag.kind === 'key') this.moveKey(this.drag, LightWidget.direction(p));
  }

  up(e) {
    const d = this.drag;
    this.drag = null;
    if (!d) return;
    if (d.kind === 'maybe-select') this.studio.selectConfig(d.key);
    if (d.kind === 'key') {
      d.stream.end().then(() => {
        if (this.movingKey?.stream === d.stream) this.movingKey = null;
        this.draw();
      });
    }
    this.draw();
  }

  /**
   * Key drag `d` is at direction `at`: drawn there at once, and its op streamed (a later move
   * before the op's turn replaces it: OpStream sends at most one at a time).
   */
  moveKey(d, at) {
    this.movingKey = { key: d.key, at, stream: d.stream };
    this.draw();
    d.stream.push(() => ({ kind: 'set-key-direction', config: d.key, key: at }));
  }

  key(e) {
    const step = 0.05;
    const moves = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] };
    if (!moves[e.key]) return;
    e.preventDefault();
    const l = this.studio.light;
    this.studio.setLight(LightWidget.direction([l[0] + moves[e.key][0], l[1] + moves[e.key][1]]));
  }

  draw() {
    const { ctx, canvas } = this;
    const w = canvas.width, h = canvas.height, R = 0.45 * w;
    const at = ([x, y]) => [w / 2 + x * R, h / 2 - y * R];
    ctx.clearRect(0, 0, w, h);
    ctx.fillStyle = '#111318';
    ctx.beginPath(); ctx.arc(w / 2, h / 2, R, 0, 2 * Math.PI); ctx.fill();
    ctx.strokeStyle = '#2c3038';
    for (const r of [0.5, Math.sin(Math.PI / 3), 1]) { ctx.beginPath(); ctx.arc(w / 2, h / 2, R * r, 0, 2 * Math.PI); ctx.stroke(); }
    ctx.beginPath(); ctx.moveTo(w / 2 - R, h / 2); ctx.lineTo(w / 2 + R, h / 2); ctx.moveTo(w / 2, h / 2 - R); ctx.lineTo(w / 2, h / 2 + R); ctx.stroke();
    ctx.fillStyle = '#9aa0aa'; ctx.font = '11px system-ui';
    ctx.fillText('T', w / 2 + R + 3, h / 2 + 4); ctx.fillText('B', w / 2 - 3, h / 2 - R - 4); ctx.fillText('N', w / 2 + 4, h / 2 - 4);
    const doc = this.studio.mirror.doc;
    // What the keys' labels say, for tests and scripts (the canvas itself has no text to read).
    const labels = doc ? doc.highlight.configs.map((_, k) => this.studio.keyLabel(k)) : [];
    if (canvas.dataset.labels !== JSON.stringify(labels)) canvas.dataset.labels = JSON.stringify(labels);
    if (doc) {
      const weights = this.studio.weights ?? [];
      doc.highlight.configs.forEach((c, k) => {
        const key = this.movingKey?.key === k ? this.movingKey.at : c.key;
        const [x, y] = at(key);
        ctx.fillStyle = this.studio.configColor(k);
        ctx.beginPath(); ctx.arc(x, y, 5 + 6 * (weights[k] ?? 0), 0, 2 * Math.PI); ctx.fill();
        // The weight at the picked point of the 3D view, as a dashed ring of the same scale.
        const atPick = this.studio.pickWeights?.[k];
        if (Number.isFinite(atPick)) {
          ctx.strokeStyle = this.studio.configColor(k); ctx.setLineDash([3, 3]);
          ctx.beginPath(); ctx.arc(x, y, 8 + 6 * atPick, 0, 2 * Math.PI); ctx.stroke(); ctx.setLineDash([]);
        }
        if (k === this.studio.selected) { ctx.strokeStyle = '#fff'; ctx.lineWidth = 2; ctx.beginPath(); ctx.arc(x, y, 13, 0, 2 * Math.PI); ctx.stroke(); ctx.lineWidth = 1; }
        // The name beside the key, on the side with room for it (keys near the rim's right).
        const label = labels[k];
        const width = ctx.measureText(label).width;
        // Near the rim's right the label goes to the left and below the dot, clear of the
        // middle (where the normal key usually is).
        const right = x + 9 + width <= w - 2;
        const lx = right ? x + 9 : Math.max(2, x - 4 - width);
        ctx.fillStyle = '#ddd'; ctx.fillText(label, lx, right ? Math.max(11, y - 8) : Math.min(h - 3, y + 20));
      });
    }
    const [lx, ly] = at(this.studio.light);
    ctx.fillStyle = '#ffd84a';
    ctx.beginPath(); ctx.arc(lx, ly, 7, 0, 2 * Math.PI); ctx.fill();
    ctx.strokeStyle = '#ffd84a';
    for (let k = 0; k < 8; ++k) {
      const a = (k * Math.PI) / 4;
      ctx.beginPath(); ctx.moveTo(lx + 9 * Math.cos(a), ly + 9 * Math.sin(a)); ctx.lineTo(lx + 13 * Math.cos(a), ly + 13 * Math.sin(a)); ctx.stroke();
    }
  }
}
