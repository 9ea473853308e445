// A canvas that shows the server's frames for one view (0 model, 1 plane): decodes each binary
// frame (WebP or JPEG after the 28-byte header) off the main thread, draws the newest one, and
// counts frames, bytes and the document version shown (data-frames and data-version, which the
// tests and the benchmark read).
//
// Decoding runs in one dedicated worker shared by the views (js/frame_decoder.js): the frame's
// bytes are transferred to it, not copied, and come back as an ImageBitmap. Where a worker
// cannot be started the page decodes with createImageBitmap itself.
import { FRAME_FORMATS } from './connection.js';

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
        if (e.data.bitmap) p.resolve(e.data.bitmap);
        else p.reject(new Error(e.data.error));
      };
      this.worker.onerror = () => this.fallBack();
    } catch {
      this.worker = null;
    }
  }

  fallBack() {
    // The worker failed to load: decode here from now on, and fail the decodes it held.
    this.worker = null;
    for (const [, p] of this.waiting) p.reject(new Error('the frame decoder stopped'));
    this.waiting.clear();
  }

  /** Resolves with the ImageBitmap of `buffer` (header included); the buffer is transferred. */
  decode(buffer, type) {
    if (!this.worker) return createImageBitmap(new Blob([new Uint8Array(buffer, HEADER_BYTES)], { type }));
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.waiting.set(id, { resolve, reject });
      this.worker.postMessage({ id, buffer, offset: HEADER_BYTES, type }, [buffer]);
    });
  }
}

let sharedDecoder = null;

export class FrameView {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.frames = 0;
    this.bytes = 0;
    this.version = -1;
    this.decoding = false;
    this.waiting = null;
    this.overlays = [];  // functions (ctx, width, height) drawn over each frame
    this.last = null;
    sharedDecoder ??= new FrameDecoder();
    this.decoder = sharedDecoder;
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
      let bitmap;
      try {
        bitmap = await this.decoder.decode(next.buffer, FRAME_FORMATS[next.header.format]);
      } catch {
        continue;  // an undecodable frame is dropped; the next one replaces it
      }
      if (this.canvas.width !== bitmap.width || this.canvas.height !== bitmap.height) {
        this.canvas.width = bitmap.width;
        this.canvas.height = bitmap.height;
      }
      this.last?.close?.();
      this.last = bitmap;
      this.frames += 1;
      this.bytes = bytes;
      this.version = next.header.version;
      this.exact = next.header.exact;
      this.redraw();
      this.canvas.dataset.frames = String(this.frames);
      this.canvas.dataset.version = String(this.version);
      this.canvas.dispatchEvent(new CustomEvent('frame', { detail: next.header }));
    }
    this.decoding = false;
  }

  redraw() {
    if (this.last) this.ctx.drawImage(this.last, 0, 0);
    for (const draw of this.overlays) draw(this.ctx, this.canvas.width, this.canvas.height);
  }
}
