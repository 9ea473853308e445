// The comments panel (a tab of the drawer, js/drawer.js): comments pinned to a look. Writing one
// pins it to this page's light (local frame) and camera and, when a point of the 3D view was
// picked (a click on the model), to that point; the list shows every comment of the document
// with its thread, the open ones by default; a click on a comment puts this page's light and
// camera where it was written and marks its point in the 3D view (or on the plane view, for a
// point of the plane), as long as the camera stays there. Writing, replying, resolving,
// reopening and deleting are the WebSocket's `comment`, `reply`, `resolve` and `delete-comment`
// messages (docs/protocol.md, "Comments"), so they are this person's (their author id), and any
// token may send them: a view-only reviewer comments too. Other people's comments arrive live (comment-added, comment-updated,
// comment-deleted); the list is read again (GET .../comments) at every welcome. Delete is shown
// for this person's own comments and to editors (`delete-comment`: the server checks the same).
import { el, notify, plainError, setText } from './ui.js';

/** The longest text a comment or a reply may have, in bytes of UTF-8 (protocol/limits.h). */
export const COMMENT_MAX_BYTES = 4000;

const FILTERS = { open: 'Open', resolved: 'Resolved', all: 'All' };

/** A light in the local frame as words: azimuth from the tangent, elevation above the surface. */
export function lightWords(l) {
  const az = ((Math.atan2(l[1], l[0]) * 180) / Math.PI + 360) % 360;
  const elev = (Math.asin(Math.max(-1, Math.min(1, l[2] / Math.hypot(...l)))) * 180) / Math.PI;
  return `light ${az.toFixed(0)}°, ${elev.toFixed(0)}° up`;
}

/** Where a comment was written, in words ("light 30°, 45° up · view yaw 20°, pitch 10° · a point"). */
export function pinWords(pin) {
  const c = pin.camera ?? {};
  const where = [lightWords(pin.light), `view yaw ${(((c.yaw ?? 0) % 360 + 360) % 360).toFixed(0)}°, pitch ${(c.pitch ?? 0).toFixed(0)}°`];
  if (pin.point) where.push('a point of the model');
  else if (pin.plane) where.push(`plane (${pin.plane[0].toFixed(2)}, ${pin.plane[1].toFixed(2)})`);
  return where.join(' · ');
}

/**
 * Where world point p falls in a frame of `width` x `height` pixels (row 0 on top) drawn by the
 * renderer's orbit camera (renderer.cpp's orbitEye: yaw about +Y, pitch up, looking at the origin,
 * +Y up, vertical field of view fovY); null behind the camera.
 */
export function projectToFrame(p, camera, width, height) {
  const yaw = (camera.yaw * Math.PI) / 180, pitch = (camera.pitch * Math.PI) / 180;
  // As core/camera.h places it: the eye orbits the look-at target, not the origin.
  const target = camera.target ?? [0, 0, 0];
  const eye = [Math.sin(yaw) * Math.cos(pitch), Math.sin(pitch), Math.cos(yaw) * Math.cos(pitch)].map((v, i) => target[i] + v * camera.distance);
  const sub = (a, b) => a.map((v, i) => v - b[i]);
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => { const n = Math.hypot(...a) || 1; return a.map((v) => v / n); };
  const f = norm(sub(target, eye));
  const r = norm(cross(f, [0, 1, 0]));
  const u = cross(r, f);
  const d = sub(p, eye);
  const z = dot(d, f);
  if (z <= 1e-6) return null;
  const t = Math.tan(((camera.fovY ?? 40) * Math.PI) / 360);
  const x = dot(d, r) / (z * t * (width / height)), y = dot(d, u) / (z * t);
  return [((x + 1) / 2) * width, ((1 - y) / 2) * height];
}

function sameCamera(a, b) {
  if (!a || !b) return false;
  const near = (x, y) => Math.abs((x ?? 0) - (y ?? 0)) < 1e-6;
  const at = (c, i) => (c.target ?? [0, 0, 0])[i];
  return ['yaw', 'pitch', 'distance', 'fovY'].every((k) => near(a[k], b[k])) && [0, 1, 2].every((i) => near(at(a, i), at(b, i)));
}

function timeWords(ms) {
  const d = new Date(ms);
  return new Date().toDateString() === d.toDateString() ? d.toLocaleTimeString() : d.toLocaleString();
}

