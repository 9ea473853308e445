// The history panel (a tab of the drawer, js/drawer.js): the document's versions, newest first,
// each with its author's display name, a readable summary of its op, its time and its names; a
// version is previewed over the 3D view (a still the server renders at that version under this
// page's light and camera), restored as a new version (the WebSocket `restore`: one set-document
// op by this author, one undo step), named and unnamed (REST named-versions), and compared with
// another (REST compare: both pictures, side by side or with a wipe, and the heat map of their
// difference with its largest and mean value). docs/protocol.md has the routes and messages.
//
// The list is read from the op log (GET /api/docs/{id}/ops), a page at a time from the newest
// version down (older pages load as the list scrolls to its end), and follows new versions live:
// each version the page's mirror reaches makes it read the log after its newest entry. Names
// come from GET .../named-versions and then from the `version-named` and `version-unnamed`
// broadcasts. A view-only page previews and compares; restoring and naming are edit-only.
import { answerError, el, notify, plainError, setAttr, setText } from './ui.js';

/** Versions read from the log per page (a document may have thousands). */
export const HISTORY_PAGE = 50;
/** The side, in pixels, of the larger side of a comparison's pictures. */
const COMPARE_SIDE = 360;
/** How long a change of light or camera waits before the preview is rendered again. */
const PREVIEW_REDRAW_MS = 250;
/** How long new versions gather before the log after the newest entry is read. */
const LIVE_READ_MS = 200;

const LAYER_WORDS = { color: 'colour layer', intensity: 'intensity layer' };

/** "key 2" for configuration index 1 (the studio counts keys from 1, the protocol from 0). */
function keyWords(config) { return Number.isInteger(config) ? `key ${config + 1}` : 'a key'; }

/** "colour layer of key 2". */
function layerWords(op) { return `${LAYER_WORDS[op.layer] ?? 'layer'} of ${keyWords(op.config)}`; }

/**
 * A readable summary of a log entry's op ("sketch fit on key 2", "brush on colour layer of
 * key 1"); `kind` is the log entry's (`op`, `undo`, `redo`, `replace`). An undo's op is the inverse
 * it applied, so it is said as what that put back.
 */
export function opSummary(op, kind = 'op') {
  if (kind === 'replace') return 'the whole document replaced';
  const what = opWords(op ?? {});
  return kind === 'undo' ? `undo: ${what}` : kind === 'redo' ? `redo: ${what}` : what;
}

function opWords(op) {
  switch (op.kind) {
    case 'sketch-fit': return `${op.arc ? 'arc re-sketched' : 'sketch fit'} on ${keyWords(op.config)}`;
    case 'edit-control-point': return `point ${op.index + 1} of ${keyWords(op.config)} moved`;
    case 'scale-curve': return `curve of ${keyWords(op.config)} scaled`;
    case 'resample-curve': return `curves resampled to ${op.count} points`;
    case 'set-curves': return 'curves set';
    case 'brush-stroke': return `${op.eraser ? 'eraser' : 'brush'} on ${layerWords(op)}${op.space === 'plane' ? ' (on the plane)' : ''}`;
    case 'gradient': return `${op.gradient ?? ''} gradient on ${layerWords(op)}`.trim();
    case 'filter': return `${op.filter} on the intensity of ${keyWords(op.config)}`;
    case 'set-layer':
      return op.width === 1 && op.height === 1 ? `${layerWords(op)} filled with one value` : `${layerWords(op)} set (an image)`;
    case 'restore-tiles': return `${layerWords(op)} put back`;
    case 'add-configuration': return op.name || op.source?.name ? `key added ("${op.name ?? op.source.name}")` : 'key added';
    case 'remove-configuration': return `${keyWords(op.index)} removed`;
    case 'select-configuration': return `saved key set to ${keyWords(op.index)}`;
    case 'set-key-direction': return `${keyWords(op.config)} moved on the hemisphere`;
    case 'set-parameterisation': return `${keyWords(op.config)} made ${op.parameterisation}`;
    case 'rename-configuration': return `${keyWords(op.config)} renamed "${op.name}"`;
    case 'set-diffuse': return 'diffuse colour changed';
    case 'set-lights': return 'lights changed';
    case 'set-mesh': return `mesh set to ${op.mesh}`;
    case 'set-camera': return 'camera changed';
    case 'set-background': return 'background changed';
    case 'set-tangent-rotation': return `tangents turned by ${op.degrees}°`;
    case 'set-document': return 'an earlier version restored';
    default: return op.kind ? op.kind.replace(/-/g, ' ') : 'an edit';
  }
}

