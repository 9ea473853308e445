// The studio as an artist's tool (issue 13), against a real `glint serve` on free loopback ports:
// every area of the paper's Figure 3 on screen at common window sizes with a fixed top bar, panes
// that keep the sizes they were given, the wheel scrolling panels unless a canvas uses it,
// gradients that stay objects until the next one, the light's and the blend weights' numbers,
// erasing and clearing a layer, names and colours of people, keyboard operation of every canvas
// and an axe-core scan, and errors in plain words. Screenshots of every step go to
// ARTIFACTS/comfort/TEST/.
//
//   node tests/web/comfort.test.mjs --glint build/cli/glint [--source .] [--artifacts DIR]
//                                   [--only REGEX] [--keep]
import path from 'node:path';

import { Studio, assert, sleep, studioSuite, waitUntil } from './harness.mjs';
import {
  VIEWPORT, areaReport, axeScan, chooseTool, layerToFrac, nextAck, planeExtent, planeToFrac, polarStroke, SKETCH_R,
} from './common.mjs';

const { args, runner, env } = studioSuite('comfort');

async function openEditor(t, example, { label = 'editor', viewport = VIEWPORT, doc = null, context = null } = {}) {
  const d = doc ?? await env.server.newDoc(example, `${t.name.slice(0, 60)} (${label})`);
  const s = await Studio.open(t, env.browser, env.server, { doc: d.id, token: d.edit_token, label, viewport, name: label });
  await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
  void context;
  return { d, s };
}

const SIZES = [[1280, 800], [1600, 1000], [1920, 1080]];

// ---- layout ------------------------------------------------------------------------------------

runner.test('layout: the five areas of Figure 3 on screen at 1280x800, 1600x1000 and 1920x1080', async (t) => {
  const d = await env.server.newDoc('fig10-colours', 'layout');
  for (const [width, height] of SIZES) {
    const { s } = await openEditor(t, null, { doc: d, label: `${width}x${height}`, viewport: { width, height } });
    await s.settle('#model-view', await s.version());
    await sleep(300);
    await s.shot('whole studio');
    const rep = await areaReport(s.page);
    t.writeJSON(`areas-${width}x${height}.json`, rep);
    for (const a of rep.areas) {
      t.log(`${width}x${height} ${a.name}: ${a.missing ? 'missing' : `${a.w}x${a.h} at (${a.x}, ${a.y})${a.inWindow ? '' : ' OUTSIDE the window'}${a.covered ? `, ${a.covered} of 5 points covered or scrolled away` : ''}`}`);
      t.check(!a.missing && a.inWindow && a.covered === 0, `${width}x${height}: ${a.name} (${a.sel}) is cut off: ${JSON.stringify(a)}`);
    }
    // Canvases big enough to draw on: the smallest square at 1280x800 is the benchmark.
    for (const a of rep.areas.filter((x) => x.sel.includes('canvas') || x.sel.includes('view') || x.sel.includes('widget')))
      t.check(Math.min(a.w, a.h) >= 150, `${width}x${height}: ${a.name} is only ${a.w}x${a.h}`);
    t.check(rep.scroll <= 0, `${width}x${height}: the page scrolls by ${rep.scroll} px`);
    if (width === 1280) {
      // The areas keep their size while the artist works: a fit's residual, a pick's readout, a
      // new colour among the swatches never move a canvas under the pen.
      const sizes = () => s.page.evaluate((sels) => sels.map((sel) => { const r = document.querySelector(sel).getBoundingClientRect(); return [sel, Math.round(r.x), Math.round(r.y), Math.round(r.width), Math.round(r.height)].join(' '); }),
        ['#shape-canvas', '#colour-canvas', '#model-view', '#plane-view', '#light-widget']);
      const before = await sizes();
      await chooseTool(s, '#shape-tools', 'sketch');
      const E = await planeExtent(s);
      const pts = polarStroke(SKETCH_R, 0, 2 * Math.PI, 40).map(planeToFrac(E));
      pts.push(pts[0]);
      let from = s.sent.length;
      await s.stroke('#shape-canvas', pts, { steps: 1 });
      await nextAck(s, from, { kind: 'sketch-fit' });
      const m = await s.box('#model-view');
      await s.page.mouse.click(m.x + m.width * 0.5, m.y + m.height * 0.45);
      await waitUntil(() => s.receivedOfType('pick').length > 0, { timeout: 10000, what: 'a pick' });
      await chooseTool(s, '#colour-tools', 'brush');
      await s.page.locator('#brush-color').fill('#12ab34');
      from = s.sent.length;
      await s.stroke('#colour-canvas', [[0.2, 0.5], [0.3, 0.5]].map(layerToFrac), { steps: 2 });
      await nextAck(s, from, { kind: 'brush-stroke' });
      await sleep(600);
      const after = await sizes();
      t.log(`1280x800 canvases before ${JSON.stringify(before)}, after a sketch, a pick and a brush ${JSON.stringify(after)}`);
      t.check(JSON.stringify(before) === JSON.stringify(after), `a canvas moved or changed size while working: ${JSON.stringify({ before, after })}`);
      await s.shot('after working');
    }
    await s.close();
  }
});

