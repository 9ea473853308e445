// The studio in one browser, against a real `glint serve` on free loopback ports (web/README.md,
// docs/protocol.md "The server"): sketch a closed curve, re-sketch one arc, a brush stroke and a
// gradient, dragging the light, what an edit redraws and the save status, and basic
// accessibility. Screenshots of every step go to
// ARTIFACTS/studio/TEST/.
//
//   node tests/web/studio.test.mjs --glint build/cli/glint [--source .] [--artifacts DIR]
//                                  [--only REGEX] [--keep]
import fs from 'node:fs';
import path from 'node:path';

import {
  Studio, assert, controlsWithNames, describeDiff, gridDiff, regionDiff, sleep, studioSuite,
  tabSequence, waitUntil,
} from './harness.mjs';
import {
  SKETCH_R, VIEWPORT, angularDistance, chooseTool, curveRadius, inArc, layerOf, layerToFrac,
  nextAck, planeExtent, planeToFrac, polarStroke, radii,
} from './common.mjs';

const { args, runner, env } = studioSuite('studio');

async function openEditor(t, example, label = 'editor') {
  const d = await env.server.newDoc(example, `${t.name} (${label})`);
  const s = await Studio.open(t, env.browser, env.server, { doc: d.id, token: d.edit_token, label, viewport: VIEWPORT, name: label });
  await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
  return { d, s };
}

// ---- shape -------------------------------------------------------------------------------------

runner.test('sketch a closed shape: curve, version and 3D view change', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  const v0 = await s.version();
  const m0 = await s.settle('#model-view', v0);
  const model0 = await s.grid('#model-view');
  const shape0 = await s.grid('#shape-canvas');
  const rest0 = await env.server.doc(d.id, d.view_token);
  t.log(`opened ${d.id} at version ${v0}; model view ${model0.w}x${model0.h} (${model0.how}), ${m0.frames} frames`);
  await s.shot('opened');

  await chooseTool(s, '#shape-tools', 'sketch');
  const E = await planeExtent(s);
  const stroke = polarStroke(SKETCH_R, 0, 2 * Math.PI, 72).map(planeToFrac(E));
  stroke.push(stroke[0]);
  const from = s.sent.length;
  await s.stroke('#shape-canvas', stroke, { steps: 2 });
  await s.shot('sketched');
  const { op, ack } = await nextAck(s, from, { kind: 'sketch-fit' });
  t.log(`sent sketch-fit with ${op.points.length} points (arc ${JSON.stringify(op.arc ?? null)}), ack version ${ack.version}`);
  assert(op.arc === undefined, `a whole-curve sketch carried an arc: ${JSON.stringify(op.arc)}`);

  const v1 = await s.waitVersion(v0 + 1);
  assert(v1 === ack.version, `#save-status[data-version] is ${v1}, the ack said ${ack.version}`);
  const m1 = await s.settle('#model-view', v1);
  const model1 = await s.grid('#model-view');
  const shape1 = await s.grid('#shape-canvas');
  await s.shot('fitted');
  const dm = gridDiff(model0, model1);
  const ds = gridDiff(shape0, shape1);
  t.log(`model view at version ${m1.version}: ${describeDiff(dm)}`);
  t.log(`shape canvas: ${describeDiff(ds)}`);
  assert(m1.version >= v1, `#model-view[data-version] ${m1.version} < ${v1}`);
  assert(dm.changed > 0 && dm.max > 15, `the 3D view did not change after the sketch: ${describeDiff(dm)}`);
  assert(ds.changed > 0, `the shape canvas did not change after the sketch: ${describeDiff(ds)}`);

  // The fitted curve follows the stroke (in plane coordinates, y up): a flipped or scaled mapping
  // of the canvas would show here.
  const rest1 = await env.server.doc(d.id, d.view_token);
  assert(rest1.version === v1, `REST version ${rest1.version}, page ${v1}`);
  const h = rest1.document.highlight;
  let worst = 0;
  for (let k = 0; k < 36; k++) {
    const th = (2 * Math.PI * k) / 36;
    worst = Math.max(worst, Math.abs(curveRadius(h.angles, h.configs[0].points, th) - SKETCH_R(th)));
  }
  t.log(`fitted radius vs the drawn r(theta): largest difference ${worst.toFixed(4)} (plane units); before all ${radii(rest0)[0]}`);
  assert(worst < 0.03, `the fitted curve is ${worst.toFixed(3)} off the drawn shape: the shape area's mapping to the plane is wrong`);
  const mirror = await s.page.evaluate(() => window.glintStudio?.mirror?.doc?.highlight.configs[0].points.map((p) => p.radius));
  if (mirror) assert(JSON.stringify(mirror) === JSON.stringify(radii(rest1)), 'the page\'s mirror of the curve differs from the REST document');
});

runner.test('a trembling stroke with a slip of the pen: the stray point is dropped and said, no star-shape warning', async (t) => {
  // Issue 11: one point of a jittery circle jumps out to radius 0.8 and back. The fit drops it
  // (no spike), the readout says so, and the jitter is not called a fold.
  const { s } = await openEditor(t, 'default');
  await chooseTool(s, '#shape-tools', 'sketch');
  const E = await planeExtent(s);
  let seed = 7;
  const jitter = () => { seed = (seed * 16807) % 2147483647; return 0.006 * (seed / 2147483647 - 0.5); };
  // 480 points: consecutive points a hundredth of a radian apart, so the jitter turns the angle
  // back between points again and again (the studio's live check once called that a fold).
  const plane = polarStroke(() => 0.3, 0, 2 * Math.PI, 480).map(([x, y]) => [x + jitter(), y + jitter()]);
  plane[150] = [(plane[150][0] * 0.8) / 0.3, (plane[150][1] * 0.8) / 0.3];
  plane.push(plane[0]);
  await s.page.evaluate(() => {
    // Every text the warning line shows while the stroke is drawn.
    window.__warnings = [];
    const line = document.querySelector('#stroke-warning');
    new MutationObserver(() => window.__warnings.push(line.textContent)).observe(line, { childList: true, characterData: true, subtree: true });
  });
  const from = s.sent.length;
  await s.stroke('#shape-canvas', plane.map(planeToFrac(E)), { steps: 1 });
  const shown = await s.page.evaluate(() => window.__warnings);
  assert(!shown.some((w) => w.includes('not star-shaped')), `while drawing a trembling circle the studio said "${shown.find((w) => w.includes('not star-shaped'))}"`);
  const { op, ack } = await nextAck(s, from, { kind: 'sketch-fit' });
  t.log(`sent ${op.points.length} points; fit ${JSON.stringify(ack.fit)}`);
  const slip = op.points.findIndex(([x, y]) => Math.hypot(x, y) > 0.6);
  assert(slip >= 0, 'the slip of the pen did not reach the op');
  assert(JSON.stringify(ack.fit?.dropped_points) === JSON.stringify([slip]),
    `the fit dropped ${JSON.stringify(ack.fit?.dropped_points)}, not the slip at ${slip}`);
  assert(ack.fit.max < 0.02, `the fit is ${ack.fit.max} off its samples: the slip made a spike`);
  await s.page.waitForFunction(() => document.querySelector('#fit-residual')?.textContent.includes('1 stray point dropped'), null, { timeout: 5000 })
    .catch(async () => { throw new Error(`the readout says "${await s.page.locator('#fit-residual').textContent()}", not that a stray point was dropped`); });
  const title = await s.page.locator('#fit-residual').getAttribute('title');
  assert(title?.includes(`point ${slip}`), `the readout's notes "${title}" do not name point ${slip}`);
  const warning = await s.page.locator('#stroke-warning').textContent();
  assert(!warning.includes('not star-shaped'), `a trembling stroke is still called "${warning}"`);
  await s.shot('stray-point-dropped');
});

runner.test('a stroke that turns back on itself is called not star-shaped while it is drawn', async (t) => {
  const { s } = await openEditor(t, 'default');
  await chooseTool(s, '#shape-tools', 'sketch');
  const E = await planeExtent(s);
  // A C: three radians round at radius 0.3, then back a radian and a half at 0.2.
  const plane = polarStroke(() => 0.3, 0, 3, 90).concat(polarStroke(() => 0.2, 3, 1.5, 45));
  await s.stroke('#shape-canvas', plane.map(planeToFrac(E)), { steps: 1 });
  await s.page.waitForFunction(() => document.querySelector('#fit-residual')?.textContent.includes('not star-shaped'), null, { timeout: 5000 })
    .catch(async () => { throw new Error(`the readout says "${await s.page.locator('#fit-residual').textContent()}" after a C-shaped stroke`); });
  const warning = await s.page.locator('#stroke-warning').textContent();
  assert(warning.includes('not star-shaped'), `a C-shaped stroke left the warning "${warning}"`);
  await s.shot('folded-stroke');
});

