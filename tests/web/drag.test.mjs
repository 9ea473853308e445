// Live direct manipulation (issue 13), against a real `glint serve` on free loopback ports:
// dragging a control point or a tangent handle (or turning the wheel to scale, or Shift-dragging a
// key in the light widget) streams its ops while the drag lasts (at most one
// in flight, all with one `drag` id), the 3D view draws frames of the new versions before the
// button is released, the handle stays under the pointer, and one undo after the drag puts the
// curve back as it was before it (docs/protocol.md, "Drags"). While the light moves, the 3D view
// takes the quality ladder (issue 18): reduced frames drawn at the view's size, the resting frame
// at full size. Screenshots of every step go to ARTIFACTS/drag/TEST/.
//
//   node tests/web/drag.test.mjs --glint build/cli/glint [--source .] [--artifacts DIR]
//                                [--only REGEX] [--keep]
import { Studio, assert, sleep, studioSuite, waitUntil } from './harness.mjs';
import { VIEWPORT, chooseTool, layerToFrac, nextAck, planeExtent, planeToFrac } from './common.mjs';

const { args, runner, env } = studioSuite('drag');

const HANDLE = 0.25;  // web/js/shape_area.js: a tangent handle's angular offset from its point
const MOVES = 40;     // pointer moves in a drag
const MOVE_MS = 50;   // between them: a drag of about 2 s

async function openEditor(t, example) {
  const d = await env.server.newDoc(example, `${t.name.slice(0, 60)}`);
  const s = await Studio.open(t, env.browser, env.server, { doc: d.id, token: d.edit_token, label: 'editor', viewport: VIEWPORT, name: 'Dragger' });
  await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
  return { d, s };
}

/** The page's pixel of a plane point on the shape canvas. */
async function planePixel(s, [x, y]) {
  const E = await planeExtent(s);
  const b = await s.box('#shape-canvas');
  const [fx, fy] = planeToFrac(E)([x, y]);
  return [b.x + fx * b.width, b.y + fy * b.height];
}

/** The radius #shape-readout shows for the selected point (what the page draws now). */
async function readoutRadius(s) {
  const text = await s.page.locator('#shape-readout').textContent();
  const m = /radius ([0-9.]+)/.exec(text ?? '');
  return m ? Number(m[1]) : NaN;
}

/**
 * Drags along the ray at `theta` from radius r0 to r1, MOVES moves MOVE_MS apart; before the
 * button goes up, reads what the page and the server did during the drag.
 */
async function dragAlongRay(s, theta, r0, r1, { onTheWay } = {}) {
  const at = (r) => planePixel(s, [r * Math.cos(theta), r * Math.sin(theta)]);
  const m = s.page.mouse;
  const [x0, y0] = await at(r0);
  await m.move(x0, y0);
  const sent0 = s.sent.length;
  const model0 = await s.frameState('#model-view');
  await m.down();
  const t0 = Date.now();
  const offsets = [];
  for (let k = 1; k <= MOVES; k++) {
    const r = r0 + ((r1 - r0) * k) / MOVES;
    const [x, y] = await at(r);
    await m.move(x, y);
    await sleep(MOVE_MS);
    if (onTheWay && k % 10 === 0) offsets.push(await onTheWay(r));
  }
  const during = await s.frameState('#model-view');
  const sentDuring = s.sent.slice(sent0).map((e) => e.msg).filter((msg) => msg.type === 'op');
  const ackedDuring = s.received.filter((e) => e.t >= t0 && e.msg.type === 'ack').length;
  const ms = Date.now() - t0;
  await m.up();
  return { model0, during, sentDuring, ackedDuring, offsets, ms, sent0 };
}

async function serverPoints(d) {
  const doc = await env.server.doc(d.id, d.view_token);
  return { version: doc.version, points: doc.document.highlight.configs[0].points, angles: doc.document.highlight.angles };
}

/** Everything the page sent since `from` is answered, and the server is where the page is. */
async function waitAnswered(s, from) {
  await waitUntil(() => {
    const seqs = s.sent.slice(from).map((e) => e.msg).filter((m) => m.type === 'op' || m.type === 'undo').map((m) => m.seq);
    const answered = new Set(s.received.filter((e) => e.msg.type === 'ack' || e.msg.type === 'reject').map((e) => e.msg.seq));
    return seqs.every((q) => answered.has(q));
  }, { timeout: 15000, what: 'the answers to every op the drag sent' });
}