/** A log entry's time: the clock time today, else the date and the time. */
export function timeWords(ms, now = Date.now()) {
  const d = new Date(ms);
  const today = new Date(now).toDateString() === d.toDateString();
  return today ? d.toLocaleTimeString() : `${d.toLocaleDateString()} ${d.toLocaleTimeString([], { hour: '2-digit', minute: '2-digit' })}`;
}

/**
 * What to say when a history request failed: a version or a name the server does not know is
 * said as such, not as a missing document.
 */
export function historyError(e, version) {
  if (e?.code === 'not-found' && (e.pointer === '/version' || e.pointer === '/a' || e.pointer === '/b'))
    return `There is no version ${version ?? 'of that number or name'} in this document.`;
  if (e?.code === 'not-found' && e.pointer === '/name') return 'No version has that name (any more).';
  if (e?.code === 'name-taken') return `${e.message?.match(/version \d+/)?.[0] ?? 'Another version'} already has that name: take it off there first, or choose another name.`;
  if (e?.code === 'rate-limited') return 'The server is still drawing your last pictures; try again in a moment.';
  return plainError(e);
}

/** The error a failed REST answer carries (its JSON `error`), or one made from its status. */

export class HistoryPanel {
  /**
   * `studio`: the running studio (js/app.js: its document id, token, api(), mirror, light,
   * camera, frameSize(), name and role); `drawer`: the drawer whose tab this is; `personColor`:
   * a person's colour from their author id (the avatars' colour).
   */
  constructor(studio, drawer, { personColor = () => '#888' } = {}) {
    this.studio = studio;
    this.drawer = drawer;
    this.personColor = personColor;
    this.entries = new Map();  // version -> log entry {version, author, name, kind, op, time_ms}
    this.names = new Map();    // version -> [{name, author, author_name, time_ms}]
    this.newest = null;        // the newest version read from the log (null: nothing read yet)
    this.oldest = null;        // the oldest version the list holds
    this.stale = true;         // the list must be read again when shown
    this.loading = false;
    this.active = null;        // the version whose row has the keyboard (roving tabindex)
    this.previewVersion = null;
    this.previewCall = 0;
    this.compareCall = 0;
    this.build();
    drawer.addTab({ id: 'history', label: 'History', panel: this.panel, title: 'History: the document\'s versions; preview, restore, name and compare them (H)' });
    drawer.addEventListener('change', (e) => { if (e.detail.open === 'history') this.refresh(); });
    studio.mirror.addEventListener('change', (e) => this.documentChanged(e.detail));
    document.addEventListener('keydown', (e) => {
      if (e.key === 'Escape' && this.previewVersion !== null && !document.querySelector('dialog[open]')) { e.preventDefault(); this.leavePreview(); }
    });
  }

  /** Listens to the connection for names given and taken off versions (after start()). */
  attach(conn) {
    conn.addEventListener('message', (e) => {
      const m = e.detail;
      if (m.type === 'version-named') { this.addName(m); this.renderNames(m.version); this.fillNameList(); }
      else if (m.type === 'version-unnamed') { this.removeName(m.name); this.renderNames(m.version); this.fillNameList(); }
    });
  }

  get docPath() { return `/api/docs/${encodeURIComponent(this.studio.docId)}`; }

  // ---- the panel --------------------------------------------------------------------------------

  build() {
    this.count = el('span', { id: 'history-count', class: 'hint' });
    this.list = el('ol', { id: 'history-list', 'aria-label': 'Versions, newest first', 'aria-describedby': 'history-help' });
    this.list.addEventListener('keydown', (e) => this.listKey(e));
    this.more = el('button', { id: 'history-more', type: 'button', text: 'Show older versions', hidden: true });
    this.more.addEventListener('click', () => this.loadOlder());
    const compare = el('button', { id: 'history-compare', type: 'button', text: 'Compare…', title: 'Compare two versions (a number or a name each) under this light and camera' });
    compare.addEventListener('click', () => this.openCompare(this.active ?? this.studio.mirror.version, this.studio.mirror.version));
    this.scroller = el('div', { class: 'history-scroll' }, this.list, this.more);
    this.panel = el('section', { id: 'history-panel', class: 'drawer-panel' },
      el('div', { class: 'panel-head' }, this.count, compare),
      this.scroller,
      el('p', { id: 'history-help', class: 'hint', text: 'Up and Down move through the versions, Enter previews one over the 3D view, Escape leaves the preview.' }));
    // The next page loads when the end of the list scrolls into sight.
    new IntersectionObserver((seen) => { if (seen.some((s) => s.isIntersecting) && !this.more.hidden) this.loadOlder(); }, { root: this.scroller })
      .observe(this.more);
    this.buildPreview();
    this.buildCompare();
  }