runner.test('select an arc, re-sketch it: only that arc changes', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  const before = await env.server.doc(d.id, d.view_token);
  const r0 = radii(before);
  const angles = before.document.highlight.angles;
  const v0 = await s.version();
  await s.settle('#model-view', v0);
  const model0 = await s.grid('#model-view');
  await s.shot('opened');
  const E = await planeExtent(s);
  const a0 = (30 * Math.PI) / 180, a1 = (120 * Math.PI) / 180;
  const R = r0[0];

  await chooseTool(s, '#shape-tools', 'select-arc');
  const from = s.sent.length;
  // First stroke: along the curve over the arc (selects it; no op).
  await s.stroke('#shape-canvas', polarStroke(() => R, a0, a1, 30).map(planeToFrac(E)), { steps: 2 });
  await sleep(300);
  await s.shot('arc-selected');
  assert(!s.sent.slice(from).some((e) => e.msg.type === 'op'), 'the selection stroke sent an op');
  // Second stroke: the new shape of that arc, bulging out to R + 0.1 in the middle.
  const bulge = (th) => R + 0.1 * Math.sin((Math.PI * (th - a0)) / (a1 - a0));
  await s.stroke('#shape-canvas', polarStroke(bulge, a0, a1, 40).map(planeToFrac(E)), { steps: 2 });
  const { op, ack } = await nextAck(s, from, { kind: 'sketch-fit' });
  t.log(`sent sketch-fit arc ${JSON.stringify(op.arc)} closed ${op.closed}, ${op.points.length} points; ack version ${ack.version}`);
  assert(op.arc, 'the re-sketch of an arc was sent without an arc');
  assert(angularDistance(op.arc.begin, a0) < 0.1 && angularDistance(op.arc.end, a1) < 0.1,
    `the arc sent (${op.arc.begin.toFixed(3)}..${op.arc.end.toFixed(3)}) is not the one selected (${a0.toFixed(3)}..${a1.toFixed(3)})`);
  const v1 = await s.waitVersion(v0 + 1);
  await s.settle('#model-view', v1);
  const model1 = await s.grid('#model-view');
  await s.shot('arc-replaced');

  const after = await env.server.doc(d.id, d.view_token);
  const r1 = radii(after);
  assert(after.version === v0 + 1, `REST version ${after.version}, expected ${v0 + 1} (one op)`);
  const moved = [], keptOutside = [], brokenOutside = [];
  angles.forEach((a, i) => {
    const inside = inArc(a, op.arc);
    if (inside && r1[i] !== r0[i]) moved.push(i);
    if (!inside) (r1[i] === r0[i] ? keptOutside : brokenOutside).push(i);
  });
  t.log(`control points: ${moved.length} inside moved, ${keptOutside.length} outside kept exactly, ${brokenOutside.length} outside changed`);
  assert(brokenOutside.length === 0, `points outside the arc changed radius: ${brokenOutside.map((i) => `#${i} ${r0[i]} -> ${r1[i]}`).join(', ')}`);
  assert(moved.length > 0, 'no control point inside the arc moved');
  const mid = (a0 + a1) / 2;
  const rMid = curveRadius(after.document.highlight.angles, after.document.highlight.configs[0].points, mid);
  t.log(`radius at the arc's middle: ${rMid.toFixed(4)} (drawn ${bulge(mid).toFixed(4)}, before ${R})`);
  assert(Math.abs(rMid - bulge(mid)) < 0.04, `the re-sketched arc does not follow the stroke: ${rMid.toFixed(3)} at its middle, drawn ${bulge(mid).toFixed(3)}`);
  const dm = gridDiff(model0, model1);
  t.log(`model view: ${describeDiff(dm)}`);
  assert(dm.changed > 0, 'the 3D view did not change after the arc was re-sketched');
});

runner.test('a version restored over REST reaches the open studio without a reload', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  const v0 = await s.version();
  await s.settle('#model-view', v0);
  const before = await env.server.doc(d.id, d.view_token);
  const r0 = radii(before);
  // Two edits by a script: a point pulled out, a colour changed.
  await env.server.postOps(d.id, d.edit_token, { kind: 'edit-control-point', config: 0, index: 3, radius: r0[3] + 0.15 });
  await env.server.postOps(d.id, d.edit_token, { kind: 'set-diffuse', color: [0.6, 0.2, 0.1] });
  await s.waitVersion(v0 + 2);
  const pulled = await s.page.evaluate(() => window.glintStudio.mirror.doc.highlight.configs[0].points[3].radius);
  assert(Math.abs(pulled - (r0[3] + 0.15)) < 1e-9, `the studio did not follow the edit: radius ${pulled}`);
  const welcomes = s.receivedOfType('welcome').length;
  // The lead restores the version the studio opened: one set-document op, version v0 + 3.
  const answer = await env.server.json('POST', `/api/docs/${d.id}/versions/${v0}/restore`,
    { token: d.edit_token, body: {} });
  t.log(`restore answered ${JSON.stringify(answer)}`);
  assert(answer.version === v0 + 3, `the restore made version ${answer.version}, expected ${v0 + 3}`);
  await s.waitVersion(v0 + 3);
  await s.settle('#model-view', v0 + 3);
  await s.shot('restored');
  const state = await s.page.evaluate(() => {
    const doc = window.glintStudio.mirror.doc;
    return { radius: doc.highlight.configs[0].points[3].radius, diffuse: doc.scene.diffuse, version: window.glintStudio.mirror.version };
  });
  t.log(`after the restore: ${JSON.stringify(state)}; welcomes ${welcomes} -> ${s.receivedOfType('welcome').length}`);
  assert(s.receivedOfType('welcome').length === welcomes,
    'the studio reconnected to follow the restore (it should take the set-document whole)');
  assert(Math.abs(state.radius - r0[3]) < 1e-9, `the restored curve shows radius ${state.radius}, the version had ${r0[3]}`);
  assert(JSON.stringify(state.diffuse) === JSON.stringify(before.document.scene.diffuse),
    `the restored diffuse is ${JSON.stringify(state.diffuse)}, the version had ${JSON.stringify(before.document.scene.diffuse)}`);
});

// ---- colour ------------------------------------------------------------------------------------

// Where a layer point of a polar configuration falls on the plane view: angle = 2 pi a, radius
// b * r(angle) (core/include/glint/core/layer.h).
function polarLayerToPlane(doc, [a, b]) {
  const h = doc.document.highlight;
  const th = 2 * Math.PI * a;
  const r = b * curveRadius(h.angles, h.configs[0].points, th);
  return [r * Math.cos(th), r * Math.sin(th)];
}

function bboxOf(fracs, margin) {
  const xs = fracs.map((p) => p[0]), ys = fracs.map((p) => p[1]);
  return [Math.min(...xs) - margin, Math.min(...ys) - margin, Math.max(...xs) + margin, Math.max(...ys) + margin];
}