/** The checks every drag shares: ops streamed during it with one drag id, frames drawn. */
function checkStreamed(t, r, what) {
  const ids = new Set(r.sentDuring.map((m) => m.drag));
  const frames = r.during.frames - r.model0.frames;
  const fps = (frames * 1000) / r.ms;
  t.log(`${what}: ${r.sentDuring.length} ops sent and ${r.ackedDuring} acked during the ${r.ms} ms drag (drag ids ${JSON.stringify([...ids])}); 3D view ${frames} frames (${fps.toFixed(1)} fps), version ${r.model0.version} -> ${r.during.version}`);
  assert(r.sentDuring.length >= 5, `${what}: only ${r.sentDuring.length} ops were sent while the button was down (a ${r.ms} ms drag)`);
  assert(ids.size === 1 && typeof [...ids][0] === 'string', `${what}: the drag's ops carry drag ids ${JSON.stringify([...ids])}, not one`);
  assert(r.during.version > r.model0.version, `${what}: the 3D view showed no frame of a new version before the release (version ${r.model0.version} -> ${r.during.version})`);
  assert(frames >= 5, `${what}: the 3D view drew ${frames} frames during the drag`);
}

runner.test('dragging a control point streams its ops, the 3D view follows before the release, the handle stays under the pointer, one undo puts it back', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  await chooseTool(s, '#shape-tools', 'edit');
  const v0 = (await serverPoints(d)).version;
  await s.settle('#model-view', v0);
  const before = await serverPoints(d);
  const i = 1;
  const theta = before.angles[i];
  const r0 = before.points[i].radius;
  const r1 = Math.min(r0 * 1.6, 0.95 * await planeExtent(s));
  await s.shot('before');
  const r = await dragAlongRay(s, theta, r0, r1, {
    onTheWay: async (want) => {
      // The handle under the pointer: the radius the page draws is the pointer's, at once.
      const shown = await readoutRadius(s);
      return Math.abs(shown - want);
    },
  });
  await s.shot('during-drag-released');
  checkStreamed(t, r, 'control point');
  const E = await planeExtent(s);
  const b = await s.box('#shape-canvas');
  const pxPerUnit = b.width / (2 * E);
  t.log(`handle off the pointer during the drag: ${r.offsets.map((o) => (o * pxPerUnit).toFixed(2)).join(', ')} px`);
  assert(r.offsets.every((o) => o * pxPerUnit < 1.5), `the handle fell behind the pointer: ${r.offsets.map((o) => (o * pxPerUnit).toFixed(2)).join(', ')} px`);
  // After the release every op is answered and the server holds where the pointer stopped.
  await waitAnswered(s, r.sent0);
  const after = await serverPoints(d);
  t.log(`point ${i}: radius ${r0} -> ${after.points[i].radius} (pointer at ${r1}); versions ${before.version} -> ${after.version}`);
  assert(Math.abs(after.points[i].radius - r1) < 2 / pxPerUnit, `the server holds radius ${after.points[i].radius}, the pointer stopped at ${r1}`);
  assert(Math.abs(await readoutRadius(s) - r1) < 2 / pxPerUnit, 'the handle moved away from where the pointer stopped after the release');
  // One undo takes back the whole drag.
  const from = s.sent.length;
  await s.page.locator('#undo').click();
  await waitAnswered(s, from);
  await waitUntil(async () => (await serverPoints(d)).version > after.version, { timeout: 10000, what: 'the undo' });
  const undone = await serverPoints(d);
  t.log(`after one undo: radius ${undone.points[i].radius} (before the drag ${r0})`);
  assert(JSON.stringify(undone.points) === JSON.stringify(before.points), `one undo did not put the curve back as it was before the drag: point ${i} radius ${undone.points[i].radius}, was ${r0}`);
  await s.settle('#model-view', undone.version);
  await s.shot('undone');
});

