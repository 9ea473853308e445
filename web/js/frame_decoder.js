// A dedicated worker that decodes the server's frames (WebP, JPEG or PNG after the 28-byte
// header) into ImageBitmaps, so that neither the copy into a Blob nor the decode runs on the
// page's main thread, where they would delay the handling of acks and pointer events.
//
// Message in: {id, buffer (transferred ArrayBuffer), offset, type}. Message out: {id, bitmap}
// (transferred) or {id, error}.
self.onmessage = async (event) => {
  const { id, buffer, offset, type } = event.data;
  try {
    const bitmap = await createImageBitmap(new Blob([new Uint8Array(buffer, offset)], { type }));
    self.postMessage({ id, bitmap }, [bitmap]);
  } catch (e) {
    self.postMessage({ id, error: String(e?.message ?? e) });
  }
};
