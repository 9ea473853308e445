// The studio: wires the connection, the mirror of the document and the areas together, and owns
// the state they share (the current light, the camera, the plane's extent, who is here, and which
// key this person has selected: theirs alone, never the document's nor anyone else's choice).
// window.glintStudio exposes it to the tests and to anyone scripting the page.
import { Connection } from './connection.js';
import { Mirror } from './mirror.js';
import { FrameView } from './frames.js';
import { LightWidget } from './light_widget.js';
import { Layout, trackCanvasSize } from './layout.js';
import { ShapeArea } from './shape_area.js';
import { BLANK, ColourArea, hexToLinear, linearToHex, linearToSrgb } from './colour_area.js';
import { layerPointOfPlane, layerTexel } from './eyedropper.js';
import { Drawer } from './drawer.js';
import { HistoryPanel } from './history_panel.js';
import { CommentsPanel } from './comments_panel.js';
import { TurntableDialog } from './turntable.js';
import {
  cleanName, notify, plainError, pressed, requestDraw, setAttr, setText, setValue, skippedText, store, stored,
  undoConflictText,
} from './ui.js';

const $ = (id) => document.getElementById(id);
/** An edit's "saving…" shows only when its ack takes this long: a fast one goes straight to "saved". */
const SAVING_SHOWN_AFTER_MS = 250;

/**
 * The areas that show what an effect of each kind changes; the others keep their pixels. A kind
 * not listed redraws all three.
 */
const AREAS_SHOWING = {
  'restore-tiles': ['colour'], 'set-layer': ['colour'],
  'set-parameterisation': ['colour'],
  'set-curves': ['shape'],
  'edit-control-point': ['shape'],
  'set-key-direction': ['light'],
  'rename-configuration': ['light'],
  'select-configuration': [], renamed: [],  // the document's saved key; its name
  'set-diffuse': [], 'set-lights': [], 'set-mesh': [], 'set-camera': [], 'set-background': [], 'set-tangent-rotation': [],
};

const PALETTE = ['#ff8c42', '#4ecdc4', '#c7f464', '#ff6b9d', '#a78bfa', '#ffd166', '#06d6a0', '#118ab2'];

/** People's colours: one per author, the same on every page and across reconnects. */
const PEOPLE = ['#ff8c42', '#4ecdc4', '#c7f464', '#ff6b9d', '#a78bfa', '#ffd166', '#06d6a0', '#5aa9e6', '#f25f5c', '#9bc53d', '#e0a3ff', '#ffb4a2'];

/** A person's colour from their author id ('a-' and hex; a client id while it is not known). */
export function personColor(author, client) {
  const key = String(author ?? `client-${client}`);
  let h = 2166136261;
  for (let i = 0; i < key.length; ++i) h = Math.imul(h ^ key.charCodeAt(i), 16777619) >>> 0;
  return PEOPLE[h % PEOPLE.length];
}

/** Up to two letters for an avatar: the first letters of the first two words, else of the name. */
export function initials(name) {
  const words = String(name ?? '').split(/[\s._-]+/).filter(Boolean);
  if (!words.length) return '?';
  const chars = (w) => [...w];
  const two = words.length > 1 ? chars(words[0])[0] + chars(words[1])[0] : chars(words[0]).slice(0, 2).join('');
  return two.toUpperCase();
}

const NAME_COLOURS = ['Amber', 'Azure', 'Coral', 'Indigo', 'Jade', 'Ochre', 'Scarlet', 'Violet', 'Olive', 'Saffron', 'Cobalt', 'Rose'];
const NAME_BIRDS = ['Heron', 'Otter', 'Lynx', 'Finch', 'Marten', 'Ibis', 'Wren', 'Fox', 'Hare', 'Kestrel', 'Newt', 'Puffin'];
/** A made-up first name for a person who has not chosen one: two words, so initials differ. */
function madeUpName() {
  const pick = (list) => list[Math.floor(Math.random() * list.length)];
  return `${pick(NAME_COLOURS)} ${pick(NAME_BIRDS)}`;
}

/** A linear value rounded to the nearest of 17 sRGB steps, back in linear (swatch buckets). */
function srgbStep(v) {
  const s = Math.round(linearToSrgb(v) * 16) / 16;
  return s <= 0.04045 ? s / 12.92 : Math.pow((s + 0.055) / 1.055, 2.4);
}

function toHex(rgb) {
  return '#' + rgb.map((v) => Math.round(255 * linearToSrgb(v)).toString(16).padStart(2, '0')).join('');
}

function fragmentParams() {
  const out = {};
  for (const part of location.hash.slice(1).split('&')) {
    const [k, v] = part.split('=');
    if (k) out[k] = decodeURIComponent(v ?? '');
  }
  return out;
}

/** Longest key (configuration) name, in bytes of UTF-8 (docs/protocol.md: rename-configuration). */
const MAX_KEY_NAME_BYTES = 128;

/** A key name as typed, its white space runs made one space and trimmed ('' names no name). */
function tidyKeyName(raw) {
  let out = String(raw ?? '');
  if (typeof out.toWellFormed === 'function') out = out.toWellFormed();
  return out.replace(/\s+/g, ' ').trim();
}

/** The protocol's Camera defaults (docs/protocol.md, Document): an orbit about the origin. */
const CAMERA_DEFAULTS = { yaw: 0, pitch: 0, distance: 3, fovY: 40, target: [0, 0, 0] };
/** The farthest a camera's target may be from the origin (core's kMaxCameraTarget, document.h). */
const MAX_CAMERA_TARGET = 10;
/** Shift+arrow keys pan the 3D view by this share of its height. */
const KEY_PAN_SHARE = 0.05;

/**
 * A camera as the page keeps it: the document's (or the protocol's defaults for what it leaves
 * out), with a target of its own (an array, never shared with the document's).
 */
function cameraFrom(camera) {
  const c = { ...CAMERA_DEFAULTS, ...(camera ?? {}) };
  c.target = [...(c.target ?? CAMERA_DEFAULTS.target)];
  return c;
}
/** How near and how far the page's orbit goes (the unit sphere's surface is at distance 1). */
const MIN_ORBIT_DISTANCE = 1.2;
const MAX_ORBIT_DISTANCE = 20;
/** Frame: the object's bounding sphere spans the frame's narrower side over this (5% to spare). */
const FRAME_MARGIN = 1.05;

/** What a new key can start as (Studio.addKey), and where this person's last choice is kept. */
const KEY_ADD_CHOICES = ['copy', 'blank', 'default'];
const KEY_ADD_STORAGE = 'glint-key-add-from';

/**
 * The default key (core's makeDefaultDocument; examples/default.json): a circle of this radius on
 * the sketching plane, polar, white, its intensity falling as (1 - s^2)^3 from the centre (s = 0)
 * to the outline (s = 1), which the default recipe paints as a linear gradient of these eleven
 * stops at s = 0, 0.1, ..., 1 (artist_tools.test.mjs checks both against a new document's key).
 */
const DEFAULT_KEY_RADIUS = 0.35;
const DEFAULT_KEY_LOBE = [1, 0.9703, 0.8847, 0.7536, 0.5927, 0.4219, 0.2621, 0.1327, 0.0467, 0.0069, 0];

/** The localStorage key of this person's display name. */
const NAME_STORAGE = 'glint-name';
/** The localStorage key that holds 'off' when this person turned the quality ladder off. */
const LADDER_STORAGE = 'glint-ladder';

function knownDocs() {
  try { return JSON.parse(stored('glint-docs') || '{}'); } catch { return {}; }
}

function rememberDoc(id, tokens) {
  const known = knownDocs();
  known[id] = { ...(known[id] || {}), ...tokens };
  store('glint-docs', JSON.stringify(known));
}

/** Base64 of a Float32Array's bytes (f32le-base64: the page's arrays are little-endian). */
function floatsToBase64(floats) {
  const bytes = new Uint8Array(floats.buffer, floats.byteOffset, floats.byteLength);
  let text = '';
  for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
  return btoa(text);
}

/** A mirrored layer as protocol JSON: a fill when every texel is the same, else its texels. */
/** A mirror layer as the wire's Layer, with its vector description when the mirror has one. */
function layerJSON(data, channels, size, description = null) {
  let uniform = true;
  for (let i = channels; i < data.length && uniform; ++i) uniform = data[i] === data[i % channels];
  const out = uniform ? { fill: channels === 1 ? data[0] : Array.from(data.subarray(0, channels)), width: size, height: size }
    : { width: size, height: size, encoding: 'f32le-base64', data: floatsToBase64(data) };
  if (description) out.description = description;
  return out;
}

class Studio {
  constructor() {
    const query = new URLSearchParams(location.search);
    const fragment = fragmentParams();
    this.docId = query.get('doc');
    this.owner = fragment.owner || stored('glint-owner') || '';
    if (fragment.owner) store('glint-owner', fragment.owner);
    this.token = fragment.token || this.owner;
    // The display name (display only: undo and ops belong to the author, connection.js): a
    // ?name= in the link, else the one this person chose last, else a made-up one.
    this.name = cleanName(query.get('name')) || cleanName(stored(NAME_STORAGE)) || madeUpName();
    store(NAME_STORAGE, this.name);
    this.mirror = new Mirror();
    // The configuration (key) this person shows and edits: starts on the document's saved key
    // (welcome.selected), then moves only when they pick another, or to keep pointing at the same
    // configuration when someone adds or removes one.
    this.selected = 0;
    this.selectionStarted = false;
    this.myCursor = null;  // the last cursor sent in presence
    this.role = 'none';
    this.light = [0.3, 0.4, Math.sqrt(1 - 0.25)];
    this.camera = null;
    this.planeExtent = 0.5;
    this.clients = new Map();  // id -> {name, role, cursor, color}
    this.me = null;
    this.following = null;
    this.followingAuthor = null;  // whom `following` is, across reconnects
    // Presenting (docs/protocol.md, "Presenting"): who presents now (a client id), their author
    // id, whether this person asked to present (asked again after this page's reconnect), and
    // the author id of the presenter this person broke away from (they stay away, across
    // reconnects of either side, until they click Follow presenter or another person presents).
    this.presenter = null;
    this.presenterAuthor = null;
    this.wantsToPresent = false;
    this.brokeAwayFrom = null;
    this.weights = [];
    this.pendingEdits = 0;
    this.pendingSince = 0;
    this.pickMark = null;
    this.frameTimes = [];
    this.weightsSeq = 0;

    this.modelView = new FrameView($('model-view'), $('model-overlay'), 0);
    this.planeView = new FrameView($('plane-view'), $('plane-overlay'), 1);
    this.shape = new ShapeArea($('shape-canvas'), this);
    this.colour = new ColourArea($('colour-canvas'), this);
    this.lightWidget = new LightWidget($('light-widget'), this);
    this.layout = new Layout();
    // The drawer beside the five areas, with the history (versions, preview, restore, compare).
    this.drawer = new Drawer(this.layout);
    this.history = new HistoryPanel(this, this.drawer, { personColor });
    this.comments = new CommentsPanel(this, this.drawer, { personColor });  // comments pinned to a look
    this.turntable = new TurntableDialog(this);  // the server's turntable of this version
    trackCanvasSize($('shape-canvas'), this.shape);
    trackCanvasSize($('colour-canvas'), this.colour);
    trackCanvasSize($('light-widget'), this.lightWidget);
    this.planeView.overlays.push((ctx, w) => this.colour.planeOverlay(ctx, w));
    this.modelView.overlays.push((ctx) => this.drawModelCursors(ctx));
    this.bindControls();
    this.bindPresenting();
    this.mirror.addEventListener('change', (e) => this.onDocumentChange(e.detail));
    setInterval(() => this.updateStats(), 500);
    this.showLight();
  }