  /** Opens or closes the drawer on this panel. */
  toggle() { this.drawer.toggle('history'); }

  /** The mirror moved: new versions are read from the log when the list is shown. */
  documentChanged(detail) {
    this.renderCount();
    const v = this.studio.mirror.version;
    // A welcome (a reconnect) or a restored version: the log and the names are read again.
    if (detail.kind === 'load') { this.stale = true; this.namesStale = true; }
    if (this.newest !== null && v > this.newest) this.stale = true;
    if (!this.drawer.isOpen('history') || !this.stale) return;
    clearTimeout(this.liveTimer);
    this.liveTimer = setTimeout(() => this.refresh(), LIVE_READ_MS);
  }

  /** Reads what the list lacks: the first page, or the versions after its newest entry. */
  async refresh() {
    if (!this.studio.docId) { setText(this.count, 'No document is open.'); return; }
    if (!this.stale || this.loading || this.studio.mirror.version < 0) return;
    this.loading = true;
    this.stale = false;
    try {
      const now = this.studio.mirror.version;
      if (this.newest === null || now < this.newest || now - this.newest > 10 * HISTORY_PAGE) {
        // First read (or so far behind that reading everything between is not worth it).
        const since = Math.max(0, now - HISTORY_PAGE);
        const [page, named] = await Promise.all([this.readLog(since, now - since), this.readNames()]);
        this.entries.clear();
        this.list.replaceChildren();
        this.names = named;
        this.namesStale = false;
        this.newest = since;
        this.oldest = since + 1;
        this.addEntries(page.ops);
        if (since === 0) this.oldest = 0;
      } else {
        // After a reconnect the names are read again: one given while this page was away is in
        // no broadcast it heard.
        if (this.namesStale) {
          this.namesStale = false;
          this.names = await this.readNames();
          for (const v of this.entries.keys()) this.renderNames(v);
        }
        while (this.newest < this.studio.mirror.version) {
          const page = await this.readLog(this.newest, Math.min(1000, this.studio.mirror.version - this.newest));
          if (!page.ops.length) break;
          this.addEntries(page.ops);
        }
      }
      this.renderEnd();
      this.fillNameList();
    } catch (e) {
      // Read again when the panel is shown again or the document moves on, not in a loop.
      this.stale = true;
      this.loading = false;
      notify(`The history could not be read: ${historyError(e)}`);
      return;
    }
    this.loading = false;
    this.renderCount();
    this.markCurrent();
    // Versions that came while the log was read are read next; a log that does not have them yet
    // (it is read after their commit, so this is a race at most) is asked again a few times only.
    const behind = this.newest === null || this.newest < this.studio.mirror.version;
    this.behindReads = behind ? (this.behindReads ?? 0) + 1 : 0;
    if (this.stale || (behind && this.behindReads <= 3)) { this.stale = true; this.documentChanged({ kind: 'later' }); }
  }

  async readLog(since, limit) {
    if (limit < 1) return { ops: [], version: this.studio.mirror.version };
    return this.studio.api(`${this.docPath}/ops?since=${since}&limit=${Math.min(limit, 10000)}`);
  }

  async readNames() {
    const { named_versions: named } = await this.studio.api(`${this.docPath}/named-versions`);
    const out = new Map();
    for (const n of named) {
      if (!out.has(n.version)) out.set(n.version, []);
      out.get(n.version).push(n);
    }
    return out;
  }

  /** The next older page of the log, below the oldest row. */
  async loadOlder() {
    if (this.loading || this.oldest === null || this.oldest <= 0) return;
    this.loading = true;
    try {
      const last = this.oldest - 1;  // the newest version this page reads
      const since = Math.max(0, last - HISTORY_PAGE);
      const page = await this.readLog(since, last - since);
      this.addEntries(page.ops);
      this.oldest = since === 0 ? 0 : since + 1;
      this.renderEnd();
    } catch (e) {
      notify(`Older versions could not be read: ${historyError(e)}`);
    } finally {
      this.loading = false;
    }
    // New versions that came while this page was read wait for no further change to be read.
    if (this.stale) this.documentChanged({ kind: 'later' });
  }

  /** Log entries into rows, each where its version puts it (newest at the top). */
  addEntries(ops) {
    for (const entry of ops) {
      if (this.entries.has(entry.version)) continue;
      this.entries.set(entry.version, entry);
      const row = this.row(entry);
      const after = [...this.list.children].find((li) => Number(li.dataset.version) < entry.version);
      this.list.insertBefore(row, after ?? null);
      this.newest = Math.max(this.newest ?? 0, entry.version);
    }
    if (this.active === null || !this.rowOf(this.active)) this.setActive(this.list.firstElementChild ? Number(this.list.firstElementChild.dataset.version) : null, false);
  }

