// The WebSocket session (docs/protocol.md, "WebSocket"): hello, acks matched to ops by seq,
// binary frames with their 28-byte header, ping for latency, and reconnecting with back-off.
// After a reconnect the server's welcome carries the whole document: the page resyncs from it,
// so ops it missed while away are never lost.
//
// The socket's URL names the document (ws_url + "/" + id), so that a proxy in front of a cluster
// routes it to the server that owns the document. A server that does not own it answers an
// `error` with code `moved` and the owner's `location`, then closes with 4011; so does an owner
// whose document another server took over. The next connect goes to that location, once.
//
// The author: the server issues each new client a secret author key (welcome.author.key); the
// page keeps it in localStorage under AUTHOR_KEY_STORAGE (one per server origin, since storage
// is per origin) and sends it back in every hello, so that reconnects, other tabs and later days
// are the same author: its undo history, its ops. Without localStorage the key lasts as long as
// the page.
import { stored, store } from './ui.js';

/** The localStorage key of this origin's author key. */
export const AUTHOR_KEY_STORAGE = 'glint.authorKey';
/** What the protocol takes as an author key (hello's author_key). */
const AUTHOR_KEY = /^[A-Za-z0-9_-]{1,128}$/;

export const FRAME_FORMATS = ['image/webp', 'image/webp', 'image/jpeg', 'image/png'];

export function parseFrameHeader(buffer) {
  const v = new DataView(buffer);
  return {
    headerVersion: v.getUint8(0),
    view: v.getUint8(1),
    format: v.getUint8(2),
    exact: (v.getUint8(3) & 1) === 1,
    // The quality ladder's rung (flags bits 1-2): the frame is 1/divisor of the view's sides.
    divisor: ((v.getUint8(3) >> 1) & 3) + 1,
    frameNumber: v.getUint32(4, true),
    version: Number(v.getBigUint64(8, true)),
    serverTimeUs: Number(v.getBigUint64(16, true)),
    width: v.getUint16(24, true),
    height: v.getUint16(26, true),
  };
}

export class Connection extends EventTarget {
  constructor({ docId, token, name }) {
    super();
    this.docId = docId;
    this.token = token;
    this.name = name;
    this.state = 'offline';
    this.seq = 0;
    this.pending = new Map();  // seq -> {resolve, reject}
    this.retryMs = 300;
    this.latencyMs = null;
    this.closedByUs = false;
    const key = stored(AUTHOR_KEY_STORAGE);
    this.authorKey = key && AUTHOR_KEY.test(key) ? key : null;
    this.authorId = null;  // public, from the welcome
  }

  setState(state) {
    if (this.state === state) return;
    this.state = state;
    this.dispatchEvent(new CustomEvent('state', { detail: state }));
  }

  async connect() {
    this.setState('connecting');
    let url;
    try {
      if (this.movedTo) {
        url = new URL(this.movedTo, location.href);
        this.movedTo = null;
      } else {
        const config = await (await fetch('/api/config')).json();
        // A relative ws_url ("/ws", behind a proxy) is resolved against this page's origin.
        url = new URL(config.ws_url.replace(/\/+$/, '') + '/' + encodeURIComponent(this.docId), location.href);
      }
      if (url.protocol === 'http:') url.protocol = 'ws:';
      if (url.protocol === 'https:') url.protocol = 'wss:';
    } catch (e) {
      return this.retry();
    }
    const ws = new WebSocket(url);
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onopen = () => {
      const hello = { type: 'hello', protocol: 1, doc: this.docId, token: this.token, name: this.name };
      // A page that started without a key takes one another tab was issued since; a page with a
      // key keeps it (changing it would end its undo history halfway through).
      if (!this.authorKey) {
        const key = stored(AUTHOR_KEY_STORAGE);
        if (key && AUTHOR_KEY.test(key)) this.authorKey = key;
      }
      if (this.authorKey) hello.author_key = this.authorKey;
      ws.send(JSON.stringify(hello));
    };
    ws.onmessage = (event) => {
      if (typeof event.data === 'string') this.onText(JSON.parse(event.data));
      else this.dispatchEvent(new CustomEvent('frame', { detail: { header: parseFrameHeader(event.data), bytes: event.data } }));
    };
    ws.onclose = (event) => {
      if (this.ws !== ws) return;
      for (const [, p] of this.pending) p.reject({ code: 'connection-lost', message: 'the connection dropped before the server answered' });
      this.pending.clear();
      clearInterval(this.pingTimer);
      // Refusals the server means (wrong token, unknown document, stale protocol, a revoked
      // link) are final.
      if ([1008, 4002, 4004, 4005].includes(event.code) || this.closedByUs) {
        this.setState('offline');
        this.dispatchEvent(new CustomEvent('closed', { detail: { code: event.code, reason: event.reason } }));
        return;
      }
      // The document is on another server now: go there at once.
      if (event.code === 4011) this.retryMs = 50;
      this.retry();
    };
  }