  get canEdit() { return this.role === 'edit'; }

  configColor(k, alpha = 1) {
    const hex = PALETTE[k % PALETTE.length];
    return alpha === 1 ? hex : hex + Math.round(alpha * 255).toString(16).padStart(2, '0');
  }

  start() {
    if (!this.docId) {
      $('doc-title').textContent = 'Glint: choose a document';
      this.openDocList();
      return;
    }
    if (!this.token) {
      notify('This link has no token: open a share link (…#token=…) or the owner link the server printed.');
      return;
    }
    this.conn = new Connection({ docId: this.docId, token: this.token, name: this.name });
    this.conn.addEventListener('state', (e) => this.onState(e.detail));
    this.conn.addEventListener('message', (e) => this.onMessage(e.detail));
    this.conn.addEventListener('frame', (e) => this.onFrame(e.detail));
    this.history.attach(this.conn);
    this.comments.attach(this.conn);
    this.conn.addEventListener('closed', (e) => notify(e.detail.reason === 'unauthorized' || e.detail.code === 4005 ? plainError({ code: 'unauthorized' }) : `The server closed the connection: ${e.detail.reason || e.detail.code}.`));
    this.conn.connect();
    new ResizeObserver(() => this.sendView()).observe($('model-stack').parentElement);
    new ResizeObserver(() => this.fitPresence()).observe($('topbar'));
    // The server's picture the artist waits for goes first (the view message lists it first;
    // docs/protocol.md, "view"). The shape and colour areas draw the artist's own work from the
    // mirror the moment the ack comes (the sketch's fitted curve, the painted texels), so what a
    // sketch or a stroke there waits on is the 3D view, as for the 3D view and the light widget;
    // painting on the plane view (the result on the plane) waits on the plane view.
    this.focusView = 'model';
    document.addEventListener('pointerdown', (e) => {
      const area = e.target.closest?.('#plane-view') ? 'plane'
        : e.target.closest?.('#model-panel, #light-widget, #shape-panel, #colour-panel') ? 'model' : null;
      if (area && area !== this.focusView) { this.focusView = area; this.sendView(); }
    }, true);
  }

  // ---- server messages ----
  onState(state) {
    const el = $('connection');
    setAttr(el, 'data-state', state);
    setText(el, state === 'connected' ? 'connected' : state === 'connecting' ? 'reconnecting…' : 'offline');
    this.updateSaveStatus();
  }

  onMessage(m) {
    switch (m.type) {
      case 'welcome': {
        this.me = m.client;
        this.role = m.role;
        this.limits = m.limits ?? null;
        document.body.dataset.role = m.role;
        // A viewer's page has no editing tool: hidden (.edit-only) or disabled (.edit-control).
        for (const el of document.querySelectorAll('.edit-control')) el.disabled = m.role !== 'edit';
        this.clients.clear();
        this.clients.set(m.client, { name: this.name, role: m.role, me: true, author: m.author?.id ?? null, config: null });
        for (const c of m.clients)
          this.clients.set(c.client, { name: c.name, role: c.role, following: c.following, author: c.author ?? null, config: c.config ?? null });
        if (!this.camera) this.camera = cameraFrom(m.document.scene?.camera);
        this.showCamera();
        // A first welcome starts on the document's saved key; after a reconnect this person stays
        // where they were (as far as the document still has it).
        if (!this.selectionStarted) this.selected = m.selected ?? m.document.highlight?.selected ?? 0;
        this.selectionStarted = true;
        this.selected = this.clampSelection(this.selected, m.document.highlight?.configs?.length ?? 1);
        this.colour.finishGradient();
        this.mirror.load(m.document, m.version);
        this.fitExtent();
        this.renderPresence();
        this.sendView(true);
        // Client ids belong to one connection (and, in a cluster, to one server): the person
        // followed before a reconnect is found again by their author id, now or when they join.
        this.following = null;
        if (this.followingAuthor) {
          const again = [...this.clients].find(([, c]) => !c.me && c.author === this.followingAuthor);
          if (again) this.resumeFollow(again[0]);
        }
        this.presenterIs(m.presenter ?? null);
        // This page's person was presenting before its reconnect (which ended that presentation).
        if (this.wantsToPresent && this.presenter === null && this.canEdit) this.conn.send({ type: 'present', on: true });
        this.requestWeights();
        this.presence({});  // the others see which key this person is on
        break;
      }
      case 'op':
        if (this.mirror.apply(m.effect, m.version) === null) this.resync();
        this.colour.othersEdited(m.effect);
        break;
      case 'ack':
        if (this.mirror.apply(m.effect, m.version) === null) this.resync();
        break;
      case 'document':
        this.selected = this.clampSelection(this.selected, m.document.highlight?.configs?.length ?? 1);
        this.mirror.load(m.document, m.version);
        notify(`The document was replaced (${m.reason}); your undo history for it ended.`, 'info');
        break;
      case 'reject': break;  // answered through the edit's promise
      case 'error':
        // `moved`: the document is on another server; the connection goes there by itself.
        if (m.code === 'moved') break;
        if (m.pointer === '/on') {
          // A present refused: someone else presents (`conflict`), or this is a view link.
          this.wantsToPresent = false;
          this.renderPresenter();
          notify(m.code === 'conflict' ? `${m.message}; you can present once they stop.` : 'Presenting takes an edit link; this link may only view.', 'info', 8000);
          break;
        }
        if (m.code === 'not-found' && m.pointer === '/client') {
          // A follow of someone who is not here (any more): the document is fine. They are
          // followed again when they come back (the same author).
          const who = this.followingName ? `${this.followingName} is` : 'The person you followed is';
          this.following = null;
          this.renderPresence();
          notify(`${who} not in this document now, so you see your own view. You follow them again when they come back.`, 'info', 10000);
          break;
        }
        notify(plainError(m));
        break;
      case 'joined':
        this.clients.set(m.client, { name: m.name, role: m.role, author: m.author ?? null, config: null });
        if (this.following === null && this.followingAuthor && m.author === this.followingAuthor) this.resumeFollow(m.client);
        this.renderPresence();
        break;
      case 'name': {
        // Someone's new display name (this page's own too: the server's word on it).
        const c = this.clients.get(m.client);
        if (!c) break;
        c.name = m.name;
        if (m.client === this.me) this.showMyName(m.name);
        this.renderPresence();
        this.renderKeyList();
        this.shape.draw();
        this.modelView.redraw();
        break;
      }
      case 'renamed':
        if (this.mirror.doc) this.mirror.doc.name = m.name;
        if (knownDocs()[this.docId]) rememberDoc(this.docId, { name: m.name });
        // The document list, when it is open, shows the new name too (its name field unless the
        // person is typing in it).
        if ($('doc-list').open) this.openDocList();
        this.onDocumentChange({ kind: 'renamed' });
        break;
      case 'presenter':
        this.presenterIs(m.client ?? null);
        break;
      case 'left':
        this.clients.delete(m.client);
        // Until they come back (a reconnect: the same author under a new client id).
        if (this.following === m.client) this.following = null;
        this.renderPresence();
        break;
      case 'presence': {
        const c = this.clients.get(m.client);
        if (!c) break;
        const moved = c.config !== (m.config ?? null);
        c.cursor = m.cursor; c.tool = m.tool; c.config = m.config ?? null;
        this.shape.draw();
        this.modelView.redraw();
        // Where they are shows in the people list and the key list; it never moves this page.
        if (moved) { this.renderPresence(); this.renderKeyList(); }
        break;
      }
      case 'weights':
        if (m.seq === this.weightsSeq) this.showWeights(m.weights);
        break;
      case 'pick':
        this.showPick(m);
        if (m.seq === this.eyedropperPickSeq) { this.eyedropperPickSeq = null; this.eyedropPick(m); }
        break;
      default: break;
    }
  }

  resync() {
    // A gap in versions (or an effect this page cannot apply): reconnecting brings the whole
    // document again.
    this.conn.drop();
  }

  onFrame({ header, bytes }) {
    if (header.view === 0) { this.modelView.push(header, bytes); this.frameTimes.push(performance.now()); }
    else this.planeView.push(header, bytes);
  }

  // ---- edits ----
  /**
   * Sends an op; the promise resolves with the ack. Errors are shown in plain words. `drag`: the
   * id of the pointer drag it is a step of (js/op_stream.js; one undo step per drag).
   */
  edit(op, { drag } = {}) {
    if (!this.canEdit) { notify(plainError({ code: 'read-only' })); return Promise.reject({ code: 'read-only' }); }
    if (op.kind !== 'gradient') this.colour.finishGradient();  // "editable until the next edit"
    if (this.pendingEdits++ === 0) {
      this.pendingSince = performance.now();
      setTimeout(() => this.updateSaveStatus(), SAVING_SHOWN_AFTER_MS);
    }
    return this.conn.sendOp(op, drag).then(
      (ack) => { this.pendingEdits -= 1; this.updateSaveStatus(); return ack; },
      (e) => { this.pendingEdits -= 1; this.updateSaveStatus(); notify(plainError(e)); throw e; });
  }

  /** For tests and scripts: an op, bypassing the page's role check (the server decides). */
  sendOp(op) { return this.conn.sendOp(op); }

  /**
   * Undoes (or redoes) this person's last edit. When someone else changed the same part after it,
   * the server refuses once (`conflict`) and the next undo passes over it to the earlier edits,
   * its ack listing what it passed over (`skipped`): both are said in plain words.
   */
  undo(redo = false) {
    if (!this.canEdit) return Promise.resolve(null);
    // A conflict's "press Ctrl+Z again" is stale once the next undo is answered.
    const settle = () => { this.conflictNotice?.remove(); this.conflictNotice = null; };
    return this.conn.request(redo ? 'redo' : 'undo').then(
      (ack) => {
        settle();
        // A skip means an older op was undone, not the gradient's last revision.
        if (Array.isArray(ack.skipped) && ack.skipped.length) this.colour.finishGradient();
        else this.colour.afterUndo(redo);
        if (Array.isArray(ack.skipped) && ack.skipped.length) notify(skippedText(ack.skipped, redo), 'info', 12000);
        return ack;
      },
      (e) => {
        settle();
        if (e?.code === 'conflict') this.conflictNotice = notify(undoConflictText(e, redo), 'error', 12000);
        else notify(plainError(e));
        return null;
      });
  }

