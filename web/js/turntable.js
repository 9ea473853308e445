// The turntable preview (issue 13, "Camera"): a dialog that plays the looping animated WebP the
// server renders of the page's current version (GET /api/docs/{id}/turntable, docs/protocol.md):
// the document's camera turning once around the object (orbit=camera) or, from the document's
// camera, its first light turning once about the vertical axis (orbit=light). The frames are
// the 3D view's frame size, scaled down to at most TURNTABLE_MAX_SIDE on their longer side.
//
// The render runs as a render job (POST /api/jobs: no request is held open while the server
// draws); the dialog polls the job, says whether it waits or is being drawn, and shows the
// answer with a link to download it, or says in words why there is none. Viewers use it too:
// a job takes the view token. Escape (the dialog's own cancel) closes it and stops the polling.
import { answerError, el, plainError, setAttr, setText } from './ui.js';

/** The longer side of a turntable's frames, at most (the server takes up to 1024). */
export const TURNTABLE_MAX_SIDE = 512;
/** How many frames a turn may have, as the dialog offers them (the server takes 2 to 120). */
export const TURNTABLE_FRAME_CHOICES = [24, 36, 72];
const DEFAULT_FRAMES = 36;
/** How often a running job is asked how it stands. */
const POLL_MS = 250;

const ORBIT_WORDS = {
  camera: 'the document\'s camera turning once around the object',
  light: 'the document\'s first light turning once about the vertical axis, seen from the document\'s camera',
};

/** The frame size of a turntable for a 3D view of w x h: the same shape, its longer side capped. */
export function turntableSize([w, h]) {
  const scale = Math.min(1, TURNTABLE_MAX_SIDE / Math.max(w, h));
  return [Math.max(16, Math.round(w * scale)), Math.max(16, Math.round(h * scale))];
}

/** Why there is no turntable, in words, from the server's error object (or a failed fetch). */
export function turntableError(e) {
  if (e instanceof TypeError) return 'the server could not be reached; check the connection and try again.';
  if (e?.code === 'rate-limited') return 'the server is still drawing your other renders; try again in a moment.';
  if (e?.code === 'not-found' && e.pointer === '/version') return 'that version is not in this document (any more).';
  if (e?.code === 'busy') return 'the server stopped before it drew it; try again.';
  return plainError(e);
}

export class TurntableDialog {
  /** `studio`: the page (its api, mirror, docId and frameSize). Builds the dialog; open() shows it. */
  constructor(studio) {
    this.studio = studio;
    this.orbit = 'camera';
    this.call = 0;           // the newest render asked for; an older one's answer is dropped
    this.url = null;         // the object URL of the picture shown (and downloaded)
    const orbitButton = (orbit, label) => {
      const b = el('button', { type: 'button', id: `turntable-orbit-${orbit}`, text: label, 'data-orbit': orbit, 'aria-pressed': String(orbit === this.orbit) });
      b.addEventListener('click', () => { this.setOrbit(orbit); this.render(); });
      return b;
    };
    this.frames = el('select', { id: 'turntable-frames' },
      ...TURNTABLE_FRAME_CHOICES.map((n) => el('option', { value: String(n), text: String(n), selected: n === DEFAULT_FRAMES })));
    this.frames.addEventListener('change', () => this.render());
    this.about = el('p', { id: 'turntable-about', class: 'hint' });
    this.status = el('p', { id: 'turntable-status', role: 'status' });
    this.image = el('img', { id: 'turntable-image', alt: '', hidden: true });
    this.download = el('a', { id: 'turntable-download', text: 'Download WebP', hidden: true });
    const close = el('button', { type: 'button', id: 'turntable-close', text: 'Close' });
    this.dialog = el('dialog', { id: 'turntable-dialog', 'aria-labelledby': 'turntable-heading', 'aria-describedby': 'turntable-about', 'data-state': 'none' },
      el('h2', { id: 'turntable-heading', text: 'Turntable' }),
      el('div', { class: 'tools' },
        el('span', { class: 'seg', role: 'group', 'aria-label': 'What turns' }, orbitButton('camera', 'Camera orbits'), orbitButton('light', 'Light orbits')),
        el('label', {}, 'Frames ', this.frames)),
      this.about, this.status,
      el('div', { id: 'turntable-picture' }, this.image),
      el('div', { class: 'tools' }, this.download, close));
    close.addEventListener('click', () => this.dialog.close());
    // Closed (Close, or Escape: the dialog's cancel): a job still running is no longer watched.
    this.dialog.addEventListener('close', () => { this.call += 1; this.dialog.removeAttribute('aria-busy'); });
    document.body.append(this.dialog);
  }

