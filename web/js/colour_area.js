// The colour area: the colour or intensity layer of the configuration this page has selected
// (Studio.selected), in its parameterisation (polar: angle across, radius up; Cartesian: plane x
// across, y up), with brushes, an eraser, vectorial gradients, intensity filters and image
// import (paper section 4).
// Brush strokes and gradients are drawn at once over the layer, before the server's result
// replaces them. The same brush paints on the result on the plane (space "plane").

import { TILE } from './mirror.js';
import { requestDraw } from './ui.js';

export function srgbToLinear(c) {
  return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
}
export function linearToSrgb(l) {
  const v = Math.min(Math.max(l, 0), 1);
  return v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055;
}
export function hexToLinear(hex) {
  const n = parseInt(hex.slice(1), 16);
  return [(n >> 16) & 255, (n >> 8) & 255, n & 255].map((v) => Math.round(srgbToLinear(v / 255) * 1e6) / 1e6);
}

// 8-bit sRGB of linear values in [0, 1] by table: with 4096 steps a value moves at most 0.4 of a
// level before rounding (the curve is steepest at 0: 12.92 x 255 / 8192), so the result is the
// exact conversion's or one level from it at a rounding boundary; a 1024 x 1024 layer converts in
// milliseconds instead of a hundred (three Math.pow per texel).
const SRGB_STEPS = 4096;
const SRGB_TABLE = Uint8ClampedArray.from({ length: SRGB_STEPS + 1 }, (_, i) => Math.round(255 * linearToSrgb(i / SRGB_STEPS)));
function srgb8(l) {
  return SRGB_TABLE[Math.round(Math.min(Math.max(l, 0), 1) * SRGB_STEPS)];
}