  /** The configuration this person has selected (theirs alone), or null before the document. */
  get selectedConfig() { return this.mirror.config(this.selected); }

  /**
   * Selects key k for this person only: nothing is sent but presence (the others see where they
   * are); the document's saved key and everyone else's selection stay as they are.
   */
  selectConfig(k) {
    if (!this.mirror.doc || !Number.isInteger(k) || k < 0 || k >= this.mirror.doc.highlight.configs.length) return;
    if (k === this.selected) return;
    this.selected = k;
    this.onDocumentChange({ kind: 'select' });
    this.presence({});
  }

  clampSelection(k, count) { return Math.min(Math.max(0, k | 0), Math.max(0, count - 1)); }

  /**
   * Keeps this person's selection on the same configuration when one is added or removed (by
   * anyone): an insertion at or before it shifts it up, a removal before it down; when theirs
   * was removed it moves to the nearest one left (as the document's saved key does).
   */
  followSelection(detail) {
    const h = this.mirror.doc.highlight;
    const e = detail.effect;
    const follow = (k) => {
      if (detail.kind === 'add-configuration') {
        const index = e.index === -1 || e.index === undefined ? h.configs.length - 1 : e.index;
        if (index <= k) k += 1;
      } else if (k > e.index || k >= h.configs.length) k -= 1;
      return this.clampSelection(k, h.configs.length);
    };
    this.selected = follow(this.selected);
    // The others' pages move theirs the same way (and say so); until then, show them there.
    for (const c of this.clients.values()) if (!c.me && Number.isInteger(c.config)) c.config = follow(c.config);
  }

  updateSaveStatus() {
    const el = $('save-status');
    const v = this.mirror.version;
    setAttr(el, 'data-version', String(v));
    const slow = this.pendingEdits > 0 && performance.now() - this.pendingSince >= SAVING_SHOWN_AFTER_MS - 1;
    let text = `saved, version ${v}`;
    if (!this.conn || this.conn.state !== 'connected') text = this.mirror.doc ? `offline, showing version ${v}` : 'not connected';
    else if (slow) text = 'saving…';
    setText(el, text);
    setAttr(el, 'title', text);  // a narrow top bar shortens it
  }

  // ---- views ----
  setLight(l) {
    this.light = l;
    this.lightWidget.draw();
    this.showLight();
    this.sendView();
    this.requestWeights();
    // The pick's weights and colours were for the old light: they go, and the same pixel is
    // picked again once the new view is sent.
    if (this.pickAt) {
      this.stalePick('The light moved: inspecting the same point again…');
      clearTimeout(this.repickTimer);
      this.repickTimer = setTimeout(() => this.pick(this.pickAt.x, this.pickAt.y), 150);
    }
  }

  /** The light as numbers: azimuth from T towards B, elevation above the surface. */
  lightWords(l = this.light) {
    const az = (Math.atan2(l[1], l[0]) * 180) / Math.PI;
    const el = (Math.asin(Math.max(-1, Math.min(1, l[2] / Math.hypot(...l)))) * 180) / Math.PI;
    return { az: (az + 360) % 360, el, text: `azimuth ${((az + 360) % 360).toFixed(0)}°, elevation ${el.toFixed(0)}°` };
  }

  showCamera() {
    const c = this.camera;
    if (!c) return;
    // A pan says where the camera looks (to 2 decimals, -0.00 written 0.00).
    const panned = c.target.some((v) => v !== 0) ? `, looking at (${c.target.map((v) => (Math.abs(v) < 0.005 ? 0 : v).toFixed(2)).join(', ')})` : '';
    setText($('camera-readout'), `· yaw ${(((c.yaw % 360) + 360) % 360).toFixed(0)}°, pitch ${c.pitch.toFixed(0)}°, distance ${c.distance.toFixed(2)}${panned}`);
  }

  showLight() {
    const w = this.lightWords();
    setText($('light-readout'), w.text);
    const widget = $('light-widget');
    setAttr(widget, 'aria-valuenow', String(Math.round(w.el)));
    setAttr(widget, 'aria-valuetext', `light ${w.text}`);
  }

  /**
   * Asks the server what is under pixel (x, y) of this page's 3D view. `forEyedropper`: the
   * answer's colour and intensity become the brush's too (its seq tells it apart).
   */
  pick(x, y, { forEyedropper = false } = {}) {
    this.pickAt = { x, y };
    this.pickSeq = (this.pickSeq ?? 0) + 1;
    if (forEyedropper) this.eyedropperPickSeq = this.pickSeq;
    this.conn?.send({ type: 'pick', seq: this.pickSeq, x, y });
  }

  // ---- the eyedropper ----
  /** Whether a pointer press samples instead of painting, orbiting or picking: armed, or Alt held. */
  eyedropperWanted(e) { return this.canEdit && (this.eyedropperArmed || e.altKey); }

  /** Arms (or puts away) the eyedropper: the next click on a canvas it reads samples there. */
  armEyedropper(on) {
    this.eyedropperArmed = on;
    setAttr($('eyedropper'), 'aria-pressed', String(on));
    document.body.classList.toggle('eyedropper-armed', on);
  }

  /**
   * Samples this person's key where they clicked: in the colour area (space 'layer', a layer
   * point) or on the result on the plane (space 'plane', a plane point, taken to the key's layer
   * through its curve: js/eyedropper.js). Outside the curve no layer shows: nothing is taken.
   */
  eyedropLayer(space, point) {
    const doc = this.mirror.doc, c = this.selectedConfig;
    if (!doc || !c) return;
    let ab = point;
    if (space === 'plane') {
      const at = layerPointOfPlane(doc.highlight, c, point);
      if (at.s > 1) { this.armEyedropper(false); notify(`That point is outside the highlight of ${this.keyWords(this.selected)}: no colour to take there.`, 'info'); return; }
      ab = at.ab;
    }
    const { color, intensity } = layerTexel(doc.highlight.layerSize, c, ab);
    this.takeBrushColour(color, intensity, `the layers of ${this.keyWords(this.selected)}`);
  }

  /** A pick the eyedropper asked for: the blended colour and intensity at that point of the 3D view. */
  eyedropPick(m) {
    if (!m.hit) { this.armEyedropper(false); notify('No surface under that pixel: no colour to take there.', 'info'); return; }
    if (!m.inside) { this.armEyedropper(false); notify('No highlight at that point of the surface: no colour to take there.', 'info'); return; }
    this.takeBrushColour(m.color, m.intensity, 'the 3D view');
  }

  /**
   * The eyedropper's result: the brush colour (linear RGB, shown in sRGB hex: a channel over 1
   * shows as 1) and the grey value (the slider's 0 to 1; a larger intensity is taken as 1, and
   * said), whichever layer is painted next. One sample, then the eyedropper is put away.
   */
  takeBrushColour(color, intensity, where) {
    this.armEyedropper(false);
    const hex = linearToHex(color);
    const picker = $('brush-color');
    picker.value = hex;
    picker.dispatchEvent(new Event('change', { bubbles: true }));  // the hex field follows
    const grey = Math.min(1, Math.max(0, intensity));
    $('brush-value').value = String(Math.round(grey * 100) / 100);
    this.showValues();
    const over = intensity > 1 ? ` (the intensity there is ${intensity.toFixed(2)}; the grey goes up to 1)` : '';
    notify(`Brush colour ${hex} and grey ${grey.toFixed(2)} from ${where}${over}.`, 'info');
  }

  /** The pick readout no longer holds: said, and its mark and weights go. */
  stalePick(text) {
    setText($('pick-info'), text);
    this.pickMark = null;
    this.pickWeights = null;
    this.showWeights(this.weights);
    this.shape.draw();
  }

  requestWeights() {
    if (!this.conn || this.conn.state !== 'connected') return;
    this.conn.send({ type: 'weights', seq: ++this.weightsSeq, light: this.light });
  }

  /**
   * The blend weights as a table: at the current light (with a bar) and, once a point of the 3D
   * view is picked, at that point.
   */
  showWeights(weights) {
    this.weights = weights;
    const el = $('blend-weights');
    el.dataset.weights = JSON.stringify(weights);
    const picked = Array.isArray(this.pickWeights) ? this.pickWeights : null;
    el.dataset.pickWeights = JSON.stringify(picked ?? []);
    const configs = this.mirror.doc?.highlight.configs ?? [];
    const table = document.createElement('table');
    const cols = document.createElement('colgroup');
    for (const kind of ['name', 'bar', 'num', ...(picked ? ['num'] : [])]) { const col = document.createElement('col'); col.className = `col-${kind}`; cols.append(col); }
    table.append(cols);
    table.createCaption().textContent = picked ? 'Blend weights at the light, then at the pick' : 'Blend weights at the light';
    const body = table.createTBody();
    weights.forEach((w, k) => {
      const row = body.insertRow();
      row.className = 'row';
      const name = document.createElement('th'); name.scope = 'row'; name.textContent = configs[k] ? this.keyLabel(k) : `key ${k + 1}`;
      const barCell = row.insertCell();
      const bar = document.createElement('div'); bar.className = 'bar'; bar.style.width = `${Math.round(w * 100)}%`; bar.style.background = this.configColor(k);
      barCell.append(bar);
      const value = row.insertCell(); value.className = 'num'; value.textContent = w.toFixed(2);
      if (picked) { const atPick = row.insertCell(); atPick.className = 'num pick'; atPick.textContent = (picked[k] ?? 0).toFixed(2); }
      row.prepend(name);
    });
    el.replaceChildren(table);
    this.lightWidget.draw();
  }

  frameSize() {
    const choice = $('view-size').value;
    if (choice !== 'fit') {
      const [w, h] = choice.split('x').map(Number);
      return [w, h];
    }
    // The box's size is set by the layout, not by the canvas in it (no feedback loop).
    const box = $('model-stack').parentElement.getBoundingClientRect();
    const side = Math.max(64, Math.min(2048, Math.floor(Math.min(box.width, box.height)) - 4));
    return [side, side];
  }

  /** Sizes the 3D view (its frame and marks) on the page: the frame, scaled to fit its box. */
  layoutModelView() {
    const stack = $('model-stack');
    const box = stack.parentElement.getBoundingClientRect();
    const [w, h] = this.frameSize();
    const scale = Math.min(1, (box.width - 4) / w, (box.height - 4) / h);
    stack.style.width = `${Math.floor(w * scale)}px`;
    stack.style.height = `${Math.floor(h * scale)}px`;
  }