// The top bar is one line at the smallest size, however many people are in the document and
// however long the document's name: a second line would take the height from every area below.
runner.test('the top bar stays one line at 1280x800 with four people and a long name, and every canvas keeps 150 px', async (t) => {
  const d = await env.server.newDoc('fig10-colours', 'A rather long document name for the shot 12 review of the car paint');
  const people = [];
  for (const name of ['Alexandra Montgomery', 'Bartholomew Fitzgerald', 'Cy', 'Dominique de la Fontaine']) {
    const { s } = await openEditor(t, null, { doc: d, label: name, viewport: { width: 1280, height: 800 } });
    people.push(s);
  }
  const s = people[0];
  await waitUntil(() => s.page.evaluate(() => document.querySelectorAll('#presence > *').length >= 4), { timeout: 15000, what: 'four people in the presence list' });
  await s.settle('#model-view', await s.version());
  await sleep(300);
  await s.shot('four people');
  const bar = await s.page.evaluate(() => {
    const b = document.getElementById('topbar').getBoundingClientRect();
    const rows = new Set();
    for (const e of document.getElementById('topbar').children) {
      const r = e.getBoundingClientRect();
      if (r.width > 0 && r.height > 0 && getComputedStyle(e).visibility !== 'hidden') rows.add(Math.round(r.top + r.height / 2));
    }
    return { height: Math.round(b.height), centres: [...rows].sort((x, y) => x - y), overflow: document.getElementById('topbar').scrollWidth - document.getElementById('topbar').clientWidth };
  });
  t.log(`top bar ${bar.height} px high; its items' vertical centres ${JSON.stringify(bar.centres)}; horizontal overflow ${bar.overflow} px`);
  t.check(bar.centres.at(-1) - bar.centres[0] <= 4, `the top bar wraps onto another line: its items' centres are at ${JSON.stringify(bar.centres)}`);
  t.check(bar.overflow <= 0, `the top bar's items run ${bar.overflow} px past its right edge`);
  // Four people fit: each chip whole inside the people's row, none scrolled out of sight.
  const chips = await s.page.evaluate(() => {
    const row = document.getElementById('presence').getBoundingClientRect();
    return [...document.querySelectorAll('#presence .avatar')].map((c) => {
      const r = c.getBoundingClientRect();
      return { name: c.title.split(' (')[0], whole: r.left >= row.left - 0.5 && r.right <= row.right + 0.5, label: c.textContent };
    });
  });
  t.log(`chips: ${chips.map((c) => `${c.name}${c.whole ? '' : ' (CUT)'}`).join(', ')}`);
  t.check(chips.length === 4 && chips.every((c) => c.whole), `not every person's chip is whole in the top bar: ${JSON.stringify(chips)}`);
  const rep = await areaReport(s.page);
  for (const a of rep.areas) {
    t.check(!a.missing && a.inWindow && a.covered === 0, `${a.name} (${a.sel}) is cut off: ${JSON.stringify(a)}`);
    if (a.sel.includes('canvas') || a.sel.includes('view') || a.sel.includes('widget'))
      t.check(Math.min(a.w, a.h) >= 150, `${a.name} is only ${a.w}x${a.h} with four people present`);
  }
  // What a narrow bar leaves out stays within reach: the name field and the title say it whole.
  const title = await s.page.locator('#doc-title').getAttribute('title');
  t.check(title && title.includes('car paint'), `the shortened title does not carry the whole name (title attribute ${JSON.stringify(title)})`);
  for (const p of people) await p.close();
});

runner.test('the top bar stays; the wheel scrolls panels unless a canvas uses it, and the canvas says so', async (t) => {
  const { s } = await openEditor(t, 'default', { viewport: { width: 1280, height: 800 } });
  const bar0 = await s.box('#topbar');
  // The wheel over the colour tools: the page does not move (only the panel may scroll).
  const tools = await s.box('#colour-tools');
  await s.page.mouse.move(tools.x + tools.width / 2, tools.y + 10);
  await s.page.mouse.wheel(0, 600);
  await sleep(300);
  const bar1 = await s.box('#topbar');
  const scrollY = await s.page.evaluate(() => window.scrollY);
  t.log(`top bar at y ${bar0.y} before the wheel, ${bar1.y} after; window scrollY ${scrollY}`);
  assert(bar1.y === 0 && scrollY === 0, `the top bar scrolled away (y ${bar1.y}, scrollY ${scrollY})`);
  // The shape canvas with the sketch tool takes no wheel: no scale-curve is sent, the event goes on.
  await chooseTool(s, '#shape-tools', 'sketch');
  const from = s.sent.length;
  const prevented = await s.page.evaluate(() => {
    const e = new WheelEvent('wheel', { deltaY: 120, bubbles: true, cancelable: true });
    document.getElementById('shape-canvas').dispatchEvent(e);
    return e.defaultPrevented;
  });
  await sleep(400);
  const scaled = s.sent.slice(from).filter((e) => e.msg.type === 'op' && e.msg.op?.kind === 'scale-curve').length;
  t.log(`wheel over the shape canvas (sketch tool): default prevented ${prevented}, scale-curve ops ${scaled}`);
  assert(!prevented && scaled === 0, 'the wheel over the shape canvas with the sketch tool still scales the curve instead of scrolling');
  // With Edit points it scales the curve, and the canvas's hint says what the wheel does.
  await chooseTool(s, '#shape-tools', 'edit');
  const c = await s.box('#shape-canvas');
  await s.page.mouse.move(c.x + c.width / 2, c.y + c.height / 2);
  const from2 = s.sent.length;
  await s.page.mouse.wheel(0, -100);
  await nextAck(s, from2, { kind: 'scale-curve' });
  for (const sel of ['#shape-canvas', '#model-view', '#colour-canvas', '#plane-view']) {
    const title = (await s.attr(sel, 'title')) ?? '';
    t.log(`${sel} title: ${title}`);
    assert(/wheel/i.test(title), `${sel} does not say on hover what the wheel does over it`);
  }
});