runner.test('dragging a tangent handle streams its ops, the 3D view follows, the handle stays under the pointer, one undo puts it back', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  await chooseTool(s, '#shape-tools', 'edit');
  const v0 = (await serverPoints(d)).version;
  await s.settle('#model-view', v0);
  const before = await serverPoints(d);
  const i = 2;
  const a = before.angles[i];
  const p = before.points[i];
  // Select the point (a click sends nothing), then drag its right handle along its own ray.
  const [px, py] = await planePixel(s, [p.radius * Math.cos(a), p.radius * Math.sin(a)]);
  const from0 = s.sent.length;
  await s.page.mouse.click(px, py);
  await sleep(200);
  const clickOps = s.sent.slice(from0).filter((e) => e.msg.type === 'op').length;
  assert(clickOps === 0, `a click on a point (no move) sent ${clickOps} ops`);
  const theta = a + HANDLE;
  const h0 = p.radius + p.tangentRight * HANDLE;
  const h1 = h0 + 0.25 * p.radius;
  const r = await dragAlongRay(s, theta, h0, h1, {
    onTheWay: async (want) => {
      const tan = await s.page.evaluate((k) => {
        const st = window.glintStudio;
        const pt = st.shape?.points?.()[k];
        return pt ? [pt.radius, pt.tangentRight] : null;
      }, i);
      return tan ? Math.abs(tan[0] + tan[1] * HANDLE - want) : 0;
    },
  });
  await s.shot('tangent-released');
  checkStreamed(t, r, 'tangent handle');
  const E = await planeExtent(s);
  const pxPerUnit = (await s.box('#shape-canvas')).width / (2 * E);
  t.log(`handle off the pointer: ${r.offsets.map((o) => (o * pxPerUnit).toFixed(2)).join(', ')} px`);
  assert(r.offsets.every((o) => o * pxPerUnit < 1.5), `the tangent handle fell behind the pointer: ${r.offsets.map((o) => (o * pxPerUnit).toFixed(2)).join(', ')} px`);
  await waitAnswered(s, r.sent0);
  const after = await serverPoints(d);
  const want = (h1 - p.radius) / HANDLE;
  t.log(`point ${i} tangents ${p.tangentLeft}/${p.tangentRight} -> ${after.points[i].tangentLeft}/${after.points[i].tangentRight} (pointer says ${want})`);
  assert(Math.abs(after.points[i].tangentRight - want) < 0.05, `the server holds tangent ${after.points[i].tangentRight}, the pointer says ${want}`);
  const from = s.sent.length;
  await s.page.keyboard.press('Control+z');
  await waitAnswered(s, from);
  await waitUntil(async () => (await serverPoints(d)).version > after.version, { timeout: 10000, what: 'the undo' });
  const undone = await serverPoints(d);
  assert(JSON.stringify(undone.points) === JSON.stringify(before.points), `one undo did not put the tangents back: ${undone.points[i].tangentLeft}/${undone.points[i].tangentRight}, were ${p.tangentLeft}/${p.tangentRight}`);
  await s.shot('tangent-undone');
});

runner.test('a turn of the wheel scales the curve live (the ops stream as it turns) and is one undo step', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  await chooseTool(s, '#shape-tools', 'edit');
  const before = await serverPoints(d);
  await s.settle('#model-view', before.version);
  const c = await s.box('#shape-canvas');
  await s.page.mouse.move(c.x + c.width / 2, c.y + c.height / 2);
  const from = s.sent.length;
  const t0 = Date.now();
  for (let k = 0; k < 12; k++) { await s.page.mouse.wheel(0, -100); await sleep(60); }
  const during = s.sent.slice(from).map((e) => e.msg).filter((m) => m.type === 'op');
  const ackedDuring = s.received.filter((e) => e.t >= t0 && e.msg.type === 'ack').length;
  await waitAnswered(s, from);
  await sleep(600);  // the wheel rests: the turn is over
  const ops = s.sent.slice(from).map((e) => e.msg).filter((m) => m.type === 'op');
  const ids = new Set(ops.map((m) => m.drag));
  const product = ops.reduce((f, m) => f * m.op.factor, 1);
  t.log(`${during.length} scale-curve ops sent (${ackedDuring} acked) while the wheel turned, ${ops.length} in all, drag ids ${JSON.stringify([...ids])}, factors multiply to ${product.toFixed(4)} (12 notches: ${(1 / 0.95) ** 12})`);
  assert(during.length >= 3, `only ${during.length} scale ops went while the wheel turned`);
  assert(ids.size === 1 && typeof [...ids][0] === 'string', `the turn's ops carry drag ids ${JSON.stringify([...ids])}`);
  assert(Math.abs(product - (1 / 0.95) ** 12) < 1e-6, `the ops scale by ${product} in all, 12 notches are ${(1 / 0.95) ** 12}`);
  const scaled = await serverPoints(d);
  assert(Math.abs(scaled.points[0].radius / before.points[0].radius - product) < 1e-3 || scaled.points[0].radius >= 1.99, 'the server did not scale the curve by the wheel\'s factor');
  await s.shot('scaled');
  const fromUndo = s.sent.length;
  await s.page.locator('#undo').click();
  await waitAnswered(s, fromUndo);
  await waitUntil(async () => (await serverPoints(d)).version > scaled.version, { timeout: 10000, what: 'the undo' });
  const undone = await serverPoints(d);
  assert(JSON.stringify(undone.points) === JSON.stringify(before.points), `one undo did not take back the whole turn of the wheel: radius ${undone.points[0].radius}, was ${before.points[0].radius}`);
});