  sendView(now = false) {
    this.layoutModelView();
    this.history.viewChanged();  // a version's preview follows the light, the camera and the size
    this.comments?.viewChanged();  // the pin readout and a comment's mark follow too
    if (!this.conn || this.conn.state !== 'connected') return;
    if (this.viewQueued && !now) return;
    this.viewQueued = true;
    requestAnimationFrame(() => {
      this.viewQueued = false;
      const [width, height] = this.frameSize();
      const planeBox = $('plane-view').getBoundingClientRect();
      const message = {
        type: 'view', views: this.focusView === 'plane' ? ['plane', 'model'] : ['model', 'plane'], width, height,
        planeSize: Math.max(64, Math.min(1024, Math.round(planeBox.width || 300))),
        light: this.light, localLight: this.light, planeExtent: this.planeExtent, format: $('frame-format').value,
        ladder: $('frame-ladder').checked,  // smaller frames while things move (docs/protocol.md)
      };
      if (this.camera) message.camera = this.camera;
      this.conn.send(message);
    });
  }

  fitExtent() {
    // The shape area and the plane view show the same square: large enough for every curve.
    const h = this.mirror.doc.highlight;
    let max = 0.05;
    for (const c of h.configs) for (const p of c.points) max = Math.max(max, p.radius);
    this.planeExtent = Math.min(2, Math.max(0.2, Math.ceil(max * 1.35 * 20) / 20));
  }

  orbit(dYaw, dPitch, zoom = 1) {
    const c = this.camera;
    this.cameraMoved();
    c.yaw = (c.yaw + dYaw) % 360;
    c.pitch = Math.max(-89, Math.min(89, c.pitch + dPitch));
    c.distance = Math.max(MIN_ORBIT_DISTANCE, Math.min(MAX_ORBIT_DISTANCE, c.distance * zoom));
    this.showCamera();
    this.sendView();
  }

  /**
   * Pans the 3D view by (dx, dy) of its on-screen pixels (CSS pixels, y down): the camera's target
   * (and its eye with it) moves in the camera's screen plane, the other way, by the size of one of
   * those pixels at the target's depth, so that a point at that depth under the pointer stays
   * under it (core/camera.h). That size is 2 d tan(fovY / 2) / H for the view's on-screen height
   * H: the frame's vertical field of view spans its height. The camera's right and up are the
   * rows of core's viewFromWorld: for yaw psi and pitch theta, right = (cos psi, 0, -sin psi) and
   * up = (-sin psi sin theta, cos theta, -cos psi sin theta).
   */
  pan(dx, dy) {
    const c = this.camera;
    const box = $('model-view').getBoundingClientRect();
    if (!box.height) return;
    this.cameraMoved();
    const perPixel = (2 * c.distance * Math.tan((c.fovY * Math.PI) / 360)) / box.height;
    const yaw = (c.yaw * Math.PI) / 180, pitch = (c.pitch * Math.PI) / 180;
    const right = [Math.cos(yaw), 0, -Math.sin(yaw)];
    const up = [-Math.sin(yaw) * Math.sin(pitch), Math.cos(pitch), -Math.cos(yaw) * Math.sin(pitch)];
    const next = c.target.map((t, k) => t + (-dx * right[k] + dy * up[k]) * perPixel);
    // Core refuses a target beyond MAX_CAMERA_TARGET (nothing but background is there): stop at it.
    const length = Math.hypot(...next);
    const scale = length > MAX_CAMERA_TARGET ? MAX_CAMERA_TARGET / length : 1;
    c.target = next.map((v) => v * scale);
    this.showCamera();
    this.sendView();
  }

  /** The camera moved: a pick's readout was for the old view. */
  cameraMoved() {
    if (this.pickAt) { this.pickAt = null; this.stalePick('The view moved: click the surface to inspect a point.'); }
  }

  /**
   * Reset view: this page's camera (its own view, never the document's) goes back to the
   * document's camera (scene.camera, which renders and turntables use; the protocol's defaults
   * fill what it leaves out), as the document holds it now.
   */
  resetCamera() {
    if (!this.camera) return;
    this.cameraMoved();
    this.camera = cameraFrom(this.mirror.doc?.scene?.camera);
    this.showCamera();
    this.sendView();
  }

  /**
   * Frame the object: the yaw, pitch and field of view stay, the camera looks at the origin again
   * (a pan is undone), and the distance becomes the one at which the object's bounding sphere
   * fills the frame with FRAME_MARGIN to spare. Every mesh is
   * centred and scaled into the unit sphere (renderer/mesh.h), so that sphere (radius 1, at the
   * origin the camera orbits) bounds any of them: seen from distance d it spans a half-angle of
   * asin(1 / d), which is the frame's narrower half-angle over the margin when
   * d = FRAME_MARGIN / sin(half-angle). The narrower half-angle is the vertical one (fovY / 2)
   * unless the frame is taller than wide.
   */
  frameObject() {
    if (!this.camera) return;
    this.cameraMoved();
    const [w, h] = this.frameSize();
    const halfY = (this.camera.fovY * Math.PI) / 360;
    const half = Math.min(halfY, Math.atan(Math.tan(halfY) * (w / h)));
    const d = FRAME_MARGIN / Math.sin(half);
    this.camera.target = [0, 0, 0];
    this.camera.distance = Math.round(Math.max(MIN_ORBIT_DISTANCE, Math.min(MAX_ORBIT_DISTANCE, d)) * 1000) / 1000;
    this.showCamera();
    this.sendView();
  }

  /** Save view: the page's camera becomes the document's (set-camera, an edit like any other). */
  saveCamera() {
    if (!this.camera) return;
    const { yaw, pitch, distance, fovY, target } = this.camera;
    this.edit({ kind: 'set-camera', camera: { yaw: ((yaw % 360) + 360) % 360, pitch, distance, fovY, target: [...target] } })
      .then(() => notify('This view is now the document\'s camera: renders, turntables and Reset view use it; Ctrl+Z puts the old one back.', 'info'), () => {});
  }

  showPick(m) {
    const el = $('pick-info');
    if (!m.hit) { el.textContent = m.reason ? `No surface here (${m.reason}).` : 'No surface under that pixel.'; this.pickMark = null; this.pickWeights = null; this.showWeights(this.weights); this.shape.draw(); return; }
    const configs = this.mirror.doc?.highlight.configs ?? [];
    const f = (v) => v.map((x) => x.toFixed(3)).join(', ');
    el.textContent =
      `dominant: ${configs[m.dominant] ? this.keyLabel(m.dominant) : m.dominant} · weights ${m.weights.map((w) => w.toFixed(2)).join(' / ')}\n` +
      `plane (x, y) = (${m.plane[0].toFixed(3)}, ${m.plane[1].toFixed(3)}) · ${m.inside ? 'inside' : 'outside'} the highlight\n` +
      `highlight ${f(m.highlight)} · colour ${f(m.color)} · intensity ${m.intensity.toFixed(3)}`;
    this.pickMark = m.plane;
    this.pickWeights = m.weights;
    this.showWeights(this.weights);
    this.shape.draw();
  }

  // ---- presence ----
  /**
   * Tells the others where this pointer is and which key this person is on: at most every 50 ms,
   * and the last state always.
   */
  presence(fields) {
    // The cursor is kept: a message for a new key (presence({})) still carries it.
    if ('cursor' in fields) this.myCursor = fields.cursor;
    if (!this.conn || this.conn.state !== 'connected') return;
    const wait = 50 - (performance.now() - (this.lastPresence || 0));
    if (wait > 0) {
      this.presenceTimer ??= setTimeout(() => { this.presenceTimer = null; this.presence({}); }, wait);
      return;
    }
    this.lastPresence = performance.now();
    this.conn.send({ type: 'presence', tool: this.shape.tool, config: this.selected, ...(this.myCursor ? { cursor: this.myCursor } : {}) });
  }

  cursors(area) {
    const out = [];
    for (const [id, c] of this.clients)
      if (!c.me && c.cursor && c.cursor.area === area) out.push({ ...c.cursor, name: c.name, color: personColor(c.author, id) });
    return out;
  }

  drawModelCursors(ctx) {
    for (const c of this.cursors('model')) {
      ctx.strokeStyle = c.color;
      ctx.beginPath(); ctx.arc(c.x, c.y, 6, 0, 2 * Math.PI); ctx.stroke();
      ctx.fillStyle = c.color; ctx.font = '12px system-ui'; ctx.fillText(c.name, c.x + 8, c.y - 8);
    }
  }

  /** How key k is called on the page: its name, or "key N" (1-based, as keys 1 to 9 pick it). */
  keyLabel(k) {
    const cfg = this.mirror.config(k);
    return cfg?.name || `key ${k + 1}`;
  }

  /** Words for where a person is: their selected key's number and name. */
  keyWords(k) {
    const cfg = this.mirror.config(k);
    if (!cfg) return '';
    return `key ${k + 1}${cfg.name ? ` (${cfg.name})` : ''}`;
  }

  /**
   * The people here, this person first: a chip each with their colour, name and the key they
   * are on (a badge in that key's colour); another's chip follows their view when clicked, one's
   * own goes to the name field.
   */
  renderPresence() {
    const box = $('presence');
    box.replaceChildren();
    const people = [...this.clients].sort(([, a], [, b]) => Number(!!b.me) - Number(!!a.me));
    for (const [id, c] of people) {
      const b = document.createElement('button');
      b.className = 'avatar' + (c.me ? ' me' : '') + (this.following === id ? ' followed' : '');
      b.dataset.client = String(id);
      const dot = document.createElement('span');
      dot.className = 'dot';
      dot.style.background = personColor(c.author, id);
      dot.textContent = initials(c.name);
      dot.setAttribute('aria-hidden', 'true');
      const who = document.createElement('span');
      who.className = 'who';
      who.textContent = c.name;
      b.append(dot, who);
      if (c.me) {
        const you = document.createElement('span');
        you.className = 'you';
        you.textContent = 'you';
        b.append(' ', you);
      }
      const k = c.me ? this.selected : c.config;
      if (Number.isInteger(k) && this.mirror.config(k)) {
        const badge = document.createElement('span');
        badge.className = 'on-key';
        badge.textContent = `key ${k + 1}`;
        badge.style.borderColor = this.configColor(k);
        b.append(' ', badge);
        b.dataset.config = String(k);
      }
      const where = Number.isInteger(k) && this.mirror.config(k) ? `, on ${this.keyWords(k)}` : '';
      // The accessible name is what the chip shows (name, 'you', the key badge); the title, its
      // description, says the rest.
      const what = c.me ? 'you: click to change your name' : this.following === id ? 'click to stop following' : 'click to follow their view';
      b.title = `${c.name} (${c.role === 'edit' ? 'editor' : 'viewer'}${where}): ${what}`;
      if (c.me) b.addEventListener('click', () => { $('my-name').focus(); $('my-name').select(); });
      else b.addEventListener('click', () => this.follow(this.following === id ? null : id));
      box.append(b);
    }
    this.fitPresence();
  }

