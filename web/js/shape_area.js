// The shape area: the polar curve of the configuration this page has selected (Studio.selected,
// its own, not the document's saved key) on its sketching plane, with control points and tangent
// handles (paper section 4, Figure 4(a), (b)).
//   sketch      a closed stroke replaces the whole curve (the server fits it);
//   select-arc  a first stroke selects an arc of the curve, a second one replaces that arc;
//   edit        drag a point (its radius) or a tangent handle; the wheel scales the curve.
// A drag streams its ops while it lasts (js/op_stream.js), so the 3D view follows it, and is one
// undo step; the handle is drawn from this page's copy at once, under the pointer.
// The user's stroke shows at once; when the fit comes back, stroke and fitted curve show together
// for a moment. While sketching, a stroke that is not star-shaped about the centre is flagged.
import { curveRadius, sampleCurve, starShaped, wrapAngle } from './curve.js';
import { OpStream } from './op_stream.js';

const HANDLE = 0.25;  // angular offset of a tangent handle from its point (radians)
const WHEEL_REST_MS = 400;  // a wheel that rests this long ends its scale drag

export class ShapeArea {
  constructor(canvas, studio) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.studio = studio;
    this.tool = 'sketch';
    this.stroke = null;      // points being drawn
    this.feedback = null;    // {stroke, until}
    this.arc = null;         // {begin, end, points} of a selection stroke
    this.drag = null;
    this.selectedPoint = -1;
    this.broken = new Set(); // points whose handles move apart
    this.preview = null;     // {index, point} while dragging
    this.wheelFactor = 1;
    canvas.addEventListener('pointerdown', (e) => this.down(e));
    canvas.addEventListener('pointermove', (e) => this.move(e));
    canvas.addEventListener('pointerup', (e) => this.up(e));
    canvas.addEventListener('pointerleave', () => studio.presence({ cursor: null }));
    canvas.addEventListener('wheel', (e) => this.wheel(e), { passive: false });
    canvas.addEventListener('keydown', (e) => this.key(e));
  }

  /**
   * The keyboard: left and right pick the previous or next control point (and the Edit points
   * tool), up and down move it out or in (Shift: five times as far), + and - scale the whole
   * curve. A point's move is sent once the keys rest.
   */
  key(e) {
    const c = this.config();
    const doc = this.studio.mirror.doc;
    if (!c || !doc) return;
    const n = doc.highlight.angles.length;
    if (e.key === 'ArrowLeft' || e.key === 'ArrowRight') {
      e.preventDefault();
      if (this.tool !== 'edit') this.studio.setShapeTool('edit');
      this.commitKeyEdit();
      const from = this.selectedPoint < 0 ? 0 : this.selectedPoint + (e.key === 'ArrowRight' ? 1 : -1);
      this.selectedPoint = ((from % n) + n) % n;
      this.showPoint();
      this.draw();
      return;
    }
    if ((e.key === 'ArrowUp' || e.key === 'ArrowDown') && this.studio.canEdit) {
      e.preventDefault();
      if (this.tool !== 'edit') this.studio.setShapeTool('edit');
      if (this.selectedPoint < 0 || this.selectedPoint >= n) this.selectedPoint = 0;
      const i = this.selectedPoint;
      if (!this.preview || this.preview.index !== i) this.preview = { index: i, point: { ...c.points[i] } };
      const step = (e.shiftKey ? 0.05 : 0.01) * (e.key === 'ArrowUp' ? 1 : -1);
      this.preview.point.radius = Math.min(2, Math.max(0.001, Math.round((this.preview.point.radius + step) * 1000) / 1000));
      this.showPoint();
      this.draw();
      clearTimeout(this.keyTimer);
      this.keyTimer = setTimeout(() => this.commitKeyEdit(), 350);
      return;
    }
    if ((e.key === '+' || e.key === '=' || e.key === '-') && this.studio.canEdit) {
      e.preventDefault();
      this.studio.edit({ kind: 'scale-curve', config: this.studio.selected, factor: e.key === '-' ? 0.95 : 1 / 0.95 }).catch(() => {});
    }
  }

  /** Sends the point moved with the keyboard, if one waits. */
  commitKeyEdit() {
    clearTimeout(this.keyTimer);
    this.keyTimer = null;
    if (!this.preview || this.drag) return;
    const { index, point } = this.preview;
    this.studio.edit({ kind: 'edit-control-point', config: this.studio.selected, index, radius: point.radius })
      .catch(() => {}).finally(() => { this.preview = null; this.showPoint(); this.draw(); });
  }

  /** The selected point as numbers, under the canvas (and for a screen reader). */
  showPoint() {
    const el = document.getElementById('shape-readout');
    const doc = this.studio.mirror.doc;
    const i = this.selectedPoint;
    if (!el) return;
    if (!doc || i < 0 || i >= doc.highlight.angles.length || this.tool !== 'edit') { if (el.textContent) el.textContent = ''; return; }
    const p = this.points()[i];
    const text = `point ${i + 1} of ${doc.highlight.angles.length} · angle ${((doc.highlight.angles[i] * 180) / Math.PI).toFixed(1)}° · radius ${p.radius.toFixed(3)}`;
    if (el.textContent !== text) el.textContent = text;
  }

  get extent() { return this.studio.planeExtent; }

  toPlane(e) {
    const r = this.canvas.getBoundingClientRect();
    const E = this.extent;
    return [(((e.clientX - r.left) / r.width) * 2 - 1) * E, (1 - ((e.clientY - r.top) / r.height) * 2) * E];
  }

  toPixel([x, y]) {
    const w = this.canvas.width, E = this.extent;
    return [w / 2 + (x / E) * (w / 2), w / 2 - (y / E) * (w / 2)];
  }

  config() { return this.studio.selectedConfig; }

  points() {
    const c = this.config();
    if (!c) return [];
    if (!this.preview) return c.points;
    const pts = c.points.map((p) => ({ ...p }));
    pts[this.preview.index] = this.preview.point;
    return pts;
  }

  handles(i) {
    const h = this.studio.mirror.doc.highlight;
    const p = this.points()[i];
    const a = h.angles[i];
    const polar = (theta, r) => [r * Math.cos(theta), r * Math.sin(theta)];
    return {
      point: polar(a, p.radius),
      left: polar(a - HANDLE, p.radius - p.tangentLeft * HANDLE),
      right: polar(a + HANDLE, p.radius + p.tangentRight * HANDLE),
    };
  }

  hit(e) {
    const doc = this.studio.mirror.doc;
    if (!doc) return null;
    const r = this.canvas.getBoundingClientRect();
    const scale = this.canvas.width / r.width;
    const mx = (e.clientX - r.left) * scale, my = (e.clientY - r.top) * scale;
    let best = null, bestD = 9 * scale;
    const consider = (index, part, p) => {
      const [x, y] = this.toPixel(p);
      const d = Math.hypot(x - mx, y - my);
      if (d < bestD) { bestD = d; best = { index, part }; }
    };
    const n = doc.highlight.angles.length;
    if (this.selectedPoint >= 0 && this.selectedPoint < n) {
      const hs = this.handles(this.selectedPoint);
      consider(this.selectedPoint, 'left', hs.left);
      consider(this.selectedPoint, 'right', hs.right);
    }
    for (let i = 0; i < n; ++i) consider(i, 'point', this.handles(i).point);
    return best;
  }

  down(e) {
    if (!this.studio.canEdit || !this.config()) return;
    this.canvas.setPointerCapture(e.pointerId);
    const p = this.toPlane(e);
    if (this.tool === 'edit') {
      const hit = this.hit(e);
      if (hit) {
        this.commitKeyEdit();
        this.selectedPoint = hit.index;
        this.drag = { ...hit, config: this.studio.selected, start: { ...this.config().points[hit.index] } };
        this.preview = { index: hit.index, point: { ...this.config().points[hit.index] } };
        this.dragStream = new OpStream((op, drag) => this.studio.edit(op, { drag }));
      }
      this.draw();
      return;
    }
    this.stroke = [p];
    this.studio.setWarning('');
  }

  move(e) {
    const p = this.toPlane(e);
    this.studio.presence({ cursor: { area: 'plane', x: p[0], y: p[1] } });
    if (this.drag && this.preview) {
      const h = this.studio.mirror.doc.highlight;
      const a = h.angles[this.drag.index];
      const pt = this.preview.point;
      if (this.drag.part === 'point') {
        // The point moves along its own angle: its radius is the projection on that ray.
        pt.radius = Math.min(2, Math.max(0.001, p[0] * Math.cos(a) + p[1] * Math.sin(a)));
      } else {
        const theta = this.drag.part === 'left' ? a - HANDLE : a + HANDLE;
        const along = p[0] * Math.cos(theta) + p[1] * Math.sin(theta);
        const t = Math.max(-50, Math.min(50, (along - pt.radius) / (this.drag.part === 'left' ? -HANDLE : HANDLE)));
        if (this.drag.part === 'left') pt.tangentLeft = t; else pt.tangentRight = t;
        if (!this.broken.has(this.drag.index)) { pt.tangentLeft = t; pt.tangentRight = t; }
      }
      this.draw();
      this.streamDrag();
      return;
    }
    if (!this.stroke) return;
    this.stroke.push(p);
    if (this.tool === 'sketch' && this.stroke.length > 8)
      this.studio.setWarning(starShaped(this.stroke) ? '' : 'not star-shaped about the centre: the fit follows the outline as seen from the centre');
    this.draw();
  }

  /**
   * The dragged point as it is now goes to the server when the drag's turn comes (the newest
   * position replaces one still waiting); nothing when it is where the last op left it.
   */
  streamDrag() {
    const drag = this.drag;
    const stream = this.dragStream;
    if (!drag || !stream) return;
    stream.push(() => {
      const p = this.preview && this.preview.index === drag.index ? this.preview.point : null;
      if (!p) return null;
      const last = drag.sent ?? drag.start;
      if (p.radius === last.radius && p.tangentLeft === last.tangentLeft && p.tangentRight === last.tangentRight) return null;
      drag.sent = { ...p };
      return { kind: 'edit-control-point', config: drag.config, index: drag.index, radius: p.radius, tangentLeft: p.tangentLeft, tangentRight: p.tangentRight };
    });
  }

  up() {
    if (this.drag && this.preview) {
      // The last position is sent (if it is not already); the page's copy shows the point
      // until the server's answer to it is in the mirror.
      this.streamDrag();
      const stream = this.dragStream;
      this.drag = null;
      stream.end().then(() => {
        if (this.dragStream !== stream) return;  // a newer drag owns the preview
        this.dragStream = null;
        this.preview = null;
        this.draw();
      });
      return;
    }
    const stroke = this.stroke;
    this.stroke = null;
    if (!stroke || stroke.length < 4) { this.draw(); return; }
    const config = this.studio.selected;
    if (this.tool === 'select-arc' && !this.arc) {
      this.arc = arcOf(stroke);
      this.studio.setWarning('now sketch the new shape of the highlighted arc');
      this.draw();
      return;
    }
    const op = { kind: 'sketch-fit', config, points: stroke };
    if (this.tool === 'select-arc') {
      op.arc = { begin: this.arc.begin, end: this.arc.end };
      op.closed = false;
      this.arc = null;
      this.studio.setWarning('');
    }
    this.feedback = { stroke, until: Infinity };
    this.draw();
    this.studio.edit(op).then((ack) => {
      if (ack?.fit) this.studio.setResidual(ack.fit);
      this.feedback = { stroke, until: performance.now() + 900 };
      this.draw();
      setTimeout(() => this.draw(), 950);
    }, () => { this.feedback = null; this.draw(); });
  }

  /**
   * The wheel scales the curve with Edit points only; with the other tools it scrolls the panel.
   * A turn of the wheel (until it rests for WHEEL_REST_MS) is a drag: its scales stream, the
   * factor turned since the last op going in the next, and it is one undo step.
   */
  wheel(e) {
    if (this.tool !== 'edit' || !this.studio.canEdit || !this.config()) return;
    e.preventDefault();
    this.wheelFactor *= e.deltaY > 0 ? 0.95 : 1 / 0.95;
    if (!this.wheelStream) this.wheelStream = new OpStream((op, drag) => this.studio.edit(op, { drag }));
    const config = this.studio.selected;
    this.wheelStream.push(() => {
      const factor = this.wheelFactor;
      this.wheelFactor = 1;
      return factor === 1 ? null : { kind: 'scale-curve', config, factor };
    });
    clearTimeout(this.wheelTimer);
    this.wheelTimer = setTimeout(() => {
      this.wheelTimer = null;
      const stream = this.wheelStream;
      this.wheelStream = null;
      stream?.end();
    }, WHEEL_REST_MS);
  }

  toggleBreak() {
    const i = this.selectedPoint;
    const c = this.config();
    if (i < 0 || !c) { this.studio.notify('Select a control point first (Edit points, then click one).', 'info'); return; }
    if (this.broken.has(i)) {
      this.broken.delete(i);
      const p = c.points[i];
      const t = (p.tangentLeft + p.tangentRight) / 2;
      this.studio.edit({ kind: 'edit-control-point', config: this.studio.selected, index: i, tangentLeft: t, tangentRight: t });
    } else {
      this.broken.add(i);
      this.studio.notify('Tangents broken: drag either handle on its own to make a corner.', 'info');
    }
    this.draw();
  }

  draw() {
    this.showPoint();
    const { ctx, canvas } = this;
    const w = canvas.width;
    ctx.clearRect(0, 0, w, w);
    ctx.fillStyle = '#0c0c0e'; ctx.fillRect(0, 0, w, w);
    ctx.strokeStyle = '#23262d';
    const E = this.extent;
    for (let r = 0.1; r < E * 1.5; r += 0.1) {
      const [cx, cy] = this.toPixel([0, 0]);
      ctx.beginPath(); ctx.arc(cx, cy, (r / E) * (w / 2), 0, 2 * Math.PI); ctx.stroke();
    }
    ctx.beginPath(); ctx.moveTo(0, w / 2); ctx.lineTo(w, w / 2); ctx.moveTo(w / 2, 0); ctx.lineTo(w / 2, w); ctx.stroke();
    const doc = this.studio.mirror.doc;
    if (!doc) return;
    const h = doc.highlight;
    // Other configurations, faint; the selected one bright.
    const mine = this.studio.selected;
    h.configs.forEach((c, k) => {
      if (k === mine) return;
      this.path(sampleCurve(h.angles, c.points), this.studio.configColor(k, 0.35), 1);
    });
    const pts = this.points();
    this.path(sampleCurve(h.angles, pts), this.studio.configColor(mine), 2);
    if (this.arc) this.path(arcSamples(h.angles, pts, this.arc), '#ffffff', 5);
    if (this.tool === 'edit') {
      for (let i = 0; i < pts.length; ++i) {
        const [x, y] = this.toPixel(this.handles(i).point);
        ctx.fillStyle = i === this.selectedPoint ? '#fff' : '#aaa';
        ctx.fillRect(x - 3, y - 3, 6, 6);
      }
      if (this.selectedPoint >= 0 && this.selectedPoint < pts.length) {
        const hs = this.handles(this.selectedPoint);
        const [px, py] = this.toPixel(hs.point);
        for (const side of ['left', 'right']) {
          const [x, y] = this.toPixel(hs[side]);
          ctx.strokeStyle = this.broken.has(this.selectedPoint) ? '#ff9f43' : '#8ab4ff';
          ctx.beginPath(); ctx.moveTo(px, py); ctx.lineTo(x, y); ctx.stroke();
          ctx.beginPath(); ctx.arc(x, y, 4, 0, 2 * Math.PI); ctx.stroke();
        }
      }
    }
    const fb = this.feedback;
    if (fb && performance.now() < fb.until) this.path(fb.stroke, '#ffffffaa', 1.5);
    else this.feedback = null;
    if (this.stroke) this.path(this.stroke, '#ffffff', 1.5);
    // Where a pick fell on this plane, and other people's cursors.
    if (this.studio.pickMark) this.cross(this.studio.pickMark, '#ffd84a');
    for (const c of this.studio.cursors('plane')) this.cross([c.x, c.y], c.color, c.name);
  }

  path(points, color, width) {
    const { ctx } = this;
    ctx.strokeStyle = color; ctx.lineWidth = width;
    ctx.beginPath();
    points.forEach((p, i) => { const [x, y] = this.toPixel(p); if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y); });
    ctx.stroke();
    ctx.lineWidth = 1;
  }

  cross(p, color, label) {
    const { ctx } = this;
    const [x, y] = this.toPixel(p);
    ctx.strokeStyle = color;
    ctx.beginPath(); ctx.moveTo(x - 6, y); ctx.lineTo(x + 6, y); ctx.moveTo(x, y - 6); ctx.lineTo(x, y + 6); ctx.stroke();
    if (label) { ctx.fillStyle = color; ctx.font = '11px system-ui'; ctx.fillText(label, x + 7, y - 7); }
  }
}

/** The counter-clockwise arc of angles a stroke covers: [begin, end] in [0, 2pi). */
export function arcOf(stroke) {
  const unwrapped = [Math.atan2(stroke[0][1], stroke[0][0])];
  for (let k = 1; k < stroke.length; ++k) {
    const previous = Math.atan2(stroke[k - 1][1], stroke[k - 1][0]);
    const a = Math.atan2(stroke[k][1], stroke[k][0]);
    const step = Math.atan2(Math.sin(a - previous), Math.cos(a - previous));
    unwrapped.push(unwrapped[k - 1] + step);
  }
  const lo = Math.min(...unwrapped), hi = Math.max(...unwrapped);
  return { begin: wrapAngle(lo), end: wrapAngle(Math.min(hi, lo + 2 * Math.PI - 1e-3)) };
}

function arcSamples(angles, points, arc) {
  let span = arc.end - arc.begin;
  if (span <= 0) span += 2 * Math.PI;
  const out = [];
  for (let k = 0; k <= 64; ++k) {
    const theta = arc.begin + (span * k) / 64;
    const r = curveRadius(angles, points, theta);
    out.push([r * Math.cos(theta), r * Math.sin(theta)]);
  }
  return out;
}