  /** The bottom of the list: version 0 (the document as created) once the log is read down to it. */
  renderEnd() {
    if (this.oldest === 0 && !this.rowOf(0)) {
      const created = { version: 0, kind: 'created', name: '', op: null, time_ms: null };
      this.list.append(this.row(created));
    }
    this.more.hidden = this.oldest === null || this.oldest <= 0;
    if (!this.more.hidden) setText(this.more, `Show versions before ${this.oldest}`);
  }

  renderCount() {
    const v = this.studio.mirror.version;
    let named = 0;
    for (const n of this.names.values()) named += n.length;
    setText(this.count, v < 0 ? '' : `version ${v} now${named ? ` · ${named} named` : ''}`);
  }

  rowOf(version) { return this.list.querySelector(`li[data-version="${version}"]`); }

  /** One version's row: a button that previews it, its names and (on the active row) its actions. */
  row(entry) {
    const v = entry.version;
    const what = entry.kind === 'created' ? 'the document as created' : opSummary(entry.op, entry.kind);
    const who = entry.kind === 'created' ? '' : (entry.name || entry.author || 'someone');
    const main = el('button', { type: 'button', class: 'history-entry', tabIndex: -1 },
      el('span', { class: 'history-version', text: `v${v}` }),
      el('span', { class: 'history-what', text: what }),
      el('span', { class: 'history-meta' },
        who ? el('span', { class: 'history-who' }, el('span', { class: 'dot', 'aria-hidden': 'true' }), who) : null,
        entry.time_ms ? el('time', { dateTime: new Date(entry.time_ms).toISOString(), text: timeWords(entry.time_ms) }) : null));
    if (who) main.querySelector('.dot').style.background = this.personColor(entry.author);
    // The row becomes the active one on the click, not on the focus that its mouse press gives:
    // the rows' heights change with it, which would move the button away before the release.
    main.addEventListener('click', () => { this.setActive(v); this.preview(v); });
    const actions = el('div', { class: 'history-actions', role: 'group', 'aria-label': `Version ${v}` },
      this.action('Preview', `Show version ${v} over the 3D view, under this light and camera`, () => this.preview(v)),
      this.action('Compare', `Compare version ${v} with the current version`, () => this.openCompare(v, this.studio.mirror.version)),
      this.action('Restore', `Make version ${v} the current one, as a new version (one undo step)`, () => this.restore(v), 'edit-only'),
      this.action('Name…', `Give version ${v} a name`, () => this.askName(v), 'edit-only'));
    const li = el('li', { class: 'history-item', 'data-version': String(v), 'data-kind': entry.kind, 'data-author': who },
      main, el('span', { class: 'history-names' }), actions);
    this.fillNames(li, v);
    if (v === this.studio.mirror.version) li.classList.add('current');
    if (v === this.previewVersion) li.classList.add('previewed');
    return li;
  }

  action(label, title, fn, cls = '') {
    const b = el('button', { type: 'button', class: cls, text: label, title, tabIndex: -1 });
    b.dataset.action = label.replace(/\W/g, '').toLowerCase();
    b.addEventListener('click', fn);
    return b;
  }

  /** The names of version v as chips, each with a button that takes it off (edit-only). */
  fillNames(li, v) {
    const box = li.querySelector('.history-names');
    const names = this.names.get(v) ?? [];
    box.replaceChildren(...names.map((n) => {
      const off = el('button', { type: 'button', class: 'edit-only unname', text: '×', 'aria-label': `Take the name ${n.name} off version ${v}`, title: `Take the name off (the version stays)`, tabIndex: li.classList.contains('active') ? 0 : -1 });
      off.addEventListener('click', () => this.unname(n.name, v));
      return el('span', { class: 'version-name', title: `named by ${n.author_name || n.author}${n.time_ms ? ' at ' + timeWords(n.time_ms) : ''}` }, el('span', { text: n.name }), off);
    }));
    li.dataset.names = JSON.stringify(names.map((n) => n.name));
  }

  renderNames(v) { const li = this.rowOf(v); if (li) this.fillNames(li, v); this.renderCount(); }

  addName(n) {
    this.removeName(n.name);
    if (!this.names.has(n.version)) this.names.set(n.version, []);
    this.names.get(n.version).push(n);
    this.names.get(n.version).sort((a, b) => (a.name < b.name ? -1 : a.name > b.name ? 1 : 0));
  }

  removeName(name) {
    for (const [v, list] of this.names) {
      const kept = list.filter((n) => n.name !== name);
      if (kept.length !== list.length) { if (kept.length) this.names.set(v, kept); else this.names.delete(v); this.renderNames(v); }
    }
  }