/**
 * Places a gradient on the colour area from (0.2, 0.5) to (0.45, 0.5) with the tool's settings,
 * then drags its end handle to (0.9, 0.7) in MOVES moves, reading what the page sent and drew
 * before the button went up. Returns the placing's {op, ack}, the drag's `from` (sent index) and
 * what checkStreamed needs. (The canvas moves when the placed gradient's controls show: its box
 * is taken each time.)
 */
async function placeAndDragEnd(s, what) {
  const m = s.page.mouse;
  let box = await s.box('#colour-canvas');
  const px = ([a, b]) => { const [fx, fy] = layerToFrac([a, b]); return [box.x + fx * box.width, box.y + fy * box.height]; };
  let from = s.sent.length;
  await m.move(...px([0.2, 0.5]));
  await m.down();
  for (let k = 1; k <= 6; k++) await m.move(...px([0.2 + (0.25 * k) / 6, 0.5]));
  await m.up();
  const placed = await nextAck(s, from, { kind: 'gradient' });
  await waitAnswered(s, from);
  const afterPlacing = await what(placed);
  await s.settle('#model-view', await s.version());
  from = s.sent.length;
  const model0 = await s.frameState('#model-view');
  const end = placed.op.end;
  box = await s.box('#colour-canvas');
  await m.move(...px(end));
  await m.down();
  const t0 = Date.now();
  for (let k = 1; k <= MOVES; k++) {
    await m.move(...px([end[0] + ((0.9 - end[0]) * k) / MOVES, end[1] + ((0.7 - end[1]) * k) / MOVES]));
    await sleep(MOVE_MS);
  }
  const during = await s.frameState('#model-view');
  const sentDuring = s.sent.slice(from).map((e) => e.msg).filter((msg) => msg.type === 'op');
  const ms = Date.now() - t0;
  await m.up();
  const ackedDuring = s.received.filter((e) => e.t >= t0 && e.msg.type === 'ack').length;
  return { placed, afterPlacing, from, streamed: { model0, during, sentDuring, ackedDuring, ms } };
}

runner.test('dragging a placed gradient\'s end handle streams its revisions, the 3D view follows, one undo puts the layer back', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  await s.page.locator('#colour-tools [data-layer=color]').click();
  await chooseTool(s, '#colour-tools', 'gradient');
  const layerOf = async () => JSON.stringify((await env.server.doc(d.id, d.view_token)).document.highlight.configs[0].color);
  const { placed, afterPlacing: layerPlaced, from, streamed } = await placeAndDragEnd(s, () => layerOf());
  const end = placed.op.end;
  await s.shot('handle-released');
  checkStreamed(t, streamed, 'gradient end handle');
  await waitAnswered(s, from);
  const last = s.sent.slice(from).map((e) => e.msg).filter((msg) => msg.type === 'op').at(-1);
  t.log(`the last revision: end ${JSON.stringify(last.op.end)}`);
  assert(Math.hypot(last.op.end[0] - 0.9, last.op.end[1] - 0.7) < 0.02, `the last revision ends at ${JSON.stringify(last.op.end)}, the pointer at [0.9, 0.7]`);
  const after = (await env.server.doc(d.id, d.view_token)).version;
  const fromUndo = s.sent.length;
  await s.page.locator('#undo').click();
  await waitAnswered(s, fromUndo);
  await waitUntil(async () => (await env.server.doc(d.id, d.view_token)).version > after, { timeout: 10000, what: 'the undo' });
  assert(await layerOf() === layerPlaced, 'one undo after the handle drag did not put the layer back as it was placed');
  const back = await s.page.evaluate(() => window.glintStudio.colour.placed?.op.end ?? null);
  t.log(`after one undo the placed gradient ends at ${JSON.stringify(back)} (placed at ${JSON.stringify(end)})`);
  assert(back && JSON.stringify(back) === JSON.stringify(end), `after one undo the placed gradient is ${JSON.stringify(back)}, not the one placed`);
  await s.shot('handle-undone');
});