  /**
   * The people's chips show names while the top bar has room for them; when it has not, only
   * their initials, "you" and key badges (the names stay in the chips' tooltips and accessible
   * names), so that the bar stays one line (studio.css) and nobody is hidden.
   */
  fitPresence() {
    const box = $('presence'), bar = $('topbar');
    box.classList.remove('compact', 'crowded');
    if (box.scrollWidth <= box.clientWidth + 1) return;
    box.classList.add('compact');
    // Compact chips take their whole width; with more people than that leaves room for, the
    // row gives way and scrolls sideways.
    if (bar.scrollWidth > bar.clientWidth + 1) box.classList.add('crowded');
  }

  /** Shows this person's name in the name field (unless they are typing in it). */
  showMyName(name) {
    const me = this.clients.get(this.me);
    if (me) me.name = name;
    const field = $('my-name');
    if (document.activeElement !== field) setValue(field, name);
  }

  /**
   * A new display name from the name field: kept in localStorage, told to everyone (set-name) and
   * sent in later hellos. An empty name puts the field back.
   */
  setMyName(raw) {
    const name = cleanName(raw);
    if (!name) { setValue($('my-name'), this.name); notify('A name needs at least one letter; your name stays as it was.', 'info'); return; }
    setValue($('my-name'), name);
    if (name === this.name) return;
    this.name = name;
    store(NAME_STORAGE, name);
    // A ?name= in the address would bring the old name back on reload: it follows.
    const url = new URL(location.href);
    if (url.searchParams.has('name')) { url.searchParams.set('name', name); history.replaceState(history.state, '', url); }
    this.conn?.setName(name);
    this.showMyName(name);
    this.renderPresence();
  }

  follow(id) {
    // Leaving the presenter's view is breaking away (until Follow presenter); following them is
    // coming back.
    if (this.presenter !== null && this.presenter !== this.me) {
      if (id === this.presenter) this.brokeAwayFrom = null;
      else if (this.following === this.presenter) this.brokeAwayFrom = this.presenterAuthor;
    }
    this.following = id;
    this.followingAuthor = id === null ? null : (this.clients.get(id)?.author ?? null);
    this.followingName = id === null ? null : (this.clients.get(id)?.name ?? null);
    this.conn.send(id === null ? { type: 'follow' } : { type: 'follow', client: id });
    this.renderPresence();
    this.renderPresenter();
    if (id !== null && this.clients.has(id)) notify(`Following ${this.clients.get(id).name}'s view; click their avatar again to stop.`, 'info');
  }

  /** Follows `id` again after a reconnect (theirs or this page's), without a notice. */
  resumeFollow(id) {
    this.following = id;
    this.conn.send({ type: 'follow', client: id });
    this.renderPresence();
    this.renderPresenter();
  }

  // ---- presenting (docs/protocol.md, "Presenting") ----

  bindPresenting() {
    // The banner sits over the top of the 3D view, where the presenter's view shows.
    const banner = document.createElement('div');
    banner.id = 'presenter-banner';
    banner.className = 'presenter-banner';
    banner.hidden = true;
    banner.setAttribute('role', 'group');
    banner.setAttribute('aria-label', 'Presentation');
    const text = document.createElement('span');
    text.id = 'presenter-text';
    text.setAttribute('role', 'status');
    const follow = document.createElement('button');
    follow.id = 'presenter-follow';
    follow.type = 'button';
    banner.append(text, follow);
    $('model-stack').append(banner);
    $('present').addEventListener('click', () => {
      if (!this.conn || !this.canEdit) return;
      const on = this.presenter !== this.me;
      this.wantsToPresent = on;
      this.conn.send({ type: 'present', on });
    });
    // One click: back to the presenter's view, or away from it.
    $('presenter-follow').addEventListener('click', () => {
      if (this.presenter === null || this.presenter === this.me) return;
      if (this.following === this.presenter) this.follow(null);
      else this.follow(this.presenter);
    });
  }

  /**
   * Who presents now (a client id, or null: nobody), from the welcome or a `presenter` message.
   * A page follows a new presenter at once unless its person broke away from them; the end of a
   * presentation ends its follow (the page shows its own view again). A presenter who stopped
   * (still here) ends a break-away too; one who left may be back in a moment (a reconnect) and
   * present again, and the break-away holds for them.
   */
  presenterIs(id) {
    const before = this.presenter;
    this.presenter = id;
    this.presenterAuthor = id === null ? null : (this.clients.get(id)?.author ?? null);
    if (id === this.me) this.wantsToPresent = true;
    else if (id !== null || before === this.me) this.wantsToPresent = false;  // stopped, or taken over
    if (id === null) {
      if (before !== null && this.clients.has(before)) this.brokeAwayFrom = null;
      if (before !== null && this.following === before) {
        this.following = null;
        this.followingAuthor = null;
        this.conn.send({ type: 'follow' });
        notify(`${this.clients.get(before)?.name ?? 'The presenter'} stopped presenting; you see your own view again.`, 'info');
      }
    } else if (id !== this.me) {
      if (this.brokeAwayFrom !== null && this.brokeAwayFrom !== this.presenterAuthor) this.brokeAwayFrom = null;
      if (this.brokeAwayFrom === null && this.following !== id) {
        this.following = id;
        this.followingAuthor = this.presenterAuthor;
        this.followingName = this.clients.get(id)?.name ?? null;
        this.conn.send({ type: 'follow', client: id });
      }
    }
    this.renderPresence();
    this.renderPresenter();
  }

  /** The Present button and the banner over the 3D view: who presents, Follow / Stop following. */
  renderPresenter() {
    const button = $('present');
    const mine = this.presenter !== null && this.presenter === this.me;
    const other = this.presenter !== null && !mine;
    const name = other ? (this.clients.get(this.presenter)?.name ?? 'Someone') : '';
    setText(button, mine ? 'Stop presenting' : 'Present');
    setAttr(button, 'aria-pressed', String(mine));
    button.disabled = other;
    button.title = mine ? 'Stop presenting: the others keep following nobody and see their own view again'
      : other ? `${name} is presenting; one person presents at a time`
        : 'Present: everyone here, and everyone who joins, follows your view (they can break away)';
    const banner = $('presenter-banner');
    banner.hidden = this.presenter === null;
    setAttr(banner, 'data-presenter', String(this.presenter ?? -1));
    const following = other && this.following === this.presenter;
    setAttr(banner, 'data-following', String(following));
    setText($('presenter-text'), mine ? 'You are presenting: the others follow your view.' : other ? `${name} is presenting` + (following ? '' : ' (you see your own view)') : '');
    const follow = $('presenter-follow');
    follow.hidden = !other;
    setText(follow, following ? 'Stop following' : 'Follow presenter');
    follow.title = following ? `Break away: see your own view (you stay away until you click Follow presenter)` : `Follow ${name}'s view again`;
  }

  // ---- document ----
  onDocumentChange(detail) {
    const doc = this.mirror.doc;
    if (!doc) return;
    if (detail.kind === 'add-configuration' || detail.kind === 'remove-configuration') {
      const before = this.selected;
      this.followSelection(detail);
      if (this.selected !== before) this.presence({});
    }
    this.selected = this.clampSelection(this.selected, doc.highlight.configs.length);
    setText($('doc-title'), doc.name);
    setAttr($('doc-title'), 'title', doc.name);  // a narrow top bar shortens the name; this says it whole
    if (document.title !== `${doc.name} · Glint`) document.title = `${doc.name} · Glint`;
    const c = this.selectedConfig;
    setText($('colour-hint'), `${this.keyLabel(this.selected)} · ${c.parameterisation}`);
    this.showKeyName();
    setAttr($('param-polar'), 'aria-pressed', String(c.parameterisation === 'polar'));
    setAttr($('param-cartesian'), 'aria-pressed', String(c.parameterisation === 'cartesian'));
    setValue($('control-count'), String(doc.highlight.angles.length));
    setValue($('mesh-select'), doc.scene.mesh);
    if (![...$('mesh-select').options].some((o) => o.value === doc.scene.mesh)) {
      const o = document.createElement('option'); o.value = o.textContent = doc.scene.mesh; $('mesh-select').append(o);
      $('mesh-select').value = doc.scene.mesh;
    }
    setValue($('diffuse-color'), toHex(doc.scene.diffuse));
    if (document.activeElement !== $('diffuse-color-hex')) setValue($('diffuse-color-hex'), toHex(doc.scene.diffuse));
    this.renderKeyList();
    // Who is on which key: the badges name the keys, which may have moved or been renamed.
    if (['add-configuration', 'remove-configuration', 'rename-configuration', 'load', 'select'].includes(detail.kind)) this.renderPresence();
    // The shape area and plane view grow when a curve outgrows them (never shrink under a hand).
    if (detail.kind === 'set-curves' || detail.kind === 'edit-control-point') {
      const before = this.planeExtent;
      let max = 0;
      for (const cfg of doc.highlight.configs) for (const p of cfg.points) max = Math.max(max, p.radius);
      if (max > 0.92 * before) { this.fitExtent(); if (this.planeExtent !== before) this.sendView(); }
    }
    if (detail.kind === 'add-configuration' || detail.kind === 'remove-configuration' || detail.kind === 'set-key-direction' || detail.kind === 'load') this.requestWeights();
    if (detail.kind === 'rename-configuration') this.showWeights(this.weights);  // the table names the keys
    if (detail.kind === 'restore-tiles' || detail.kind === 'set-layer') this.colour.tilesChanged(detail.effect);
    // The fit's residual is of the curve the fit made: an undo, another edit of the curves or
    // another key makes it stale.
    if (this.residualAt && (((detail.kind === 'set-curves' || detail.kind === 'edit-control-point') && this.mirror.version !== this.residualAt.version) ||
        this.residualAt.config !== this.selected || detail.kind === 'load')) {
      this.residualAt = null;
      setText($('fit-residual'), '');
      $('fit-residual').title = '';
    }
    if (['restore-tiles', 'set-layer', 'load', 'add-configuration', 'remove-configuration', 'set-diffuse'].includes(detail.kind)) this.scheduleSwatches();
    // Only the areas that show what changed are drawn again (a brush stroke leaves the shape
    // area and the light widget as they were).
    const areas = AREAS_SHOWING[detail.kind] ?? ['shape', 'colour', 'light'];
    if (areas.includes('shape')) requestDraw(this.shape);
    if (areas.includes('colour')) this.colour.requestDraw();
    if (areas.includes('light')) requestDraw(this.lightWidget);
    this.updateSaveStatus();
  }