  /** The row with the keyboard: its button and actions are the list's tab stops (roving tabindex). */
  setActive(v, focus = false) {
    if (v === null) return;
    const before = this.active !== null ? this.rowOf(this.active) : null;
    const li = this.rowOf(v);
    if (!li) return;
    if (before && before !== li) {
      before.classList.remove('active');
      for (const b of before.querySelectorAll('button')) b.tabIndex = -1;
    }
    this.active = v;
    li.classList.add('active');
    for (const b of li.querySelectorAll('button')) b.tabIndex = 0;
    if (focus) li.querySelector('.history-entry').focus();
  }

  /** Up and Down move between rows, Home and End to the newest and the oldest read. */
  listKey(e) {
    if (!e.target.classList.contains('history-entry')) return;
    const rows = [...this.list.children];
    const at = rows.indexOf(e.target.closest('li'));
    const to = { ArrowUp: at - 1, ArrowDown: at + 1, Home: 0, End: rows.length - 1 }[e.key];
    if (to === undefined) return;
    e.preventDefault();
    const row = rows[Math.max(0, Math.min(rows.length - 1, to))];
    this.setActive(Number(row.dataset.version), true);
    if (e.key === 'ArrowDown' && to >= rows.length - 1) this.loadOlder();
  }

  /** The current version's row is marked (and previewing it is leaving the preview). */
  markCurrent() {
    const v = this.studio.mirror.version;
    for (const li of this.list.querySelectorAll('li.current')) if (Number(li.dataset.version) !== v) li.classList.remove('current');
    this.rowOf(v)?.classList.add('current');
  }

  // ---- preview over the 3D view -----------------------------------------------------------------

  buildPreview() {
    this.previewImage = el('img', { id: 'history-preview', class: 'history-preview', alt: '', hidden: true, 'data-version': '-1' });
    this.previewText = el('span', { class: 'preview-text', role: 'status' });
    const leave = el('button', { type: 'button', text: 'Back to current (Esc)', title: 'Leave the preview: the 3D view shows the current document again' });
    leave.addEventListener('click', () => this.leavePreview());
    const restore = el('button', { type: 'button', class: 'edit-only', text: 'Restore', title: 'Make this version the current one, as a new version (one undo step)' });
    restore.addEventListener('click', () => this.restore(this.previewVersion));
    const compare = el('button', { type: 'button', text: 'Compare with current' });
    compare.addEventListener('click', () => this.openCompare(this.previewVersion, this.studio.mirror.version));
    this.previewBanner = el('div', { id: 'history-preview-banner', class: 'preview-banner', role: 'group', 'aria-label': 'Preview of an earlier version', hidden: true },
      el('strong', { text: 'Preview' }), this.previewText, el('span', { class: 'preview-actions' }, restore, compare, leave));
    const stack = document.getElementById('model-stack');
    stack.append(this.previewImage, this.previewBanner);
  }

  /**
   * Shows version v over the 3D view: a still the server renders at v under this page's light,
   * camera and frame size (GET .../render?version=v), marked as a preview. The current version
   * is the live view itself: previewing it leaves the preview.
   */
  async preview(v) {
    if (v === this.studio.mirror.version) { this.leavePreview(); return; }
    for (const li of this.list.querySelectorAll('li.previewed')) li.classList.remove('previewed');
    this.rowOf(v)?.classList.add('previewed');
    this.previewVersion = v;
    const entry = this.entries.get(v);
    setText(this.previewText, `of version ${v}${entry ? ` (${entry.name || entry.author}: ${opSummary(entry.op, entry.kind)})` : v === 0 ? ' (as created)' : ''}, not the current document`);
    this.previewBanner.hidden = false;
    document.getElementById('model-stack').classList.add('previewing');
    await this.drawPreview();
  }

  /** Renders the previewed version again (the light, the camera or the frame size changed). */
  async drawPreview() {
    const v = this.previewVersion;
    if (v === null) return;
    const call = ++this.previewCall;
    const [w, h] = this.studio.frameSize();
    setAttr(this.previewImage, 'data-state', 'loading');
    try {
      const res = await this.studio.api(`${this.docPath}/render?${this.viewQuery(w, h)}&version=${v}&format=png`, { raw: true });
      if (!res.ok) throw await answerError(res);
      const url = URL.createObjectURL(await res.blob());
      const img = new Image();
      img.src = url;
      await img.decode();
      if (call !== this.previewCall || this.previewVersion !== v) { URL.revokeObjectURL(url); return; }
      if (this.previewImage.src.startsWith('blob:')) URL.revokeObjectURL(this.previewImage.src);
      this.previewImage.src = url;
      this.previewImage.alt = `Preview of version ${v}, rendered by the server under the current light and camera`;
      this.previewImage.hidden = false;
      setAttr(this.previewImage, 'data-version', String(v));
      setAttr(this.previewImage, 'data-state', 'shown');
    } catch (e) {
      if (call !== this.previewCall) return;
      setAttr(this.previewImage, 'data-state', 'failed');
      notify(`Version ${v} could not be previewed: ${historyError(e, v)}`);
    }
  }