// A translucent gradient blends over what was under it, so a revision cannot simply replace
// it: the drag first undoes it, and the server draws each later step of the drag over the layer
// as it was before the drag (docs/protocol.md, "Drags"). The layer after the drag is the last
// position's gradient over the layer before it was placed, exactly: not a pile of the drag's steps.
runner.test('dragging a translucent gradient\'s handle is live too, and leaves one gradient where the pointer let go', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  await s.page.locator('#colour-tools [data-layer=color]').click();
  // Something under the gradient, so that a piled-up drag would show.
  await chooseTool(s, '#colour-tools', 'brush');
  const painted = s.sent.length;
  await s.stroke('#colour-canvas', [[0.3, 0.4], [0.7, 0.6]].map(layerToFrac), { steps: 6 });
  await nextAck(s, painted, { kind: 'brush-stroke' });
  await waitAnswered(s, painted);
  const before = (await env.server.doc(d.id, d.view_token)).document.highlight.configs[0].color;
  await chooseTool(s, '#colour-tools', 'gradient');
  await s.page.locator('#brush-opacity').fill('0.5');
  await s.page.locator('#gradient-from').fill('#ff0000');
  await s.page.locator('#gradient-to').fill('#0000ff');
  const { placed, from, streamed } = await placeAndDragEnd(s, async (p) => {
    assert(p.op.opacity === 0.5, `the gradient was placed at opacity ${p.op.opacity}`);
  });
  const sentDuring = streamed.sentDuring;
  await s.shot('translucent-released');
  checkStreamed(t, streamed, 'translucent gradient end handle');
  const undos = s.sent.slice(from).filter((e) => e.msg.type === 'undo').length;
  assert(undos === 1, `the drag sent ${undos} undos (one: the placed gradient's, before the drag)`);
  await waitAnswered(s, from);
  await sleep(300);
  await waitAnswered(s, from);
  const last = s.sent.slice(from).map((e) => e.msg).filter((msg) => msg.type === 'op').at(-1).op;
  // What the layer must be: that last gradient, once, over the layer before the first was placed.
  const check = await env.server.newDoc('default', `${t.name} (expected)`);
  const r1 = await env.server.request('POST', `/api/docs/${check.id}/ops`, { token: check.edit_token, body: { op: { kind: 'set-layer', config: 0, layer: 'color', width: before.width, height: before.height, encoding: 'f32le-base64', data: before.data } } });
  assert(r1.status === 200, `setting up the expected layer answered ${r1.status}: ${r1.text.slice(0, 300)}`);
  const r2 = await env.server.request('POST', `/api/docs/${check.id}/ops`, { token: check.edit_token, body: { op: last } });
  assert(r2.status === 200, `the expected gradient answered ${r2.status}: ${r2.text.slice(0, 300)}`);
  const want = (await env.server.doc(check.id, check.view_token)).document.highlight.configs[0].color;
  const got = (await env.server.doc(d.id, d.view_token)).document.highlight.configs[0].color;
  const floats = (l) => new Float32Array(Uint8Array.from(Buffer.from(l.data, 'base64')).buffer);
  const [a, b] = [floats(got), floats(want)];
  let worst = 0;
  for (let i = 0; i < a.length; ++i) worst = Math.max(worst, Math.abs(a[i] - b[i]));
  t.log(`${sentDuring.length} steps; the layer against the last step's gradient once over the layer before: largest difference ${worst.toExponential(2)}`);
  assert(a.length === b.length && worst < 1e-6, `the drag left the layer ${worst} from one gradient at the last position: its steps piled up`);
  const still = await s.page.evaluate(() => window.glintStudio.colour.placed?.op ?? null);
  assert(still && Math.hypot(still.end[0] - 0.9, still.end[1] - 0.7) < 0.02 && still.opacity === 0.5, `after the drag the placed gradient is ${JSON.stringify(still)}`);
  // One undo takes the moved gradient away: the layer as it was before it was placed.
  const fromUndo = s.sent.length;
  await s.page.locator('#undo').click();
  await waitAnswered(s, fromUndo);
  await waitUntil(async () => JSON.stringify((await env.server.doc(d.id, d.view_token)).document.highlight.configs[0].color) === JSON.stringify(before),
    { timeout: 10000, what: 'one undo putting back the layer as it was before the gradient' });
  await s.shot('translucent-undone');
});

