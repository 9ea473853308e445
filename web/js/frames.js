// A canvas that shows the server's frames for one view (0 model, 1 plane), with a transparent
// canvas over it for the page's own marks (strokes being painted, other people's cursors, a
// pick); counts frames, bytes and the document version shown (data-frames and data-version,
// which the tests and the benchmark read).
//
// Decoding and drawing run in one dedicated worker shared by the views (js/frame_decoder.js):
// each view's canvas is transferred to it (transferControlToOffscreen), the frame's bytes are
// transferred too, and the worker draws the decoded frame itself, so a frame reaches the screen
// without waiting for the main thread. Where a worker or OffscreenCanvas is missing, the page
// decodes with createImageBitmap and draws itself.
//
// The quality ladder: while things move the server may draw a frame at 1/2, 1/3 or 1/4 of each
// side (the header's divisor, docs/protocol.md "Binary frames"); it is drawn scaled up, smoothly,
// to the size of the view's last full-size frame when the sides match it (each side divided and
// rounded up), else to its own size times the divisor. data-rung says the divisor of the frame
// shown (1: full size).
import { FRAME_FORMATS } from './connection.js';
import { notify } from './ui.js';

const HEADER_BYTES = 28;

class FrameDecoder {
  constructor() {
    this.nextId = 1;
    this.waiting = new Map();  // id -> {resolve, reject}
    try {
      this.worker = new Worker(new URL('./frame_decoder.js', import.meta.url));
      this.worker.onmessage = (e) => {
        const p = this.waiting.get(e.data.id);
        if (!p) return;
        this.waiting.delete(e.data.id);
        if (e.data.error) p.reject(new Error(e.data.error));
        else p.resolve(e.data);
      };
      this.worker.onerror = () => this.failed();
    } catch {
      this.worker = null;
    }
  }

  failed() {
    // The worker did not load (a broken install): the canvases it was given cannot be drawn
    // from here any more, so say so instead of showing stale frames without a word.
    this.worker = null;
    for (const [, p] of this.waiting) p.reject(new Error('the frame decoder stopped'));
    this.waiting.clear();
    notify('The frame decoder (js/frame_decoder.js) failed to start: the views cannot show frames. Reload the page.');
  }

  /** Hands `canvas` to the worker, which draws view `view`'s frames on it; false where it cannot. */
  attach(view, canvas) {
    if (!this.worker || typeof canvas.transferControlToOffscreen !== 'function') return false;
    const surface = canvas.transferControlToOffscreen();
    this.worker.postMessage({ view, surface }, [surface]);
    return true;
  }

  /**
   * Decodes `buffer` (header included; transferred) of view `view`. Resolves with {width,
   * height, drawnAt} once the worker has drawn it on the view's canvas, or with {bitmap} for a
   * view the worker has no canvas of.
   */
  decode(view, buffer, type, width, height) {
    if (!this.worker) {
      return createImageBitmap(new Blob([new Uint8Array(buffer, HEADER_BYTES)], { type })).then((bitmap) => ({ bitmap }));
    }
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.waiting.set(id, { resolve, reject });
      this.worker.postMessage({ id, view, buffer, offset: HEADER_BYTES, type, width, height }, [buffer]);
    });
  }
}

let sharedDecoder = null;

export class FrameView {
  constructor(canvas, overlay, view) {
    this.canvas = canvas;
    this.overlay = overlay;
    this.overlayCtx = overlay.getContext('2d');
    this.view = view;
    this.frames = 0;
    this.bytes = 0;
    this.version = -1;
    this.width = canvas.width;  // the shown frame's size (the canvas's own may lag behind it)
    this.height = canvas.height;
    this.drawnAt = null;  // performance.now() of the drawing of the shown frame
    this.fullWidth = 0;  // the last full-size frame's size (a reduced frame is scaled up to it)
    this.fullHeight = 0;
    this.decoding = false;
    this.waiting = null;
    this.overlays = [];  // functions (ctx, width, height) drawing the marks over the frame
    sharedDecoder ??= new FrameDecoder();
    this.decoder = sharedDecoder;
    this.ctx = this.decoder.attach(view, canvas) ? null : canvas.getContext('2d');
  }

  push(header, buffer) {
    // A frame that arrives while another decodes replaces the waiting one: stale frames are worthless.
    this.waiting = { header, buffer };
    if (!this.decoding) this.decodeNext();
  }

  async decodeNext() {
    this.decoding = true;
    while (this.waiting) {
      const next = this.waiting;
      this.waiting = null;
      const bytes = next.buffer.byteLength;  // before the buffer is transferred
      const [width, height] = this.drawSize(next.header);
      let shown;
      try {
        shown = await this.decoder.decode(this.view, next.buffer, FRAME_FORMATS[next.header.format], width, height);
      } catch {
        continue;  // an undecodable frame is dropped; the next one replaces it
      }
      if (shown.bitmap) {
        const { bitmap } = shown;
        if (this.canvas.width !== width || this.canvas.height !== height) {
          this.canvas.width = width;
          this.canvas.height = height;
        }
        this.ctx.imageSmoothingEnabled = true;
        this.ctx.imageSmoothingQuality = 'high';
        this.ctx.drawImage(bitmap, 0, 0, width, height);
        bitmap.close();
        shown = { width, height, drawnAt: performance.timeOrigin + performance.now() };
      }
      if (next.header.divisor === 1) {
        this.fullWidth = next.header.width;
        this.fullHeight = next.header.height;
      }
      this.drawnAt = shown.drawnAt - performance.timeOrigin;
      this.frames += 1;
      this.bytes = bytes;
      this.version = next.header.version;
      this.exact = next.header.exact;
      if (this.width !== shown.width || this.height !== shown.height) {
        this.width = shown.width;
        this.height = shown.height;
        this.redraw();  // the marks are in frame pixels
      }
      this.canvas.dataset.frames = String(this.frames);
      this.canvas.dataset.rung = String(next.header.divisor);
      this.canvas.dataset.version = String(this.version);
      this.canvas.dispatchEvent(new CustomEvent('frame', { detail: next.header }));
    }
    this.decoding = false;
  }

  /** The size a frame is drawn at: its own, or, for a rung of the ladder, the view's. */
  drawSize({ width, height, divisor }) {
    if (divisor <= 1) return [width, height];
    const { fullWidth: w, fullHeight: h } = this;
    if (w && Math.ceil(w / divisor) === width && Math.ceil(h / divisor) === height) return [w, h];
    return [width * divisor, height * divisor];
  }

  /** Draws the marks again (the frame under them is the worker's). */
  redraw() {
    const { overlay, overlayCtx: ctx } = this;
    if (overlay.width !== this.width || overlay.height !== this.height) {
      overlay.width = this.width;
      overlay.height = this.height;
    } else {
      ctx.clearRect(0, 0, overlay.width, overlay.height);
    }
    for (const draw of this.overlays) draw(ctx, this.width, this.height);
  }
}