  /**
   * The light, camera and size of this page's 3D view as render and compare take them: camera is
   * yaw,pitch,distance,fovY and, for a panned view, the target's x,y,z (docs/protocol.md, REST).
   */
  viewQuery(w, h) {
    const c = this.studio.camera ?? { yaw: 0, pitch: 0, distance: 3, fovY: 40 };
    const light = this.studio.light.map((x) => x.toFixed(6)).join(',');
    const target = c.target ?? [0, 0, 0];
    const numbers = [c.yaw, c.pitch, c.distance, c.fovY ?? 40, ...(target.some((v) => v !== 0) ? target : [])];
    const camera = numbers.map((x) => Number(x).toFixed(4)).join(',');
    return `light=${light}&camera=${camera}&size=${w}x${h}&view=model`;
  }

  /** The page's view changed (js/app.js sendView): a shown preview follows it. */
  viewChanged() {
    if (this.previewVersion === null) return;
    clearTimeout(this.previewTimer);
    this.previewTimer = setTimeout(() => this.drawPreview(), PREVIEW_REDRAW_MS);
  }

  leavePreview() {
    if (this.previewVersion === null) return;
    this.previewVersion = null;
    ++this.previewCall;
    this.previewImage.hidden = true;
    setAttr(this.previewImage, 'data-version', '-1');
    setAttr(this.previewImage, 'data-state', 'none');
    this.previewBanner.hidden = true;
    document.getElementById('model-stack').classList.remove('previewing');
    for (const li of this.list.querySelectorAll('li.previewed')) li.classList.remove('previewed');
  }

  // ---- restore and names ------------------------------------------------------------------------

  /**
   * Makes version v the current one as a new version: the WebSocket `restore`, one set-document
   * op by this page's author, so this person's next undo takes it back.
   */
  async restore(v) {
    if (v === null || v === undefined) return;
    if (!this.studio.canEdit) { notify(plainError({ code: 'read-only' })); return; }
    this.studio.colour?.finishGradient();
    try {
      const ack = await this.studio.conn.request('restore', { version: v });
      this.leavePreview();
      notify(`Version ${v} restored as version ${ack.version}; Ctrl+Z takes it back.`, 'info', 8000);
    } catch (e) {
      notify(`Version ${v} was not restored: ${historyError(e, v)}`);
    }
  }

  /** An inline field under version v's row for its new name (Enter saves, Escape cancels). */
  askName(v) {
    const li = this.rowOf(v);
    if (!li || li.querySelector('form')) { li?.querySelector('form input')?.focus(); return; }
    const input = el('input', { type: 'text', maxLength: 128, required: true, spellcheck: false, placeholder: 'approved for shot 12', 'aria-label': `Name for version ${v}` });
    const cancel = el('button', { type: 'button', text: 'Cancel' });
    const form = el('form', { class: 'history-name-form' }, input, el('button', { type: 'submit', text: 'Save name' }), cancel);
    const close = () => { form.remove(); li.querySelector('.history-entry').focus(); };
    cancel.addEventListener('click', close);
    input.addEventListener('keydown', (e) => { if (e.key === 'Escape') { e.preventDefault(); e.stopPropagation(); close(); } });
    form.addEventListener('submit', async (e) => {
      e.preventDefault();
      const name = input.value.trim();
      if (!name) { notify('A version name needs at least one character.'); return; }
      if (/^[0-9]+$/.test(name)) { notify('A version name cannot be digits alone (that would read as a version number).'); return; }
      if (await this.name(v, name)) close();
    });
    li.querySelector('.history-names').after(form);
    input.focus();
  }

  /** Names version v (REST POST .../named-versions); true when the server took it. */
  async name(v, name) {
    if (!this.studio.canEdit) { notify(plainError({ code: 'read-only' })); return false; }
    try {
      const made = await this.studio.api(`${this.docPath}/named-versions`, { method: 'POST', body: { name, version: v, author: this.studio.name } });
      this.addName(made);
      this.renderNames(v);
      this.fillNameList();
      return true;
    } catch (e) {
      notify(`Version ${v} was not named: ${historyError(e, v)}`);
      return false;
    }
  }