runner.test('panes: dragging a splitter resizes them, and a reload keeps the sizes', async (t) => {
  const { s } = await openEditor(t, 'default', { viewport: { width: 1600, height: 1000 } });
  const left0 = await s.box('#left-column').catch(() => null);
  assert(left0, 'the studio has no #left-column pane');
  const bar = await s.box('#split-left-width');
  await s.page.mouse.move(bar.x + bar.width / 2, bar.y + bar.height / 2);
  await s.page.mouse.down();
  await s.page.mouse.move(bar.x + bar.width / 2 + 90, bar.y + bar.height / 2, { steps: 5 });
  await s.page.mouse.up();
  const left1 = await s.box('#left-column');
  const shape0 = await s.box('#shape-panel');
  const split = await s.box('#split-left');
  await s.page.mouse.move(split.x + split.width / 2, split.y + split.height / 2);
  await s.page.mouse.down();
  await s.page.mouse.move(split.x + split.width / 2, split.y + split.height / 2 - 80, { steps: 5 });
  await s.page.mouse.up();
  const shape1 = await s.box('#shape-panel');
  t.log(`left column ${left0.width} -> ${left1.width} px; shape panel ${shape0.height} -> ${shape1.height} px`);
  assert(Math.abs(left1.width - left0.width - 90) < 6, `the left column is ${left1.width} px after dragging its splitter 90 px from ${left0.width}`);
  assert(Math.abs(shape0.height - shape1.height - 80) < 8, `the shape panel is ${shape1.height} px after dragging the split up 80 px from ${shape0.height}`);
  await s.shot('resized');
  await s.page.reload({ waitUntil: 'load' });
  await s.waitConnected();
  await sleep(300);
  const left2 = await s.box('#left-column');
  const shape2 = await s.box('#shape-panel');
  t.log(`after a reload: left column ${left2.width} px, shape panel ${shape2.height} px`);
  assert(Math.abs(left2.width - left1.width) < 2 && Math.abs(shape2.height - shape1.height) < 3, 'a reload lost the pane sizes');
  // From the keyboard: a focused splitter moves with the arrow keys.
  await s.page.locator('#split-left-width').focus();
  await s.page.keyboard.press('ArrowLeft');
  const left3 = await s.box('#left-column');
  assert(left3.width < left2.width - 10, `ArrowLeft on the focused splitter left the column at ${left3.width} px`);
  await s.shot('after-reload');
});

// ---- gradients as objects ------------------------------------------------------------------------

/** The ops a live drag sent since `from`, once every one is answered (the last: where it ended). */
async function lastOfDrag(s, from) {
  await nextAck(s, from, { kind: 'gradient' });
  // Every op sent answered, and still so a while later: the drag's stream sends its last
  // position only once the op in flight is answered (and at most every 20 ms), so a moment when
  // all sent ops are answered may come before the last one is sent.
  const allAnswered = () => {
    const seqs = s.sent.slice(from).map((e) => e.msg).filter((m) => m.type === 'op').map((m) => m.seq);
    const answered = new Set(s.received.filter((e) => e.msg.type === 'ack' || e.msg.type === 'reject').map((e) => e.msg.seq));
    return seqs.every((q) => answered.has(q)) ? seqs.length : -1;
  };
  await waitUntil(async () => {
    const n = allAnswered();
    if (n < 0) return false;
    await sleep(250);
    if (allAnswered() !== n) return false;
    return true;
  }, { timeout: 10000, what: 'the answers to the handle drag\'s revisions' });
  // ... and the page has taken in the last one (its version shown).
  const ops = s.sent.slice(from).map((e) => e.msg).filter((m) => m.type === 'op');
  const last = s.received.find((e) => e.msg.type === 'ack' && e.msg.seq === ops.at(-1).seq);
  if (last) await s.waitVersion(last.msg.version);
  return ops;
}

/** Places a gradient by dragging over the colour area from layer point a to b. */
async function dragGradient(s, a, b) {
  const pts = [];
  for (let k = 0; k <= 8; k++) pts.push([a[0] + ((b[0] - a[0]) * k) / 8, a[1] + ((b[1] - a[1]) * k) / 8]);
  const from = s.sent.length;
  await s.stroke('#colour-canvas', pts.map(layerToFrac), { steps: 2 });
  return nextAck(s, from, { kind: 'gradient' });
}

const opsSince = (s, from) => s.sent.slice(from).map((e) => e.msg).filter((m) => m.type === 'op' || m.type === 'undo' || m.type === 'redo');