/** The keys' directions on the server. */
async function serverKeys(d) {
  const doc = await env.server.doc(d.id, d.view_token);
  return { version: doc.version, keys: doc.document.highlight.configs.map((c) => c.key) };
}

runner.test('Shift-dragging a key in the light widget streams its set-key-direction ops, the 3D view follows, one Ctrl+Z puts the key back', async (t) => {
  const { d, s } = await openEditor(t, 'fig10-colours');
  const before = await serverKeys(d);
  await s.settle('#model-view', before.version);
  // The tangent key (on the rim at T), dragged in towards the light (web/js/light_widget.js: a
  // direction (x, y, z) sits at (x, y) of the disk, whose radius is 0.45 of the canvas).
  const k = before.keys.findIndex(([x, y]) => x > 0.9 && Math.abs(y) < 0.1);
  assert(k >= 0, `no key at the tangent: ${JSON.stringify(before.keys)}`);
  const b = await s.box('#light-widget');
  const pixel = ([x, y]) => [b.x + b.width * (0.5 + 0.45 * x), b.y + b.height * (0.5 - 0.45 * y)];
  const from = before.keys[k].slice(0, 2), to = [0.45, 0.35];
  const m = s.page.mouse;
  await m.move(...pixel(from));
  const sent0 = s.sent.length;
  const model0 = await s.frameState('#model-view');
  await s.page.keyboard.down('Shift');
  await m.down();
  const t0 = Date.now();
  for (let i = 1; i <= MOVES; i++) {
    const f = i / MOVES;
    await m.move(...pixel([from[0] + (to[0] - from[0]) * f, from[1] + (to[1] - from[1]) * f]));
    await sleep(MOVE_MS);
  }
  const during = await s.frameState('#model-view');
  const sentDuring = s.sent.slice(sent0).map((e) => e.msg).filter((msg) => msg.type === 'op');
  const ackedDuring = s.received.filter((e) => e.t >= t0 && e.msg.type === 'ack').length;
  const ms = Date.now() - t0;
  await s.shot('key dragged, button still down');
  await m.up();
  await s.page.keyboard.up('Shift');
  checkStreamed(t, { model0, during, sentDuring, ackedDuring, ms }, 'key direction');
  assert(sentDuring.every((msg) => msg.op.kind === 'set-key-direction' && msg.op.config === k),
    `the drag sent ${JSON.stringify([...new Set(sentDuring.map((msg) => `${msg.op.kind} ${msg.op.config}`))])}, not set-key-direction of key ${k + 1}`);
  await waitAnswered(s, sent0);
  const after = await serverKeys(d);
  t.log(`key ${k + 1}: ${JSON.stringify(before.keys[k])} -> ${JSON.stringify(after.keys[k])} (pointer stopped at ${JSON.stringify(to)}); versions ${before.version} -> ${after.version}`);
  assert(Math.hypot(after.keys[k][0] - to[0], after.keys[k][1] - to[1]) < 0.02, `the server holds key ${k + 1} at ${JSON.stringify(after.keys[k])}, the pointer stopped at ${JSON.stringify(to)}`);
  await s.settle('#model-view', after.version);
  await s.shot('key dragged');
  // One Ctrl+Z takes the whole drag back: every key where it was, in one new version.
  const undoFrom = s.sent.length;
  await s.page.keyboard.press('Control+z');
  await waitAnswered(s, undoFrom);
  await waitUntil(async () => (await serverKeys(d)).version > after.version, { timeout: 10000, what: 'the undo' });
  const undone = await serverKeys(d);
  t.log(`after one undo: version ${undone.version}, key ${k + 1} at ${JSON.stringify(undone.keys[k])} (before the drag ${JSON.stringify(before.keys[k])})`);
  assert(undone.version === after.version + 1, `the undo made versions ${after.version} -> ${undone.version}`);
  assert(JSON.stringify(undone.keys) === JSON.stringify(before.keys), `one undo did not put the keys back: ${JSON.stringify(undone.keys)}, were ${JSON.stringify(before.keys)}`);
  await s.settle('#model-view', undone.version);
  await s.shot('undone');
});