  /**
   * The key-directions as a list: this person's own selection marked, and beside each key the
   * others who are on it. Rebuilt only when a name, a key or someone's selection changed.
   */
  renderKeyList() {
    const h = this.mirror.doc?.highlight;
    if (!h) return;
    const items = h.configs.map((cfg, k) => `${this.keyLabel(k)} (${cfg.key.map((v) => v.toFixed(2)).join(', ')})`);
    const here = h.configs.map(() => []);
    for (const [id, c] of this.clients)
      if (!c.me && Number.isInteger(c.config) && here[c.config]) here[c.config].push({ id, name: c.name });
    const signature = JSON.stringify([this.selected, items, here]);
    if (signature === this.keyListSignature) return;
    this.keyListSignature = signature;
    const list = $('key-list');
    // Rebuilding must not take the keyboard's focus away from the list.
    const focused = list.contains(document.activeElement) ? [...list.children].indexOf(document.activeElement) : -1;
    list.replaceChildren();
    items.forEach((text, k) => {
      const li = document.createElement('li');
      li.textContent = text;
      const mine = k === this.selected;
      li.className = mine ? 'selected' : '';
      li.style.color = mine ? '' : this.configColor(k);
      if (mine) li.setAttribute('aria-current', 'true');
      li.dataset.config = String(k);
      if (mine) {
        const you = document.createElement('span');
        you.className = 'you';
        you.textContent = 'you';
        li.append(' ', you);
      }
      for (const p of here[k]) {
        const chip = document.createElement('span');
        chip.className = 'here';
        chip.dataset.client = String(p.id);
        chip.style.borderColor = personColor(this.clients.get(p.id)?.author, p.id);
        chip.textContent = p.name;
        chip.title = `${p.name} is on this key`;
        li.append(' ', chip);
      }
      li.tabIndex = 0;
      li.title = (mine ? 'your selected key' : 'select this key (Enter): only your own view moves to it') +
        (this.canEdit ? '; F2 or a double click names it' : '');
      li.addEventListener('click', () => this.selectConfig(k));
      li.addEventListener('dblclick', () => this.startKeyRename(k));
      li.addEventListener('keydown', (e) => {
        if (e.key === 'Enter' || e.key === ' ') { e.preventDefault(); this.selectConfig(k); }
        if (e.key === 'F2') { e.preventDefault(); this.startKeyRename(k); }
      });
      list.append(li);
    });
    if (focused >= 0) list.children[Math.min(focused, list.children.length - 1)]?.focus();
  }

  /** The name field shows this person's selected key's name (unless they are typing in it). */
  showKeyName() {
    const field = $('key-name');
    const cfg = this.selectedConfig;
    if (!cfg || document.activeElement === field) return;
    // A name sent and not yet acknowledged stays in the field (not the old one for a moment).
    const pending = this.keyRenamePending;
    setValue(field, pending && pending.config === this.selected ? pending.name : cfg.name);
    field.removeAttribute('aria-invalid');
    setAttr(field, 'aria-label', `Name of ${this.keyWords(this.selected)}`);
    field.placeholder = `key ${this.selected + 1}`;
  }

  /** F2 or a double click on key k in the list: it becomes this person's key, its name field takes the focus. */
  startKeyRename(k) {
    if (!this.canEdit) return;
    this.selectConfig(k);
    this.showKeyName();
    $('key-name').focus();
    $('key-name').select();
  }

  /**
   * Names this person's selected key (rename-configuration: everyone's key list and light widget
   * show it when its op arrives). An empty name takes the name off (the key shows as "key N"); a
   * name over 128 bytes of UTF-8 is refused here, in words, and the field stays for a shorter one.
   */
  renameKey(raw) {
    const field = $('key-name');
    const cfg = this.selectedConfig;
    if (!cfg) return;
    const name = tidyKeyName(raw);
    const bytes = new TextEncoder().encode(name).length;
    if (bytes > MAX_KEY_NAME_BYTES) {
      field.setAttribute('aria-invalid', 'true');
      notify(`A key's name is at most ${MAX_KEY_NAME_BYTES} bytes of UTF-8; this one is ${bytes}. The key keeps its name.`);
      return;
    }
    field.removeAttribute('aria-invalid');
    setValue(field, name);
    const pending = this.keyRenamePending;
    if (pending ? pending.config === this.selected && pending.name === name : name === cfg.name) return;
    const sent = (this.keyRenamePending = { config: this.selected, name });
    const settle = () => { if (this.keyRenamePending === sent) this.keyRenamePending = null; this.showKeyName(); };
    this.edit({ kind: 'rename-configuration', config: this.selected, name }).then(settle, settle);
  }

  // ---- documents (REST) ----
  async api(path, { method = 'GET', body, token = this.token, raw = false } = {}) {
    const headers = {};
    if (token) headers.Authorization = `Bearer ${token}`;
    let payload = body;
    if (body !== undefined && !(body instanceof Blob) && !(body instanceof ArrayBuffer)) { headers['Content-Type'] = 'application/json'; payload = JSON.stringify(body); }
    else if (body !== undefined) headers['Content-Type'] = 'application/octet-stream';
    const res = await fetch(path, { method, headers, body: payload });
    if (raw) return res;
    const text = await res.text();
    const json = text ? JSON.parse(text) : {};
    if (!res.ok) throw json.error || { message: `HTTP ${res.status}` };
    return json;
  }

  async openDocList() {
    const dialog = $('doc-list');
    const items = $('doc-items');
    // Built aside and put in at once: two refreshes at a time (a rename's answer and its
    // broadcast) leave one list, the newer one.
    const call = (this.docListCall = (this.docListCall ?? 0) + 1);
    const lis = [];
    const add = (id, name, token) => {
      const li = document.createElement('li');
      const a = document.createElement('a');
      a.href = `/?doc=${encodeURIComponent(id)}#token=${encodeURIComponent(token)}`;
      a.textContent = name || id;
      const meta = document.createElement('span'); meta.className = 'hint'; meta.textContent = id;
      li.append(a, meta);
      lis.push(li);
    };
    try {
      if (this.owner) {
        const { documents } = await this.api('/api/docs', { token: this.owner });
        for (const d of documents) add(d.id, `${d.name} (v${d.version})`, d.edit_token);
      } else {
        const known = knownDocs();
        for (const [id, t] of Object.entries(known)) add(id, t.name || id, t.edit_token || t.view_token);
      }
      const { examples } = await this.api('/api/examples', { token: '' });
      if (call !== this.docListCall) return;
      items.replaceChildren(...lis);
      $('doc-new-example').replaceChildren(...examples.map((e) => { const o = document.createElement('option'); o.value = o.textContent = e; return o; }));
    } catch (e) { notify(plainError(e)); }
    if (document.activeElement !== $('doc-name')) $('doc-name').value = this.mirror.doc?.name ?? '';
    if (!dialog.open) dialog.showModal();
  }

  async createDoc(body) {
    try {
      const made = await this.api('/api/docs', { method: 'POST', body, token: '' });
      rememberDoc(made.id, { name: made.name, edit_token: made.edit_token, view_token: made.view_token });
      location.href = `/?doc=${encodeURIComponent(made.id)}#token=${encodeURIComponent(made.edit_token)}`;
    } catch (e) { notify(plainError(e)); }
  }

  async share(kind) {
    try {
      const d = await this.api(`/api/docs/${encodeURIComponent(this.docId)}`);
      const token = kind === 'edit' ? d.edit_token : d.view_token;
      const link = `${location.origin}/?doc=${encodeURIComponent(this.docId)}#token=${encodeURIComponent(token)}`;
      try { await navigator.clipboard.writeText(link); notify(`${kind === 'edit' ? 'Edit' : 'View'} link copied: ${link}`, 'info', 10000); }
      catch { notify(`${kind === 'edit' ? 'Edit' : 'View'} link (copy it by hand): ${link}`, 'info', 20000); }
    } catch (e) { notify(plainError(e)); }
  }

  updateStats() {
    const now = performance.now();
    this.frameTimes = this.frameTimes.filter((t) => now - t < 1000);
    setText($('stat-fps'), String(this.frameTimes.length));
    setText($('stat-latency'), this.conn?.latencyMs != null ? this.conn.latencyMs.toFixed(1) : '–');
    setText($('stat-bytes'), (this.modelView.bytes / 1024).toFixed(1));
  }