runner.test('a placed gradient stays an object: the next gradient\'s settings never touch it, its own controls and handles edit it in one op', async (t) => {
  const { d, s } = await openEditor(t, 'default', { viewport: { width: 1600, height: 1000 } });
  await s.page.locator('#colour-tools [data-layer=color]').click();
  await chooseTool(s, '#colour-tools', 'gradient');
  await s.page.locator('#gradient-kind').selectOption('angular');
  const first = await dragGradient(s, [0.3, 0.3], [0.7, 0.6]);
  t.log(`placed: ${first.op.gradient} at version ${first.ack.version}`);
  const layer0 = JSON.stringify((await env.server.doc(d.id, d.view_token)).document.highlight.configs[0].color);
  // Preparing the next gradient: kind, colours, a middle stop. Nothing is sent, nothing changes.
  // While a gradient is placed its settings are folded into one button, which opens them.
  let from = s.sent.length;
  assert(!(await s.page.locator('#gradient-kind').isVisible()), 'the next gradient\'s settings take room while a gradient is placed');
  await s.page.locator('#gradient-next-toggle').click();
  await s.page.locator('#gradient-kind').selectOption('linear');
  await s.page.locator('#gradient-from').fill('#00ff00');
  await s.page.locator('#gradient-mid-on').check();
  await s.page.locator('#gradient-to').fill('#0000ff');
  await sleep(800);
  const sentWhilePreparing = opsSince(s, from);
  const layer1 = JSON.stringify((await env.server.doc(d.id, d.view_token)).document.highlight.configs[0].color);
  t.log(`while preparing the next gradient the page sent ${JSON.stringify(sentWhilePreparing.map((m) => m.type === 'op' ? m.op.kind : m.type))}`);
  assert(sentWhilePreparing.length === 0, `preparing the next gradient rewrote the placed one: ${JSON.stringify(sentWhilePreparing.map((m) => m.type === 'op' ? `${m.op.kind}:${m.op.gradient}` : m.type))}`);
  assert(layer0 === layer1, 'the placed gradient changed while the next one was being prepared');
  // The placed gradient's own controls: its kind, in one op (full opacity: no undo needed).
  assert(await s.page.locator('#gradient-placed').isVisible(), 'the placed gradient shows no controls of its own');
  assert(await s.page.locator('#placed-kind').inputValue() === 'angular', 'the placed gradient\'s kind control does not show its kind');
  from = s.sent.length;
  const v0 = await s.version();
  await s.page.locator('#placed-kind').selectOption('radial');
  const revised = await nextAck(s, from, { kind: 'gradient' });
  await sleep(300);
  const revOps = opsSince(s, from);
  t.log(`revising the kind sent ${JSON.stringify(revOps.map((m) => m.type === 'op' ? `${m.op.kind}:${m.op.gradient}` : m.type))}; version ${v0} -> ${await s.version()}`);
  assert(revised.op.gradient === 'radial' && JSON.stringify(revised.op.start) === JSON.stringify(first.op.start), `the revision is ${JSON.stringify(revised.op)}`);
  assert(revOps.length === 1 && (await s.version()) === v0 + 1, `a tweak of the placed gradient cost ${revOps.length} messages and ${(await s.version()) - v0} versions`);
  await s.shot('placed-revised');
  // Its end handle: dragged to a new place, the gradient follows.
  from = s.sent.length;
  const endFrac = layerToFrac(first.op.end);
  const box = await s.box('#colour-canvas');
  await s.page.mouse.move(box.x + endFrac[0] * box.width, box.y + endFrac[1] * box.height);
  await s.page.mouse.down();
  await s.page.mouse.move(box.x + 0.9 * box.width, box.y + 0.5 * box.height, { steps: 4 });
  await s.page.mouse.up();
  // The drag is live (issue 13: its revisions stream with one drag id, one undo step): the last
  // one sent is where the handle was let go.
  const dragOps = await lastOfDrag(s, from);
  const moved = dragOps.at(-1);
  t.log(`end handle moved: ${dragOps.length} revisions (drag ids ${JSON.stringify([...new Set(dragOps.map((m) => m.drag))])}), end ${JSON.stringify(moved.op.end)}, kind ${moved.op.gradient}`);
  assert(Math.abs(moved.op.end[0] - 0.9) < 0.03 && moved.op.gradient === 'radial', `dragging the end handle sent ${JSON.stringify(moved.op)}`);
  // Ctrl+Z steps back through the revisions, and the gradient stays editable in each earlier form.
  const placedNow = () => s.page.evaluate(() => {
    const p = window.glintStudio.colour.placed;
    return p && { gradient: p.op.gradient, end: p.op.end, kind: document.getElementById('placed-kind').value };
  });
  let v1 = await s.version();
  await s.page.locator('#colour-canvas').focus();
  await s.page.keyboard.press('Control+z');
  await s.waitVersion(v1 + 1);
  await sleep(100);
  const back1 = await placedNow();
  await s.page.keyboard.press('Control+z');
  await s.waitVersion(v1 + 2);
  await sleep(100);
  const back2 = await placedNow();
  t.log(`after one Ctrl+Z the placed gradient is ${JSON.stringify(back1)}; after two ${JSON.stringify(back2)}`);
  assert(back1 && back1.gradient === 'radial' && back1.kind === 'radial' && JSON.stringify(back1.end) === JSON.stringify(first.op.end),
    `one Ctrl+Z after moving the end handle left the placed gradient as ${JSON.stringify(back1)}`);
  assert(back2 && back2.gradient === 'angular' && back2.kind === 'angular', `two Ctrl+Z left the placed gradient as ${JSON.stringify(back2)}`);
  const layerBack = JSON.stringify((await env.server.doc(d.id, d.view_token)).document.highlight.configs[0].color);
  assert(layerBack === layer0, 'two Ctrl+Z did not bring back the layer of the first placement');
  // Enter finishes it; the next drag places a new gradient with the prepared settings.
  await s.page.locator('#colour-canvas').focus();
  await s.page.keyboard.press('Enter');
  assert(!(await s.page.locator('#gradient-placed').isVisible()), 'Enter did not finish the placed gradient');
  from = s.sent.length;
  const next = await dragGradient(s, [0.2, 0.8], [0.8, 0.8]);
  const nextOps = opsSince(s, from);
  t.log(`the next gradient: ${next.op.gradient}, ${next.op.stops.length} stops; messages ${JSON.stringify(nextOps.map((m) => m.type))}`);
  assert(next.op.gradient === 'linear' && next.op.stops.length === 3 && nextOps.length === 1, `the next gradient is ${JSON.stringify(next.op)} after ${nextOps.length} messages`);
  await s.shot('next-gradient');
  // On the plane view: a gradient placed there has its handles there.
  const E = await planeExtent(s);
  const toFrac = planeToFrac(E);
  from = s.sent.length;
  await s.stroke('#plane-view', [[-0.1, 0], [0, 0], [0.1, 0]].map(toFrac), { steps: 3 });
  const onPlane = await nextAck(s, from, { kind: 'gradient' });
  assert(onPlane.op.space === 'plane', `a gradient dragged on the plane view was placed in ${onPlane.op.space}`);
  from = s.sent.length;
  const pb = await s.box('#plane-view');
  const [ex, ey] = toFrac(onPlane.op.end);
  const [tx, ty] = toFrac([0.1, 0.1]);
  await s.page.mouse.move(pb.x + ex * pb.width, pb.y + ey * pb.height);
  await s.page.mouse.down();
  await s.page.mouse.move(pb.x + tx * pb.width, pb.y + ty * pb.height, { steps: 4 });
  await s.page.mouse.up();
  const planeMoved = (await lastOfDrag(s, from)).at(-1);
  t.log(`plane gradient: end ${JSON.stringify(onPlane.op.end)} dragged to ${JSON.stringify(planeMoved.op.end)}; start ${JSON.stringify(planeMoved.op.start)}`);
  assert(planeMoved.op.space === 'plane' && Math.hypot(planeMoved.op.end[0] - 0.1, planeMoved.op.end[1] - 0.1) < 0.02 * E * 2 &&
    JSON.stringify(planeMoved.op.start) === JSON.stringify(onPlane.op.start), `dragging the plane gradient's end handle sent ${JSON.stringify(planeMoved.op)}`);
  await s.shot('plane-gradient');
});