  /** Pings; a server silent for 6 s (frozen, or a dead network path) counts as gone. */
  heartbeat() {
    if (performance.now() - this.lastPong > 6000) {
      // A close handshake with a frozen peer would hang: forget this socket and start anew.
      const ws = this.ws;
      this.ws = null;
      clearInterval(this.pingTimer);
      for (const [, p] of this.pending) p.reject({ code: 'connection-lost', message: 'the server stopped answering' });
      this.pending.clear();
      try { ws.close(); } catch (e) { /* already closing */ }
      this.retry();
      return;
    }
    this.send({ type: 'ping', t: performance.now() });
  }

  retry() {
    this.setState('connecting');
    clearTimeout(this.retryTimer);
    this.retryTimer = setTimeout(() => this.connect(), this.retryMs);
    this.retryMs = Math.min(this.retryMs * 2, 5000);
  }

  onText(message) {
    if (message.type === 'welcome') {
      const author = message.author;
      if (author && typeof author.key === 'string' && AUTHOR_KEY.test(author.key)) {
        this.authorKey = author.key;
        if (stored(AUTHOR_KEY_STORAGE) !== author.key) store(AUTHOR_KEY_STORAGE, author.key);
      }
      this.authorId = typeof author?.id === 'string' ? author.id : null;
      this.retryMs = 300;
      this.setState('connected');
      clearInterval(this.pingTimer);
      this.lastPong = performance.now();
      this.pingTimer = setInterval(() => this.heartbeat(), 2000);
    } else if (message.type === 'error' && message.pointer === '/author_key' && this.state !== 'connected') {
      // The server refused the stored author key (its hello gets no welcome, and the close that
      // follows would be final): forget it and say hello again as a new author.
      this.authorKey = null;
      store(AUTHOR_KEY_STORAGE, null);
      const ws = this.ws;
      this.ws = null;
      try { ws?.close(); } catch (e) { /* already closing */ }
      this.retry();
    } else if (message.type === 'error' && message.code === 'moved') {
      // Where the document is served now (the close 4011 that follows reconnects there).
      if (typeof message.location === 'string' && /^(wss?|https?):\/\//.test(message.location)) this.movedTo = message.location;
    } else if (message.type === 'pong') {
      this.latencyMs = performance.now() - message.t;
      this.lastPong = performance.now();
    } else if ((message.type === 'ack' || message.type === 'reject') && this.pending.has(message.seq)) {
      const p = this.pending.get(message.seq);
      this.pending.delete(message.seq);
      if (message.type === 'ack') p.resolve(message); else p.reject(message);
    }
    this.dispatchEvent(new CustomEvent('message', { detail: message }));
  }

  send(message) {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(message));
  }

  /** Sends an op (or undo/redo when `type` says so); resolves with the ack, rejects with the reject. */
  request(type, fields = {}) {
    const seq = ++this.seq;
    return new Promise((resolve, reject) => {
      if (!this.ws || this.ws.readyState !== WebSocket.OPEN || this.state !== 'connected') {
        reject({ code: 'offline', message: 'not connected to the server: the edit was not sent' });
        return;
      }
      this.pending.set(seq, { resolve, reject });
      this.send({ type, seq, ...fields });
    });
  }

  /** An op; `drag` (optional): the id of the drag it is a step of (docs/protocol.md, "Drags"). */
  sendOp(op, drag) { return this.request('op', drag ? { op, drag } : { op }); }

  /** A new display name: for the hellos from now on, and told to everyone now when connected. */
  setName(name) {
    this.name = name;
    if (this.state === 'connected') this.send({ type: 'set-name', name });
  }

  /** Drops the socket as if the network failed (tests and the reconnect button use it). */
  drop() { if (this.ws) this.ws.close(); }
}