  // ---- controls ----
  bindControls() {
    const shapeTools = $('shape-tools');
    for (const b of shapeTools.querySelectorAll('[data-tool]'))
      b.addEventListener('click', () => this.setShapeTool(b.dataset.tool));
    $('break-tangent').addEventListener('click', () => this.shape.toggleBreak());
    $('control-count').addEventListener('change', (e) => {
      const count = Math.round(Number(e.target.value));
      if (count >= 3 && count <= 256) this.edit({ kind: 'resample-curve', count }).catch(() => {});
      else notify('The number of control points must be between 3 and 256.');
    });
    const colourTools = $('colour-tools');
    for (const b of colourTools.querySelectorAll('[data-layer]')) b.addEventListener('click', () => this.setLayer(b.dataset.layer));
    for (const b of colourTools.querySelectorAll('button[data-tool]')) b.addEventListener('click', () => this.setColourTool(b.dataset.tool));
    colourTools.dataset.layer = this.colour.layer;
    this.bindValues();
    $('layer-clear').addEventListener('click', () => this.setWholeLayer(this.colour.layer === 'color' ? [1, 1, 1] : 1, 'cleared'));
    $('layer-fill').addEventListener('click', () => {
      const set = this.colour.settings();
      this.setWholeLayer(this.colour.layer === 'color' ? set.color : set.value, 'filled');
    });
    const filter = (kind, id) => () => {
      const amount = Number($(id).value);
      this.edit({ kind: 'filter', config: this.selected, filter: kind, amount }).catch(() => {});
    };
    $('apply-gain').addEventListener('click', filter('gain', 'filter-gain'));
    $('apply-gamma').addEventListener('click', filter('gamma', 'filter-gamma'));
    $('apply-blur').addEventListener('click', filter('blur', 'filter-blur'));
    $('import-image').addEventListener('change', async (e) => {
      const file = e.target.files[0];
      if (!file) return;
      try {
        await this.api(`/api/docs/${encodeURIComponent(this.docId)}/layers/${this.selected}/${this.colour.layer}`, { method: 'POST', body: file });
        notify(`${file.name} imported into the ${this.colour.layer} layer.`, 'info');
      } catch (err) { notify(`Could not import ${file.name}: ${plainError(err)}`); }
      e.target.value = '';
    });
    // The placed gradient's own controls (the tool's settings above are for the next one).
    $('placed-kind').addEventListener('change', (e) => this.colour.editPlaced({ gradient: e.target.value }));
    $('placed-done').addEventListener('click', () => this.colour.finishGradient());
    // The next gradient's settings, folded while a gradient is placed: the button opens them.
    $('gradient-next-toggle').addEventListener('click', () => {
      const open = !$('gradient-next').classList.contains('open');
      $('gradient-next').classList.toggle('open', open);
      $('gradient-next-toggle').setAttribute('aria-expanded', String(open));
      $('gradient-next-toggle').textContent = open ? 'next gradient ▾' : 'next gradient ▸';
    });
    $('eyedropper').addEventListener('click', () => this.armEyedropper(!this.eyedropperArmed));
    const param = (p) => () => this.edit({ kind: 'set-parameterisation', config: this.selected, parameterisation: p }).catch(() => {});
    $('param-polar').addEventListener('click', param('polar'));
    $('param-cartesian').addEventListener('click', param('cartesian'));

    // The plane view: brushes paint on the final result (space "plane").
    const plane = $('plane-view');
    const toPlane = (e) => {
      const r = plane.getBoundingClientRect();
      return [(((e.clientX - r.left) / r.width) * 2 - 1) * this.planeExtent, (1 - ((e.clientY - r.top) / r.height) * 2) * this.planeExtent];
    };
    plane.addEventListener('pointerdown', (e) => this.colour.down(e, 'plane', plane, toPlane));
    plane.addEventListener('pointermove', (e) => this.colour.move(e));
    plane.addEventListener('pointerup', (e) => this.colour.up(e));
    plane.addEventListener('keydown', (e) => this.colour.key(e, 'plane'));
    plane.addEventListener('focus', () => this.planeView.redraw());
    plane.addEventListener('blur', () => this.planeView.redraw());

    // The 3D view: drag to orbit, Shift+drag or the middle button to pan, wheel to zoom, click to pick.
    const model = $('model-view');
    let drag = null;
    model.addEventListener('pointerdown', (e) => {
      if (e.button === 1) e.preventDefault();  // no autoscroll: the middle button pans
      model.setPointerCapture(e.pointerId);
      // The eyedropper (armed, or Alt held) samples where the press lets go; it never orbits.
      const pan = e.button === 1 || e.shiftKey;
      drag = { x: e.clientX, y: e.clientY, moved: false, pan, eyedropper: !pan && this.eyedropperWanted(e) };
    });
    model.addEventListener('mousedown', (e) => { if (e.button === 1) e.preventDefault(); });
    model.addEventListener('auxclick', (e) => { if (e.button === 1) e.preventDefault(); });
    model.addEventListener('pointermove', (e) => {
      const r = model.getBoundingClientRect();
      const sx = this.modelView.width / r.width;
      this.presence({ cursor: { area: 'model', x: (e.clientX - r.left) * sx, y: (e.clientY - r.top) * sx } });
      if (!drag || !this.camera) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 2 && !drag.eyedropper) drag.moved = true;
      if (!drag.moved) return;
      drag.x = e.clientX; drag.y = e.clientY;
      if (drag.pan) this.pan(dx, dy);
      else this.orbit(-dx * 0.4, dy * 0.3);
    });
    model.addEventListener('pointerup', (e) => {
      if (drag && !drag.moved && !drag.pan) {
        const r = model.getBoundingClientRect();
        const x = Math.floor(((e.clientX - r.left) / r.width) * this.modelView.width);
        const y = Math.floor(((e.clientY - r.top) / r.height) * this.modelView.height);
        this.pick(x, y, { forEyedropper: drag.eyedropper });
      }
      drag = null;
    });
    model.addEventListener('wheel', (e) => { e.preventDefault(); if (this.camera) this.orbit(0, 0, e.deltaY > 0 ? 1.1 : 1 / 1.1); }, { passive: false });
    // The keyboard: arrow keys orbit (with Shift: pan), + and - zoom, Enter inspects the point in the middle.
    model.addEventListener('keydown', (e) => {
      const moves = { ArrowLeft: [-5, 0], ArrowRight: [5, 0], ArrowUp: [0, 5], ArrowDown: [0, -5] };
      if (moves[e.key] && this.camera && e.shiftKey) {
        // The picture moves the way the arrow points, by KEY_PAN_SHARE of the view's height.
        e.preventDefault();
        const step = model.getBoundingClientRect().height * KEY_PAN_SHARE;
        const [x, y] = moves[e.key];
        this.pan(Math.sign(x) * step, -Math.sign(y) * step);
      } else if (moves[e.key] && this.camera) { e.preventDefault(); this.orbit(...moves[e.key]); }
      else if ((e.key === '+' || e.key === '=' || e.key === '-') && this.camera) { e.preventDefault(); this.orbit(0, 0, e.key === '-' ? 1.1 : 1 / 1.1); }
      else if (e.key === 'Home') { e.preventDefault(); this.resetCamera(); }
      else if (e.key === '.') { e.preventDefault(); this.frameObject(); }
      else if (e.key === 'Enter') {
        e.preventDefault(); e.stopPropagation();
        this.pick(Math.floor(this.modelView.width / 2), Math.floor(this.modelView.height / 2), { forEyedropper: this.canEdit && !!this.eyedropperArmed });
      }
    });
    $('camera-reset').addEventListener('click', () => this.resetCamera());
    $('camera-frame').addEventListener('click', () => this.frameObject());
    $('camera-save').addEventListener('click', () => this.saveCamera());
    $('turntable').addEventListener('click', () => this.turntable.open());
    $('view-size').addEventListener('change', () => this.sendView(true));
    $('frame-format').addEventListener('change', () => this.sendView(true));
    // The quality ladder, on unless this browser turned it off (kept as glint-ladder).
    $('frame-ladder').checked = stored(LADDER_STORAGE) !== 'off';
    $('frame-ladder').addEventListener('change', (e) => {
      store(LADDER_STORAGE, e.target.checked ? null : 'off');
      this.sendView(true);
    });
    $('mesh-select').addEventListener('change', (e) => this.edit({ kind: 'set-mesh', mesh: e.target.value }).catch(() => {}));
    $('mesh-upload').addEventListener('change', async (e) => {
      const file = e.target.files[0];
      if (!file) return;
      try {
        const out = await this.api(`/api/docs/${encodeURIComponent(this.docId)}/mesh`, { method: 'POST', body: file });
        notify(`${file.name}: ${out.triangles} triangles${out.warnings.length ? '; ' + out.warnings.join('; ') : ''}.`, 'info', 10000);
      } catch (err) { notify(`Could not use ${file.name}: ${plainError(err)}`); }
      e.target.value = '';
    });
    $('diffuse-color').addEventListener('change', (e) => this.edit({ kind: 'set-diffuse', color: hexToLinear(e.target.value) }).catch(() => {}));

    // Keys.
    $('key-add').addEventListener('click', () => this.addKey());
    const addFrom = $('key-add-from');
    if (KEY_ADD_CHOICES.includes(stored(KEY_ADD_STORAGE))) addFrom.value = stored(KEY_ADD_STORAGE);
    addFrom.addEventListener('change', () => store(KEY_ADD_STORAGE, addFrom.value));
    $('key-remove').addEventListener('click', () => this.edit({ kind: 'remove-configuration', index: this.selected }).catch(() => {}));
    $('key-jump').addEventListener('click', () => { const c = this.selectedConfig; if (c) this.setLight([...c.key]); });
    // The selected key's name: Enter or leaving the field names it, Escape puts it back.
    const keyName = $('key-name');
    keyName.addEventListener('change', () => this.renameKey(keyName.value));
    keyName.addEventListener('keydown', (e) => {
      if (e.key === 'Enter') { e.preventDefault(); this.renameKey(keyName.value); }
      if (e.key === 'Escape') { e.preventDefault(); setValue(keyName, this.selectedConfig?.name ?? ''); keyName.blur(); this.showKeyName(); }
    });
    keyName.addEventListener('blur', () => { if (keyName.getAttribute('aria-invalid') !== 'true') this.showKeyName(); });

    // Top bar. The name field: Enter or leaving it changes the name, Escape puts it back.
    const nameField = $('my-name');
    setValue(nameField, this.name);
    nameField.addEventListener('change', () => this.setMyName(nameField.value));
    nameField.addEventListener('keydown', (e) => {
      if (e.key === 'Enter') { e.preventDefault(); this.setMyName(nameField.value); nameField.blur(); }
      if (e.key === 'Escape') { e.preventDefault(); setValue(nameField, this.name); nameField.blur(); }
    });
    $('undo').addEventListener('click', () => this.undo(false));
    $('redo').addEventListener('click', () => this.undo(true));
    $('share-edit').addEventListener('click', () => this.share('edit'));
    $('share-view').addEventListener('click', () => this.share('view'));
    $('toggle-stats').addEventListener('click', () => {
      const stats = $('stats-overlay');
      stats.hidden = !stats.hidden;
      $('toggle-stats').setAttribute('aria-pressed', String(!stats.hidden));
    });
    $('help-button').addEventListener('click', () => $('help-sheet').showModal());
    $('help-close').addEventListener('click', () => $('help-sheet').close());
    $('doc-menu').addEventListener('click', () => this.openDocList());
    $('doc-list-close').addEventListener('click', () => $('doc-list').close());
    $('doc-new').addEventListener('click', () => this.createDoc({}));
    $('doc-new-from-example').addEventListener('click', () => this.createDoc({ example: $('doc-new-example').value }));
    $('doc-rename').addEventListener('click', async () => {
      try { await this.api(`/api/docs/${encodeURIComponent(this.docId)}/rename`, { method: 'POST', body: { name: $('doc-name').value } }); notify('Renamed.', 'info'); this.openDocList(); }
      catch (e) { notify(plainError(e)); }
    });
    $('doc-duplicate').addEventListener('click', async () => {
      try {
        const made = await this.api(`/api/docs/${encodeURIComponent(this.docId)}/duplicate`, { method: 'POST', body: {} });
        rememberDoc(made.id, { name: made.name, edit_token: made.edit_token, view_token: made.view_token });
        location.href = `/?doc=${encodeURIComponent(made.id)}#token=${encodeURIComponent(made.edit_token)}`;
      } catch (e) { notify(plainError(e)); }
    });
    $('doc-delete').addEventListener('click', async () => {
      if (!confirm('Delete this document for everyone? This cannot be undone.')) return;
      try { await this.api(`/api/docs/${encodeURIComponent(this.docId)}`, { method: 'DELETE', raw: true }); location.href = '/'; }
      catch (e) { notify(plainError(e)); }
    });