// ---- numbers -----------------------------------------------------------------------------------

runner.test('numbers: the light in degrees, weights at the light and at the picked point, slider values, hex fields, swatches', async (t) => {
  const { s } = await openEditor(t, 'fig10-colours', { viewport: { width: 1600, height: 1000 } });
  await s.settle('#model-view', await s.version());
  const readLight = () => s.page.evaluate(() => ({ text: document.getElementById('light-readout')?.textContent ?? null,
    aria: document.getElementById('light-widget').getAttribute('aria-valuetext'), light: window.glintStudio.light }));
  const l0 = await readLight();
  const deg = (l) => ({ az: ((Math.atan2(l[1], l[0]) * 180) / Math.PI + 360) % 360, el: (Math.asin(l[2]) * 180) / Math.PI });
  t.log(`light ${JSON.stringify(l0)}`);
  assert(l0.text && /azimuth\s+\d+°/.test(l0.text) && /elevation\s+\d+°/.test(l0.text), `the light's direction is not shown in degrees: ${l0.text}`);
  const shown = (text) => ({ az: Number(text.match(/azimuth\s+(-?\d+)/)[1]), el: Number(text.match(/elevation\s+(-?\d+)/)[1]) });
  const want = deg(l0.light);
  assert(Math.abs(shown(l0.text).az - want.az) <= 1 && Math.abs(shown(l0.text).el - want.el) <= 1, `shown ${l0.text}, the light is ${JSON.stringify(want)}`);
  assert(l0.aria && l0.aria.includes('elevation'), 'the light widget exposes no value (aria-valuetext)');
  // Pick a point: its weights beside the weights at the light.
  const m = await s.box('#model-view');
  await s.page.mouse.click(m.x + m.width * 0.5, m.y + m.height * 0.45);
  await waitUntil(() => s.receivedOfType('pick').some((p) => p.hit), { timeout: 15000, what: 'a pick that hit' });
  const pick = s.receivedOfType('pick').filter((p) => p.hit).at(-1);
  await sleep(200);
  const table = await s.page.evaluate(() => ({ pick: JSON.parse(document.getElementById('blend-weights').dataset.pickWeights ?? '[]'),
    text: document.getElementById('blend-weights').textContent }));
  t.log(`pick weights ${JSON.stringify(pick.weights)}; the table shows ${JSON.stringify(table)}`);
  assert(table.pick.length === pick.weights.length && table.pick.every((w, k) => Math.abs(w - pick.weights[k]) < 1e-9), 'the blend weights at the picked point are not shown');
  assert(/at the pick/.test(table.text), 'the weights table does not say which weights are at the pick');
  await s.shot('picked');
  // The light moves: the pick's numbers go at once, and the same point is inspected again.
  const pickText = await s.page.locator('#pick-info').textContent();
  const picks0 = s.sentOfType('pick').length;
  await s.page.locator('#light-widget').focus();
  for (let k = 0; k < 4; k++) await s.page.keyboard.press('ArrowLeft');
  const after = await s.page.locator('#pick-info').textContent();
  const l1 = await readLight();
  t.log(`after the light moved: ${l1.text}; pick readout ${JSON.stringify(after.slice(0, 80))}`);
  assert(after !== pickText, 'the pick readout stayed after the light moved');
  assert(l1.text !== l0.text, 'the light readout did not follow the light');
  await waitUntil(() => s.sentOfType('pick').length > picks0, { timeout: 5000, what: 'the point picked again under the new light' });
  // Slider values beside the sliders.
  const values = await s.page.evaluate(() => [...document.querySelectorAll('#colour-tools output')].map((o) => ({ for: o.htmlFor.value, text: o.textContent })));
  t.log(`slider values: ${JSON.stringify(values)}`);
  for (const id of ['brush-size', 'brush-hardness', 'brush-opacity']) assert(values.some((v) => v.for === id && v.text), `${id} shows no value`);
  await s.page.locator('#brush-size').fill('0.1');
  assert((await s.page.locator('output[for=brush-size]').textContent()).includes('0.100'), 'the size value does not follow its slider');
  // Hex fields: typed, the picker and the next brush take it.
  await s.page.locator('#brush-color-hex').fill('#33cc99');
  await s.page.locator('#brush-color-hex').press('Enter');
  assert(await s.page.locator('#brush-color').inputValue() === '#33cc99', 'the brush colour picker did not take the typed hex');
  // The diffuse colour's hex field: Enter sends it as one edit.
  let from = s.sent.length;
  await s.page.locator('#diffuse-color-hex').fill('#406080');
  await s.page.locator('#diffuse-color-hex').press('Enter');
  const diffuse = await nextAck(s, from, { kind: 'set-diffuse' });
  await sleep(300);
  const diffuseOps = opsSince(s, from).filter((m) => m.op?.kind === 'set-diffuse').length;
  t.log(`diffuse from its hex field: ${JSON.stringify(diffuse.op.color)}, ${diffuseOps} op(s)`);
  assert(diffuseOps === 1 && Math.abs(diffuse.op.color[2] - 0.2159) < 0.01, `the diffuse hex field sent ${diffuseOps} ops: ${JSON.stringify(diffuse.op)}`);
  // Swatches of the document's colours: one click, the brush colour.
  const swatches = await s.page.locator('#swatches .swatch').evaluateAll((bs) => bs.map((b) => b.dataset.color));
  t.log(`swatches: ${swatches.join(' ')}`);
  assert(swatches.length >= 3, `only ${swatches.length} swatches for a document of three coloured keys`);
  await s.page.locator('#swatches .swatch').nth(1).click();
  assert(await s.page.locator('#brush-color').inputValue() === swatches[1], 'a swatch click did not set the brush colour');
  assert(await s.page.locator('#brush-color-hex').inputValue() === swatches[1], 'the hex field did not follow the swatch');
  await s.shot('numbers');
});

// ---- layers ------------------------------------------------------------------------------------