runner.test('brush stroke and gradient change the plane view there', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  const doc0 = await env.server.doc(d.id, d.view_token);
  assert(doc0.document.highlight.configs[0].parameterisation === 'polar', 'the default example is not polar');
  let v = await s.version();
  await s.settle('#plane-view', v);
  const plane0 = await s.grid('#plane-view');
  const colour0 = await s.grid('#colour-canvas');
  await s.shot('opened');
  const E = await planeExtent(s);
  const toPlaneFrac = planeToFrac(E);

  // Brush: colour layer, the default colour (#ffcc66 over the white layer), a short stroke at
  // angles 36..72 degrees, 60% of the way out.
  await chooseTool(s, '#colour-tools', 'brush');
  const layerPts = [];
  for (let k = 0; k <= 10; k++) layerPts.push([0.1 + 0.01 * k, 0.6]);
  let from = s.sent.length;
  await s.stroke('#colour-canvas', layerPts.map(layerToFrac), { steps: 2 });
  const brush = await nextAck(s, from, { kind: 'brush-stroke' });
  t.log(`brush-stroke: ${brush.op.points.length} points, layer ${brush.op.layer}, space ${brush.op.space}, radius ${brush.op.radius}, first ${JSON.stringify(brush.op.points[0])}, version ${brush.ack.version}`);
  assert(brush.op.layer === 'color' && (brush.op.space ?? 'layer') === 'layer', `unexpected brush op ${JSON.stringify({ layer: brush.op.layer, space: brush.op.space })}`);
  const p0 = brush.op.points[0];
  assert(Math.abs(p0[0] - 0.1) < 0.02 && Math.abs(p0[1] - 0.6) < 0.02, `the brush's first point ${JSON.stringify(p0)} is not where the mouse went down (layer 0.1, 0.6)`);
  v = await s.waitVersion(brush.ack.version);
  await s.settle('#plane-view', v);
  const plane1 = await s.grid('#plane-view');
  const colour1 = await s.grid('#colour-canvas');
  await s.shot('brushed');
  const dBrush = gridDiff(plane0, plane1);
  const where = bboxOf(layerPts.map((p) => toPlaneFrac(polarLayerToPlane(doc0, p))), (brush.op.radius * 2 * Math.PI * 0.6 * 0.35) / (2 * E) + 0.06);
  const rd = regionDiff(dBrush, where);
  t.log(`plane view after the brush: ${describeDiff(dBrush)}`);
  t.log(`expected region [${where.map((x) => x.toFixed(2)).join(',')}]: mean diff inside ${rd.inside.toFixed(2)} (max ${rd.inMax.toFixed(1)}), outside ${rd.outside.toFixed(2)} (max ${rd.outMax.toFixed(1)})`);
  assert(dBrush.changed > 0, 'the plane view did not change after the brush stroke');
  if (!(rd.inMax > 10 && rd.inside > 4 * rd.outside)) {
    // Say how it is off: the same region mirrored top to bottom (plane y down) or left to right.
    const flipY = regionDiff(dBrush, [where[0], 1 - where[3], where[2], 1 - where[1]]);
    const flipX = regionDiff(dBrush, [1 - where[2], where[1], 1 - where[0], where[3]]);
    const how = flipY.inside > 4 * flipY.outside ? 'it appeared mirrored top to bottom: the plane view shows plane y pointing down, the shape area and the plane-view brush (web/js/app.js toPlane) take y up'
      : flipX.inside > 4 * flipX.outside ? 'it appeared mirrored left to right' : 'not at a mirrored place either';
    t.check(false, `the plane view changed elsewhere than under the brush (expected region [${where.map((x) => x.toFixed(2)).join(',')}] ` +
      `for layer points at angles 36..72 degrees, 0.6 of the radius; changed cells' bbox [${dBrush.bbox.map((x) => x.toFixed(2)).join(',')}]): ${how}`);
  }
  assert(dBrush.changedShare < 0.25, `the brush stroke changed ${(100 * dBrush.changedShare).toFixed(0)}% of the plane view`);
  const dCol = gridDiff(colour0, colour1);
  t.log(`colour canvas after the brush: ${describeDiff(dCol)}`);
  assert(dCol.changed > 0, 'the colour area does not show the brush stroke');

  // Gradient: intensity layer, linear, white at b = 0.2 to black at b = 0.9 (the outer part of
  // the highlight darkens, the middle stays).
  await s.page.locator('#colour-tools [data-layer=intensity]').click();
  await chooseTool(s, '#colour-tools', 'gradient');
  from = s.sent.length;
  const g0 = [0.5, 0.2], g1 = [0.5, 0.9];
  const gStroke = [];
  for (let k = 0; k <= 10; k++) gStroke.push([0.5, 0.2 + 0.07 * k]);
  await s.stroke('#colour-canvas', gStroke.map(layerToFrac), { steps: 2 });
  const grad = await nextAck(s, from, { kind: 'gradient' });
  t.log(`gradient: ${grad.op.gradient} on ${grad.op.layer}, start ${JSON.stringify(grad.op.start)} end ${JSON.stringify(grad.op.end)}, version ${grad.ack.version}`);
  assert(Math.hypot(grad.op.start[0] - g0[0], grad.op.start[1] - g0[1]) < 0.02 &&
    Math.hypot(grad.op.end[0] - g1[0], grad.op.end[1] - g1[1]) < 0.02,
    `the gradient's start/end ${JSON.stringify([grad.op.start, grad.op.end])} are not the drag's ${JSON.stringify([g0, g1])}`);
  v = await s.waitVersion(grad.ack.version);
  await s.settle('#plane-view', v);
  const plane2 = await s.grid('#plane-view');
  await s.shot('gradient');
  const dGrad = gridDiff(plane1, plane2);
  t.log(`plane view after the gradient: ${describeDiff(dGrad)}`);
  assert(dGrad.changed > 0, 'the plane view did not change after the gradient');
  // Inner disc (b < 0.2: untouched by the ramp, white end) against the outer ring (b 0.6..0.95).
  const doc2 = await env.server.doc(d.id, d.view_token);
  const ring = (b0, b1) => {
    let sum = 0, n = 0;
    for (let k = 0; k < 48; k++) for (let j = 0; j <= 4; j++) {
      const [fx, fy] = toPlaneFrac(polarLayerToPlane(doc2, [k / 48, b0 + ((b1 - b0) * j) / 4]));
      const c = Math.min(dGrad.n - 1, Math.floor(fy * dGrad.n)) * dGrad.n + Math.min(dGrad.n - 1, Math.floor(fx * dGrad.n));
      sum += dGrad.cells[c]; n++;
    }
    return sum / n;
  };
  const inner = ring(0.0, 0.15), outer = ring(0.65, 0.95);
  t.log(`gradient change by radius: inner disc ${inner.toFixed(2)}, outer ring ${outer.toFixed(2)}`);
  assert(outer > 2 * inner + 2, `the gradient did not change the plane view where it darkens the layer (outer ${outer.toFixed(2)} vs inner ${inner.toFixed(2)})`);
  // The brush stroke's colour is still there (the gradient was on the other layer).
  assert(layerOf(doc2, 0, 'color') !== layerOf(doc0, 0, 'color'), 'the colour layer lost the brush stroke');

  // "Brushes paint here too": a stroke on the plane view itself (space plane) changes the plane
  // view under the pointer. Upper right: plane angle 30..60 degrees, radius 0.2.
  await s.page.locator('#colour-tools [data-layer=color]').click();
  await chooseTool(s, '#colour-tools', 'brush');
  const planePts = polarStroke(() => 0.2, Math.PI / 6, Math.PI / 3, 8);
  from = s.sent.length;
  await s.stroke('#plane-view', planePts.map(toPlaneFrac), { steps: 2 });
  const onPlane = await nextAck(s, from, { kind: 'brush-stroke' });
  const q0 = onPlane.op.points[0];
  t.log(`brush on the plane view: space ${onPlane.op.space}, first point ${JSON.stringify(q0)} (drawn at ${JSON.stringify(planePts[0])}), version ${onPlane.ack.version}`);
  assert(onPlane.op.space === 'plane', `a stroke on the plane view was sent in space ${onPlane.op.space}`);
  assert(Math.hypot(q0[0] - planePts[0][0], q0[1] - planePts[0][1]) < 0.02, 'the plane-view brush points are not the plane coordinates under the pointer');
  v = await s.waitVersion(onPlane.ack.version);
  await s.settle('#plane-view', v);
  const plane3 = await s.grid('#plane-view');
  await s.shot('brush-on-plane-view');
  const dPlane = gridDiff(plane2, plane3);
  const under = bboxOf(planePts.map(toPlaneFrac), 0.08);
  const ru = regionDiff(dPlane, under);
  t.log(`plane view after the plane-view brush: ${describeDiff(dPlane)}; under the pointer [${under.map((x) => x.toFixed(2)).join(',')}] ${ru.inside.toFixed(2)}, elsewhere ${ru.outside.toFixed(2)}`);
  assert(dPlane.changed > 0, 'a brush stroke on the plane view did not change it');
  t.check(ru.inside > 4 * ru.outside, `a brush stroke on the plane view changed it elsewhere than under the pointer (under [${under.map((x) => x.toFixed(2)).join(',')}], ` +
    `changed cells' bbox [${dPlane.bbox.map((x) => x.toFixed(2)).join(',')}]): the plane frames and the page's plane coordinates disagree (y flipped)`);
});

// ---- the paper's Figure 7, from nothing -------------------------------------------------------

