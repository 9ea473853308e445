// The in-page half of bench/browser_bench.mjs's measurement without DevTools: loaded by a copy of
// the studio (never by web/ itself) in a Chromium that no driver is attached to, it makes the
// same strokes as the Playwright cells with synthetic pointer events and logs each stroke's time
// from pointerup to the drawing of #model-view with the stroke's version, as console lines
// "BENCH {json}" (Chromium's --enable-logging prints them on stderr).
//
// Query: ?doc=...&selfdriven=N (N measured strokes of each kind per size, after two warm-ups).
const COUNT = Number(new URLSearchParams(location.search).get('selfdriven') || 30);
const SIZES = ['512x512', '1280x1024'];

// Synthetic pointers have no active pointer to capture.
Element.prototype.setPointerCapture = function setPointerCapture() {};
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const log = (o) => console.log(`BENCH ${JSON.stringify(o)}`);
const $ = (sel) => document.querySelector(sel);

async function until(pred, timeout = 30000, what = 'condition') {
  const deadline = performance.now() + timeout;
  while (!pred()) {
    if (performance.now() > deadline) throw new Error(`timed out waiting for ${what}`);
    await sleep(10);
  }
}

function fire(el, type, [fx, fy]) {
  const r = el.getBoundingClientRect();
  el.dispatchEvent(new PointerEvent(type, {
    clientX: r.left + fx * r.width, clientY: r.top + fy * r.height, pointerId: 1, bubbles: true,
    isPrimary: true, button: 0, buttons: type === 'pointerup' ? 0 : 1, pointerType: 'mouse',
  }));
}

// No new frame of the 3D view for `quiet` ms (the colour-exact frame has come).
async function rest(quiet = 400) {
  const model = $('#model-view');
  let last = model.dataset.frames, since = performance.now();
  while (performance.now() - since < quiet) {
    await sleep(25);
    if (model.dataset.frames !== last) { last = model.dataset.frames; since = performance.now(); }
  }
}

// The strokes of browser_bench.mjs's cells, as fractions of the canvas.
function brushStroke(k) {
  const b = 0.15 + 0.7 * ((k * 0.37) % 1), a0 = 0.1 + 0.5 * ((k * 0.61) % 1);
  const pts = [];
  for (let j = 0; j <= 10; j++) pts.push([a0 + 0.025 * j, b]);
  return pts;
}
function sketchStroke(k) {
  const E = window.glintStudio?.planeExtent ?? 1, scale = k % 2 ? 0.85 : 1;
  const pts = [];
  for (let j = 0; j <= 48; j++) {
    const t = (2 * Math.PI * j) / 48;
    const r = scale * (0.27 + 0.06 * Math.cos(3 * t) + 0.04 * Math.sin(t));
    pts.push([(r * Math.cos(t) / E + 1) / 2, (1 - r * Math.sin(t) / E) / 2]);
  }
  return pts;
}

async function measuredStroke(canvas, pts) {
  const model = $('#model-view');
  const target = Number($('#save-status').dataset.version) + 1;
  fire(canvas, 'pointerdown', pts[0]);
  for (const p of pts.slice(1)) { fire(canvas, 'pointermove', p); await sleep(4); }
  let drawn = 0;
  const seen = new MutationObserver(() => {
    // When the frame decoder's worker drew it on the canvas (web/js/frames.js, drawnAt); the
    // page learns it a message later.
    if (!drawn && Number(model.dataset.version) >= target) drawn = window.glintStudio.modelView.drawnAt ?? performance.now();
  });
  seen.observe(model, { attributes: true, attributeFilter: ['data-version'] });
  const up = performance.now();
  fire(canvas, 'pointerup', pts[pts.length - 1]);
  await until(() => drawn > 0, 30000, `the frame of version ${target}`);
  seen.disconnect();
  return drawn - up;
}

async function main() {
  await until(() => window.glintStudio && $('#connection')?.dataset.state === 'connected' &&
    document.body.dataset.role === 'edit', 30000, 'the studio to connect');
  const model = $('#model-view');
  for (const size of SIZES) {
    const [w, h] = size.split('x').map(Number);
    $('#view-size').value = size;
    $('#view-size').dispatchEvent(new Event('change'));
    await until(() => model.width === w && model.height === h, 30000, `${size} frames`);
    await rest(600);
    for (const kind of ['brush', 'sketch']) {
      const area = kind === 'brush' ? '#colour-tools' : '#shape-tools';
      $(`${area} [data-tool="${kind}"]`).click();
      const canvas = $(kind === 'brush' ? '#colour-canvas' : '#shape-canvas');
      for (let k = 0; k < COUNT + 2; k++) {
        await rest();
        const ms = await measuredStroke(canvas, kind === 'brush' ? brushStroke(k) : sketchStroke(k));
        if (k >= 2) log({ size, kind, ms });
      }
    }
  }
  log({ done: true });
}

main().catch((e) => log({ error: String(e?.message ?? e) }));