/** The mirrored layer's value at layer point (a, b) of the page's selected key. */
const texel = (s, layer, [a, b]) => s.page.evaluate(([layer, a, b]) => {
  const st = window.glintStudio;
  const n = st.mirror.doc.highlight.layerSize;
  const c = st.mirror.config(st.selected);
  const ch = layer === 'color' ? 3 : 1;
  const i = (Math.min(n - 1, Math.floor(b * n)) * n + Math.min(n - 1, Math.floor(a * n))) * ch;
  return Array.from(c[layer].subarray(i, i + ch));
}, [layer, a, b]);

async function brushAt(s, b, tool = 'brush') {
  await chooseTool(s, '#colour-tools', tool);
  const pts = [];
  for (let k = 0; k <= 6; k++) pts.push([0.4 + 0.03 * k, b]);
  const from = s.sent.length;
  await s.stroke('#colour-canvas', pts.map(layerToFrac), { steps: 1 });
  return nextAck(s, from, { kind: tool === 'gradient' ? 'gradient' : 'brush-stroke' });
}

runner.test('layers: the eraser goes back to the blank layer or to black; clear and fill a layer', async (t) => {
  const { d, s } = await openEditor(t, 'default', { viewport: { width: 1600, height: 1000 } });
  // A second page on the document: it takes the fill from the broadcast (a 1x1 set-layer is its
  // own effect, not every tile of the layer).
  const other = await Studio.open(t, env.browser, env.server, { doc: d.id, token: d.edit_token, label: 'other', viewport: VIEWPORT, name: 'other' });
  await s.page.locator('#colour-tools [data-layer=color]').click();
  await chooseTool(s, '#colour-tools', 'brush');
  await s.page.locator('#brush-color').fill('#ff0000');
  await s.page.locator('#brush-hardness').fill('1');
  const at = [0.49, 0.5];
  const blank = await texel(s, 'color', at);
  await brushAt(s, 0.5);
  const red = await texel(s, 'color', at);
  t.log(`blank ${JSON.stringify(blank)}, after a red stroke ${JSON.stringify(red)}`);
  assert(red[1] < 0.2, 'the red brush stroke did not reach the layer');
  // Eraser, to blank (the default): back to the blank layer, not to black.
  await chooseTool(s, '#colour-tools', 'eraser');
  assert(await s.page.locator('#eraser-target').isVisible(), 'the eraser offers no choice of what it erases to');
  const erased = await brushAt(s, 0.5, 'eraser');
  const back = await texel(s, 'color', at);
  t.log(`eraser to blank: op eraser ${erased.op.eraser}, colour ${JSON.stringify(erased.op.color)}; texel ${JSON.stringify(back)}`);
  assert(back.every((v, k) => Math.abs(v - blank[k]) < 0.02), `the eraser left ${JSON.stringify(back)}, the blank layer is ${JSON.stringify(blank)}`);
  // To black: the protocol's eraser.
  await s.page.locator('#eraser-target').selectOption('black');
  const toBlack = await brushAt(s, 0.5, 'eraser');
  const black = await texel(s, 'color', at);
  t.log(`eraser to black: op eraser ${toBlack.op.eraser}; texel ${JSON.stringify(black)}`);
  assert(toBlack.op.eraser === true && black.every((v) => v < 0.02), `the eraser to black left ${JSON.stringify(black)}`);
  await s.shot('erased');
  // Clear: the whole layer blank again; fill: the whole layer one colour; Ctrl+Z undoes a fill.
  await s.page.locator('#layer-more summary').click();
  let from = s.sent.length;
  await s.page.locator('#layer-clear').click();
  const cleared = await nextAck(s, from, { kind: 'set-layer' });
  const uniform = () => s.page.evaluate(() => {
    const st = window.glintStudio; const c = st.mirror.config(st.selected).color;
    let min = [9, 9, 9], max = [-9, -9, -9];
    for (let i = 0; i < c.length; i += 3) for (let k = 0; k < 3; k++) { min[k] = Math.min(min[k], c[i + k]); max[k] = Math.max(max[k], c[i + k]); }
    return { min, max };
  });
  const u1 = await uniform();
  t.log(`clear: ${cleared.op.kind} ${cleared.op.width}x${cleared.op.height}; layer min ${JSON.stringify(u1.min)} max ${JSON.stringify(u1.max)}`);
  assert(u1.min.every((v) => v > 0.999) && u1.max.every((v) => v < 1.001), 'Clear layer did not set the layer blank');
  await chooseTool(s, '#colour-tools', 'brush');
  await s.page.locator('#brush-color').fill('#0000ff');
  from = s.sent.length;
  await s.page.locator('#layer-fill').click();
  await nextAck(s, from, { kind: 'set-layer' });
  const u2 = await uniform();
  t.log(`fill with blue: min ${JSON.stringify(u2.min)} max ${JSON.stringify(u2.max)}`);
  assert(u2.max[0] < 0.01 && u2.min[2] > 0.99, 'Fill layer did not fill the layer with the brush colour');
  await other.waitVersion(await s.version());
  const seen = await other.page.evaluate(() => {
    const c = window.glintStudio.mirror.config(0).color;
    let blue = 0;
    for (let i = 0; i < c.length; i += 3) blue += c[i] < 0.01 && c[i + 2] > 0.99;
    return { blue, texels: c.length / 3, resyncs: window.glintStudio.stats?.resyncs ?? null };
  });
  t.log(`the other page: ${seen.blue} of ${seen.texels} texels blue`);
  assert(seen.blue === seen.texels, `the other page's mirror has ${seen.blue} of ${seen.texels} texels of the fill`);
  const v = await s.version();
  await s.page.locator('#colour-canvas').focus();
  await s.page.keyboard.press('Control+z');
  await s.waitVersion(v + 1);
  const u3 = await uniform();
  assert(u3.min.every((x) => x > 0.999), `Ctrl+Z after the fill left ${JSON.stringify(u3)}`);
  await s.shot('cleared-filled');
});

