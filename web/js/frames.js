// A canvas that shows the server's frames for one view (0 model, 1 plane): decodes each binary
// frame (WebP or JPEG after the 28-byte header) off the main thread with createImageBitmap, draws
// the newest one, and counts frames, bytes and the document version shown (data-frames and
// data-version, which the tests and the benchmark read).
import { FRAME_FORMATS } from './connection.js';

export class FrameView {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.frames = 0;
    this.bytes = 0;
    this.version = -1;
    this.decoding = null;
    this.waiting = null;
    this.overlays = [];  // functions (ctx, width, height) drawn over each frame
    this.last = null;
  }

  push(header, buffer) {
    // A frame that arrives while another decodes replaces the waiting one: stale frames are worthless.
    this.waiting = { header, buffer };
    if (!this.decoding) this.decodeNext();
  }

  async decodeNext() {
    const next = this.waiting;
    this.waiting = null;
    if (!next) { this.decoding = null; return; }
    this.decoding = (async () => {
      try {
        const blob = new Blob([new Uint8Array(next.buffer, 28)], { type: FRAME_FORMATS[next.header.format] });
        const bitmap = await createImageBitmap(blob);
        if (this.canvas.width !== bitmap.width || this.canvas.height !== bitmap.height) {
          this.canvas.width = bitmap.width;
          this.canvas.height = bitmap.height;
        }
        this.last?.close?.();
        this.last = bitmap;
        this.frames += 1;
        this.bytes = next.buffer.byteLength;
        this.version = next.header.version;
        this.exact = next.header.exact;
        this.redraw();
        this.canvas.dataset.frames = String(this.frames);
        this.canvas.dataset.version = String(this.version);
        this.canvas.dispatchEvent(new CustomEvent('frame', { detail: next.header }));
      } catch (e) {
        // An undecodable frame is dropped; the next one replaces it.
      }
    })();
    await this.decoding;
    this.decodeNext();
  }

  redraw() {
    if (this.last) this.ctx.drawImage(this.last, 0, 0);
    for (const draw of this.overlays) draw(this.ctx, this.canvas.width, this.canvas.height);
  }
}