  /** Takes a name off its version (REST DELETE .../named-versions/{name}); the version stays. */
  async unname(name, v) {
    if (!this.studio.canEdit) { notify(plainError({ code: 'read-only' })); return; }
    try {
      const res = await this.studio.api(`${this.docPath}/named-versions/${encodeURIComponent(name)}`, { method: 'DELETE', raw: true });
      if (!res.ok) throw await answerError(res);
      this.removeName(name);
      this.fillNameList();
      this.rowOf(v)?.querySelector('.history-entry').focus();
    } catch (e) {
      notify(`The name "${name}" was not taken off: ${historyError(e, v)}`);
    }
  }

  // ---- compare ----------------------------------------------------------------------------------

  buildCompare() {
    const field = (id, label) => el('label', {}, label, el('input', { id, type: 'text', list: 'compare-names', required: true, spellcheck: false, size: 8, title: 'A version number or a version\'s name' }));
    this.compareLayout = 'side';
    const layoutButton = (layout, text) => {
      const b = el('button', { type: 'button', id: `compare-${layout}`, text, 'aria-pressed': String(layout === 'side'), 'data-layout': layout });
      b.addEventListener('click', () => this.setCompareLayout(layout));
      return b;
    };
    const figure = (id, caption, label) => el('figure', { id: `${id}-figure` },
      el('canvas', { id, width: 16, height: 16, role: 'img', 'aria-label': label }), el('figcaption', { id: `${id}-caption`, text: caption }));
    this.wipeInput = el('input', { id: 'compare-wipe-position', type: 'range', min: 0, max: 100, value: 50, 'aria-label': 'Wipe position: A left of it, B right of it' });
    this.wipeInput.addEventListener('input', () => this.drawWipe());
    const wipeFigure = el('figure', { id: 'compare-wipe-figure' },
      el('canvas', { id: 'compare-wipe-view', width: 16, height: 16, role: 'img', 'aria-label': 'A left of the wipe line, B right of it' }),
      el('figcaption', {}, this.wipeInput, el('span', { text: 'A left of the line, B right of it: drag over the picture or the slider' })));
    const form = el('form', { id: 'compare-form', class: 'tools' },
      field('compare-a', 'A'), field('compare-b', 'B'), el('datalist', { id: 'compare-names' }),
      el('span', { class: 'seg', role: 'group', 'aria-label': 'How to show A and B' }, layoutButton('side', 'Side by side'), layoutButton('wipe', 'Wipe')),
      el('button', { type: 'submit', text: 'Compare' }));
    form.addEventListener('submit', (e) => { e.preventDefault(); this.runCompare(); });
    this.compareStatus = el('p', { id: 'compare-status', role: 'status' });
    this.comparePictures = el('div', { id: 'compare-pictures', 'data-layout': 'side' },
      figure('compare-a-view', 'A', 'Version A'), figure('compare-b-view', 'B', 'Version B'), wipeFigure,
      figure('compare-heat', 'difference: black none, then red, yellow, white at a quarter', 'Heat map of the difference between A and B'));
    const close = el('button', { type: 'button', id: 'compare-close', text: 'Close' });
    this.compareDialog = el('dialog', { id: 'compare-dialog', 'aria-labelledby': 'compare-heading' },
      el('h2', { id: 'compare-heading', text: 'Compare versions under this light and camera' }), form, this.compareStatus, this.comparePictures, close);
    close.addEventListener('click', () => this.compareDialog.close());
    // Dragging over the wipe picture moves the line.
    const wipeCanvas = wipeFigure.querySelector('canvas');
    const drag = (e) => {
      if (!(e.buttons & 1)) return;
      const r = wipeCanvas.getBoundingClientRect();
      this.wipeInput.value = String(Math.round(Math.max(0, Math.min(1, (e.clientX - r.left) / r.width)) * 100));
      this.drawWipe();
    };
    wipeCanvas.addEventListener('pointerdown', (e) => { wipeCanvas.setPointerCapture(e.pointerId); drag(e); });
    wipeCanvas.addEventListener('pointermove', drag);
    document.body.append(this.compareDialog);
  }

  /** The named versions as suggestions for the compare fields. */
  fillNameList() {
    const list = document.getElementById('compare-names');
    const options = [];
    for (const [v, names] of [...this.names].sort((a, b) => b[0] - a[0]))
      for (const n of names) options.push(el('option', { value: n.name, text: `version ${v}` }));
    list.replaceChildren(...options);
  }

  /** Opens the comparison of a and b (each a version number or name) and draws it. */
  openCompare(a, b) {
    this.fillNameList();
    document.getElementById('compare-a').value = String(a);
    document.getElementById('compare-b').value = String(b);
    if (!this.compareDialog.open) this.compareDialog.showModal();
    this.runCompare();
  }