// An import is a set-layer at the layer's size, whose effect (issue 16) is the op itself, not
// its texels cut into tiles: the studio's mirror must take it as it took restore-tiles.
runner.test('an image imported over REST reaches the open studio: its mirror holds the layer the server holds', async (t) => {
  const { d, s } = await openEditor(t, 'default');
  const v0 = await s.version();
  const png = fs.readFileSync(path.join(args.source, 'docs/images/studio-colour.png'));
  const r = await fetch(`${env.server.base}/api/docs/${d.id}/layers/0/color`, {
    method: 'POST', headers: { Authorization: `Bearer ${d.edit_token}`, 'Content-Type': 'image/png' }, body: png });
  const answer = await r.json();
  assert(r.status === 200, `the import answered ${r.status}: ${JSON.stringify(answer)}`);
  t.log(`imported ${png.length} bytes as version ${answer.version} (from ${v0})`);
  await s.page.waitForFunction((v) => Number(document.querySelector('#save-status')?.dataset.version) >= v,
    answer.version, { timeout: 30000 });
  const rest = await env.server.doc(d.id, d.view_token);
  const layer = rest.document.highlight.configs[0].color;
  assert(layer.data, `the REST document's colour layer is not texels: ${JSON.stringify(layer).slice(0, 200)}`);
  const expected = Array.from(new Float32Array(Uint8Array.from(Buffer.from(layer.data, 'base64')).buffer));
  const mirror = await s.page.evaluate(() => Array.from(window.glintStudio.mirror.doc.highlight.configs[0].color));
  assert(mirror.length === expected.length, `the mirror's layer has ${mirror.length} values, the server's ${expected.length}`);
  let worst = 0;
  for (let i = 0; i < mirror.length; ++i) worst = Math.max(worst, Math.abs(mirror[i] - expected[i]));
  t.log(`mirror against the REST layer: ${mirror.length} values, largest difference ${worst}`);
  assert(worst === 0, `the studio's mirror differs from the server's layer by up to ${worst}`);
  const welcomes = s.receivedOfType('welcome').length;
  assert(welcomes === 1, `the studio reconnected to apply the import (${welcomes} welcomes): it could not apply its effect`);
  await s.shot('imported');
});

/**
 * The artist's actions in a from-nothing test, counted: `act(promise)` counts one click, drag,
 * choice or colour and, once it is done, checks that neither the page nor any panel is scrolled
 * (Playwright scrolls a control into view before it uses it, so a scrolled panel means the artist
 * would have had to scroll). `open()` starts a blank document from the document list.
 */
