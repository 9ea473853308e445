// A dedicated worker that decodes the server's frames (WebP, JPEG or PNG after the 28-byte
// header) and draws them, so that neither the copy into a Blob, nor the decode, nor the drawing
// waits for the page's main thread, which handles acks, pointer events and the page's layout.
//
// A view's canvas is handed over once (transferControlToOffscreen on the page): the worker then
// draws each decoded frame of that view on it, and the browser shows it without a main-thread
// frame. A view without a canvas here gets the ImageBitmap back instead.
//
// A frame of the quality ladder (drawn by the server at 1/2, 1/3 or 1/4 of each side while
// things move) is scaled up to the size the page asks for (`width`, `height`: the view's), with
// the browser's best smoothing, so the canvas keeps the view's size whatever rung arrives.
//
// Messages in: {view, surface (transferred OffscreenCanvas)}, or {id, view, buffer (transferred
// ArrayBuffer), offset, type, width, height (the size to draw at; the frame's own when left
// out)}. Messages out: {id, width, height, drawnAt} once drawn, at that size (drawnAt:
// performance.timeOrigin + performance.now(), a wall-clock time in ms), {id, bitmap}
// (transferred) for a view without a canvas here, or {id, error}.
const surfaces = new Map();  // view -> {canvas, ctx}

/** Draws `bitmap` over the whole of a `width` x `height` canvas, smoothly when it is scaled. */
function drawScaled(ctx, bitmap, width, height) {
  if (bitmap.width === width && bitmap.height === height) {
    ctx.drawImage(bitmap, 0, 0);
    return;
  }
  ctx.imageSmoothingEnabled = true;  // a resized canvas forgets them: set for each frame
  ctx.imageSmoothingQuality = 'high';
  ctx.drawImage(bitmap, 0, 0, width, height);
}

self.onmessage = async (event) => {
  const m = event.data;
  if (m.surface) {
    surfaces.set(m.view, { canvas: m.surface, ctx: m.surface.getContext('2d') });
    return;
  }
  const { id, view, buffer, offset, type } = m;
  try {
    const bitmap = await createImageBitmap(new Blob([new Uint8Array(buffer, offset)], { type }));
    const surface = surfaces.get(view);
    if (!surface) {
      self.postMessage({ id, bitmap }, [bitmap]);
      return;
    }
    const { canvas, ctx } = surface;
    const width = m.width || bitmap.width, height = m.height || bitmap.height;
    if (canvas.width !== width || canvas.height !== height) {
      canvas.width = width;
      canvas.height = height;
    }
    drawScaled(ctx, bitmap, width, height);
    bitmap.close();
    self.postMessage({ id, width, height, drawnAt: performance.timeOrigin + performance.now() });
  } catch (e) {
    self.postMessage({ id, error: String(e?.message ?? e) });
  }
};