    document.addEventListener('keydown', (e) => this.shortcut(e));
  }

  /**
   * Adds a key at the current light and selects it for this person once it is there. `from` (the
   * menu beside Add key, kept in localStorage) says what it starts as; every choice is an
   * add-configuration with the whole configuration as `source` (without one the server would
   * copy the document's saved key, not this person's):
   *  - 'copy': this person's selected key, curve and layers. A copy too large for one message
   *    (layers of 1024^2) leaves the copying to the server, which copies the saved key, and says so.
   *  - 'blank': the default key's round outline (DEFAULT_KEY_RADIUS), polar, blank layers
   *    (white colour, full intensity: what the eraser and Clear layer go back to).
   *  - 'default': the key of a new document (core's makeDefaultDocument, examples/default.json):
   *    the blank key, then its intensity lobe painted by the same gradient op the default recipe
   *    applies (DEFAULT_KEY_LOBE), so core rasterises it at this document's layer size. Two ops,
   *    two versions: Ctrl+Z takes the lobe back first, then the key.
   * New keys have no name: they are "key N" by their place until someone names them.
   */
  addKey(from = $('key-add-from').value) {
    const doc = this.mirror.doc;
    const mine = this.selectedConfig;
    if (!doc || !mine) return;
    if (!KEY_ADD_CHOICES.includes(from)) { notify(`A new key is a copy, blank or the default, not "${from}".`); return; }
    const size = doc.highlight.layerSize;
    const name = '';
    const copy = from === 'copy';
    let op = {
      kind: 'add-configuration', index: -1,
      source: copy ? {
        name, key: this.light, parameterisation: mine.parameterisation,
        points: mine.points.map((p) => ({ radius: p.radius, tangentLeft: p.tangentLeft, tangentRight: p.tangentRight })),
        color: layerJSON(mine.color, 3, size, mine.colorDescription), intensity: layerJSON(mine.intensity, 1, size, mine.intensityDescription),
      } : {
        name, key: this.light, parameterisation: 'polar',
        points: doc.highlight.angles.map(() => ({ radius: DEFAULT_KEY_RADIUS, tangentLeft: 0, tangentRight: 0 })),
        color: { fill: [...BLANK.color], width: size, height: size }, intensity: { fill: BLANK.intensity, width: size, height: size },
      },
    };
    const limit = this.limits?.max_message_bytes ?? 16 << 20;
    if (copy && JSON.stringify(op).length + 200 > limit) {
      op = { kind: 'add-configuration', index: -1, key: this.light, name };
      notify(`${this.keyWords(this.selected)} is too large to copy in one message: the new key copies the document's saved key instead.`, 'info', 10000);
    }
    // The ack's effect is in the mirror by now (its message is handled before this promise
    // settles); -1 appended it.
    return this.edit(op).then((ack) => {
      const at = ack?.effect?.index;
      this.selectConfig(Number.isInteger(at) && at >= 0 ? at : this.mirror.doc.highlight.configs.length - 1);
      if (from !== 'default') return ack;
      // The selection follows the key if someone adds or removes another before this goes.
      return this.edit({
        kind: 'gradient', config: this.selected, layer: 'intensity', space: 'layer', gradient: 'linear',
        start: [0, 0], end: [0, 1], opacity: 1,
        stops: DEFAULT_KEY_LOBE.map((v, i) => ({ position: i / (DEFAULT_KEY_LOBE.length - 1), color: [v, v, v] })),
      });
    }).catch(() => {});
  }

  setShapeTool(tool) {
    this.shape.tool = tool;
    this.shape.arc = null;
    pressed($('shape-tools'), '[data-tool]', tool, 'tool');
    this.setWarning(tool === 'select-arc' ? 'sketch over the part of the curve to change' : '');
    this.shape.draw();
  }

  setColourTool(tool) {
    // Another tool ends the placed gradient's editing (it stays as placed).
    if (tool !== 'gradient') this.colour.finishGradient();
    this.colour.tool = tool;
    $('colour-tools').dataset.tool = tool;
    pressed($('colour-tools'), 'button[data-tool]', tool, 'tool');
    this.colour.requestDraw();
  }
  setLayer(layer) {
    // The last gradient was placed on the other layer: stop colours picked from now on are for
    // the next gradient, not a revision of that one.
    if (layer !== this.colour.layer) {
      this.colour.finishGradient();
      this.colour.swapGradientSettings(this.colour.layer, layer);
    }
    this.colour.layer = layer;
    $('colour-tools').dataset.layer = layer;
    pressed($('colour-tools'), '[data-layer]', layer, 'layer');
    this.colour.draw();
  }
  setWarning(text) { $('stroke-warning').textContent = text; }

  /**
   * Sets every texel of this person's layer to one value (Clear: the blank layer a new key has,
   * white and full intensity; Fill: the brush's colour or grey): a set-layer of one pixel, which
   * the server stretches over the layer.
   */
  setWholeLayer(value, what) {
    if (!this.selectedConfig) return;
    const layer = this.colour.layer;
    const texel = new Float32Array(layer === 'color' ? value : [value]);
    this.colour.finishGradient();
    this.edit({ kind: 'set-layer', config: this.selected, layer, width: 1, height: 1, encoding: 'f32le-base64', data: floatsToBase64(texel) })
      .then(() => notify(`${layer === 'color' ? 'Colour' : 'Intensity'} layer of ${this.keyWords(this.selected)} ${what}; Ctrl+Z puts it back.`, 'info'), () => {});
  }

  /** Slider values beside their sliders, hex fields beside the colour pickers, swatches. */
  bindValues() {
    for (const out of document.querySelectorAll('output.value')) {
      const input = $(out.htmlFor.value);
      input.addEventListener('input', () => this.showValues());
    }
    for (const [picker, hex] of [['brush-color', 'brush-color-hex'], ['gradient-from', 'gradient-from-hex'], ['gradient-mid', 'gradient-mid-hex'],
      ['gradient-to', 'gradient-to-hex'], ['diffuse-color', 'diffuse-color-hex']]) {
      const p = $(picker), h = $(hex);
      const fromPicker = () => { setValue(h, p.value); h.removeAttribute('aria-invalid'); };
      p.addEventListener('input', fromPicker);
      p.addEventListener('change', fromPicker);
      const fromHex = (commit) => {
        const v = h.value.trim().replace(/^([0-9a-f]{6})$/i, '#$1').toLowerCase();
        const ok = /^#[0-9a-f]{6}$/.test(v);
        // Typing shows the colour at once; Enter or leaving the field commits it (the diffuse
        // colour's change is an edit).
        if (ok) { setValue(p, v); h.removeAttribute('aria-invalid'); if (commit) setValue(h, v); p.dispatchEvent(new Event(commit ? 'change' : 'input', { bubbles: true })); }
        else if (commit) h.setAttribute('aria-invalid', 'true');
      };
      h.addEventListener('input', () => fromHex(false));
      h.addEventListener('change', () => fromHex(true));
    }
    this.showValues();
  }

  showValues() {
    const format = {
      'brush-size': (v) => v.toFixed(3), 'brush-hardness': (v) => v.toFixed(2), 'brush-opacity': (v) => `${Math.round(v * 100)}%`,
      'brush-value': (v) => v.toFixed(2), 'gradient-mid-pos': (v) => v.toFixed(2),
    };
    for (const out of document.querySelectorAll('output.value')) {
      const id = out.htmlFor.value;
      const v = Number($(id).value);
      const text = (format[id] ?? ((x) => String(x)))(v);
      setText(out, text);
      setAttr($(id), 'aria-valuetext', text);
    }
  }

  scheduleSwatches() {
    clearTimeout(this.swatchTimer);
    this.swatchTimer = setTimeout(() => this.renderSwatches(), 300);
  }

  /**
   * The document's colours as swatches: the most common colours of every key's colour layer
   * (sampled, in steps of 1/16 of sRGB), and the diffuse colour. A click makes one the brush's.
   */
  renderSwatches() {
    const doc = this.mirror.doc;
    if (!doc) return;
    const counts = new Map();
    for (const c of doc.highlight.configs) {
      const data = c.color;
      const texels = data.length / 3;
      const stride = Math.max(1, Math.floor(texels / 16384));
      for (let i = 0; i < texels; i += stride) {
        const rgb = [data[3 * i], data[3 * i + 1], data[3 * i + 2]];
        const key = toHex(rgb.map((v) => srgbStep(v)));
        counts.set(key, (counts.get(key) ?? 0) + 1);
      }
    }
    const colours = [...counts].sort((a, b) => b[1] - a[1]).slice(0, 9).map(([hex]) => hex);
    const diffuse = toHex(doc.scene.diffuse);
    if (!colours.includes(diffuse)) colours.push(diffuse);
    const box = $('swatches');
    const signature = colours.join(' ');
    if (box.dataset.colours === signature) return;
    box.dataset.colours = signature;
    box.replaceChildren(...colours.map((hex) => {
      const b = document.createElement('button');
      b.className = 'swatch';
      b.style.background = hex;
      b.dataset.color = hex;
      b.title = `${hex}${hex === diffuse ? ' (diffuse)' : ''}: make it the brush colour`;
      b.setAttribute('aria-label', `Brush colour ${hex}${hex === diffuse ? ', the diffuse colour' : ''}`);
      b.addEventListener('click', () => { const p = $('brush-color'); p.value = hex; p.dispatchEvent(new Event('change', { bubbles: true })); });
      return b;
    }));
  }
  setResidual(fit) {
    // The fit's own verdicts (core/fit.h): stray points it dropped and a real fold. The live
    // star-shape guess made while drawing goes when the fit finds only hand jitter.
    const notes = fit.notes ?? [];
    const folded = notes.some((n) => n.startsWith('not star-shaped'));
    const dropped = fit.dropped > 0 ? ` · ${fit.dropped} stray point${fit.dropped === 1 ? '' : 's'} dropped` : '';
    const readout = $('fit-residual');
    this.residualAt = { version: this.mirror.version, config: this.selected };
    readout.textContent = `fit: rms ${fit.rms.toFixed(4)}, max ${fit.max.toFixed(4)}${dropped}${folded ? ' · the stroke was not star-shaped' : ''}`;
    readout.title = notes.join('\n');
    if (!folded && $('stroke-warning').textContent.startsWith('not star-shaped')) this.setWarning('');
  }
  notify(text, kind) { notify(text, kind); }

  shortcut(e) {
    if (e.target.closest('input, select, textarea') || document.querySelector('dialog[open]')) return;
    const k = e.key;
    if ((e.ctrlKey || e.metaKey) && k.toLowerCase() === 'z') { e.preventDefault(); this.undo(e.shiftKey); return; }
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    if (k === 'Escape' && this.eyedropperArmed) { e.preventDefault(); this.armEyedropper(false); return; }
    // Enter finishes a placed gradient (a focused button or list item keeps its own Enter).
    if (k === 'Enter') {
      if (this.colour.placed && !e.target.closest('button, a, li, [role=button], [role=separator]')) { e.preventDefault(); this.colour.finishGradient(); }
      return;
    }
    const actions = {
      s: () => this.setShapeTool('sketch'), a: () => this.setShapeTool('select-arc'), e: () => this.setShapeTool('edit'),
      b: () => this.shape.toggleBreak(), p: () => this.setColourTool('brush'), x: () => this.setColourTool('eraser'),
      g: () => this.setColourTool('gradient'), c: () => this.setLayer('color'), i: () => this.setLayer('intensity'),
      o: () => { if (this.canEdit) this.armEyedropper(!this.eyedropperArmed); },
      k: () => $('key-add').click(), j: () => $('key-jump').click(), f: () => $('toggle-stats').click(),
      d: () => this.openDocList(), '?': () => $('help-sheet').showModal(), h: () => this.history.toggle(),
      '[': () => { const s = $('brush-size'); s.value = String(Math.max(0.005, Number(s.value) / 1.25)); this.showValues(); },
      ']': () => { const s = $('brush-size'); s.value = String(Math.min(0.3, Number(s.value) * 1.25)); this.showValues(); },
    };
    if (actions[k]) { e.preventDefault(); actions[k](); return; }
    if (/^[1-9]$/.test(k)) this.selectConfig(Number(k) - 1);
  }
}

const studio = new Studio();
window.glintStudio = studio;
studio.start();