function artistActions(s) {
  const log = { count: 0, scrolled: [] };
  log.act = async (what) => {
    log.count++;
    const r = await what;
    const scrolled = await s.page.evaluate(() => [...document.querySelectorAll('body *')]
      .filter((e) => e.scrollTop > 0 || e.scrollLeft > 0).map((e) => e.id || e.className)
      .concat(window.scrollY > 0 ? ['window'] : []));
    if (scrolled.length) log.scrolled.push(`action ${log.count}: ${scrolled.join(', ')}`);
    return r;
  };
  log.open = async () => {
    await s.page.goto(`${env.server.base}/#owner=${env.server.owner}`);
    // One action; it navigates, so the scroll check waits for the studio (the next action's).
    log.count++;
    await s.page.locator('#doc-new').click();
    await s.page.waitForURL(/[?&]doc=/, { timeout: 20000 });
    await s.waitConnected();
    await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
    const url = new URL(s.page.url());
    return { id: url.searchParams.get('doc'), token: decodeURIComponent(url.hash.replace(/^#token=/, '')) };
  };
  // Unit-disk point -> page pixel of the light widget (web/js/light_widget.js: the disk is 0.9 of
  // the half side).
  const atDisk = async ([x, y]) => {
    const widget = await s.box('#light-widget');
    return [widget.x + ((x * 0.9 + 1) / 2) * widget.width, widget.y + ((1 - y * 0.9) / 2) * widget.height];
  };
  /** A double click on the light widget at unit-disk point `at` (a key there): one action. */
  log.keyAt = async (at) => {
    const [x, y] = await atDisk(at);
    const from = s.sent.length;
    await log.act(s.page.mouse.dblclick(x, y));
    return nextAck(s, from, { kind: 'add-configuration' });
  };
  /** Drags the light to unit-disk point `to` to look at the result (not counted). */
  log.dragLight = async (to) => {
    const [x0, y0] = await atDisk([-0.3, -0.3]);
    const [x1, y1] = await atDisk(to);
    await s.page.mouse.move(x0, y0);
    await s.page.mouse.down();
    await s.page.mouse.move(x1, y1, { steps: 8 });
    await s.page.mouse.up();
  };
  return log;
}

// Issue 5's "done": from a blank document, with the mouse alone (clicks, drags, and colour
// pickers), an artist makes the Figure 7 trefoil: three keys (normal, tangent, bitangent), a
// trefoil at each (larger toward the tangent keys), green, blue and red colour gradients from the
// centre out, intensity falling off to the outline; halfway between the normal and bitangent keys
// the green and red blend to yellow on the sketching plane.
// At 1280x800 (the smallest window the layout promises every area in), counting the actions:
// the issue found Figure 7 took about 22 in the studio it was filed against.
runner.test('Figure 7 from a blank document at 1280x800, with the mouse alone, in fewer than 22 actions', async (t) => {
  const s = await Studio.open(t, env.browser, env.server, { doc: '', token: '', label: 'artist', viewport: { width: 1280, height: 800 }, waitConnected: false });
  const artist = artistActions(s);
  const { act } = artist;
  const { id, token } = await artist.open();
  let rest = await env.server.doc(id, token);
  assert(rest.document.highlight.configs.length === 1, `a blank document has ${rest.document.highlight.configs.length} configurations`);
  assert(rest.name === 'untitled', `a new blank document is called "${rest.name}", not "untitled"`);
  await s.shot('blank');

  const looks = [
    { size: 0.24, color: '#00ff00', name: 'green' },
    { size: 0.36, color: '#0000ff', name: 'blue' },
    { size: 0.36, color: '#ff0000', name: 'red' },
  ];
  const trefoil = (size) => (th) => size * (0.62 + 0.38 * Math.cos(3 * th));
  const ramp = [];
  for (let j = 0; j <= 10; j++) ramp.push([0.5, 0.02 + 0.096 * j]);
  const sketchTrefoil = async (size) => {
    const E = await planeExtent(s);
    const stroke = polarStroke(trefoil(Math.min(size, 0.95 * E)), 0, 2 * Math.PI, 90).map(planeToFrac(E));
    stroke.push(stroke[0]);
    const from = s.sent.length;
    await act(s.stroke('#shape-canvas', stroke, { steps: 2 }));
    await nextAck(s, from, { kind: 'sketch-fit' });
  };
  // Colour: a linear gradient from the centre (b = 0) to the outline (b = 1), full colour to 45%.
  const colourRamp = async (look) => {
    await act(s.page.locator('#gradient-from').fill(look.color));
    await act(s.page.locator('#gradient-to').fill(look.color.replace(/ff/g, '73')));
    const from = s.sent.length;
    await act(s.stroke('#colour-canvas', ramp.map(layerToFrac), { steps: 2 }));
    await nextAck(s, from, { kind: 'gradient' });
  };

  // The normal key: its trefoil, the green ramp, and the intensity from white at the centre to
  // black at the outline (the intensity layer's own next-gradient settings start white to black).
  await sketchTrefoil(looks[0].size);
  await act(chooseTool(s, '#colour-tools', 'gradient'));
  await colourRamp(looks[0]);
  await act(s.page.locator('#colour-tools [data-layer=intensity]').click());
  const intensityStops = await s.page.evaluate(() => [document.getElementById('gradient-from').value, document.getElementById('gradient-to').value]);
  t.check(JSON.stringify(intensityStops) === JSON.stringify(['#ffffff', '#000000']), `the intensity layer's next gradient is ${intensityStops}, not its own white to black`);
  let from = s.sent.length;
  await act(s.stroke('#colour-canvas', ramp.map(layerToFrac), { steps: 2 }));
  await nextAck(s, from, { kind: 'gradient' });
  await s.shot('key-0-green');
  // The tangent and bitangent keys: a double click on the light widget adds each as a copy of
  // the key before (its trefoil, its intensity), then a larger trefoil and its own colour.
  for (const [k, at] of [[1, [0.97, 0]], [2, [0, 0.97]]]) {
    await artist.keyAt(at);
    await s.page.waitForFunction((k) => window.glintStudio.selected === k, k, { timeout: 10000 });
    await sketchTrefoil(looks[k].size);
    await act(s.page.locator('#colour-tools [data-layer=color]').click());
    await colourRamp(looks[k]);
    await s.shot(`key-${k}-${looks[k].name}`);
  }
  t.log(`${artist.count} actions (clicks, drags, colours and choices) from a blank document to Figure 7`);
  assert(artist.scrolled.length === 0, `the artist would have had to scroll: ${artist.scrolled.join('; ')}`);
  assert(artist.count < 22, `Figure 7 took ${artist.count} actions`);
  rest = await env.server.doc(id, token);
  const keys = rest.document.highlight.configs.map((c) => c.key);
  t.log(`keys: ${JSON.stringify(keys.map((k) => k.map((v) => +v.toFixed(2))))}`);
  assert(keys.length === 3 && keys[1][0] > 0.9 && keys[2][1] > 0.9, `the keys are not normal, tangent, bitangent: ${JSON.stringify(keys)}`);

  // The document is Figure 7's: three trefoils, the tangent keys' larger, the colours in place.
  rest = await env.server.doc(id, token);
  const h = rest.document.highlight;
  const lobes = (c) => {
    const r = [];
    for (let j = 0; j < 360; j++) r.push(curveRadius(h.angles, c.points, (2 * Math.PI * j) / 360));
    let peaks = 0;
    for (let j = 0; j < 360; j++) if (r[j] > r[(j + 359) % 360] && r[j] >= r[(j + 1) % 360] && r[j] > 1.2 * Math.min(...r)) peaks++;
    return { peaks, max: Math.max(...r) };
  };
  const shapes = h.configs.map(lobes);
  t.log(`curves: ${shapes.map((x, k) => `${looks[k].name}: ${x.peaks} lobes, max radius ${x.max.toFixed(3)}`).join('; ')}`);
  for (const [k, x] of shapes.entries()) assert(x.peaks === 3, `configuration ${k} has ${x.peaks} lobes, not a trefoil's 3`);
  assert(shapes[1].max > 1.2 * shapes[0].max && shapes[2].max > 1.2 * shapes[0].max, 'the tangent keys\' trefoils are not larger than the normal one');
  const texel = (layer, size, a, b, channels) => {
    if ('fill' in layer) return Array.isArray(layer.fill) ? layer.fill : [layer.fill];
    const n = layer.width ?? size;
    const bytes = Buffer.from(layer.data, 'base64');
    const f = new Float32Array(bytes.buffer, bytes.byteOffset, bytes.length / 4);
    const i = (Math.round(b * (n - 1)) * n + Math.round(a * (n - 1))) * channels;
    return Array.from(f.slice(i, i + channels));
  };
  const dominant = ['red', 'green', 'blue'];
  for (let k = 0; k < 3; k++) {
    const c = texel(h.configs[k].color, h.layerSize, 0.3, 0.1, 3);
    const inner = texel(h.configs[k].intensity, h.layerSize, 0.3, 0.1, 1)[0];
    const outer = texel(h.configs[k].intensity, h.layerSize, 0.3, 0.9, 1)[0];
    t.log(`${looks[k].name} key: colour near the centre ${c.map((v) => v.toFixed(2))}, intensity ${inner.toFixed(2)} near the centre, ${outer.toFixed(2)} near the outline`);
    assert(dominant[c.indexOf(Math.max(...c))] === looks[k].name && Math.max(...c) > 0.6, `configuration ${k} is not ${looks[k].name} near its centre: ${c}`);
    assert(inner > 0.8 && outer < 0.3, `configuration ${k}'s intensity does not fall off to the outline (${inner}, ${outer})`);
  }

  // Halfway between the normal and bitangent keys, the plane view shows yellow at the centre.
  await artist.dragLight([0, Math.SQRT1_2]);
  const v = await s.version();
  await sleep(300);
  await s.settle('#plane-view', v);
  const centre = await s.page.evaluate(() => {
    // The view's canvas belongs to the frame decoder's worker: read a copy of what it shows.
    const c = document.querySelector('#plane-view');
    const copy = document.createElement('canvas');
    copy.width = c.width; copy.height = c.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(c, 0, 0);
    const d = ctx.getImageData(Math.floor(c.width / 2) - 3, Math.floor(c.height / 2) - 3, 6, 6).data;
    const m = [0, 0, 0];
    for (let i = 0; i < d.length; i += 4) for (let k = 0; k < 3; k++) m[k] += d[i + k] / (d.length / 4);
    return m;
  });
  await s.shot('halfway-normal-bitangent');
  t.log(`plane view centre halfway between the normal and bitangent keys: rgb ${centre.map((x) => x.toFixed(0))}`);
  assert(centre[0] > 100 && centre[1] > 100 && centre[2] < 0.5 * Math.min(centre[0], centre[1]),
    `the centre is not yellow (green and red blended): rgb ${centre.map((x) => x.toFixed(0))}`);
});

// ---- the paper's Figure 8, from nothing -------------------------------------------------------

// Issue 13's "done": the dispersion example (paper section 5, Figure 8) from a blank document,
// with the mouse alone and counting the artist's actions: a circle at the normal key with a white
// radial gradient, a rectangle at the grazing keys with a rainbow across it, Cartesian lookups
// throughout. The rainbow takes five stops: the placed gradient's "+ stop" inserts one in the
// widest gap (in the colour the gradient has there), and its colour is set like any other's.
runner.test('Figure 8 from a blank document at 1280x800, with the mouse alone, in fewer than 40 actions', async (t) => {
  // The smallest window the layout promises every area of Figure 3 in: nothing here may scroll.
  const s = await Studio.open(t, env.browser, env.server, { doc: '', token: '', label: 'artist', viewport: { width: 1280, height: 800 }, waitConnected: false });
  const artist = artistActions(s);
  const { act } = artist;
  const { id, token } = await artist.open();

  const sketch = async (points) => {
    const E = await planeExtent(s);
    const from = s.sent.length;
    await act(s.stroke('#shape-canvas', points.map(planeToFrac(E)), { steps: 2 }));
    await nextAck(s, from, { kind: 'sketch-fit' });
  };
  const placeGradient = async (a, b) => {
    const from = s.sent.length;
    const line = [];
    for (let j = 0; j <= 10; j++) line.push([a[0] + ((b[0] - a[0]) * j) / 10, a[1] + ((b[1] - a[1]) * j) / 10]);
    await act(s.stroke('#colour-canvas', line.map(layerToFrac), { steps: 2 }));
    await nextAck(s, from, { kind: 'gradient' });
  };
  const reviseAnd = async (what) => {
    const from = s.sent.length;
    await act(what());
    await nextAck(s, from, { kind: 'gradient' });
  };
  const pickLayer = (layer) => act(s.page.locator(`#colour-tools [data-layer=${layer}]`).click());
  const cartesian = async () => {
    const from = s.sent.length;
    await act(s.page.locator('#param-cartesian').click());
    await nextAck(s, from, { kind: 'set-parameterisation' });
  };

  // The normal key: a circle, Cartesian, a white-to-grey radial colour, intensity to black.
  await act(chooseTool(s, '#shape-tools', 'sketch'));
  const circle = polarStroke(() => 0.2, 0, 2 * Math.PI, 72);
  circle.push(circle[0]);
  await sketch(circle);
  await cartesian();
  await pickLayer('color');
  await act(chooseTool(s, '#colour-tools', 'gradient'));
  await act(s.page.locator('#gradient-kind').selectOption('radial'));
  await act(s.page.locator('#gradient-to').fill('#a0a0a0'));
  await placeGradient([0.5, 0.5], [1, 0.5]);
  await pickLayer('intensity');
  await act(s.page.locator('#gradient-to').fill('#000000'));
  await placeGradient([0.5, 0.5], [1, 0.5]);
  await s.shot('normal-key');

  // The tangent key, a copy of the normal one (a double click on the light widget): a rectangle,
  // and a rainbow across it.
  await artist.keyAt([0.97, 0]);
  await s.page.waitForFunction(() => window.glintStudio.selected === 1, null, { timeout: 10000 });
  const rectangle = [];
  const corners = [[0.42, -0.2], [0.42, 0.2], [-0.42, 0.2], [-0.42, -0.2], [0.42, -0.2]];
  for (let c = 0; c < 4; c++)
    for (let j = 0; j < 12; j++) {
      const [a, b] = [corners[c], corners[c + 1]];
      rectangle.push([a[0] + ((b[0] - a[0]) * j) / 12, a[1] + ((b[1] - a[1]) * j) / 12]);
    }
  rectangle.push(rectangle[0]);
  await sketch(rectangle);
  await pickLayer('color');
  await act(s.page.locator('#gradient-kind').selectOption('linear'));
  await act(s.page.locator('#gradient-from').fill('#b300e7'));
  await act(s.page.locator('#gradient-mid-on').check());
  await act(s.page.locator('#gradient-mid').fill('#00e633'));
  await act(s.page.locator('#gradient-to').fill('#ff0000'));
  await placeGradient([0.05, 0.5], [0.95, 0.5]);
  // Two more stops: blue between violet and green, yellow between green and red.
  await reviseAnd(() => s.page.locator('#placed-stop-add').click());
  await reviseAnd(() => s.page.locator('#placed-stops input[type=color][data-stop="1"]').fill('#1a33ff'));
  await reviseAnd(() => s.page.locator('#placed-stop-add').click());
  await reviseAnd(() => s.page.locator('#placed-stops input[type=color][data-stop="3"]').fill('#ffee00'));
  await s.shot('rainbow-placed');
  // With a five-stop gradient placed, its controls leave the colour area its canvas.
  const canvas = await s.page.evaluate(() => {
    const r = document.getElementById('colour-canvas').getBoundingClientRect();
    return { w: Math.round(r.width), h: Math.round(r.height), bottom: Math.round(r.bottom), window: window.innerHeight };
  });
  t.log(`colour canvas with the rainbow placed: ${canvas.w}x${canvas.h}, bottom at ${canvas.bottom} of ${canvas.window}`);
  assert(Math.min(canvas.w, canvas.h) >= 150 && canvas.bottom <= canvas.window, `the placed gradient's controls leave the colour canvas ${JSON.stringify(canvas)}`);
  // The intensity layer keeps its own stops (white to black, as placed on the normal key).
  await pickLayer('intensity');
  await act(s.page.locator('#gradient-kind').selectOption('radial'));
  await act(s.page.locator('#gradient-to').fill('#959595'));
  await placeGradient([0.5, 0.5], [1, 0.5]);
  await s.shot('tangent-key');

  // The bitangent key: a copy of the tangent one.
  await artist.keyAt([0, 0.97]);
  t.log(`${artist.count} actions (clicks, drags, colours and choices) from a blank document to Figure 8`);

  // The document is Figure 8's.
  const rest = await env.server.doc(id, token);
  const h = rest.document.highlight;
  assert(h.configs.length === 3, `${h.configs.length} keys, not three`);
  const keys = h.configs.map((c) => c.key);
  assert(keys[0][2] > 0.99 && keys[1][0] > 0.9 && keys[2][1] > 0.9, `the keys are not normal, tangent, bitangent: ${JSON.stringify(keys)}`);
  assert(h.configs.every((c) => c.parameterisation === 'cartesian'), `not every key looks its layers up in Cartesian coordinates: ${h.configs.map((c) => c.parameterisation)}`);
  const spread = (c) => {
    const r = [];
    for (let j = 0; j < 360; j++) r.push(curveRadius(h.angles, c.points, (2 * Math.PI * j) / 360));
    return Math.max(...r) / Math.min(...r);
  };
  const spreads = h.configs.map(spread);
  t.log(`outline max / min radius: ${spreads.map((x) => x.toFixed(2)).join(', ')}`);
  assert(spreads[0] < 1.1, `the normal key's outline is not a circle (max / min radius ${spreads[0]})`);
  assert(spreads[1] > 1.8 && spreads[2] > 1.8, 'the grazing keys\' outlines are not the rectangle');
  const texel = (layer, a, b, channels) => {
    if ('fill' in layer) return Array.isArray(layer.fill) ? layer.fill : [layer.fill];
    const n = layer.width;
    const bytes = Buffer.from(layer.data, 'base64');
    const f = new Float32Array(bytes.buffer, bytes.byteOffset, bytes.length / 4);
    const i = (Math.round(b * (n - 1)) * n + Math.round(a * (n - 1))) * channels;
    return Array.from(f.slice(i, i + channels));
  };
  const hue = ([r, g, b]) => {
    const mx = Math.max(r, g, b), mn = Math.min(r, g, b);
    if (mx - mn < 1e-6) return NaN;
    const hh = mx === r ? ((g - b) / (mx - mn)) % 6 : mx === g ? (b - r) / (mx - mn) + 2 : (r - g) / (mx - mn) + 4;
    return (60 * hh + 360) % 360;
  };
  const across = [0.1, 0.3, 0.5, 0.7, 0.92].map((a) => hue(texel(h.configs[1].color, a, 0.5, 3)));
  t.log(`the tangent key's colour across the rectangle: hues ${across.map((x) => x.toFixed(0)).join(', ')} degrees`);
  assert(across.every((x, k) => k === 0 || x < across[k - 1] - 20) && across[0] > 245 && across.at(-1) < 30,
    `the tangent key's colour is not a rainbow from violet to red: hues ${across.map((x) => x.toFixed(0))}`);
  assert(JSON.stringify(h.configs[2].color) === JSON.stringify(h.configs[1].color), 'the bitangent key is not the tangent key\'s copy');
  const white = texel(h.configs[0].color, 0.5, 0.5, 3);
  assert(white.every((v) => v > 0.9), `the normal key is not white at its centre: ${white}`);
  const fall = [0.5, 0.95].map((b) => texel(h.configs[0].intensity, 0.5, b, 1)[0]);
  assert(fall[0] > 0.9 && fall[1] < 0.2, `the normal key's intensity does not fall off to its edge: ${fall}`);

  // At a grazing light the plane view shows the rainbow: violet or blue to the left, red to the right.
  await artist.dragLight([0.97, 0]);
  const v = await s.version();
  await sleep(300);
  await s.settle('#plane-view', v);
  const row = await s.page.evaluate(() => {
    const c = document.querySelector('#plane-view');
    const copy = document.createElement('canvas');
    copy.width = c.width; copy.height = c.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(c, 0, 0);
    return [0.3, 0.7].map((fx) => {
      const d = ctx.getImageData(Math.floor(c.width * fx) - 2, Math.floor(c.height / 2) - 2, 4, 4).data;
      const m = [0, 0, 0];
      for (let i = 0; i < d.length; i += 4) for (let k = 0; k < 3; k++) m[k] += d[i + k] / (d.length / 4);
      return m;
    });
  });
  await s.shot('grazing-light');
  t.log(`plane view at the tangent key, 30% and 70% across: rgb ${row.map((m) => m.map((x) => x.toFixed(0)).join('/')).join(', ')}`);
  assert(row[0][2] > row[0][0] && row[1][0] > row[1][2], `the plane view does not show the rainbow across the rectangle: ${JSON.stringify(row)}`);
  // Nothing of it needed a scroll: not the page, and no panel (Playwright scrolls a control into
  // view before it clicks it; a panel scrolled from 0 would show that it had to).
  const scrolled = await s.page.evaluate(() => ({
    y: window.scrollY, over: document.scrollingElement.scrollHeight - window.innerHeight,
    panels: [...document.querySelectorAll('body *')].filter((e) => e.scrollTop > 0 || e.scrollLeft > 0).map((e) => e.id || e.className),
  }));
  assert(scrolled.y === 0 && scrolled.over <= 0 && scrolled.panels.length === 0, `the page or a panel scrolled (${JSON.stringify(scrolled)})`);
  assert(artist.scrolled.length === 0, `the artist would have had to scroll: ${artist.scrolled.join('; ')}`);
  assert(artist.count < 40, `Figure 8 took ${artist.count} actions`);
});

// The server draws and sends first the view a page lists first (docs/protocol.md, "view"): the
// studio lists the one the artist waits on: the 3D view after a sketch in the shape area (which
// draws the fitted curve itself), the plane view while painting on it.
runner.test('the view the artist waits on is listed first: 3D after a sketch or an orbit, plane while painting on it', async (t) => {
  const { s } = await openEditor(t, 'default');
  const lastViews = () => s.sentOfType('view').at(-1)?.views;
  await waitUntil(() => lastViews(), { timeout: 10000, what: 'a view message' });
  t.log(`at the start: ${JSON.stringify(lastViews())}`);
  assert(lastViews()[0] === 'model', `a fresh page lists ${JSON.stringify(lastViews())}`);
  await chooseTool(s, '#shape-tools', 'sketch');
  const E = await planeExtent(s);
  const stroke = polarStroke(SKETCH_R, 0, 2 * Math.PI, 40).map(planeToFrac(E));
  stroke.push(stroke[0]);
  const from = s.sent.length;
  await s.stroke('#shape-canvas', stroke, { steps: 1 });
  await nextAck(s, from, { kind: 'sketch-fit' });
  assert(lastViews()[0] === 'model', `after a sketch the page lists ${JSON.stringify(lastViews())}`);
  // A dab on the plane view: the result on the plane is what that waits on.
  const p = await s.box('#plane-view');
  await s.page.mouse.click(p.x + p.width * 0.5, p.y + p.height * 0.5);
  await waitUntil(() => lastViews()[0] === 'plane', { timeout: 5000, what: `the plane view listed first while painting on it (${JSON.stringify(lastViews())})` });
  const m = await s.box('#model-view');
  await s.page.mouse.move(m.x + m.width * 0.3, m.y + m.height * 0.5);
  await s.page.mouse.down();
  await s.page.mouse.move(m.x + m.width * 0.4, m.y + m.height * 0.5, { steps: 3 });
  await s.page.mouse.up();
  await waitUntil(() => lastViews()[0] === 'model', { timeout: 5000, what: `the 3D view listed first after an orbit (${JSON.stringify(lastViews())})` });
  t.log(`after a sketch: model first; painting on the plane view: plane first; after an orbit: ${JSON.stringify(lastViews())}`);
});

// ---- light -------------------------------------------------------------------------------------

runner.test('drag the light over the hemisphere: blend weights and 3D view change', async (t) => {
  const { d, s } = await openEditor(t, 'fig7-trefoil');
  const v0 = await s.version();
  await s.settle('#model-view', v0);
  await s.page.waitForFunction(() => JSON.parse(document.querySelector('#blend-weights')?.dataset.weights || '[]').length > 0, null, { timeout: 10000 });
  const w0 = JSON.parse(await s.attr('#blend-weights', 'data-weights'));
  const model0 = await s.grid('#model-view');
  const keys = (await env.server.doc(d.id, d.view_token)).document.highlight.configs.map((c) => c.key);
  t.log(`${keys.length} keys ${JSON.stringify(keys)}; weights ${JSON.stringify(w0)}`);
  assert(w0.length === keys.length, `#blend-weights holds ${w0.length} weights for ${keys.length} configurations`);
  await s.shot('opened');

  // Disk point -> widget fraction (web/js/light_widget.js: the unit disk is 0.9 of the half side).
  const toFrac = ([x, y]) => [(x * 0.9 + 1) / 2, (1 - y * 0.9) / 2];
  const path = [];
  for (let k = 0; k <= 30; k++) { const u = -0.75 + (1.5 * k) / 30; path.push([u, -0.35 + 0.3 * Math.sin(Math.PI * k / 30)]); }
  const nearKey = path.slice(0, 2).some((p) => keys.some((kk) => Math.hypot(kk[0] - p[0], kk[1] - p[1]) < 0.12));
  assert(!nearKey, 'the drag would start on a key (test geometry)');
  const views0 = s.sentOfType('view').length;
  const frames0 = (await s.frameState('#model-view')).frames;
  await s.stroke('#light-widget', path.map(toFrac), { steps: 3, pauseMs: 15 });
  const views = s.sentOfType('view').slice(views0);
  await s.page.waitForFunction((w) => document.querySelector('#blend-weights').dataset.weights !== w, JSON.stringify(w0), { timeout: 10000 });
  const m1 = await s.settle('#model-view', v0);
  const w1 = JSON.parse(await s.attr('#blend-weights', 'data-weights'));
  const model1 = await s.grid('#model-view');
  await s.shot('light-dragged');
  const light = await s.page.evaluate(() => window.glintStudio?.light);
  t.log(`${views.length} view messages during the drag, ${m1.frames - frames0} frames; last light ${JSON.stringify(views.at(-1)?.light)}; studio light ${JSON.stringify(light)}`);
  t.log(`weights after: ${JSON.stringify(w1)}`);
  assert(views.length >= 3, `only ${views.length} view messages while dragging the light`);
  assert(w1.length === keys.length, `#blend-weights holds ${w1.length} weights`);
  const sum = w1.reduce((a, b) => a + b, 0);
  assert(Math.abs(sum - 1) < 1e-3, `the blend weights sum to ${sum}`);
  assert(w1.some((w, k) => Math.abs(w - w0[k]) > 0.01), 'the blend weights did not change');
  const dm = gridDiff(model0, model1);
  t.log(`model view: ${describeDiff(dm)}`);
  assert(dm.changed > 0 && dm.max > 15, `the 3D view did not change with the light: ${describeDiff(dm)}`);
  if (light) {
    const end = path.at(-1);
    assert(Math.hypot(light[0] - end[0], light[1] - end[1]) < 0.05, `the light ${JSON.stringify(light)} is not where the drag ended ${JSON.stringify(end)}`);
  }
  // The weights shown are the server's for that light (a `weights` request of our own).
  const ans = await s.page.evaluate(async (l) => {
    const cfg = await (await fetch('/api/config')).json();
    const url = new URL(cfg.ws_url, location.href);
    const q = new URLSearchParams(location.search);
    const token = new URLSearchParams(location.hash.slice(1)).get('token');
    return new Promise((resolve) => {
      const ws = new WebSocket(url);
      const timer = setTimeout(() => resolve({ error: 'timeout' }), 10000);
      ws.onopen = () => ws.send(JSON.stringify({ type: 'hello', protocol: 1, doc: q.get('doc'), token, name: 'probe' }));
      ws.onmessage = (e) => {
        if (typeof e.data !== 'string') return;
        const m = JSON.parse(e.data);
        if (m.type === 'welcome') ws.send(JSON.stringify({ type: 'weights', seq: 7, light: l }));
        if (m.type === 'weights' || m.type === 'error') { clearTimeout(timer); ws.close(); resolve(m); }
      };
    });
  }, light);
  t.log(`server weights at the studio's light: ${JSON.stringify(ans.weights ?? ans)}`);
  if (ans.weights) assert(ans.weights.every((w, k) => Math.abs(w - w1[k]) < 1e-6), `#blend-weights ${JSON.stringify(w1)} differ from the server's ${JSON.stringify(ans.weights)} at the same light`);
});

// ---- accessibility -----------------------------------------------------------------------------

runner.test('accessibility: names of the tool controls, Tab reaches every tool', async (t) => {
  const { s } = await openEditor(t, 'default');
  await s.shot('opened');
  const roots = ['#shape-tools', '#colour-tools', '#topbar', '#side-panel', '#model-panel'];
  const controls = await controlsWithNames(s.page, roots);
  t.writeJSON('controls.json', controls);
  for (const r of roots) assert(!controls.some((c) => c.root === r && c.missing), `${r} is missing from the page`);
  const unnamed = controls.filter((c) => c.visible && !c.name);
  t.log(`${controls.length} controls in ${roots.join(' ')}; ${controls.filter((c) => c.visible).length} visible; unnamed: ${unnamed.length}`);
  const titleOnly = controls.filter((c) => c.visible && c.via === 'title');
  if (titleOnly.length) t.log(`named by title only: ${titleOnly.map((c) => c.id || c.tool || c.html).join(', ')}`);
  assert(unnamed.length === 0, `controls without an accessible name:\n  ${unnamed.map((c) => c.html).join('\n  ')}`);

  const tools = controls.filter((c) => (c.root === '#shape-tools' || c.root === '#colour-tools') && c.visible && !c.disabled && c.tag === 'button');
  const seq = await tabSequence(s.page, 160);
  t.writeJSON('tab-order.json', seq);
  const reached = new Set(seq.filter(Boolean).map((e) => `${e.id}|${e.tool}`));
  const missed = tools.filter((c) => !reached.has(`${c.id}|${c.tool}`) && c.tool);
  t.log(`Tab visited ${new Set(seq.filter(Boolean).map((e) => e.key)).size} distinct elements; tool buttons in the tool areas: ${tools.filter((c) => c.tool).length}, missed ${missed.length}`);
  assert(missed.length === 0, `tool buttons Tab never reaches: ${missed.map((c) => c.tool).join(', ')}`);
  // Focus moves through the tools in order (shape tools before colour tools, as on the page).
  const order = seq.filter((e) => e && e.tool && e.area).map((e) => `${e.area}:${e.tool}`);
  t.log(`tool focus order: ${[...new Set(order)].join(' ')}`);
  const firstColour = order.findIndex((x) => x.startsWith('#colour-tools'));
  const lastShape = order.findIndex((x) => x.startsWith('#shape-tools'));
  assert(lastShape >= 0 && firstColour > lastShape, 'Tab does not reach the shape tools before the colour tools');
  // A tool button works from the keyboard: focus it, press Enter.
  await s.page.locator('#shape-tools [data-tool=select-arc]').focus();
  await s.page.keyboard.press('Enter');
  const pressed = await s.attr('#shape-tools [data-tool=select-arc]', 'aria-pressed');
  assert(pressed === 'true', `Enter on the focused select-arc tool left aria-pressed ${pressed}`);
  await s.shot('keyboard-tool');
  // Names that say which control is which: the same name on several controls of one area is
  // ambiguous to a screen reader (reported, not failed).
  const byName = new Map();
  for (const c of controls.filter((c) => c.visible)) {
    const k = `${c.root}|${c.name.toLowerCase()}`;
    byName.set(k, [...(byName.get(k) ?? []), c.id || c.tool || c.html.slice(0, 40)]);
  }
  const dup = [...byName].filter(([, v]) => v.length > 1).map(([k, v]) => `${k.split('|')[1]} (${k.split('|')[0]}: ${v.join(', ')})`);
  if (dup.length) t.log(`controls sharing one accessible name: ${dup.join('; ')}`);
  // The light widget works from the keyboard (arrow keys move the light).
  const light0 = await s.page.evaluate(() => window.glintStudio?.light);
  const views0 = s.sentOfType('view').length;
  await s.page.locator('#light-widget').focus();
  await s.page.keyboard.press('ArrowLeft');
  await s.page.keyboard.press('ArrowLeft');
  await sleep(300);
  const light1 = await s.page.evaluate(() => window.glintStudio?.light);
  t.log(`light before ${JSON.stringify(light0)}, after two ArrowLeft on #light-widget ${JSON.stringify(light1)}; view messages ${s.sentOfType('view').length - views0}`);
  assert(s.sentOfType('view').length > views0, 'arrow keys on the focused light widget do not move the light');
});

// ---- what an edit redraws -----------------------------------------------------------------------

runner.test('an edit redraws only what it changed; "saving…" only while an ack is slow', async (t) => {
  const { s } = await openEditor(t, 'default');
  let v = await s.version();
  await s.settle('#model-view', v);
  // Count the areas' drawings and every text #save-status shows, from here on.
  await s.page.evaluate(() => {
    const studio = window.glintStudio;
    const counts = window.__draws = { shape: 0, colour: 0, light: 0 };
    for (const [name, area] of [['shape', studio.shape], ['colour', studio.colour], ['light', studio.lightWidget]]) {
      const draw = area.draw.bind(area);
      area.draw = () => { counts[name] += 1; return draw(); };
    }
    const el = document.querySelector('#save-status');
    const texts = window.__saveTexts = [];
    new MutationObserver(() => texts.push(el.textContent)).observe(el, { childList: true, characterData: true, subtree: true });
  });
  // Draws already queued (the colour canvas's blur when a tool button takes the focus asks for
  // one on the next animation frame) land before the counts are read and reset.
  const take = () => s.page.evaluate(async () => {
    await new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)));
    const out = { draws: { ...window.__draws }, texts: [...window.__saveTexts] };
    for (const k of Object.keys(window.__draws)) window.__draws[k] = 0;
    window.__saveTexts.length = 0;
    return out;
  });

  // A brush stroke in the colour area: the colour area draws; the shape area and the light
  // widget show nothing it changes and keep their pixels; a quick ack goes straight to "saved".
  await chooseTool(s, '#colour-tools', 'brush');
  await take();
  let from = s.sent.length;
  await s.stroke('#colour-canvas', [[0.3, 0.5], [0.4, 0.5], [0.5, 0.5]].map(layerToFrac), { steps: 2 });
  const brush = await nextAck(s, from, { kind: 'brush-stroke' });
  v = await s.waitVersion(brush.ack.version);
  await s.settle('#model-view', v);
  const afterBrush = await take();
  t.log(`brush stroke (ack ${brush.ack.version}): draws ${JSON.stringify(afterBrush.draws)}, #save-status showed ${JSON.stringify(afterBrush.texts)}`);
  assert(afterBrush.draws.colour > 0, 'the colour area did not draw the brush stroke');
  assert(afterBrush.draws.shape === 0 && afterBrush.draws.light === 0,
    `a brush stroke redrew areas it cannot change: ${JSON.stringify(afterBrush.draws)}`);
  assert(!afterBrush.texts.includes('saving…'), `a quick ack still flashed "saving…": ${JSON.stringify(afterBrush.texts)}`);
  assert(afterBrush.texts.at(-1) === `saved, version ${v}`, `#save-status shows ${JSON.stringify(afterBrush.texts.at(-1))}, not "saved, version ${v}"`);

  // A sketch redraws the shape area, not the colour area.
  await chooseTool(s, '#shape-tools', 'sketch');
  await take();
  from = s.sent.length;
  const E = await planeExtent(s);
  const closed = polarStroke((th) => 0.8 * SKETCH_R(th), 0, 2 * Math.PI, 48).map(planeToFrac(E));
  closed.push(closed[0]);
  await s.stroke('#shape-canvas', closed, { steps: 2 });
  const sketch = await nextAck(s, from, { kind: 'sketch-fit' });
  v = await s.waitVersion(sketch.ack.version);
  await s.settle('#model-view', v);
  const afterSketch = await take();
  t.log(`sketch (ack ${sketch.ack.version}): draws ${JSON.stringify(afterSketch.draws)}`);
  assert(afterSketch.draws.shape > 0, 'the shape area did not draw the fitted curve');
  assert(afterSketch.draws.colour === 0, `a sketch redrew the colour area: ${JSON.stringify(afterSketch.draws)}`);

  // With the server stopped the ack is slow: "saving…" shows, then "saved" once it comes.
  await chooseTool(s, '#colour-tools', 'brush');
  env.server.pause();
  try {
    await s.stroke('#colour-canvas', [[0.3, 0.3], [0.4, 0.3]].map(layerToFrac), { steps: 2 });
    await s.page.waitForFunction(() => document.querySelector('#save-status').textContent === 'saving…', null, { timeout: 3000 });
    await s.shot('saving');
  } finally {
    env.server.resume();
  }
  await s.page.waitForFunction((n) => document.querySelector('#save-status').textContent === `saved, version ${n}`, v + 1, { timeout: 10000 });
  t.log(`slow ack: #save-status showed ${JSON.stringify((await take()).texts)}`);
});