export class CommentsPanel {
  /**
   * `studio`: the running studio (js/app.js: docId, api(), conn, light, camera, setLight(),
   * sendView(), showCamera(), canEdit, planeExtent and the two views' overlays); `drawer`: the
   * drawer whose tab this is; `personColor`: a person's colour from their author id.
   */
  constructor(studio, drawer, { personColor = () => '#888' } = {}) {
    this.studio = studio;
    this.drawer = drawer;
    this.personColor = personColor;
    this.comments = new Map();  // id -> comment, as the server sent it
    this.pending = new Map();   // seq -> {resolve, reject}: this page's comment messages
    this.picked = null;         // the last picked point of the 3D view {position, normal}
    this.marked = null;         // the comment whose point is marked
    this.me = null;             // this page's author id (the welcome's)
    this.build();
    drawer.addTab({ id: 'comments', label: 'Comments', panel: this.panel, title: 'Comments pinned to a light and a view: write, reply, resolve, go to one' });
    studio.modelView.overlays.push((ctx, w, h) => this.drawModelMark(ctx, w, h));
    studio.planeView.overlays.push((ctx, w) => this.drawPlaneMark(ctx, w));
  }

  get docPath() { return `/api/docs/${encodeURIComponent(this.studio.docId)}`; }

  /** Listens to the connection: welcomes (read the list again), picks, comment broadcasts, rejects. */
  attach(conn) {
    conn.addEventListener('message', (e) => this.onMessage(e.detail));
  }

  onMessage(m) {
    switch (m.type) {
      case 'welcome': this.me = m.author?.id ?? this.me; this.picked = null; this.reload(); break;
      case 'pick': this.picked = m.hit ? { position: m.position, normal: m.normal } : null; this.showPin(); break;
      case 'comment-added': case 'comment-updated': this.put(m.comment); this.answered(m.seq, m.comment); break;
      case 'comment-deleted': this.comments.delete(m.id); if (this.marked?.id === m.id) this.mark(null); this.render(); this.answered(m.seq, null); break;
      case 'reject': this.refused(m); break;
      default: break;
    }
  }

  // ---- the panel --------------------------------------------------------------------------------

  build() {
    this.count = el('span', { id: 'comments-count', class: 'hint', 'aria-live': 'polite' });
    this.filter = el('select', { id: 'comments-filter' });
    for (const [value, label] of Object.entries(FILTERS)) this.filter.append(el('option', { value, text: label }));
    this.filter.addEventListener('change', () => this.render());
    this.text = el('textarea', { id: 'comment-text', rows: 3, maxLength: COMMENT_MAX_BYTES, placeholder: 'What do you see here?', 'aria-describedby': 'comment-pin' });
    this.pinText = el('p', { id: 'comment-pin', class: 'hint' });
    this.send = el('button', { id: 'comment-send', type: 'submit', text: 'Comment' });
    const form = el('form', { id: 'comment-form', class: 'comment-form' },
      el('label', { for: 'comment-text', text: 'New comment' }), this.text, this.pinText, this.send);
    form.addEventListener('submit', (e) => { e.preventDefault(); this.write(); });
    this.text.addEventListener('keydown', (e) => { if (e.key === 'Enter' && (e.ctrlKey || e.metaKey)) { e.preventDefault(); this.write(); } });
    this.text.addEventListener('focus', () => this.showPin());
    this.list = el('ol', { id: 'comments-list', class: 'comments-list', 'aria-label': 'Comments' });
    this.panel = el('section', { id: 'comments-panel', class: 'drawer-panel' },
      el('div', { class: 'panel-head' }, this.count, el('label', { for: 'comments-filter', text: 'Show' }), this.filter),
      form,
      el('div', { class: 'comments-scroll' }, this.list));
    this.showPin();
    this.render();
  }

  /** The pin a comment written now gets: this page's light and camera, and its picked point. */
  pinNow() {
    const c = this.studio.camera ?? {};
    const camera = { yaw: c.yaw ?? 0, pitch: c.pitch ?? 0, distance: c.distance ?? 3, fovY: c.fovY ?? 40 };
    if (c.target && c.target.some((v) => v !== 0)) camera.target = [...c.target];  // a panned view
    const pin = { light: [...this.studio.light], camera };
    if (this.picked) pin.point = { position: [...this.picked.position], normal: [...this.picked.normal] };
    return pin;
  }