runner.test('another person on the document sees the drag live too, and its one undo', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  const other = await Studio.open(t, env.browser, env.server, { doc: d.id, token: d.edit_token, label: 'watcher', viewport: VIEWPORT, name: 'Watcher' });
  await chooseTool(s, '#shape-tools', 'edit');
  const before = await serverPoints(d);
  await s.settle('#model-view', before.version);
  await other.settle('#model-view', before.version);
  const watch0 = await other.frameState('#model-view');
  const i = 3;
  const r0 = before.points[i].radius;
  const r1 = r0 * 1.5;
  const r = await dragAlongRay(s, before.angles[i], r0, r1);
  const watched = await other.frameState('#model-view');
  checkStreamed(t, r, 'control point (dragger)');
  const frames = watched.frames - watch0.frames;
  t.log(`the watcher's 3D view drew ${frames} frames during the drag, version ${watch0.version} -> ${watched.version}`);
  assert(frames >= 5 && watched.version > watch0.version, `the other page's 3D view drew ${frames} frames (version ${watch0.version} -> ${watched.version}) during the drag`);
  await waitAnswered(s, r.sent0);
  const after = await serverPoints(d);
  await other.waitVersion(after.version);
  const seen = await other.page.evaluate((k) => window.glintStudio.mirror.doc.highlight.configs[0].points[k].radius, i);
  assert(Math.abs(seen - after.points[i].radius) < 1e-9, `the watcher's copy holds radius ${seen}, the server ${after.points[i].radius}`);
  await other.shot('watcher-after-drag');
  const from = s.sent.length;
  await s.page.locator('#undo').click();
  await waitAnswered(s, from);
  await other.waitVersion(after.version + 1);
  const back = await other.page.evaluate(() => window.glintStudio.mirror.doc.highlight.configs[0].points);
  assert(JSON.stringify(back) === JSON.stringify(before.points), 'after the dragger\'s one undo the watcher does not see the curve as it was before the drag');
});


/**
 * Records each frame #model-view draws: its header's rung and size, the canvas's size, and a
 * 24 x 24 grid of the canvas's grey levels taken as it is drawn (the picture the page shows).
 */
async function recordModelFrames(s) {
  await s.page.evaluate(() => {
    window.__ladder = [];
    const canvas = document.querySelector('#model-view');
    const grid = document.createElement('canvas');
    grid.width = grid.height = 24;
    const g = grid.getContext('2d', { willReadFrequently: true });
    canvas.addEventListener('frame', (e) => {
      g.drawImage(canvas, 0, 0, 24, 24);
      const px = g.getImageData(0, 0, 24, 24).data;
      const grey = [];
      for (let i = 0; i < px.length; i += 4) grey.push((px[i] + px[i + 1] + px[i + 2]) / 3);
      const h = e.detail;
      window.__ladder.push({ divisor: h.divisor, exact: h.exact, w: h.width, h: h.height, cw: canvas.width, ch: canvas.height,
        shown: [window.glintStudio.modelView.width, window.glintStudio.modelView.height], grey });
    });
  });
}

/** Drags the light along an arc at 45 degrees of elevation, `moves` moves 16 ms apart. */
async function dragLight(s, moves, { halfway } = {}) {
  const box = await s.box('#light-widget');
  const at = (k) => {
    const az = ((-150 + (100 * k) / moves) * Math.PI) / 180, r = Math.cos(Math.PI / 4);
    return [box.x + ((r * Math.cos(az) * 0.9 + 1) / 2) * box.width, box.y + ((1 - r * Math.sin(az) * 0.9) / 2) * box.height];
  };
  await s.page.mouse.move(...at(0));
  await s.page.mouse.down();
  for (let k = 1; k <= moves; k++) {
    await s.page.mouse.move(...at(k));
    await sleep(16);
    if (k === moves / 2 && halfway) await halfway();
  }
  await s.page.mouse.up();
}

