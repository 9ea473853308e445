// The colour area: the colour or intensity layer of the configuration this page has selected
// (Studio.selected), in its parameterisation (polar: angle across, radius up; Cartesian: plane x
// across, y up), with brushes, an eraser, vectorial gradients, intensity filters and image
// import (paper section 4).
// Brush strokes and gradients are drawn at once over the layer, before the server's result
// replaces them. The same brush paints on the result on the plane (space "plane").

import { TILE } from './mirror.js';
import { OpStream } from './op_stream.js';
import { requestDraw } from './ui.js';

export function srgbToLinear(c) {
  return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
}
export function linearToSrgb(l) {
  const v = Math.min(Math.max(l, 0), 1);
  return v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055;
}
/** '#rrggbb' of a linear colour (clamped to [0, 1]). */
export function linearToHex(rgb) {
  return '#' + rgb.map((v) => Math.round(255 * linearToSrgb(v)).toString(16).padStart(2, '0')).join('');
}

function lerp(a, b, t) { return [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]; }

/** Where p falls along a to b, 0 to 1. */
function projectOn(a, b, p) {
  const dx = b[0] - a[0], dy = b[1] - a[1];
  const len2 = dx * dx + dy * dy;
  return len2 > 0 ? Math.min(1, Math.max(0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2)) : 0;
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

/** The most stops a gradient may have (core/ops.h kMaxGradientStops). */
export const MAX_GRADIENT_STOPS = 64;

/**
 * `stops` with one more, in the middle of the widest gap between neighbours, in the colour the
 * gradient has there (linear interpolation in linear RGB, as core rasterises it): the picture
 * does not change until the artist gives the new stop another colour or place.
 */
export function withStopAdded(stops) {
  let widest = 0;
  for (let k = 1; k < stops.length - 1; ++k)
    if (stops[k + 1].position - stops[k].position > stops[widest + 1].position - stops[widest].position) widest = k;
  const a = stops[widest], b = stops[widest + 1];
  const position = Math.round(((a.position + b.position) / 2) * 1000) / 1000;
  const color = a.color.map((v, i) => Math.round(((v + b.color[i]) / 2) * 1e6) / 1e6);
  return [...stops.slice(0, widest + 1), { position, color }, ...stops.slice(widest + 1)];
}

/** The blank layer a new key starts with: white colour, full intensity. */
export const BLANK = { color: [1, 1, 1], intensity: 1 };

export class ColourArea {
  constructor(canvas, studio) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.studio = studio;
    this.layer = 'color';
    this.tool = 'brush';
    this.stroke = null;
    this.pending = [];  // strokes sent and not yet reflected
    // The gradient last placed, an object until the next one is placed (or Enter, another tool,
    // layer or key, another edit): {op, version}. Its handles and its own controls edit it; the
    // tool's settings are for the next gradient and never touch it.
    this.placed = null;
    this.keyCursor = { layer: [0.5, 0.5], plane: [0, 0] };  // where the keyboard paints
    this.keyStart = null;  // a gradient's start set with Space, waiting for its end
    canvas.addEventListener('pointerdown', (e) => this.down(e, 'layer'));
    canvas.addEventListener('pointermove', (e) => this.move(e, 'layer'));
    canvas.addEventListener('pointerup', (e) => this.up(e));
    canvas.addEventListener('keydown', (e) => this.key(e, 'layer'));
    canvas.addEventListener('focus', () => this.requestDraw());
    canvas.addEventListener('blur', () => this.requestDraw());
  }

  settings() {
    const value = (id) => document.getElementById(id).value;
    return {
      radius: Number(value('brush-size')),
      hardness: Number(value('brush-hardness')),
      opacity: Number(value('brush-opacity')),
      color: hexToLinear(value('brush-color')),
      value: Number(value('brush-value')),
      eraseTo: value('eraser-target'),
    };
  }

  toLayer(e, canvas = this.canvas) {
    const r = canvas.getBoundingClientRect();
    return [(e.clientX - r.left) / r.width, 1 - (e.clientY - r.top) / r.height];
  }

  /** Starts a stroke in layer space ("layer") or on the plane view ("plane", plane coordinates). */
  down(e, space, canvas = this.canvas, toPoint = (ev) => this.toLayer(ev)) {
    if (!this.studio.canEdit || !this.studio.selectedConfig) return;
    // The eyedropper (armed, or Alt held) takes the colour there instead of painting.
    if (this.studio.eyedropperWanted(e)) { e.preventDefault(); this.studio.eyedropLayer(space, toPoint(e)); return; }
    canvas.setPointerCapture(e.pointerId);
    const p = toPoint(e);
    this.stroke = { space, points: [p], toPoint, canvas, editHandle: this.handleAt(p, space) };
    const placed = this.placed;
    if (this.stroke.editHandle && placed) {
      // A placed gradient's handle drag is live: its revisions stream (one drag id, one undo
      // step: js/op_stream.js), and the whole drag is one revision for Ctrl+Z (afterUndo). Each
      // step replaces the last: a full-opacity gradient sets every texel of its layer, and the
      // server draws a translucent one's later steps over the layer as it was before the drag
      // (docs/protocol.md, "Drags"); so a translucent one is undone first, and the drag streams
      // once that undo is answered.
      const live = { base: placed.op, history: [...placed.history, placed.op], sent: null, failed: false };
      if (placed.op.opacity < 1) {
        live.undone = this.studio.conn.request('undo').catch((e) => {
          live.failed = true;
          this.studio.notify(`The gradient could not be moved: ${e.message || e.code}`);
        });
      }
      live.stream = new OpStream((op, drag) => this.sendRevision(live, op, drag));
      this.stroke.live = live;
    }
  }

  /** What moving the dragged handle of gradient `g` to `at` changes in it. */
  handleChanges(editHandle, g, at) {
    if (editHandle === 'start' || editHandle === 'end') return { [editHandle]: at };
    const k = Number(editHandle.slice(5));
    const stops = g.stops.map((x) => ({ ...x }));
    const lo = stops[k - 1].position, hi = stops[k + 1].position;
    stops[k].position = Math.round(Math.min(hi, Math.max(lo, projectOn(g.start, g.end, at))) * 1000) / 1000;
    return { stops };
  }

  /** The live drag's gradient where the pointer is now goes when its turn comes. */
  streamHandle(s) {
    const live = s.live;
    live.stream.push(() => {
      const op = { ...live.base, ...this.handleChanges(s.editHandle, live.base, s.points[s.points.length - 1]) };
      if (JSON.stringify(op) === JSON.stringify(live.sent ?? live.base)) return null;
      live.sent = op;
      return op;
    });
  }

  /** One revision of a live handle drag: once acknowledged it is the placed gradient. */
  sendRevision(live, op, drag) {
    const send = () => (live.failed ? Promise.resolve(null) : this.studio.edit(op, { drag }));
    return (live.undone ? live.undone.then(send) : send()).then((ack) => {
      if (ack && this.placed && live) {
        this.placed = { op, version: ack.version, history: live.history };
        this.showPlaced();
        this.requestDraw();
        if (op.space === 'plane') this.studio.planeView.redraw();
      }
      return ack;
    });
  }

  move(e) {
    if (!this.stroke) return;
    this.stroke.points.push(this.stroke.toPoint(e));
    if (this.stroke.live) this.streamHandle(this.stroke);
    if (this.stroke.space === 'layer') this.requestDraw();
    else this.studio.planeView.redraw();
  }

  up() {
    const s = this.stroke;
    this.stroke = null;
    if (!s) return;
    if (s.live) {
      // The last position goes (if it has not), then the drag ends.
      this.streamHandle(s);
      s.live.stream.end().then(() => this.requestDraw());
      return;
    }
    this.paint(s, s.points);
  }

  /** The op of the current tool along `points` (a gradient: first to last) and sends it. */
  paint(s, points) {
    const config = this.studio.selected;
    const set = this.settings();
    let op;
    if (this.tool === 'gradient') {
      if (points.length < 2) return;
      const a = points[0], b = points[points.length - 1];
      if (Math.hypot(a[0] - b[0], a[1] - b[1]) < 1e-4) return;
      this.finishGradient();  // placing the next one ends the last one's editing
      op = this.gradientOp(config, s.space, a, b);
    } else {
      // Thin the stroke: points closer than a fifth of the radius add nothing to the stamps.
      const pts = [points[0]];
      const minStep = s.space === 'layer' ? set.radius / 5 : (set.radius / 5) * this.studio.planeExtent;
      for (const p of points) {
        const q = pts[pts.length - 1];
        if (Math.hypot(p[0] - q[0], p[1] - q[1]) >= minStep) pts.push(p);
      }
      op = {
        kind: 'brush-stroke', config, layer: this.layer, space: s.space, points: pts,
        radius: set.radius, hardness: set.hardness, opacity: set.opacity,
        color: set.color, value: set.value, eraser: false,
      };
      if (this.tool === 'eraser') {
        // To black: the protocol's eraser (0 on either layer). To blank: a brush of the blank
        // layer's value (white, full intensity).
        if (set.eraseTo === 'black') op.eraser = true;
        else { op.color = [...BLANK.color]; op.value = BLANK.intensity; }
      }
    }
    this.send(s, op).catch(() => {});  // refusals are said by Studio.edit
  }

  send(stroke, op) {
    const preview = { ...stroke, op };
    this.pending.push(preview);
    const done = () => {
      this.pending = this.pending.filter((p) => p !== preview);
      if (stroke.space === 'plane') this.studio.planeView.redraw();  // its overlay showed the stroke
      else this.requestDraw();
    };
    const sent = this.studio.edit(op).then((ack) => {
      if (op.kind === 'gradient') this.place(op, ack.version);
      done();
      return ack;
    }, (e) => { done(); throw e; });
    this.requestDraw();
    return sent;
  }

  /**
   * The next gradient's stops are each layer's own: a grey ramp for the intensity stays white to
   * black while the colour layer's gradients are green, and switching layers never makes the
   * artist pick the stops again (the kind, the gradient's shape, is the same for both). Keeps the
   * stops of layer `from` and shows `to`'s (the page's defaults until `to` has its own).
   */
  swapGradientSettings(from, to) {
    const ids = ['gradient-from', 'gradient-mid-on', 'gradient-mid-pos', 'gradient-mid', 'gradient-to'];
    const read = (id) => { const e = document.getElementById(id); return e.type === 'checkbox' ? e.checked : e.value; };
    this.gradientSettings ??= {};
    this.gradientSettings[from] = Object.fromEntries(ids.map((id) => [id, read(id)]));
    // What the page starts with (the markup's values).
    const initial = (e) => (e.type === 'checkbox' ? e.defaultChecked
      : e.tagName === 'SELECT' ? (e.querySelector('option[selected]') ?? e.options[0]).value : e.defaultValue);
    this.gradientDefaults ??= Object.fromEntries(ids.map((id) => [id, initial(document.getElementById(id))]));
    const next = this.gradientSettings[to] ?? this.gradientDefaults;
    for (const id of ids) {
      const e = document.getElementById(id);
      const v = next[id];
      if (e.type === 'checkbox') { if (e.checked !== v) { e.checked = v; e.dispatchEvent(new Event('change', { bubbles: true })); } }
      else if (e.value !== v) { e.value = v; e.dispatchEvent(new Event('input', { bubbles: true })); e.dispatchEvent(new Event('change', { bubbles: true })); }
    }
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

  /** A gradient is placed (or placed again): it is the object its handles and controls edit. */
  place(op, version) {
    // A revision keeps the gradient's earlier forms, for Ctrl+Z (afterUndo).
    const history = this.revisedFrom ?? [];
    this.revisedFrom = null;
    this.placed = { op, version, history };
    this.showPlaced();
    this.requestDraw();
    if (op.space === 'plane') this.studio.planeView.redraw();
  }

  /** Ends the placed gradient's editing: it stays as it is, the next drag places a new one. */
  finishGradient() {
    if (!this.placed) return;
    const plane = this.placed.op.space === 'plane';
    this.placed = null;
    this.showPlaced();
    this.requestDraw();
    if (plane) this.studio.planeView.redraw();
  }

  /** Someone else's op: the placed gradient can no longer be placed again over their work. */
  othersEdited(effect) {
    const g = this.placed?.op;
    if (!g || !effect) return;
    const sameLayer = (effect.kind === 'restore-tiles' || effect.kind === 'set-layer') && effect.config === g.config && effect.layer === g.layer;
    if (sameLayer || effect.kind === 'add-configuration' || effect.kind === 'remove-configuration') {
      this.finishGradient();
      this.studio.notify('Someone else changed this layer: your gradient stays as placed; drag to place a new one.', 'info');
    }
  }

  /** The placed gradient's controls: its kind, each stop's colour and the middle stops' places. */
  showPlaced() {
    const row = document.getElementById('gradient-placed');
    const g = this.placed?.op;
    row.hidden = !g;
    if (!g) return;
    document.getElementById('placed-kind').value = g.gradient;
    const box = document.getElementById('placed-stops');
    box.replaceChildren();
    g.stops.forEach((stop, k) => {
      const label = document.createElement('label');
      const colour = document.createElement('input');
      colour.type = 'color';
      colour.value = linearToHex(stop.color);
      colour.dataset.stop = String(k);
      colour.setAttribute('aria-label', `Placed gradient, stop ${k + 1} colour`);
      colour.addEventListener('change', () => {
        const stops = this.placed.op.stops.map((x) => ({ ...x }));
        stops[k].color = hexToLinear(colour.value);
        this.revise({ stops });
      });
      label.title = `Stop ${k + 1} of ${g.stops.length}, at ${stop.position.toFixed(2)}`;
      label.append(colour);
      if (k > 0 && k < g.stops.length - 1) {
        const at = document.createElement('input');
        at.type = 'range'; at.min = '0'; at.max = '1'; at.step = '0.01'; at.value = String(stop.position);
        at.setAttribute('aria-label', `Placed gradient, stop ${k + 1} position`);
        at.setAttribute('aria-valuetext', stop.position.toFixed(2));
        at.addEventListener('change', () => {
          const stops = this.placed.op.stops.map((x) => ({ ...x }));
          stops[k].position = Math.min(stops[k + 1].position, Math.max(stops[k - 1].position, Number(at.value)));
          this.revise({ stops });
        });
        label.append(at);
        const remove = document.createElement('button');
        remove.type = 'button';
        remove.className = 'stop-remove';
        remove.textContent = '\u00d7';
        remove.title = `Remove stop ${k + 1}`;
        remove.setAttribute('aria-label', `Remove stop ${k + 1} of the placed gradient`);
        remove.addEventListener('click', () => this.revise({ stops: this.placed.op.stops.filter((_, j) => j !== k) }));
        label.append(remove);
      }
      box.append(label);
    });
    const add = document.createElement('button');
    add.type = 'button';
    add.id = 'placed-stop-add';
    add.textContent = '+ stop';
    add.disabled = g.stops.length >= MAX_GRADIENT_STOPS;
    add.title = 'Add a stop in the middle of the widest gap between two stops, in the colour the gradient has there (then set its colour and place)';
    add.addEventListener('click', () => this.revise({ stops: withStopAdded(this.placed.op.stops) }));
    box.append(add);
  }

  editPlaced(changes) { this.revise(changes); }

  /**
   * This page's undo (or redo) was applied. Undoing a revision of a full-opacity gradient (each
   * one op) puts back its previous form, which stays the object being edited; any other undo or
   * redo ends the editing (the gradient shown is no longer the one the controls would revise).
   */
  afterUndo(redo) {
    const p = this.placed;
    if (!p) return;
    if (!redo && p.op.opacity >= 1 && p.history.length) {
      this.placed = { op: p.history[p.history.length - 1], version: this.studio.mirror.version, history: p.history.slice(0, -1) };
      this.showPlaced();
      this.requestDraw();
      if (p.op.space === 'plane') this.studio.planeView.redraw();
      return;
    }
    this.finishGradient();
  }

  /**
   * Places the placed gradient again with `changes` (handles, stops, kind). At full opacity a
   * gradient sets every texel of its layer, so the revised one alone replaces it: one op, and
   * Ctrl+Z steps back through the revisions. A translucent one blends over what was under it:
   * that one is undone first (two ops).
   */
  revise(changes) {
    const last = this.placed;
    if (!last) return Promise.resolve(null);
    const op = { ...last.op, ...changes };
    const again = () => {
      this.revisedFrom = [...last.history, last.op];
      return this.send({ space: op.space, points: [op.start, op.end] }, op).catch(() => { this.revisedFrom = null; });
    };
    if (op.opacity >= 1) return again();
    this.placed = null;
    return this.studio.conn.request('undo').then(again,
      (e) => this.studio.notify(`The gradient could not be revised: ${e.message || e.code}`));
  }

  /**
   * A pointer near a handle of the placed gradient, in the space it was placed in (the colour
   * area's layer or the plane view's plane): start, end or stop-K.
   */
  handleAt(p, space = 'layer') {
    const g = this.placed?.op;
    if (!g || g.space !== space || this.tool !== 'gradient' || g.layer !== this.layer || g.config !== this.studio.selected) return null;
    const near = 0.03 * (space === 'plane' ? 2 * this.studio.planeExtent : 1);
    for (const name of ['start', 'end'])
      if (Math.hypot(g[name][0] - p[0], g[name][1] - p[1]) < near) return name;
    for (let k = 1; k < g.stops.length - 1; ++k) {
      const q = lerp(g.start, g.end, g.stops[k].position);
      if (Math.hypot(q[0] - p[0], q[1] - p[1]) < near) return `stop-${k}`;
    }
    return null;
  }

  /**
   * The keyboard: arrow keys move the brush cursor (Shift: further), Space paints a dab there
   * (a gradient: the first Space marks its start, the second places it; the eyedropper, armed
   * with O: takes the colour there), Enter finishes a placed gradient.
   */
  key(e, space) {
    const E = space === 'plane' ? this.studio.planeExtent : 1;
    const step = (e.shiftKey ? 0.1 : 0.02) * E;
    const moves = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] };
    const c = this.keyCursor[space];
    if (moves[e.key]) {
      e.preventDefault();
      const lo = space === 'plane' ? -E : 0, hi = space === 'plane' ? E : 1;
      c[0] = Math.min(hi, Math.max(lo, c[0] + moves[e.key][0]));
      c[1] = Math.min(hi, Math.max(lo, c[1] + moves[e.key][1]));
      this.redrawSpace(space);
      return;
    }
    if (e.key === ' ') {
      e.preventDefault();
      if (!this.studio.canEdit || !this.studio.selectedConfig) return;
      if (this.studio.eyedropperArmed) { this.studio.eyedropLayer(space, [...c]); return; }
      if (this.tool === 'gradient') {
        if (!this.keyStart || this.keyStart.space !== space) { this.keyStart = { space, at: [...c] }; this.redrawSpace(space); return; }
        const from = this.keyStart.at;
        this.keyStart = null;
        this.paint({ space, points: [from, [...c]] }, [from, [...c]]);
        return;
      }
      this.paint({ space, points: [[...c]] }, [[...c]]);
      return;
    }
    if (e.key === 'Enter') { e.preventDefault(); e.stopPropagation(); this.keyStart = null; this.finishGradient(); }
  }

  redrawSpace(space) {
    if (space === 'plane') this.studio.planeView.redraw();
    else this.requestDraw();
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
    // The axes' names on a dark backing: readable over a bright layer.
    const polar = c.parameterisation === 'polar';
    ctx.font = '11px system-ui';
    const label = (text, x, y) => {
      ctx.fillStyle = '#000000b0'; ctx.fillRect(x - 2, y - 10, ctx.measureText(text).width + 4, 13);
      ctx.fillStyle = '#d0d4da'; ctx.fillText(text, x, y);
    };
    const across = polar ? 'angle →' : 'x →';
    label(across, w - ctx.measureText(across).width - 5, w - 4);
    label(polar ? '↑ radius (inside the curve)' : '↑ y', 4, 12);
    for (const p of [...this.pending, ...(this.stroke ? [this.stroke] : [])])
      if (p.space === 'layer' && !p.editHandle) this.drawStroke(ctx, p, w, (q) => [q[0] * w, (1 - q[1]) * w], w);
    this.drawHandles(ctx, 'layer', (q) => [q[0] * w, (1 - q[1]) * w]);
    if (this.canvas.matches(':focus-visible')) this.drawKeyCursor(ctx, 'layer', (q) => [q[0] * w, (1 - q[1]) * w], w);
  }

  /** The placed gradient's handles, where it was placed: drag an end or a middle stop to move it. */
  drawHandles(ctx, space, px) {
    const g = this.placed?.op;
    if (g && g.space === space && this.tool === 'gradient' && g.layer === this.layer && g.config === this.studio.selected) {
      const moving = this.stroke?.editHandle;
      const live = moving ? this.stroke.points[this.stroke.points.length - 1] : null;
      const at = (name) => (moving === name ? live : g[name]);
      const [a, b] = [at('start'), at('end')].map(px);
      ctx.strokeStyle = '#ffffff'; ctx.setLineDash([4, 4]);
      ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke(); ctx.setLineDash([]);
      for (const [x, y] of [a, b]) { ctx.beginPath(); ctx.arc(x, y, 6, 0, 2 * Math.PI); ctx.stroke(); }
      for (let k = 1; k < g.stops.length - 1; ++k) {
        const t = moving === `stop-${k}` ? projectOn(at('start'), at('end'), live) : g.stops[k].position;
        const [x, y] = px(lerp(at('start'), at('end'), t));
        ctx.fillStyle = linearToHex(g.stops[k].color);
        ctx.beginPath(); ctx.arc(x, y, 5, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
      }
    }
  }

  /** The keyboard's brush cursor (and a gradient's start marked with Space). */
  drawKeyCursor(ctx, space, toPixel, unit) {
    const [x, y] = toPixel(this.keyCursor[space]);
    const r = Math.max(4, (this.tool === 'gradient' ? 0.02 : this.settings().radius) * unit);
    ctx.strokeStyle = '#f0b54a'; ctx.lineWidth = 1.5;
    ctx.beginPath(); ctx.arc(x, y, r, 0, 2 * Math.PI); ctx.stroke();
    ctx.beginPath(); ctx.moveTo(x - 4, y); ctx.lineTo(x + 4, y); ctx.moveTo(x, y - 4); ctx.lineTo(x, y + 4); ctx.stroke();
    if (this.keyStart?.space === space) {
      const [sx, sy] = toPixel(this.keyStart.at);
      ctx.setLineDash([4, 4]); ctx.beginPath(); ctx.moveTo(sx, sy); ctx.lineTo(x, y); ctx.stroke(); ctx.setLineDash([]);
    }
    ctx.lineWidth = 1;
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
    const [r, g, b] = (s.op?.color ?? (this.tool === 'eraser' ? BLANK.color : set.color)).map((v) => Math.round(255 * linearToSrgb(v)));
    ctx.fillStyle = `rgba(${r},${g},${b},0.5)`;
    if ((s.op ? s.op.eraser : this.tool === 'eraser' && set.eraseTo === 'black')) ctx.fillStyle = 'rgba(0,0,0,0.6)';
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
      if (p.space === 'plane' && !p.editHandle) this.drawStroke(ctx, p, w, toPixel, (w / 2) / E);
    this.drawHandles(ctx, 'plane', toPixel);
    if (document.getElementById('plane-view').matches(':focus-visible')) this.drawKeyCursor(ctx, 'plane', toPixel, (w / 2) / E);
  }
}