export class ColourArea {
  constructor(canvas, studio) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.studio = studio;
    this.layer = 'color';
    this.tool = 'brush';
    this.stroke = null;
    this.pending = [];  // strokes sent and not yet reflected
    canvas.addEventListener('pointerdown', (e) => this.down(e, 'layer'));
    canvas.addEventListener('pointermove', (e) => this.move(e, 'layer'));
    canvas.addEventListener('pointerup', (e) => this.up(e));
  }

  settings() {
    const value = (id) => document.getElementById(id).value;
    return {
      radius: Number(value('brush-size')),
      hardness: Number(value('brush-hardness')),
      opacity: Number(value('brush-opacity')),
      color: hexToLinear(value('brush-color')),
      value: Number(value('brush-value')),
    };
  }

  toLayer(e, canvas = this.canvas) {
    const r = canvas.getBoundingClientRect();
    return [(e.clientX - r.left) / r.width, 1 - (e.clientY - r.top) / r.height];
  }

  /** Starts a stroke in layer space ("layer") or on the plane view ("plane", plane coordinates). */
  down(e, space, canvas = this.canvas, toPoint = (ev) => this.toLayer(ev)) {
    if (!this.studio.canEdit || !this.studio.selectedConfig) return;
    canvas.setPointerCapture(e.pointerId);
    const p = toPoint(e);
    this.stroke = { space, points: [p], toPoint, canvas, editHandle: space === 'layer' ? this.handleAt(p) : null };
  }

  move(e) {
    if (!this.stroke) return;
    this.stroke.points.push(this.stroke.toPoint(e));
    if (this.stroke.space === 'layer') this.requestDraw();
    else this.studio.planeView.redraw();
  }

  up() {
    const s = this.stroke;
    this.stroke = null;
    if (!s) return;
    const config = this.studio.selected;
    const set = this.settings();
    let op;
    if (s.editHandle) {
      // A handle of the last gradient moved: undo that gradient, place the edited one.
      this.reviseGradient({ ...this.lastGradient, [s.editHandle]: s.points[s.points.length - 1] });
      return;
    }
    if (this.tool === 'gradient') {
      if (s.points.length < 2) return;
      op = this.gradientOp(config, s.space, s.points[0], s.points[s.points.length - 1]);
    } else {
      // Thin the stroke: points closer than a fifth of the radius add nothing to the stamps.
      const pts = [s.points[0]];
      const minStep = s.space === 'layer' ? set.radius / 5 : (set.radius / 5) * this.studio.planeExtent;
      for (const p of s.points) {
        const q = pts[pts.length - 1];
        if (Math.hypot(p[0] - q[0], p[1] - q[1]) >= minStep) pts.push(p);
      }
      op = {
        kind: 'brush-stroke', config, layer: this.layer, space: s.space, points: pts,
        radius: set.radius, hardness: set.hardness, opacity: set.opacity,
        color: set.color, value: set.value, eraser: this.tool === 'eraser',
      };
    }
    this.send(s, op);
  }

  send(stroke, op) {
    const preview = { ...stroke, op };
    this.pending.push(preview);
    const done = () => {
      this.pending = this.pending.filter((p) => p !== preview);
      if (stroke.space === 'plane') this.studio.planeView.redraw();  // its overlay showed the stroke
      else this.requestDraw();
    };
    this.studio.edit(op).then((ack) => {
      // The gradient stays editable by its handles until another edit of this page.
      this.lastGradient = op.kind === 'gradient' ? { ...op, version: ack.version } : null;
      done();
    }, done);
    this.requestDraw();
  }

  /** The gradient op of the tool's settings: its kind, two or three stops, the opacity. */
  gradientOp(config, space, start, end) {
    const value = (id) => document.getElementById(id).value;
    const stops = [{ position: 0, color: hexToLinear(value('gradient-from')) }];
    if (document.getElementById('gradient-mid-on').checked)
      stops.push({ position: Number(value('gradient-mid-pos')), color: hexToLinear(value('gradient-mid')) });
    stops.push({ position: 1, color: hexToLinear(value('gradient-to')) });
    return {
      kind: 'gradient', config, layer: this.layer, space, gradient: value('gradient-kind'),
      start, end, stops, opacity: this.settings().opacity,
    };
  }

  /** Replaces the last gradient (still the newest version) by one with new handles or stops. */
  reviseGradient(next) {
    const last = this.lastGradient;
    if (!last || last.version !== this.studio.mirror.version) {
      this.lastGradient = null;
      this.studio.notify('Someone edited since your gradient: place a new one instead.', 'info');
      this.draw();
      return;
    }
    const op = this.gradientOp(last.config, last.space, next.start, next.end);
    this.lastGradient = null;
    this.studio.conn.request('undo').then(
      () => this.send({ space: last.space, points: [op.start, op.end] }, op),
      (e) => this.studio.notify(`The gradient could not be revised: ${e.message || e.code}`));
  }

  /** A pointer near a handle of the last gradient (layer space only). */
  handleAt(p) {
    const g = this.lastGradient;
    if (!g || g.space !== 'layer' || this.tool !== 'gradient') return null;
    for (const name of ['start', 'end'])
      if (Math.hypot(g[name][0] - p[0], g[name][1] - p[1]) < 0.03) return name;
    return null;
  }

  /** Redraws at the next animation frame; several requests before it draw once. */
  requestDraw() { requestDraw(this); }

  /**
   * An effect changed texels (restore-tiles: some tiles; set-layer: all of them): the cached
   * picture of that layer is stale there.
   */
  tilesChanged(effect) {
    const cache = this.layerCache;
    const c = this.studio.mirror.doc?.highlight.configs[effect.config];
    if (!cache || !c || (effect.layer === 'color' ? c.color : c.intensity) !== cache.data) return;
    if (effect.kind === 'set-layer') return void cache.dirty.push([0, 0, cache.n, cache.n]);
    for (const t of effect.tiles) cache.dirty.push([t.x * TILE, t.y * TILE, TILE, TILE]);
  }

  /**
   * The shown layer as an n x n canvas in sRGB, image row 0 at the layer's top (b = 1). Kept
   * between draws: converted again only where effects changed texels, or whole when the
   * configuration, the layer or the document (a reload) changed.
   */
  layerCanvas(data, ch, n) {
    let cache = this.layerCache;
    if (!cache || cache.data !== data || cache.n !== n) {
      const canvas = document.createElement('canvas');
      canvas.width = canvas.height = n;
      cache = this.layerCache = { data, n, ch, canvas, ctx: canvas.getContext('2d'), image: new ImageData(n, n), dirty: [[0, 0, n, n]] };
    }
    if (!cache.dirty.length) return cache.canvas;
    const out = cache.image.data;
    for (const [x0, y0, w, h] of cache.dirty) {
      const x1 = Math.min(n, x0 + w), y1 = Math.min(n, y0 + h);
      for (let y = y0; y < y1; ++y)  // layer row y is image row n - 1 - y
        for (let x = x0; x < x1; ++x) {
          const src = (y * n + x) * ch;
          const dst = ((n - 1 - y) * n + x) * 4;
          out[dst] = srgb8(data[src]);
          out[dst + 1] = srgb8(data[src + (ch === 3 ? 1 : 0)]);
          out[dst + 2] = srgb8(data[src + (ch === 3 ? 2 : 0)]);
          out[dst + 3] = 255;
        }
      cache.ctx.putImageData(cache.image, 0, 0, x0, n - y1, x1 - x0, y1 - y0);
    }
    cache.dirty = [];
    return cache.canvas;
  }

  draw() {
    const { ctx, canvas } = this;
    const c = this.studio.selectedConfig;
    const w = canvas.width;
    ctx.clearRect(0, 0, w, w);
    if (!c) return;
    const n = this.studio.mirror.doc.highlight.layerSize;
    const layer = this.layerCanvas(this.layer === 'color' ? c.color : c.intensity, this.layer === 'color' ? 3 : 1, n);
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(layer, 0, 0, w, w);
    ctx.fillStyle = '#9aa0aa'; ctx.font = '11px system-ui';
    const polar = c.parameterisation === 'polar';
    ctx.fillText(polar ? 'angle →' : 'x →', w - 48, w - 4);
    ctx.fillText(polar ? '↑ radius (inside the curve)' : '↑ y', 4, 12);
    for (const p of [...this.pending, ...(this.stroke ? [this.stroke] : [])])
      if (p.space === 'layer' && !p.editHandle) this.drawStroke(ctx, p, w, (q) => [q[0] * w, (1 - q[1]) * w], w);
    const g = this.lastGradient;
    if (g && g.space === 'layer' && this.tool === 'gradient') {
      // The last gradient's handles: drag one to move it (the gradient is placed again).
      const moving = this.stroke?.editHandle;
      const at = (name) => (moving === name ? this.stroke.points[this.stroke.points.length - 1] : g[name]);
      const [a, b] = [at('start'), at('end')].map((q) => [q[0] * w, (1 - q[1]) * w]);
      ctx.strokeStyle = '#ffffff'; ctx.setLineDash([4, 4]);
      ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke(); ctx.setLineDash([]);
      for (const [x, y] of [a, b]) { ctx.beginPath(); ctx.arc(x, y, 6, 0, 2 * Math.PI); ctx.stroke(); }
    }
  }

  /** The local preview of a stroke: the brush footprint or the gradient's line. */
  drawStroke(ctx, s, w, toPixel, unit) {
    const set = this.settings();
    if (this.tool === 'gradient' || s.op?.kind === 'gradient') {
      const a = toPixel(s.points[0]), b = toPixel(s.points[s.points.length - 1]);
      ctx.strokeStyle = '#ffffff'; ctx.setLineDash([5, 4]);
      ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
      ctx.setLineDash([]);
      return;
    }
    const radius = (s.op?.radius ?? set.radius) * unit;
    const [r, g, b] = (s.op?.color ?? set.color).map((v) => Math.round(255 * linearToSrgb(v)));
    ctx.fillStyle = this.tool === 'eraser' || s.op?.eraser ? 'rgba(0,0,0,0.6)' : `rgba(${r},${g},${b},0.5)`;
    for (const p of s.points) {
      const [x, y] = toPixel(p);
      ctx.beginPath(); ctx.arc(x, y, radius, 0, 2 * Math.PI); ctx.fill();
    }
  }

  /** Overlay for the plane view (strokes painted on the result). */
  planeOverlay(ctx, w) {
    const E = this.studio.planeExtent;
    const toPixel = ([x, y]) => [w / 2 + (x / E) * (w / 2), w / 2 - (y / E) * (w / 2)];
    for (const p of [...this.pending, ...(this.stroke ? [this.stroke] : [])])
      if (p.space === 'plane') this.drawStroke(ctx, p, w, toPixel, (w / 2) / E);
  }
}