  setCompareLayout(layout) {
    this.compareLayout = layout;
    this.comparePictures.dataset.layout = layout;
    for (const b of this.compareDialog.querySelectorAll('button[data-layout]')) setAttr(b, 'aria-pressed', String(b.dataset.layout === layout));
    this.drawWipe();
  }

  /**
   * Asks the server for both versions under this page's light and camera and the heat map of
   * their difference (GET .../compare, layout side: a | b | heat in one picture, cut apart here),
   * with its largest and mean value and the pixels changed.
   */
  async runCompare() {
    const a = document.getElementById('compare-a').value.trim();
    const b = document.getElementById('compare-b').value.trim() || String(this.studio.mirror.version);
    if (!a) { setText(this.compareStatus, 'Say which version A is: a number or a name.'); return; }
    const call = ++this.compareCall;
    const [fw, fh] = this.studio.frameSize();
    const scale = Math.min(1, COMPARE_SIDE / Math.max(fw, fh));
    const w = Math.max(16, Math.round(fw * scale)), h = Math.max(16, Math.round(fh * scale));
    setAttr(this.compareDialog, 'data-state', 'loading');
    setText(this.compareStatus, 'Rendering both versions…');
    try {
      const query = `a=${encodeURIComponent(a)}&b=${encodeURIComponent(b)}&${this.viewQuery(w, h)}&layout=side&format=png`;
      const res = await this.studio.api(`${this.docPath}/compare?${query}`, { raw: true });
      if (!res.ok) throw await answerError(res);
      const picture = await createImageBitmap(await res.blob());
      if (call !== this.compareCall) return;
      const [va, vb] = (res.headers.get('X-Glint-Versions') ?? `${a},${b}`).split(',');
      const max = Number(res.headers.get('X-Glint-Diff-Max'));
      const mean = Number(res.headers.get('X-Glint-Diff-Mean'));
      const changed = Number(res.headers.get('X-Glint-Diff-Changed'));
      this.compared?.picture.close();
      this.compared = { picture, w, h, va: Number(va), vb: Number(vb) };
      [['compare-a-view', 0], ['compare-b-view', 1], ['compare-heat', 2]].forEach(([id, k]) => {
        const canvas = document.getElementById(id);
        canvas.width = w; canvas.height = h;
        canvas.getContext('2d').drawImage(picture, k * w, 0, w, h, 0, 0, w, h);
      });
      const label = (v, given) => `version ${v}${String(v) !== given ? ` ("${given}")` : ''}${Number(v) === this.studio.mirror.version ? ', current' : ''}`;
      setText(document.getElementById('compare-a-view-caption'), `A: ${label(va, a)}`);
      setText(document.getElementById('compare-b-view-caption'), `B: ${label(vb, b)}`);
      document.getElementById('compare-a-view').setAttribute('aria-label', `A: ${label(va, a)}`);
      document.getElementById('compare-b-view').setAttribute('aria-label', `B: ${label(vb, b)}`);
      this.drawWipe();
      setText(this.compareStatus, changed === 0
        ? `Versions ${va} and ${vb} look the same under this light and camera (largest difference ${max.toFixed(3)}).`
        : `Largest difference ${max.toFixed(3)}, mean ${mean.toFixed(4)} (1 is black against white); ${changed} of ${w * h} pixels changed by more than one 8-bit step.`);
      Object.assign(this.compareDialog.dataset, { state: 'shown', versions: `${va},${vb}`, max: String(max), mean: String(mean), changed: String(changed) });
    } catch (e) {
      if (call !== this.compareCall) return;
      setAttr(this.compareDialog, 'data-state', 'failed');
      setText(this.compareStatus, `No comparison: ${historyError(e, e?.pointer === '/b' ? b : a)}`);
    }
  }

  /** The wipe picture: A left of the line, B right of it, the line in white. */
  drawWipe() {
    const c = this.compared;
    if (!c || this.compareLayout !== 'wipe') return;
    const canvas = document.getElementById('compare-wipe-view');
    canvas.width = c.w; canvas.height = c.h;
    const ctx = canvas.getContext('2d');
    const line = Math.round((Number(this.wipeInput.value) / 100) * c.w);
    ctx.drawImage(c.picture, c.w, 0, c.w, c.h, 0, 0, c.w, c.h);
    if (line > 0) ctx.drawImage(c.picture, 0, 0, line, c.h, 0, 0, line, c.h);
    ctx.fillStyle = '#fff';
    ctx.fillRect(Math.min(c.w - 1, line), 0, 1, c.h);
    setAttr(this.wipeInput, 'aria-valuetext', `A left of ${this.wipeInput.value}% of the width, B right of it`);
  }
}