// ---- accessibility -----------------------------------------------------------------------------

const CANVASES = ['#shape-canvas', '#colour-canvas', '#model-view', '#plane-view', '#light-widget'];

runner.test('accessibility: every canvas focusable, named and worked from the keyboard; an axe-core scan finds nothing serious', async (t) => {
  const { d, s } = await openEditor(t, 'fig10-colours', { viewport: { width: 1600, height: 1000 } });
  await s.settle('#model-view', await s.version());
  const info = await s.page.evaluate((sels) => sels.map((sel) => {
    const e = document.querySelector(sel);
    return { sel, tabIndex: e.tabIndex, label: e.getAttribute('aria-label'), role: e.getAttribute('role') };
  }), CANVASES);
  t.log(`canvases: ${JSON.stringify(info)}`);
  for (const c of info) assert(c.tabIndex >= 0 && c.label && c.role, `${c.sel} is not focusable with a role and a label: ${JSON.stringify(c)}`);
  // In the accessibility tree, with a name.
  for (const sel of CANVASES) {
    const snap = await s.page.locator(sel).ariaSnapshot().catch((e) => `error ${e.message}`);
    t.log(`${sel} aria snapshot: ${snap.split('\n')[0]}`);
    assert(snap && !/^error/.test(snap) && snap.trim() !== '', `${sel} is absent from the accessibility tree`);
  }
  // Visible focus.
  for (const sel of CANVASES) {
    await s.page.locator(sel).focus();
    await s.page.keyboard.press('Shift');  // keyboard modality for :focus-visible
    const outline = await s.page.evaluate((sel) => { const st = getComputedStyle(document.querySelector(sel)); return `${st.outlineStyle} ${st.outlineWidth}`; }, sel);
    assert(!outline.startsWith('none'), `${sel} shows no focus (outline ${outline})`);
  }
  // The shape area: arrows pick a point and move it.
  await s.page.locator('#shape-canvas').focus();
  let from = s.sent.length;
  await s.page.keyboard.press('ArrowRight');
  for (let k = 0; k < 3; k++) await s.page.keyboard.press('ArrowUp');
  const edit = await nextAck(s, from, { kind: 'edit-control-point' });
  const readout = await s.page.locator('#shape-readout').textContent();
  t.log(`shape keyboard: ${JSON.stringify(edit.op)}; readout ${readout}`);
  assert(Number.isInteger(edit.op.index) && edit.op.radius > 0, 'arrow keys on the shape area did not move a control point');
  // The light: arrows move it, and its value follows in ARIA.
  await s.page.locator('#light-widget').focus();
  const v0 = await s.attr('#light-widget', 'aria-valuetext');
  await s.page.keyboard.press('ArrowDown');
  await s.page.keyboard.press('ArrowDown');
  const v1 = await s.attr('#light-widget', 'aria-valuetext');
  t.log(`light aria-valuetext ${v0} -> ${v1}`);
  assert(v0 && v1 && v0 !== v1, 'the light widget\'s ARIA value does not follow the arrow keys');
  // The camera: arrows orbit (a view message with a new yaw), its numbers are said.
  await s.page.locator('#model-view').focus();
  const views = s.sentOfType('view').length;
  const yaw0 = await s.page.evaluate(() => window.glintStudio.camera.yaw);
  await s.page.keyboard.press('ArrowRight');
  await waitUntil(() => s.sentOfType('view').length > views, { timeout: 5000, what: 'a view message after ArrowRight on the 3D view' });
  const yaw1 = await s.page.evaluate(() => window.glintStudio.camera.yaw);
  const cam = await s.page.locator('#camera-readout').textContent();
  t.log(`camera yaw ${yaw0} -> ${yaw1}; readout ${cam}`);
  assert(yaw1 !== yaw0 && /yaw/.test(cam), 'the 3D view does not orbit from the keyboard or say where the camera is');
  // The colour area and the plane view: arrows move the brush cursor, Space paints there.
  await chooseTool(s, '#colour-tools', 'brush');
  await s.page.locator('#colour-canvas').focus();
  from = s.sent.length;
  await s.page.keyboard.press('ArrowRight');
  await s.page.keyboard.press('Space');
  const dab = await nextAck(s, from, { kind: 'brush-stroke' });
  t.log(`colour area Space: ${JSON.stringify(dab.op.points)} in ${dab.op.space}`);
  assert(Math.abs(dab.op.points[0][0] - 0.52) < 1e-6 && Math.abs(dab.op.points[0][1] - 0.5) < 1e-6, 'Space on the colour area did not paint at the keyboard cursor');
  await s.page.locator('#plane-view').focus();
  from = s.sent.length;
  await s.page.keyboard.press('Space');
  const dab2 = await nextAck(s, from, { kind: 'brush-stroke' });
  assert(dab2.op.space === 'plane', 'Space on the plane view did not paint on the plane');
  // Enter on the 3D view inspects the point in the middle (the weights table then has the pick's).
  await s.page.locator('#model-view').focus();
  const picks = s.receivedOfType('pick').length;
  await s.page.keyboard.press('Enter');
  await waitUntil(() => s.receivedOfType('pick').length > picks, { timeout: 10000, what: 'a pick after Enter on the 3D view' });
  await sleep(200);
  await s.shot('keyboard');
  // axe-core, injected into the page.
  // Scanned in four states: the editor after the keyboard tour (a pick in the weights table), with
  // the gradient tool on the intensity layer and the whole-layer tools open, the help sheet open,
  // and a view-only page.
  const scan = (page, state) => axeScan(t, page, state);
  await scan(s.page, 'editor');
  await s.page.locator('#colour-tools [data-layer=intensity]').click();
  await chooseTool(s, '#colour-tools', 'gradient');
  await s.page.locator('#layer-more summary').click();
  await scan(s.page, 'gradient tool, intensity layer, whole-layer tools');
  await s.page.locator('#help-button').click();
  await s.page.waitForSelector('#help-sheet[open]', { timeout: 5000 });
  await scan(s.page, 'help sheet');
  await s.page.keyboard.press('Escape');
  const viewer = await Studio.open(t, env.browser, env.server, { doc: d.id, token: d.view_token, label: 'viewer', viewport: { width: 1280, height: 800 }, name: 'Viewer' });
  await viewer.page.waitForFunction(() => document.body.dataset.role === 'view', null, { timeout: 10000 });
  await scan(viewer.page, 'view-only page');
});