runner.test('while the light moves, reduced frames fill the 3D view at its size; the resting frame is full size; the switch turns it off and is kept', async (t) => {
  const { s } = await openEditor(t, 'default');
  await s.page.locator('#view-size').selectOption('1280x1024');
  await s.page.waitForFunction(() => document.querySelector('#model-view').width === 1280, null, { timeout: 30000 });
  await s.settle('#model-view', 0);
  assert(await s.page.locator('#frame-ladder').isChecked(), 'the ladder is not on by default');
  assert(s.sentOfType('view').at(-1).ladder === true, 'the view message does not ask for the ladder');
  await recordModelFrames(s);
  await dragLight(s, 60, {
    halfway: async () => {
      await s.shot('during-light-drag');  // a reduced frame scaled up, unless the drag rested
      t.log(`the screenshot during the drag shows a frame of rung ${await s.attr('#model-view', 'data-rung')}`);
    },
  });
  // The resting frame comes 250 ms after the last move (its lossless encode of 1280 x 1024 takes
  // a while on a busy machine).
  // A move the page sends late (a busy machine) may come after a resting frame: wait until an
  // exact frame is the last for a second.
  await waitUntil(async () => {
    await s.page.waitForFunction(() => window.__ladder.at(-1)?.exact, null, { timeout: 15000 });
    const count = await s.page.evaluate(() => window.__ladder.length);
    await sleep(1000);
    return s.page.evaluate((n) => window.__ladder.length === n, count);
  }, { timeout: 30000, what: 'the resting frame' });
  await s.shot('after-light-drag');
  const frames = await s.page.evaluate(() => window.__ladder);
  const reduced = frames.filter((f) => f.divisor > 1);
  t.log(`${frames.length} frames: rungs ${frames.map((f) => f.divisor + (f.exact ? 'x' : '')).join(' ')} (x: exact); reduced sizes ${[...new Set(reduced.map((f) => `${f.w}x${f.h}`))].join(', ')}`);
  assert(reduced.length > 0, 'no frame of the light drag came at a reduced rung (1280x1024 on llvmpipe is over the 16.7 ms target)');
  for (const f of reduced) {
    assert(f.w === Math.ceil(1280 / f.divisor) && f.h === Math.ceil(1024 / f.divisor), `a frame of rung ${f.divisor} is ${f.w}x${f.h}`);
    assert(f.cw === 1280 && f.ch === 1024 && f.shown[0] === 1280 && f.shown[1] === 1024,
      `a ${f.w}x${f.h} frame was drawn at ${f.shown.join('x')} on a ${f.cw}x${f.ch} canvas, not at the view's 1280x1024`);
  }
  const last = frames.at(-1);
  assert(last.divisor === 1 && last.exact && last.w === 1280 && last.h === 1024, `the resting frame is ${JSON.stringify({ ...last, grey: undefined })}`);
  // The last frame of the drag shows the same light as the resting one: scaled up, it is the same
  // picture, a little softer (drawn unscaled it would fill a corner).
  const before = frames.at(-2);
  const meanDiff = before.grey.reduce((a, v, i) => a + Math.abs(v - last.grey[i]), 0) / before.grey.length;
  t.log(`the drag's last frame (rung ${before.divisor}) against the resting one: mean grey difference ${meanDiff.toFixed(2)} of 255`);
  assert(meanDiff < 4, `the drag's last frame differs from the resting frame by ${meanDiff.toFixed(2)} grey levels on average`);

  // Off: every frame at full size; the choice is kept for the next visit.
  await s.page.locator('#frame-ladder').uncheck();
  await waitUntil(() => s.sentOfType('view').at(-1)?.ladder === false, { what: 'a view message with ladder false' });
  await s.settle('#model-view', 0);
  await recordModelFrames(s);
  await dragLight(s, 40);
  await s.settle('#model-view', 0);
  const off = await s.page.evaluate(() => window.__ladder);
  t.log(`ladder off: ${off.length} frames, rungs ${[...new Set(off.map((f) => f.divisor))].join(' ')}`);
  assert(off.length > 0 && off.every((f) => f.divisor === 1 && f.w === 1280), 'a frame came reduced with the ladder off');
  await s.page.reload({ waitUntil: 'load' });
  await s.waitConnected();
  assert(!(await s.page.locator('#frame-ladder').isChecked()), 'the ladder switch was not kept over a reload');
  await waitUntil(() => s.sentOfType('view').at(-1)?.ladder === false, { what: 'the reloaded page asking for no ladder' });
  await s.shot('ladder-off-after-reload');
});

process.exitCode = await runner.run();