// ---- the DOM contract --------------------------------------------------------------------------

runner.test('DOM contract of web/README.md; the owner link lists the documents', async (t) => {
  const readme = fs.readFileSync(path.join(args.source, 'web', 'README.md'), 'utf8');
  const table = readme.split('## Layout')[1].split('State the tests read')[0];
  const ids = [...new Set([...table.matchAll(/`#([a-z][a-z0-9-]*)`/g)].map((m) => m[1]))];
  const { d, s } = await openEditor(t, 'default');
  const missing = await s.page.evaluate((ids) => ids.filter((id) => !document.getElementById(id)), ids);
  t.log(`${ids.length} ids in web/README.md's layout table; missing from the page: ${JSON.stringify(missing)}`);
  assert(missing.length === 0, `ids of web/README.md missing from the studio: ${missing.join(', ')}`);
  // Both views' first frames arrive in either order (the smaller one decodes first): wait for
  // both before reading the attributes.
  await s.page.waitForFunction(() => ['model-view', 'plane-view'].every((id) => Number(document.getElementById(id).dataset.frames) > 0), null, { timeout: 15000 }).catch(() => {});
  const state = await s.page.evaluate(() => ({
    connection: document.querySelector('#connection').dataset.state,
    version: document.querySelector('#save-status').dataset.version,
    role: document.body.dataset.role,
    weights: document.querySelector('#blend-weights').dataset.weights,
    model: { ...document.querySelector('#model-view').dataset },
    plane: { ...document.querySelector('#plane-view').dataset },
    live: document.querySelector('#messages').getAttribute('aria-live'),
  }));
  t.log(`state attributes: ${JSON.stringify(state)}`);
  assert(state.connection === 'connected' && state.role === 'edit', 'connection/role attributes');
  assert(Number.isInteger(Number(state.version)), `#save-status[data-version] is ${state.version}`);
  assert(Array.isArray(JSON.parse(state.weights)), '#blend-weights[data-weights] is not a JSON array');
  for (const v of ['model', 'plane']) {
    assert(Number(state[v].frames) > 0 && Number(state[v].version) === Number(state.version), `#${v}-view data-frames/data-version: ${JSON.stringify(state[v])}`);
  }
  assert(state.live, '#messages has no aria-live');
  await s.page.locator('#help-button').click();
  await s.page.waitForSelector('#help-sheet[open]', { timeout: 5000 });
  await s.shot('help-sheet');
  await s.page.keyboard.press('Escape');

  // The owner link: the document list, one entry per document, each a link to it.
  const o = await Studio.open(t, env.browser, env.server, { doc: '', token: '', label: 'owner', viewport: VIEWPORT, waitConnected: false });
  await o.page.goto(`${env.server.base}/#owner=${env.server.owner}`);
  await o.page.waitForSelector('#doc-list[open] #doc-items li', { timeout: 10000 });
  await sleep(300);
  const listed = await o.page.locator('#doc-items li a').evaluateAll((as) => as.map((a) => a.getAttribute('href')));
  const docs = await env.server.docs();
  t.log(`owner's document list: ${listed.length} links for ${Object.keys(docs).length} documents`);
  await o.shot('document-list');
  assert(listed.length === Object.keys(docs).length, `the owner's list shows ${listed.length} documents, the server has ${Object.keys(docs).length}`);
  assert(listed.some((h) => h.includes(`doc=${d.id}`)), `the owner's list has no link to ${d.id}`);
});

process.exitCode = await runner.run();