  /** Shows the dialog and renders the page's current version. */
  open() {
    if (!this.dialog.open) this.dialog.showModal();
    this.render();
  }

  setOrbit(orbit) {
    this.orbit = orbit;
    for (const b of this.dialog.querySelectorAll('button[data-orbit]')) setAttr(b, 'aria-pressed', String(b.dataset.orbit === orbit));
  }

  /**
   * Asks the server for the turntable of the version the page shows now, as a render job, and
   * shows it once drawn. The dialog's data-state is `loading`, `shown` or `failed`; data-version,
   * data-orbit, data-frames and data-size (WxH) say what was asked for.
   */
  async render() {
    const studio = this.studio;
    const call = ++this.call;
    const version = studio.mirror.version;
    const frames = Number(this.frames.value);
    const [w, h] = turntableSize(studio.frameSize());
    const orbit = this.orbit;
    const get = `/api/docs/${encodeURIComponent(studio.docId)}/turntable?orbit=${orbit}&frames=${frames}&size=${w}x${h}&version=${version}`;
    Object.assign(this.dialog.dataset, { state: 'loading', version: String(version), orbit, frames: String(frames), size: `${w}x${h}` });
    setText(this.about, `Version ${version}: ${ORBIT_WORDS[orbit]}, ${frames} frames of ${w} x ${h}. Renders and turntables use the document's camera and lights, not your view: Save view makes your view the document's camera.`);
    setText(this.status, `Asking the server to draw ${frames} frames…`);
    this.dialog.setAttribute('aria-busy', 'true');
    // Until the new picture is there, none shows: the old one was of other parameters.
    this.image.hidden = true;
    this.download.hidden = true;
    try {
      let job = await studio.api('/api/jobs', { method: 'POST', body: { get } });
      const started = performance.now();
      while (job.status === 'queued' || job.status === 'running') {
        if (call !== this.call) return;
        const seconds = Math.round((performance.now() - started) / 1000);
        setText(this.status, `${job.status === 'queued' ? 'Waiting for the server to start' : 'The server is drawing'} ${frames} frames of ${w} x ${h}…${seconds ? ` (${seconds} s)` : ''}`);
        await new Promise((resolve) => setTimeout(resolve, POLL_MS));
        job = await studio.api(`/api/jobs/${encodeURIComponent(job.id)}`);
      }
      if (call !== this.call) return;
      if (job.status !== 'done') throw job.error ?? { message: `the render job ended ${job.status} (HTTP ${job.http_status ?? '?'})` };
      const res = await studio.api(job.result, { raw: true });
      if (!res.ok) throw await answerError(res);
      const drawn = Number(res.headers.get('X-Glint-Version') ?? version);
      const url = URL.createObjectURL(await res.blob());
      const image = new Image();
      image.src = url;
      await image.decode();
      if (call !== this.call) { URL.revokeObjectURL(url); return; }
      if (this.url) URL.revokeObjectURL(this.url);
      this.url = url;
      this.image.src = url;
      this.image.width = w;
      this.image.height = h;
      this.image.alt = `Turntable of version ${drawn}: ${ORBIT_WORDS[orbit]}, ${frames} frames, playing in a loop`;
      this.image.hidden = false;
      this.download.href = url;
      this.download.download = `${studio.docId}-v${drawn}-turntable-${orbit}.webp`;
      this.download.hidden = false;
      setText(this.status, `Version ${drawn}, ${frames} frames of ${w} x ${h}, playing in a loop.`);
      Object.assign(this.dialog.dataset, { state: 'shown', version: String(drawn) });
    } catch (e) {
      if (call !== this.call) return;
      this.dialog.dataset.state = 'failed';
      setText(this.status, `No turntable: ${turntableError(e)}`);
    } finally {
      if (call === this.call) this.dialog.removeAttribute('aria-busy');
    }
  }
}
