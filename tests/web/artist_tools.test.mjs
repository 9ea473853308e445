// The artist's tools around the keys, the camera and the brush colour (issue 13), against a real
// `glint serve` on free loopback ports: keys named and renamed from the key list (live on another
// page and in the light widget), a new key added as a copy, blank or the default key, the 3D
// view's camera reset and framed (buttons and keys) and panned (Shift+drag, the middle button,
// Shift+arrows; the grabbed point stays under the pointer), the turntable dialog (the server's
// animation of the page's version, for an editor and a viewer), and the eyedropper on the plane
// view and the 3D view. Screenshots of every step go to ARTIFACTS/artist-tools/TEST/.
//
//   node tests/web/artist_tools.test.mjs --glint build/cli/glint [--source .] [--artifacts DIR]
//                                        [--only REGEX] [--keep]
import { Studio, assert, sleep, studioSuite, waitUntil } from './harness.mjs';
import { VIEWPORT, axeScan, nextAck } from './common.mjs';

const { args, runner, env } = studioSuite('artist-tools');

const open = (t, d, label, extra = {}) =>
  Studio.open(t, env.browser, env.server, { doc: d.id, token: d.edit_token, label, viewport: VIEWPORT, name: label, ...extra });

/** What the page's key list and light widget call each key. */
const keyNames = (s) => s.page.evaluate(() => ({
  list: [...document.querySelectorAll('#key-list li')].map((li) => li.firstChild?.textContent ?? ''),
  widget: JSON.parse(document.getElementById('light-widget').dataset.labels ?? '[]'),
}));

/** The ops (and undos) the page sent since `from`. */
const opsSince = (s, from) => s.sent.slice(from).map((e) => e.msg).filter((m) => m.type === 'op');

// ---- named keys --------------------------------------------------------------------------------