// ---- errors and stale readouts -------------------------------------------------------------------

runner.test('plain words: a stale follow is not a deleted document; the fit residual goes with an undo; the stats cover no heading', async (t) => {
  const { d, s } = await openEditor(t, 'default', { viewport: { width: 1280, height: 800 } });
  // Follow someone who is not here (as after a restart, with their old client id).
  await s.page.evaluate(() => window.glintStudio.follow(987654));
  await waitUntil(() => s.receivedOfType('error').length > 0, { timeout: 5000, what: 'the server\'s answer to a follow of nobody' });
  const err = s.receivedOfType('error').at(-1);
  await sleep(200);
  const said = await s.page.locator('#messages').textContent();
  t.log(`server: ${JSON.stringify(err)}; the page said: ${said}`);
  assert(!/does not exist|deleted/i.test(said), `a stale follow was told as a missing document: ${said}`);
  assert(/not in this document|not here/i.test(said), `the page did not say the person followed is not here: ${said}`);
  // Sketch: the residual shows; Ctrl+Z: it goes.
  await chooseTool(s, '#shape-tools', 'sketch');
  const E = await planeExtent(s);
  const pts = polarStroke(SKETCH_R, 0, 2 * Math.PI, 48).map(planeToFrac(E));
  pts.push(pts[0]);
  let from = s.sent.length;
  await s.stroke('#shape-canvas', pts, { steps: 1 });
  const fit = await nextAck(s, from, { kind: 'sketch-fit' });
  await sleep(100);
  const r0 = await s.page.locator('#fit-residual').textContent();
  await s.page.locator('#shape-canvas').focus();
  await s.page.keyboard.press('Control+z');
  await s.waitVersion(fit.ack.version + 1);
  await sleep(100);
  const r1 = await s.page.locator('#fit-residual').textContent();
  t.log(`residual after the fit: ${JSON.stringify(r0)}; after Ctrl+Z: ${JSON.stringify(r1)}`);
  assert(/rms/.test(r0), 'no residual after the fit');
  assert(!/rms/.test(r1), 'the fit residual stayed after the undo');
  // The statistics: shown, they cover no heading (nor anything of a panel).
  await s.page.locator('#toggle-stats').click();
  const overlap = await s.page.evaluate(() => {
    const o = document.getElementById('stats-overlay').getBoundingClientRect();
    const hit = (r) => o.left < r.right && r.left < o.right && o.top < r.bottom && r.top < o.bottom;
    return [...document.querySelectorAll('main h2, main canvas')].filter((e) => hit(e.getBoundingClientRect())).map((e) => e.id || e.textContent.slice(0, 30));
  });
  t.log(`stats overlay over: ${JSON.stringify(overlap)}`);
  assert(overlap.length === 0, `the statistics cover ${overlap.join(', ')}`);
  await s.shot('stats');
  void d;
});

// ---- people ------------------------------------------------------------------------------------

runner.test('people: initials from the name, one colour per person on every page and after a reload, the document\'s name everywhere', async (t) => {
  const d = await env.server.newDoc('default', 'people');
  const a = (await openEditor(t, null, { doc: d, label: 'Ada Lovelace' })).s;
  const b = (await openEditor(t, null, { doc: d, label: 'Grace Hopper' })).s;
  const chips = (s) => s.page.evaluate(() => [...document.querySelectorAll('#presence .avatar')].map((e) => ({
    who: e.querySelector('.who')?.textContent, dot: e.querySelector('.dot')?.textContent, color: e.querySelector('.dot')?.style.background })));
  await waitUntil(async () => (await chips(a)).length === 2 && (await chips(b)).length === 2, { timeout: 10000, what: 'both people on both pages' });
  const ca = await chips(a), cb = await chips(b);
  t.log(`on Ada's page ${JSON.stringify(ca)}; on Grace's ${JSON.stringify(cb)}`);
  const find = (list, who) => list.find((c) => c.who === who);
  assert(find(ca, 'Ada Lovelace').dot === 'AL' && find(ca, 'Grace Hopper').dot === 'GH', `avatars read ${ca.map((c) => c.dot).join(', ')}`);
  for (const who of ['Ada Lovelace', 'Grace Hopper'])
    assert(find(ca, who).color === find(cb, who).color, `${who} has two colours: ${find(ca, who).color} and ${find(cb, who).color}`);
  // Grace reloads (a new connection, the same author): her colour stays.
  await b.page.reload({ waitUntil: 'load' });
  await b.waitConnected();
  await waitUntil(async () => (await chips(a)).filter((c) => c.who === 'Grace Hopper').length === 1 && (await chips(a)).length === 2, { timeout: 10000, what: 'Grace back on Ada\'s page' });
  const ca2 = await chips(a);
  t.log(`after Grace's reload, on Ada's page ${JSON.stringify(ca2)}`);
  assert(find(ca2, 'Grace Hopper').color === find(ca, 'Grace Hopper').color, `Grace's colour changed with her reload: ${find(ca, 'Grace Hopper').color} -> ${find(ca2, 'Grace Hopper').color}`);
  // A rename: the title bar and the tab's title on both pages.
  await env.server.json('POST', `/api/docs/${d.id}/rename`, { token: d.edit_token, body: { name: 'Brushed steel' } });
  for (const s of [a, b]) {
    await waitUntil(() => s.page.evaluate(() => document.getElementById('doc-title').textContent === 'Brushed steel' && document.title.startsWith('Brushed steel')), { timeout: 10000, what: `the new name on ${s.label}'s page` });
  }
  await a.shot('people');
});

process.exitCode = await runner.run();