  showPin() {
    if (!this.studio.camera) { setText(this.pinText, 'Pinned to your light and view once the document is open.'); return; }
    setText(this.pinText, `Pinned to ${pinWords(this.pinNow())}${this.picked ? '' : ' (click the model first to pin a point)'}.`);
  }

  /** A change of light, camera or view size: the pin readout and the mark follow. */
  viewChanged() {
    this.showPin();
    this.studio.modelView.redraw();
    this.studio.planeView.redraw();
  }

  // ---- reading and showing ------------------------------------------------------------------------

  async reload() {
    if (!this.studio.docId) return;
    try {
      const { comments } = await this.studio.api(`${this.docPath}/comments`);
      this.comments = new Map(comments.map((c) => [c.id, c]));
    } catch (e) {
      notify(`The comments could not be read: ${plainError(e)}`);
      return;
    }
    if (this.marked) this.marked = this.comments.get(this.marked.id) ?? null;
    this.render();
  }

  put(comment) {
    this.comments.set(comment.id, comment);
    if (this.marked?.id === comment.id) this.marked = comment;
    this.render();
  }

  render() {
    const all = [...this.comments.values()].sort((a, b) => a.id - b.id);
    const open = all.filter((c) => !c.resolved).length;
    setText(this.count, `${open} open, ${all.length - open} resolved`);
    const which = this.filter.value;
    const shown = all.filter((c) => which === 'all' || (which === 'open') === !c.resolved);
    const focused = document.activeElement?.closest?.('.comment')?.dataset.id;
    this.list.replaceChildren(...shown.map((c) => this.row(c)));
    if (!shown.length) this.list.append(el('li', { class: 'hint comments-empty', text: which === 'resolved' ? 'No resolved comments.' : which === 'open' ? 'No open comments.' : 'No comments yet.' }));
    if (focused) this.list.querySelector(`.comment[data-id="${focused}"] .comment-go`)?.focus({ preventScroll: true });
  }

  row(c) {
    const who = c.author_name || c.author;
    // Its name is what it shows (who, when, open or resolved, the text, where); the title says
    // what a click does.
    const go = el('button', { type: 'button', class: 'comment-go', title: 'Put your light and view where this comment was written, and mark its point' },
      el('span', { class: 'comment-meta' },
        el('span', { class: 'comment-who', text: who, style: `color: ${this.personColor(c.author)}` }),
        el('time', { class: 'hint', dateTime: new Date(c.time_ms).toISOString(), text: `${timeWords(c.time_ms)} · v${c.version}` }),
        el('span', { class: `comment-state${c.resolved ? ' resolved' : ''}`, text: c.resolved ? 'resolved' : 'open' })),
      el('span', { class: 'comment-text', text: c.text }),
      el('span', { class: 'comment-where hint', text: pinWords(c.pin) }));
    go.addEventListener('click', () => this.goTo(c.id));
    const thread = el('ol', { class: 'comment-thread', 'aria-label': `Replies to ${who}` },
      ...c.replies.map((r) => el('li', {}, el('strong', { text: r.author_name || r.author, style: `color: ${this.personColor(r.author)}` }), ` ${r.text} `, el('time', { class: 'hint', dateTime: new Date(r.time_ms).toISOString(), text: timeWords(r.time_ms) }))));
    const replyId = `comment-reply-${c.id}`;
    const input = el('input', { id: replyId, type: 'text', maxLength: COMMENT_MAX_BYTES, placeholder: 'Reply…', 'aria-label': `Reply to ${who}` });
    const reply = el('form', { class: 'comment-reply' }, input, el('button', { type: 'submit', text: 'Reply' }));
    reply.addEventListener('submit', (e) => { e.preventDefault(); this.reply(c.id, input); });
    const resolve = el('button', { type: 'button', class: 'comment-resolve', text: c.resolved ? 'Reopen' : 'Resolve', title: c.resolved ? 'Open this comment again' : 'Mark this comment resolved' });
    resolve.addEventListener('click', () => this.resolve(c.id, !c.resolved));
    const actions = el('div', { class: 'comment-actions' }, resolve);
    if (this.studio.canEdit || (this.me && c.author === this.me)) {
      const del = el('button', { type: 'button', class: 'comment-delete', text: 'Delete', title: 'Delete this comment and its replies' });
      del.addEventListener('click', () => this.remove(c.id));
      actions.append(del);
    }
    if (c.resolution) actions.append(el('span', { class: 'hint', text: `${c.resolved ? 'resolved' : 'reopened'} by ${c.resolution.author_name || c.resolution.author}` }));
    return el('li', { class: `comment${this.marked?.id === c.id ? ' marked' : ''}`, 'data-id': String(c.id), 'data-resolved': String(c.resolved) },
      go, c.replies.length ? thread : null, reply, actions);
  }