runner.test('named keys: renamed from the key list, shown in the list and the light widget, live on another page', async (t) => {
  const d = await env.server.newDoc('fig10-colours', 'named keys');
  const a = await open(t, d, 'ann', { viewport: { width: 1280, height: 800 } });
  const b = await open(t, d, 'bob');
  await a.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
  const before = await keyNames(a);
  t.log(`keys before: ${JSON.stringify(before)}`);
  // A double click on the second key: it is Ann's key and its name field has the focus.
  await a.page.locator('#key-list li:nth-child(2)').dblclick();
  const focus = await a.page.evaluate(() => ({ id: document.activeElement?.id, value: document.activeElement?.value, selected: window.glintStudio.selected }));
  t.log(`after the double click: ${JSON.stringify(focus)}`);
  assert(focus.id === 'key-name' && focus.selected === 1, `a double click on key 2 did not open its name: ${JSON.stringify(focus)}`);
  assert(focus.value === before.list[1].replace(/ \(.*$/, ''), `the name field shows ${JSON.stringify(focus.value)}, not key 2's name`);
  let from = a.sent.length;
  await a.page.locator('#key-name').fill('rim light');
  await a.page.keyboard.press('Enter');
  const renamed = await nextAck(a, from, { kind: 'rename-configuration' });
  await sleep(300);
  t.log(`rename: ${JSON.stringify(renamed.op)}; ${opsSince(a, from).length} op(s)`);
  assert(renamed.op.config === 1 && renamed.op.name === 'rim light', `the rename went as ${JSON.stringify(renamed.op)}`);
  assert(opsSince(a, from).length === 1, `Enter sent ${opsSince(a, from).length} ops for one rename`);
  await waitUntil(async () => (await keyNames(a)).widget[1] === 'rim light', { timeout: 5000, what: 'the light widget to name the key' });
  const mine = await keyNames(a);
  assert(mine.list[1].startsWith('rim light'), `Ann's key list says ${mine.list[1]}`);
  // Bob sees it without doing anything: the list and the light widget.
  await b.waitVersion(renamed.ack.version);
  await waitUntil(async () => { const n = await keyNames(b); return n.list[1]?.startsWith('rim light') && n.widget[1] === 'rim light'; },
    { timeout: 5000, what: 'bob\'s key list and light widget to show the new name' });
  await a.shot('renamed');
  await b.shot('renamed on another page');
  // Bob renames his own key (the first) while Ann's field shows hers: her field keeps her key's name.
  await b.page.locator('#key-list li:nth-child(1)').click();
  await b.page.locator('#key-list li:nth-child(1)').press('F2');
  assert(await b.page.evaluate(() => document.activeElement?.id) === 'key-name', 'F2 on a key in the list does not go to its name');
  from = b.sent.length;
  await b.page.locator('#key-name').fill('face');
  await b.page.locator('#key-name').press('Tab');  // leaving the field names the key too
  const bobs = await nextAck(b, from, { kind: 'rename-configuration' });
  assert(bobs.op.config === 0 && bobs.op.name === 'face', `bob's rename went as ${JSON.stringify(bobs.op)}`);
  await a.waitVersion(bobs.ack.version);
  await waitUntil(async () => (await keyNames(a)).list[0].startsWith('face'), { timeout: 5000, what: 'Ann to see bob\'s name' });
  assert(await a.page.locator('#key-name').inputValue() === 'rim light', 'bob\'s rename of another key changed Ann\'s name field');
  // Too long a name (200 bytes of UTF-8 in 100 letters) is refused in words; Escape puts it back.
  from = a.sent.length;
  await a.page.locator('#key-name').fill('é'.repeat(100));
  await a.page.locator('#key-name').press('Enter');
  await sleep(300);
  const said = await a.page.locator('#messages').innerText();
  t.log(`too long: ${opsSince(a, from).length} op(s); said ${JSON.stringify(said)}`);
  assert(opsSince(a, from).length === 0, 'a name over 128 bytes was sent');
  assert(/at most 128 bytes/.test(said), `a name over 128 bytes was not refused in words: ${said}`);
  assert(await a.attr('#key-name', 'aria-invalid') === 'true', 'the refused name is not marked invalid');
  await a.page.locator('#key-name').press('Escape');
  assert(await a.page.locator('#key-name').inputValue() === 'rim light', 'Escape did not put the name back');
  // An empty name takes it off: the key is "key 2" in the list and the widget.
  await a.page.locator('#key-list li:nth-child(2)').dblclick();
  from = a.sent.length;
  await a.page.locator('#key-name').fill('');
  await a.page.keyboard.press('Enter');
  const unnamed = await nextAck(a, from, { kind: 'rename-configuration' });
  assert(unnamed.op.name === '', `an empty name went as ${JSON.stringify(unnamed.op)}`);
  await waitUntil(async () => { const n = await keyNames(a); return n.list[1].startsWith('key 2') && n.widget[1] === 'key 2'; },
    { timeout: 5000, what: 'the unnamed key to show as key 2' });
  await a.shot('unnamed');
  // The view-only page has no name field.
  const viewer = await Studio.open(t, env.browser, env.server, { doc: d.id, token: d.view_token, label: 'viewer', viewport: VIEWPORT, name: 'viewer' });
  await viewer.page.waitForFunction(() => document.body.dataset.role === 'view', null, { timeout: 10000 });
  assert(!(await viewer.page.locator('#key-name').isVisible()), 'a viewer sees the key name field');
});

// ---- adding a key: a copy, blank or the default ------------------------------------------------

/** The document as the server has it (REST). */
const restDoc = (d) => env.server.doc(d.id, d.edit_token);

/** Puts the page's light at direction l (normalised) and waits for the page to take it. */
async function lightAt(s, l) {
  const n = Math.hypot(...l);
  await s.page.evaluate((u) => window.glintStudio.setLight(u), l.map((v) => v / n));
}

runner.test('add key: a copy of my key, blank or the default key, as the artist chooses; the choice is kept', async (t) => {
  const d = await env.server.newDoc('fig10-colours', 'add key');
  const fresh = await env.server.newDoc('default', 'the default key');
  const s = await open(t, d, 'ann', { viewport: { width: 1280, height: 800 } });
  await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
  assert(await s.page.locator('#key-add-from').count() === 1, 'there is no choice of what a new key starts as (#key-add-from)');
  const choices = await s.page.locator('#key-add-from option').evaluateAll((os) => os.map((o) => o.value));
  t.log(`choices: ${JSON.stringify(choices)}`);
  assert(JSON.stringify(choices) === JSON.stringify(['copy', 'blank', 'default']), `the choices are ${JSON.stringify(choices)}`);
  const angles = (await restDoc(d)).document.highlight.angles.length;
  // Blank, with the K shortcut: the default's round outline, white, full intensity, at the light.
  await s.page.locator('#key-add-from').selectOption('blank');
  await lightAt(s, [0.5, 0.5, 0.7]);
  await s.page.evaluate(() => document.activeElement?.blur?.());
  let from = s.sent.length;
  await s.page.keyboard.press('k');
  const blank = await nextAck(s, from, { kind: 'add-configuration' });
  const src = blank.op.source;
  t.log(`blank: ${JSON.stringify({ ...src, points: `${src.points.length} x ${JSON.stringify(src.points[0])}` })}`);
  assert(src && src.parameterisation === 'polar' && src.points.length === angles && src.points.every((p) => p.radius === 0.35 && !p.tangentLeft && !p.tangentRight),
    `a blank key's curve went as ${JSON.stringify(src?.points?.slice(0, 2))} (${src?.parameterisation})`);
  assert(JSON.stringify(src.color.fill) === '[1,1,1]' && src.intensity.fill === 1, `a blank key's layers went as ${JSON.stringify([src.color, src.intensity])}`);
  const light = await s.page.evaluate(() => window.glintStudio.light);
  assert(src.key.every((v, k) => Math.abs(v - light[k]) < 1e-9), `the blank key is at ${src.key}, the light at ${light}`);
  await waitUntil(() => s.page.evaluate(() => window.glintStudio.selected === 3), { timeout: 5000, what: 'the new key to be selected' });
  // The default: a new document's key, exactly (curve and layers as the server holds them).
  await s.page.locator('#key-add-from').selectOption('default');
  await lightAt(s, [-0.5, 0.4, 0.75]);
  from = s.sent.length;
  await s.page.locator('#key-add').click();
  const added = await nextAck(s, from, { kind: 'add-configuration' });
  const lobe = await nextAck(s, from, { kind: 'gradient' });
  t.log(`default: add-configuration at ${added.ack.effect.index}, then ${lobe.op.kind} on config ${lobe.op.config} ${lobe.op.layer}`);
  assert(added.ack.effect.index === 4 && lobe.op.config === 4 && lobe.op.layer === 'intensity', `the default key's lobe went to config ${lobe.op.config} (${lobe.op.layer})`);
  await s.shot('default key added');
  const got = (await restDoc(d)).document.highlight;
  const want = (await restDoc(fresh)).document.highlight;
  const mine = got.configs[4], theirs = want.configs[0];
  t.log(`the new key ${JSON.stringify({ name: mine.name, key: mine.key, parameterisation: mine.parameterisation, radius: mine.points[0].radius })}; a new document's ${JSON.stringify({ parameterisation: theirs.parameterisation, radius: theirs.points[0].radius })}`);
  assert(got.layerSize === want.layerSize, `the test needs equal layer sizes: ${got.layerSize} and ${want.layerSize}`);
  assert(JSON.stringify(mine.intensity) === JSON.stringify(theirs.intensity), 'the default key\'s intensity is not a new document\'s');
  assert(JSON.stringify(mine.color) === JSON.stringify(theirs.color), 'the default key\'s colour is not a new document\'s');
  assert(mine.parameterisation === theirs.parameterisation && mine.points.every((p) => JSON.stringify(p) === JSON.stringify(theirs.points[0])) &&
    theirs.points.every((p) => JSON.stringify(p) === JSON.stringify(theirs.points[0])), 'the default key\'s curve is not a new document\'s circle');
  // A copy of my key (the second): its curve and layers.
  await s.page.locator('#key-list li:nth-child(2)').click();
  await s.page.locator('#key-add-from').selectOption('copy');
  await lightAt(s, [0.1, -0.6, 0.8]);
  from = s.sent.length;
  await s.page.locator('#key-add').click();
  const copied = await nextAck(s, from, { kind: 'add-configuration' });
  const after = (await restDoc(d)).document.highlight;
  const copy = after.configs[copied.ack.effect.index], original = after.configs[1];
  t.log(`copy of key 2 at ${copied.ack.effect.index}: radii ${copy.points.slice(0, 3).map((p) => p.radius)}, key 2's ${original.points.slice(0, 3).map((p) => p.radius)}`);
  assert(JSON.stringify(copy.points) === JSON.stringify(original.points) && JSON.stringify(copy.color) === JSON.stringify(original.color) &&
    JSON.stringify(copy.intensity) === JSON.stringify(original.intensity) && copy.parameterisation === original.parameterisation, 'the copy is not key 2');
  // The choice is kept for the next visit.
  await s.page.locator('#key-add-from').selectOption('blank');
  await s.page.reload();
  await s.waitConnected();
  const kept = await s.page.locator('#key-add-from').inputValue();
  assert(kept === 'blank', `after a reload the choice is ${kept}, not the last one (blank)`);
  await s.shot('after reload');
});

// ---- the camera: reset, frame ------------------------------------------------------------------

/** Whether two cameras are the same (field by field: key order is no part of it). */
const sameCamera = (a, b) => ['yaw', 'pitch', 'distance', 'fovY'].every((k) => a?.[k] === b?.[k]);

/** The camera of the last view message the page sent. */
const lastViewCamera = (s) => s.sentOfType('view').at(-1)?.camera;

/**
 * How much of the 3D view's frame the object spans: the longest run of pixels, along the middle
 * row and the middle column, that differ from the frame's corner (the background), over the side.
 */
const objectSpan = (s) => s.page.evaluate(() => {
  const e = document.getElementById('model-view');
  const c = document.createElement('canvas');
  c.width = e.width; c.height = e.height;
  const cx = c.getContext('2d');
  cx.drawImage(e, 0, 0);
  const { data } = cx.getImageData(0, 0, c.width, c.height);
  const at = (x, y) => { const i = (y * c.width + x) * 4; return [data[i], data[i + 1], data[i + 2]]; };
  const bg = at(1, 1);
  const differs = (p) => p.some((v, k) => Math.abs(v - bg[k]) > 8);
  const span = (n, pixel) => {
    let first = -1, last = -1;
    for (let i = 0; i < n; ++i) if (differs(pixel(i))) { if (first < 0) first = i; last = i; }
    return first < 0 ? 0 : (last - first + 1) / n;
  };
  return Math.max(span(c.width, (x) => at(x, c.height >> 1)), span(c.height, (y) => at(c.width >> 1, y)));
});

runner.test('camera: reset to the document\'s camera, frame the object, save the view; from the buttons and the keys', async (t) => {
  const d = await env.server.newDoc('fig7-trefoil', 'camera');
  const s = await open(t, d, 'ann');
  await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
  await s.settle('#model-view', await s.version());
  assert(await s.page.locator('#camera-reset').count() === 1 && await s.page.locator('#camera-frame').count() === 1,
    'the 3D view has no Reset view or Frame button');
  // Someone sets the document's camera over REST: this page's view stays where it is.
  const stored = { yaw: 40, pitch: 15, distance: 3.5, fovY: 40 };
  const posted = await env.server.postOps(d.id, d.edit_token, { kind: 'set-camera', camera: stored });
  await s.waitVersion(posted.version);
  const mine = await s.page.evaluate(() => ({ ...window.glintStudio.camera }));
  t.log(`after the document's camera was set to ${JSON.stringify(stored)}, the page's is ${JSON.stringify(mine)}`);
  assert(mine.yaw === 0 && mine.distance === 3, 'the page\'s view moved when the document\'s camera changed');
  // Orbit and zoom out from the keyboard, then Frame: the same direction, the object fills the view.
  await s.page.locator('#model-view').focus();
  await s.page.keyboard.press('ArrowRight');
  await s.page.keyboard.press('ArrowUp');
  for (let k = 0; k < 5; k++) await s.page.keyboard.press('-');
  await sleep(300);
  const far = await s.page.evaluate(() => ({ ...window.glintStudio.camera }));
  await s.settle('#model-view', posted.version);
  const spanFar = await objectSpan(s);
  await s.shot('zoomed out');
  await s.page.locator('#camera-frame').click();
  await waitUntil(() => lastViewCamera(s)?.distance !== far.distance, { timeout: 5000, what: 'a view message after Frame' });
  const framed = lastViewCamera(s);
  await sleep(200);
  await s.settle('#model-view', posted.version);
  const spanFramed = await objectSpan(s);
  const want = 1.05 / Math.sin((framed.fovY * Math.PI) / 360);
  t.log(`zoomed out ${JSON.stringify(far)}: the sphere spans ${spanFar.toFixed(3)} of the frame; framed ${JSON.stringify(framed)} (want distance ${want.toFixed(3)}): ${spanFramed.toFixed(3)}`);
  assert(framed.yaw === far.yaw && framed.pitch === far.pitch && framed.fovY === far.fovY, `Frame turned the camera: ${JSON.stringify(framed)} from ${JSON.stringify(far)}`);
  assert(Math.abs(framed.distance - want) < 0.002, `Frame put the camera at ${framed.distance}, not ${want.toFixed(3)}`);
  // The unit sphere at that distance spans tan(asin(sin(20 deg) / 1.05)) / tan(20 deg) = 0.947 of the side.
  assert(spanFramed > 0.92 && spanFramed < 0.975, `after Frame the sphere spans ${spanFramed.toFixed(3)} of the frame, not about 0.95`);
  await s.shot('framed');
  // Home (the view focused): back to the document's camera.
  await s.page.locator('#model-view').focus();
  await s.page.keyboard.press('Home');
  await waitUntil(() => lastViewCamera(s)?.yaw === stored.yaw, { timeout: 5000, what: 'a view message with the document\'s camera after Home' });
  const reset = lastViewCamera(s);
  t.log(`Home: ${JSON.stringify(reset)}`);
  assert(sameCamera(reset, stored), `Home set the camera to ${JSON.stringify(reset)}, not the document's ${JSON.stringify(stored)}`);
  // Save view: this view becomes the document's camera; Reset view then comes back to it.
  for (let k = 0; k < 3; k++) await s.page.keyboard.press('ArrowLeft');
  const from = s.sent.length;
  await s.page.locator('#camera-save').click();
  const saved = await nextAck(s, from, { kind: 'set-camera' });
  const doc = await env.server.doc(d.id, d.edit_token);
  t.log(`Save view: ${JSON.stringify(saved.op.camera)}; the document's camera ${JSON.stringify(doc.document.scene.camera)}`);
  assert(saved.op.camera.yaw === 25 && sameCamera(doc.document.scene.camera, saved.op.camera), 'Save view did not make this view the document\'s camera');
  await s.page.locator('#model-view').focus();
  await s.page.keyboard.press('ArrowUp');
  await s.page.locator('#camera-reset').click();
  await waitUntil(() => lastViewCamera(s)?.pitch === saved.op.camera.pitch, { timeout: 5000, what: 'Reset view to the saved camera' });
  assert(sameCamera(lastViewCamera(s), saved.op.camera), `Reset view went to ${JSON.stringify(lastViewCamera(s))}`);
  await s.shot('reset to the saved view');
});

// ---- the eyedropper ----------------------------------------------------------------------------

/** The brush's colour (hex) and grey value as the page shows them. */
const brushNow = (s) => s.page.evaluate(() => ({
  hex: document.getElementById('brush-color').value, hexField: document.getElementById('brush-color-hex').value,
  grey: Number(document.getElementById('brush-value').value), armed: document.getElementById('eyedropper').getAttribute('aria-pressed'),
}));

/** Clicks at fraction [fx, fy] of an element's box, with modifiers held. */
async function clickAt(s, sel, [fx, fy], modifiers = []) {
  const b = await s.box(sel);
  for (const k of modifiers) await s.page.keyboard.down(k);
  await s.page.mouse.click(b.x + fx * b.width, b.y + fy * b.height);
  for (const k of modifiers) await s.page.keyboard.up(k);
}

const RED = '#ff0000', BLUE = '#0000ff';

runner.test('eyedropper: the brush takes the colour and grey under the pointer in the colour area, the plane view and the 3D view', async (t) => {
  // The default key (a circle of radius 0.35, polar) with its colour layer red for angles under
  // half a turn (the upper half of the plane) and blue above, and its intensity falling from 1
  // at the centre to 0 at the outline (b, the radius).
  const d = await env.server.newDoc('default', 'eyedropper');
  const red = [1, 0, 0], blue = [0, 0, 1];
  const painted = await env.server.postOps(d.id, d.edit_token, [
    { kind: 'gradient', config: 0, layer: 'color', space: 'layer', gradient: 'linear', start: [0, 0.5], end: [1, 0.5], opacity: 1,
      stops: [{ position: 0, color: red }, { position: 0.49, color: red }, { position: 0.51, color: blue }, { position: 1, color: blue }] },
    { kind: 'gradient', config: 0, layer: 'intensity', space: 'layer', gradient: 'linear', start: [0, 0], end: [0, 1], opacity: 1,
      stops: [{ position: 0, color: [1, 1, 1] }, { position: 1, color: [0, 0, 0] }] },
  ]);
  const s = await open(t, d, 'ann');
  await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
  await s.waitVersion(painted.version);
  assert(await s.page.locator('#eyedropper').count() === 1, 'there is no eyedropper (#eyedropper)');
  const n = await s.page.evaluate(() => window.glintStudio.mirror.doc.highlight.layerSize);
  const greyAt = (b) => 1 - (Math.floor(b * n) + 0.5) / n;  // the intensity gradient at a texel's centre
  const paintOps = () => opsSince(s, 0).filter((m) => m.op.kind === 'brush-stroke' || m.op.kind === 'gradient').length;
  // The colour area, Alt-click: layer point (0.25, 0.3) is red, (0.75, 0.3) blue; the grey is the intensity there.
  await clickAt(s, '#colour-canvas', [0.25, 1 - 0.3], ['Alt']);
  let b = await brushNow(s);
  t.log(`colour area at (0.25, 0.3): ${JSON.stringify(b)}`);
  assert(b.hex === RED && b.hexField === RED, `Alt-click on the red half of the colour area gave ${b.hex}`);
  assert(Math.abs(b.grey - greyAt(0.3)) <= 0.011, `the grey there is ${b.grey}, the intensity ${greyAt(0.3).toFixed(3)}`);
  await clickAt(s, '#colour-canvas', [0.75, 1 - 0.3], ['Alt']);
  b = await brushNow(s);
  assert(b.hex === BLUE, `Alt-click on the blue half of the colour area gave ${b.hex}`);
  // The plane view, O then a click: plane point (0, 0.2) lies at a quarter turn, inside the curve.
  const E = await s.page.evaluate(() => window.glintStudio.planeExtent);
  const planeFrac = ([x, y]) => [(x / E + 1) / 2, (1 - y / E) / 2];
  await s.page.evaluate(() => document.activeElement?.blur?.());
  await s.page.keyboard.press('o');
  assert((await brushNow(s)).armed === 'true', 'O did not arm the eyedropper');
  await s.shot('eyedropper armed');
  await clickAt(s, '#plane-view', planeFrac([0, 0.2]));
  b = await brushNow(s);
  t.log(`plane view at (0, 0.2): ${JSON.stringify(b)} (s = ${(0.2 / 0.35).toFixed(3)})`);
  assert(b.hex === RED && b.armed === 'false', `a click on the plane view's upper half gave ${b.hex} (armed ${b.armed})`);
  assert(Math.abs(b.grey - greyAt(0.2 / 0.35)) <= 0.011, `the grey at s = 0.571 is ${b.grey}, the intensity ${greyAt(0.2 / 0.35).toFixed(3)}`);
  await s.page.keyboard.press('o');
  await clickAt(s, '#plane-view', planeFrac([0.05, -0.2]));
  assert((await brushNow(s)).hex === BLUE, 'a click on the plane view\'s lower half did not give blue');
  // Outside the curve nothing is taken, and the page says so.
  await s.page.keyboard.press('o');
  await clickAt(s, '#plane-view', planeFrac([0.9 * E, 0.9 * E]));  // a corner: r = 1.27 E, outside the 0.35 circle
  assert((await brushNow(s)).hex === BLUE, 'a click outside the highlight changed the brush');
  assert(/outside the highlight/.test(await s.page.locator('#messages').innerText()), 'a click outside the highlight was not explained');
  // The keyboard: the plane view focused, O, Space takes it at the brush cursor (the centre: red, full intensity).
  await s.page.locator('#plane-view').focus();
  await s.page.keyboard.press('o');
  await s.page.keyboard.press('Space');
  b = await brushNow(s);
  t.log(`plane view, O and Space at the centre: ${JSON.stringify(b)}`);
  assert(b.hex === RED && Math.abs(b.grey - greyAt(0)) <= 0.011, `O and Space at the plane's centre gave ${JSON.stringify(b)}`);
  // Escape puts it away.
  await s.page.keyboard.press('o');
  await s.page.keyboard.press('Escape');
  assert((await brushNow(s)).armed === 'false', 'Escape did not put the eyedropper away');
  // The 3D view: the light straight on, the sphere's middle sees the highlight's centre. Alt-click:
  // the brush takes the pick's colour and intensity, and the camera does not move.
  await s.page.evaluate(() => window.glintStudio.setLight([0, 0, 1]));
  await s.settle('#model-view', painted.version);
  const camera = await s.page.evaluate(() => JSON.stringify(window.glintStudio.camera));
  const picks = s.receivedOfType('pick').length;
  await clickAt(s, '#model-view', [0.5, 0.5], ['Alt']);
  await waitUntil(() => s.receivedOfType('pick').length > picks, { timeout: 10000, what: 'the pick the eyedropper asked for' });
  const pick = s.receivedOfType('pick').at(-1);
  await sleep(200);
  b = await brushNow(s);
  const want = await s.page.evaluate((c) => {
    const toSrgb = (l) => { const v = Math.min(Math.max(l, 0), 1); return v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055; };
    return '#' + c.map((v) => Math.round(255 * toSrgb(v)).toString(16).padStart(2, '0')).join('');
  }, pick.color);
  t.log(`3D view Alt-click: pick ${JSON.stringify({ hit: pick.hit, inside: pick.inside, color: pick.color, intensity: pick.intensity })}; brush ${JSON.stringify(b)}`);
  assert(pick.hit && pick.inside, `the middle of the sphere is not inside the highlight: ${JSON.stringify(pick)}`);
  assert(b.hex === want && Math.abs(b.grey - Math.min(1, pick.intensity)) <= 0.006, `the brush took ${JSON.stringify(b)} from a pick of ${want}, ${pick.intensity}`);
  // One key, so the blend is its layers: near the centre (s about 0.1) its colour is red or blue by the angle.
  assert(b.hex === RED || b.hex === BLUE, `the one key's layer is red or blue, the brush took ${b.hex}`);
  assert(await s.page.evaluate(() => JSON.stringify(window.glintStudio.camera)) === camera, 'the Alt-click orbited the camera');
  t.check(paintOps() === 0, `the eyedropper painted: ${paintOps()} paint ops sent`);
  await s.shot('eyedropper from the 3D view');
});

// ---- the camera: pan ---------------------------------------------------------------------------

/**
 * Where the object is along one line of a picture of the 3D view: the first and last pixel (frame
 * pixels) along the row (axis 'x') or column ('y') through `at` that differ from the picture's
 * corner (the background). `sel` is the 3D view's canvas or the history's preview image.
 */
const objectEdges = (s, axis, at, sel = '#model-view') => s.page.evaluate(([ax, at, sel]) => {
  const e = document.querySelector(sel);
  const c = document.createElement('canvas');
  c.width = e.naturalWidth || e.width; c.height = e.naturalHeight || e.height;
  const cx = c.getContext('2d');
  cx.drawImage(e, 0, 0, c.width, c.height);
  const { data } = cx.getImageData(0, 0, c.width, c.height);
  const px = (x, y) => { const i = (y * c.width + x) * 4; return [data[i], data[i + 1], data[i + 2]]; };
  const bg = px(1, 1);
  const n = ax === 'x' ? c.width : c.height;
  const line = Math.round(at ?? (ax === 'x' ? c.height : c.width) / 2);
  let first = -1, last = -1;
  for (let i = 0; i < n; ++i) {
    const p = ax === 'x' ? px(i, line) : px(line, i);
    if (p.some((v, k) => Math.abs(v - bg[k]) > 8)) { if (first < 0) first = i; last = i; }
  }
  return { first, last, width: c.width, height: c.height };
}, [axis, at, sel]);

/**
 * Where the unit sphere's outline crosses the line through the picture of its centre, for a
 * centre `offset` world units off the view's axis at depth `depth` (along that line, positive
 * right or down): the tangents from the eye, at atan(offset / depth) -+ asin(1 / |centre|),
 * through a focal length of (height / 2) / tan(fovY / 2) frame pixels from the middle `centre`.
 */
const sphereEdges = ({ offset, depth, fovY, height, centre }) => {
  const f = height / 2 / Math.tan((fovY * Math.PI) / 360);
  const a = Math.atan2(offset, depth), b = Math.asin(1 / Math.hypot(offset, depth));
  return { first: centre + f * Math.tan(a - b), last: centre + f * Math.tan(a + b) };
};

const sameTarget = (a, b, eps = 1e-9) => [0, 1, 2].every((k) => Math.abs((a?.[k] ?? 0) - (b?.[k] ?? 0)) <= eps);

runner.test('camera: Shift+drag and the middle button pan with the pointer; Shift+arrows; Frame, Reset view and Save view handle the target; a viewer is unaffected; a preview is panned too', async (t) => {
  const d = await env.server.newDoc('fig7-trefoil', 'pan');
  const s = await open(t, d, 'ann');
  const viewer = await Studio.open(t, env.browser, env.server, { doc: d.id, token: d.view_token, label: 'viewer', viewport: VIEWPORT, name: 'viewer' });
  await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
  const v0 = await s.version();
  await viewer.settle('#model-view', v0);
  // Zoomed out (to distance 3 x 1.1^4 = 4.39) so that the panned sphere stays inside the frame.
  await s.page.locator('#model-view').focus();
  for (let k = 0; k < 4; k++) await s.page.keyboard.press('-');
  await sleep(300);
  await s.settle('#model-view', v0);
  const camera0 = await s.page.evaluate(() => ({ ...window.glintStudio.camera }));
  const viewerBefore = await objectEdges(viewer, 'x');
  const rowBefore = await objectEdges(s, 'x');
  const colBefore = await objectEdges(s, 'y');
  const box = await s.box('#model-view');
  const framePerCss = rowBefore.height / box.height;  // frame pixels per CSS pixel
  // A world unit at the target's depth, in CSS pixels of the view (core/camera.h).
  const cssPerWorld = box.height / (2 * camera0.distance * Math.tan((camera0.fovY * Math.PI) / 360));
  t.log(`camera ${JSON.stringify(camera0)}; frame ${rowBefore.width}x${rowBefore.height} shown at ${box.width.toFixed(0)}x${box.height.toFixed(0)}; the sphere spans ${rowBefore.first}..${rowBefore.last} of the middle row`);
  assert(sameTarget(camera0.target, [0, 0, 0]), `the page starts looking at ${JSON.stringify(camera0.target)}, not the origin`);
  // Shift+drag from the middle (where the origin, the target, is) 80 CSS pixels to the right.
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2, dx = 80;
  await s.page.keyboard.down('Shift');
  await s.page.mouse.move(cx, cy);
  await s.page.mouse.down();
  await s.page.mouse.move(cx + dx, cy, { steps: 8 });
  await s.page.mouse.up();
  await s.page.keyboard.up('Shift');
  await waitUntil(() => Math.abs(lastViewCamera(s)?.target?.[0] ?? 0) > 0, { timeout: 5000, what: 'a view message with a target after Shift+drag' });
  const panned = lastViewCamera(s);
  await sleep(200);
  await s.settle('#model-view', v0);
  const rowPanned = await objectEdges(s, 'x');
  const wantTarget = [-dx / cssPerWorld, 0, 0];
  const offset = (dx * framePerCss) / (rowBefore.height / (2 * camera0.distance * Math.tan((camera0.fovY * Math.PI) / 360)));
  const want = sphereEdges({ offset, depth: camera0.distance, fovY: camera0.fovY, height: rowBefore.height, centre: rowBefore.width / 2 });
  const wantBefore = sphereEdges({ offset: 0, depth: camera0.distance, fovY: camera0.fovY, height: rowBefore.height, centre: rowBefore.width / 2 });
  t.log(`Shift+drag ${dx} px: target ${JSON.stringify(panned.target)} (want ${JSON.stringify(wantTarget)}); the sphere spans ${rowPanned.first}..${rowPanned.last}, want ${want.first.toFixed(1)}..${want.last.toFixed(1)} (unpanned: ${wantBefore.first.toFixed(1)}..${wantBefore.last.toFixed(1)}, measured ${rowBefore.first}..${rowBefore.last})`);
  assert(panned.yaw === camera0.yaw && panned.pitch === camera0.pitch && panned.distance === camera0.distance, `Shift+drag orbited: ${JSON.stringify(panned)}`);
  assert(sameTarget(panned.target, wantTarget, 1e-6), `Shift+drag moved the target to ${JSON.stringify(panned.target)}, not ${JSON.stringify(wantTarget)}`);
  // The origin was under the pointer and stays under it: the outline is where the sphere seen
  // with its centre under the pointer has it, within 2 frame pixels (measured against the
  // unpanned picture's own offset from the formula, the mesh's facets and the pixel grid).
  for (const k of ['first', 'last']) {
    const moved = rowPanned[k] - rowBefore[k], wantMoved = want[k] - wantBefore[k];
    assert(Math.abs(moved - wantMoved) <= 2, `the sphere's ${k} edge moved ${moved} frame pixels, not ${wantMoved.toFixed(1)}: the grabbed point left the pointer`);
  }
  await s.shot('panned right by Shift+drag');
  // The viewer's page has its own view: no pan there.
  await sleep(300);
  const viewerAfter = await objectEdges(viewer, 'x');
  const viewerCamera = lastViewCamera(viewer);
  t.log(`the viewer: ${JSON.stringify(viewerCamera)}, sphere ${viewerAfter.first}..${viewerAfter.last} (before ${viewerBefore.first}..${viewerBefore.last})`);
  assert(sameTarget(viewerCamera?.target, [0, 0, 0]) && viewerAfter.first === viewerBefore.first && viewerAfter.last === viewerBefore.last,
    'the viewer\'s view moved when the editor panned');
  // The middle button pans too: back left and down by 40; the picture moves down with it.
  await s.page.mouse.move(cx + dx, cy);
  await s.page.mouse.down({ button: 'middle' });
  await s.page.mouse.move(cx, cy + 40, { steps: 8 });
  await s.page.mouse.up({ button: 'middle' });
  await waitUntil(() => Math.abs(lastViewCamera(s)?.target?.[1] ?? 0) > 0, { timeout: 5000, what: 'a view message after the middle-button drag' });
  const middle = lastViewCamera(s);
  await sleep(200);
  await s.settle('#model-view', v0);
  const colDown = await objectEdges(s, 'y', rowBefore.width / 2);
  const wantDown = sphereEdges({ offset: 40 / cssPerWorld, depth: camera0.distance, fovY: camera0.fovY, height: rowBefore.height, centre: rowBefore.height / 2 });
  const wantUp = sphereEdges({ offset: 0, depth: camera0.distance, fovY: camera0.fovY, height: rowBefore.height, centre: rowBefore.height / 2 });
  t.log(`middle-drag back and down 40 px: target ${JSON.stringify(middle.target)}; the sphere spans rows ${colDown.first}..${colDown.last}, want ${wantDown.first.toFixed(1)}..${wantDown.last.toFixed(1)} (unpanned: ${wantUp.first.toFixed(1)}..${wantUp.last.toFixed(1)}, measured ${colBefore.first}..${colBefore.last})`);
  assert(sameTarget(middle.target, [0, 40 / cssPerWorld, 0], 1e-6), `the middle button moved the target to ${JSON.stringify(middle.target)}`);
  for (const k of ['first', 'last'])
    assert(Math.abs(colDown[k] - colBefore[k] - (wantDown[k] - wantUp[k])) <= 2, `after the middle-button drag the sphere's ${k} row is ${colDown[k]}, ${colBefore[k]} unpanned: not ${(wantDown[k] - wantUp[k]).toFixed(1)} further`);
  await s.shot('panned down by the middle button');
  // Shift+ArrowRight: the picture moves right by 5% of the view's height.
  await s.page.locator('#model-view').focus();
  await s.page.keyboard.press('Shift+ArrowRight');
  await waitUntil(() => (lastViewCamera(s)?.target?.[0] ?? 0) < -1e-3, { timeout: 5000, what: 'a view message after Shift+ArrowRight' });
  const keyed = lastViewCamera(s);
  t.log(`Shift+ArrowRight: target ${JSON.stringify(keyed.target)}`);
  assert(sameTarget(keyed.target, [-(0.05 * box.height) / cssPerWorld, middle.target[1], 0], 1e-6) && keyed.yaw === camera0.yaw,
    `Shift+ArrowRight set the camera to ${JSON.stringify(keyed)}`);
  // Save view: the target goes to the document; Reset view comes back to it after another pan.
  let from = s.sent.length;
  await s.page.locator('#camera-save').click();
  const saved = await nextAck(s, from, { kind: 'set-camera' });
  const doc = await env.server.doc(d.id, d.edit_token);
  t.log(`Save view: ${JSON.stringify(saved.op.camera)}; the document's camera ${JSON.stringify(doc.document.scene.camera)}`);
  assert(sameTarget(saved.op.camera.target, keyed.target) && sameTarget(doc.document.scene.camera.target, keyed.target),
    'Save view did not give the document this view\'s target');
  // A preview of the version before is drawn with the same (panned) camera: the sphere where the
  // live view has it.
  const live = await objectEdges(s, 'x', rowBefore.height / 2 + 40 * framePerCss);
  await s.page.evaluate((v) => window.glintStudio.history.preview(v), saved.ack.version - 1);
  await s.page.waitForSelector('#history-preview[data-state=shown]', { timeout: 10000, state: 'attached' });
  const preview = await objectEdges(s, 'x', rowBefore.height / 2 + 40 * framePerCss, '#history-preview');
  const src = await s.page.evaluate(() => window.glintStudio.history.viewQuery(...window.glintStudio.frameSize()));
  t.log(`the preview of version ${saved.ack.version - 1} (${src}): the sphere spans ${preview.first}..${preview.last}, the live view ${live.first}..${live.last}`);
  assert(/camera=(-?[\d.]+,){6}-?[\d.]+&/.test(src), `the preview asked for camera=${src}: no target`);
  assert(Math.abs(preview.first - live.first) <= 1 && Math.abs(preview.last - live.last) <= 1, 'the preview is not panned as the view is');
  await s.shot('a preview of the panned view');
  await s.page.keyboard.press('Escape');
  await s.page.locator('#model-view').focus();
  for (let k = 0; k < 3; k++) await s.page.keyboard.press('Shift+ArrowUp');
  await waitUntil(() => !sameTarget(lastViewCamera(s)?.target, keyed.target), { timeout: 5000, what: 'a pan after Save view' });
  await s.page.locator('#camera-reset').click();
  await waitUntil(() => sameTarget(lastViewCamera(s)?.target, keyed.target), { timeout: 5000, what: 'Reset view to the saved target' });
  // Frame: the origin in the middle again.
  await s.page.locator('#camera-frame').click();
  await waitUntil(() => sameTarget(lastViewCamera(s)?.target, [0, 0, 0], 0), { timeout: 5000, what: 'Frame to look at the origin' });
  await sleep(200);
  await s.settle('#model-view', saved.ack.version);
  const framed = await objectEdges(s, 'x');
  t.log(`Frame: ${JSON.stringify(lastViewCamera(s))}; the sphere spans ${framed.first}..${framed.last} of ${framed.width}`);
  assert(Math.abs(framed.first + framed.last - (framed.width - 1)) <= 2, 'after Frame the sphere is not in the middle of the view');
  await s.shot('framed');
});

// ---- the turntable ------------------------------------------------------------------------------

/**
 * The turntable dialog's picture, decoded in the page (ImageDecoder, from the same object URL the
 * image shows): its frame count, whether it is animated, each frame's size, and the mean absolute
 * difference (0 to 255) between its first frame and the one half a turn later.
 */
const turntablePicture = (s) => s.page.evaluate(async () => {
  const dialog = document.getElementById('turntable-dialog');
  const image = document.getElementById('turntable-image');
  const blob = await (await fetch(image.src)).blob();
  const decoder = new ImageDecoder({ data: await blob.arrayBuffer(), type: blob.type || 'image/webp' });
  await decoder.tracks.ready;
  await decoder.completed;
  const track = decoder.tracks.selectedTrack;
  const pixels = async (index) => {
    const { image: frame } = await decoder.decode({ frameIndex: index });
    const canvas = new OffscreenCanvas(frame.displayWidth, frame.displayHeight);
    const ctx = canvas.getContext('2d');
    ctx.drawImage(frame, 0, 0);
    const size = [frame.displayWidth, frame.displayHeight];
    frame.close();
    return { size, data: ctx.getImageData(0, 0, size[0], size[1]).data };
  };
  const first = await pixels(0), half = await pixels(Math.floor(track.frameCount / 2));
  let diff = 0;
  for (let i = 0; i < first.data.length; ++i) diff += Math.abs(first.data[i] - half.data[i]);
  return {
    type: blob.type, frames: track.frameCount, animated: track.animated, sizes: [first.size, half.size],
    change: diff / first.data.length, shown: [image.naturalWidth, image.naturalHeight], visible: !image.hidden && image.complete,
    download: { href: document.getElementById('turntable-download').href === image.src, name: document.getElementById('turntable-download').download },
    asked: { ...dialog.dataset }, open: dialog.open, status: document.getElementById('turntable-status').textContent,
  };
});

/** The `get` of every render job the page submits (POST /api/jobs), as it goes. */
function watchJobs(s) {
  const gets = [];
  s.page.on('request', (r) => {
    if (r.method() === 'POST' && new URL(r.url()).pathname === '/api/jobs') gets.push(JSON.parse(r.postData() ?? '{}').get);
  });
  return gets;
}

runner.test('turntable: a dialog plays the server\'s animation of the page\'s version (camera or light orbit, the frames asked for, at the 3D view\'s size capped), downloads it, closes on Escape; a viewer too; errors in words', async (t) => {
  const d = await env.server.newDoc('fig7-trefoil', 'turntable');
  const s = await open(t, d, 'ann', { viewport: { width: 1280, height: 800 } });
  const viewer = await Studio.open(t, env.browser, env.server, { doc: d.id, token: d.view_token, label: 'viewer', viewport: { width: 1280, height: 800 }, name: 'viewer' });
  await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
  // An edit first, so that the version asked for is not one any other default would give.
  const posted = await env.server.postOps(d.id, d.edit_token, { kind: 'set-diffuse', color: [0.05, 0.1, 0.3] });
  await s.waitVersion(posted.version);
  const version = await s.version();
  const jobs = watchJobs(s);
  assert(await s.page.locator('#turntable').count() === 1, 'the 3D view\'s camera tools have no Turntable button');
  await s.page.locator('#turntable').click();
  await s.page.waitForFunction(() => document.getElementById('turntable-dialog')?.open, null, { timeout: 5000 });
  // A turn of 24 frames (not the default 36: the count is the one asked for).
  await s.page.locator('#turntable-frames').selectOption('24');
  await s.page.waitForFunction(() => { const d = document.getElementById('turntable-dialog'); return d.dataset.state === 'shown' && d.dataset.frames === '24'; }, null, { timeout: 60000 });
  const frame = await s.page.evaluate(() => window.glintStudio.frameSize());
  const scale = Math.min(1, 512 / Math.max(...frame));
  const want = frame.map((v) => Math.max(16, Math.round(v * scale)));
  const camera = await turntablePicture(s);
  t.log(`3D view frames ${frame.join('x')}, turntable asked ${want.join('x')}; jobs ${JSON.stringify(jobs)}; decoded ${JSON.stringify({ ...camera, asked: undefined })}; dialog ${JSON.stringify(camera.asked)}`);
  assert(jobs.length >= 1 && jobs.every((g) => g.startsWith(`/api/docs/${d.id}/turntable?`)), `the dialog submitted ${JSON.stringify(jobs)}, not turntable jobs`);
  const last = new URLSearchParams(jobs.at(-1).split('?')[1]);
  assert(last.get('version') === String(version), `the job asked for version ${last.get('version')}, the page shows ${version}`);
  assert(last.get('orbit') === 'camera' && last.get('frames') === '24' && last.get('size') === want.join('x'), `the job asked for ${jobs.at(-1)}`);
  assert(camera.type === 'image/webp' && camera.animated && camera.frames === 24, `the picture is ${camera.type}, animated ${camera.animated}, ${camera.frames} frames: not a 24-frame animation`);
  assert(camera.sizes.every(([w, h]) => w === want[0] && h === want[1]) && camera.shown[0] === want[0] && camera.shown[1] === want[1],
    `the frames are ${JSON.stringify(camera.sizes)} (shown ${camera.shown}), not ${want.join('x')}`);
  assert(camera.change > 0.5, `the first frame and the one half a turn later differ by ${camera.change.toFixed(2)} on average: no turn`);
  assert(camera.visible && camera.asked.version === String(version) && camera.status.includes(`Version ${version}`), `the dialog shows ${JSON.stringify(camera.asked)}: ${camera.status}`);
  assert(camera.download.href && camera.download.name.endsWith('.webp'), `the download link is ${JSON.stringify(camera.download)}`);
  await s.shot('turntable, camera orbit');
  await axeScan(t, s.page, 'turntable dialog');
  // The light orbits instead: a new job for the same version.
  const before = jobs.length;
  await s.page.locator('#turntable-orbit-light').click();
  await s.page.waitForFunction(() => { const d = document.getElementById('turntable-dialog'); return d.dataset.state === 'shown' && d.dataset.orbit === 'light'; }, null, { timeout: 60000 });
  const light = await turntablePicture(s);
  t.log(`light orbit: jobs ${JSON.stringify(jobs.slice(before))}; ${light.frames} frames of ${JSON.stringify(light.sizes[0])}, change ${light.change.toFixed(2)}`);
  assert(jobs.length > before && /[?&]orbit=light(&|$)/.test(jobs.at(-1)) && jobs.at(-1).includes(`version=${version}`), `Light orbits asked for ${JSON.stringify(jobs.slice(before))}`);
  assert(light.frames === 24 && light.animated && light.change > 0.5, `the light's turntable is ${light.frames} frames, change ${light.change}`);
  assert(await s.page.locator('#turntable-orbit-light').getAttribute('aria-pressed') === 'true', 'Light orbits is not shown pressed');
  await s.shot('turntable, light orbit');
  // Escape closes it.
  await s.page.keyboard.press('Escape');
  await s.page.waitForFunction(() => !document.getElementById('turntable-dialog').open, null, { timeout: 3000 });
  // A viewer has the button and the dialog too (a job takes the view token).
  await viewer.page.waitForFunction(() => document.body.dataset.role === 'view', null, { timeout: 10000 });
  const viewerJobs = watchJobs(viewer);
  await viewer.page.locator('#turntable').click();
  await viewer.page.waitForFunction(() => document.getElementById('turntable-dialog').dataset.state === 'shown', null, { timeout: 60000 });
  const seen = await turntablePicture(viewer);
  const viewerVersion = await viewer.version();
  const viewerFrame = await viewer.page.evaluate(() => window.glintStudio.frameSize());
  const viewerWant = viewerFrame.map((v) => Math.max(16, Math.round(v * Math.min(1, 512 / Math.max(...viewerFrame)))));
  t.log(`the viewer: 3D view frames ${viewerFrame.join('x')}, jobs ${JSON.stringify(viewerJobs)}, ${seen.frames} frames of ${JSON.stringify(seen.sizes[0])}, version ${seen.asked.version} (page ${viewerVersion})`);
  assert(seen.frames === 36 && seen.animated && viewerJobs.at(-1)?.includes(`version=${viewerVersion}`), `the viewer's turntable: ${seen.frames} frames, jobs ${JSON.stringify(viewerJobs)}`);
  assert(seen.sizes.every(([w, h]) => w === viewerWant[0] && h === viewerWant[1]), `the viewer's frames are ${JSON.stringify(seen.sizes)}, not ${viewerWant.join('x')}`);
  await viewer.shot('turntable for a viewer');
  await viewer.page.keyboard.press('Escape');
  await viewer.page.waitForFunction(() => !document.getElementById('turntable-dialog').open, null, { timeout: 3000 });
  // A refusal is said in words (here: this token's render jobs are full).
  await viewer.page.route('**/api/jobs', (route) => route.request().method() === 'POST'
    ? route.fulfill({ status: 429, contentType: 'application/json', body: JSON.stringify({ error: { code: 'rate-limited', message: 'this token already has 4 jobs queued or running', pointer: '' } }) })
    : route.continue());
  await viewer.page.locator('#turntable').click();
  await viewer.page.waitForFunction(() => document.getElementById('turntable-dialog').dataset.state === 'failed', null, { timeout: 10000 });
  const refused = await viewer.page.evaluate(() => ({ status: document.getElementById('turntable-status').textContent, image: !document.getElementById('turntable-image').hidden }));
  t.log(`a refused job: "${refused.status}"`);
  assert(refused.status.startsWith('No turntable: the server is still drawing your other renders') && !refused.image, `a refused job shows "${refused.status}" (image shown: ${refused.image})`);
  await viewer.shot('turntable refused');
});

process.exitCode = await runner.run();