  // ---- going to a comment -----------------------------------------------------------------------

  /** Puts this page's light and camera where comment `id` was written, and marks its point. */
  goTo(id) {
    const c = this.comments.get(id);
    if (!c) return;
    const s = this.studio;
    s.camera = { ...(s.camera ?? {}), ...c.pin.camera };
    if (s.camera.target && !c.pin.camera.target) s.camera.target = [0, 0, 0];
    s.cameraMoved?.();
    s.showCamera();
    this.mark(c);
    s.setLight([...c.pin.light]);  // sends the view (light and camera together)
    this.render();
  }

  mark(c) {
    this.marked = c;
    this.studio.modelView.redraw();
    this.studio.planeView.redraw();
  }

  /** The marked comment's point over the 3D view, while the camera is where it was written. */
  drawModelMark(ctx, w, h) {
    const c = this.marked;
    if (!c?.pin.point || !sameCamera(this.studio.camera, c.pin.camera)) return;
    const at = projectToFrame(c.pin.point.position, this.studio.camera, w, h);
    if (!at) return;
    this.drawPin(ctx, at, this.personColor(c.author));
  }

  /** The marked comment's point of the plane over the plane view. */
  drawPlaneMark(ctx, w) {
    const c = this.marked;
    if (!c?.pin.plane) return;
    const E = this.studio.planeExtent;
    this.drawPin(ctx, [w / 2 + (c.pin.plane[0] / E) * (w / 2), w / 2 - (c.pin.plane[1] / E) * (w / 2)], this.personColor(c.author));
  }

  drawPin(ctx, [x, y], color) {
    ctx.save();
    ctx.lineWidth = 2;
    ctx.strokeStyle = '#000';
    ctx.fillStyle = color;
    ctx.beginPath(); ctx.arc(x, y, 7, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    ctx.strokeStyle = '#fff';
    ctx.beginPath(); ctx.arc(x, y, 11, 0, 2 * Math.PI); ctx.stroke();
    ctx.restore();
  }

  // ---- writing ----------------------------------------------------------------------------------

  /** Sends a comment message; resolves with the comment its own broadcast carries, or rejects. */
  request(type, fields) {
    const conn = this.studio.conn;
    if (!conn || conn.state !== 'connected') return Promise.reject({ code: 'offline', message: 'not connected to the server' });
    const seq = ++conn.seq;  // the connection's counter: no seq is shared with an op's
    return new Promise((resolve, reject) => {
      this.pending.set(seq, { resolve, reject });
      conn.send({ type, seq, ...fields });
    });
  }

  answered(seq, comment) {
    const p = seq !== undefined && this.pending.get(seq);
    if (!p) return;
    this.pending.delete(seq);
    p.resolve(comment);
  }

  refused(m) {
    const p = this.pending.get(m.seq);
    if (!p) return;
    this.pending.delete(m.seq);
    p.reject(m);
  }

  async write() {
    const text = this.text.value.trim();
    if (!text) { notify('Write something first.'); this.text.focus(); return; }
    this.send.disabled = true;
    try {
      const made = await this.request('comment', { text, pin: this.pinNow() });
      this.text.value = '';
      this.marked = made;
      this.render();
    } catch (e) {
      notify(`The comment was not saved: ${plainError(e)}`);
    } finally {
      this.send.disabled = false;
    }
  }

  async reply(id, input) {
    const text = input.value.trim();
    if (!text) { input.focus(); return; }
    try {
      await this.request('reply', { comment: id, text });
      this.list.querySelector(`.comment[data-id="${id}"] .comment-reply input`)?.focus();
    } catch (e) {
      notify(`The reply was not saved: ${plainError(e)}`);
    }
  }

  async resolve(id, resolved) {
    try {
      await this.request('resolve', { comment: id, resolved });
    } catch (e) {
      notify(`The comment was not ${resolved ? 'resolved' : 'reopened'}: ${plainError(e)}`);
    }
  }

  async remove(id) {
    try {
      await this.request('delete-comment', { comment: id });
    } catch (e) {
      notify(`The comment was not deleted: ${plainError(e)}`);
    }
  }
}
