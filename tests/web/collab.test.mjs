// The studio with several people, against a real `glint serve` on free loopback ports: two
// editors on one document (an edit in one shows in the other; undo undoes only one's own op;
// each sees the other's cursor over the 3D view and on the sketching plane), the
// view-only link (no tools, its ops refused), and losing the server (the page shows it, reconnects
// and catches up with an edit made while it was away). Screenshots of every step go to
// ARTIFACTS/collab/TEST/.
//
//   node tests/web/collab.test.mjs --glint build/cli/glint [--source .] [--artifacts DIR]
//                                  [--only REGEX] [--keep]
import {
  Studio, assert, describeDiff, gridDiff, sleep, studioSuite, waitUntil,
} from './harness.mjs';
import {
  SKETCH_R, VIEWPORT, axeScan, chooseTool, layerOf, layerToFrac, nextAck, planeExtent, planeToFrac,
  polarStroke, radii, sameJSON,
} from './common.mjs';

const { args, runner, env } = studioSuite('collab');

const open = (t, d, token, label, extra = {}) =>
  Studio.open(t, env.browser, env.server, { doc: d.id, token, label, viewport: VIEWPORT, name: label, ...extra });

async function sketch(s) {
  await chooseTool(s, '#shape-tools', 'sketch');
  const E = await planeExtent(s);
  const pts = polarStroke(SKETCH_R, 0, 2 * Math.PI, 60).map(planeToFrac(E));
  pts.push(pts[0]);
  const from = s.sent.length;
  await s.stroke('#shape-canvas', pts, { steps: 2 });
  return nextAck(s, from, { kind: 'sketch-fit' });
}

async function brush(s, y = 0.5) {
  await chooseTool(s, '#colour-tools', 'brush');
  const pts = [];
  for (let k = 0; k <= 12; k++) pts.push([0.55 + 0.02 * k, y]);
  const from = s.sent.length;
  await s.stroke('#colour-canvas', pts.map(layerToFrac), { steps: 2 });
  return nextAck(s, from, { kind: 'brush-stroke' });
}

// Who made a log entry (GET /api/docs/{id}/ops): its display name, `name` since the author
// identities of issue 16 made `author` the public author id (before: `author` was the name).
const whoseEntry = (o) => o.name ?? o.author;

const curvesOf = (doc) => ({ angles: doc.document.highlight.angles, points: doc.document.highlight.configs.map((c) => c.points) });

// ---- two editors -------------------------------------------------------------------------------

runner.test('two editors: an edit shows in the other; undo undoes only my op', async (t) => {
  const d = await env.server.newDoc('default', 'two editors');
  const a = await open(t, d, d.edit_token, 'alice');
  const b = await open(t, d, d.edit_token, 'bob');
  const doc0 = await env.server.doc(d.id, d.view_token);
  const v0 = doc0.version;
  await a.settle('#model-view', v0);
  await b.settle('#model-view', v0);
  // Each page lists the other in #presence.
  await waitUntil(async () => (await a.page.locator('#presence [data-client]').count()) >= 2, { what: 'alice to see bob in #presence', timeout: 10000 });
  const bModel0 = await b.grid('#model-view');
  await a.shot('both-open');
  await b.shot('both-open');

  // Alice sketches: Bob's page shows the new version and a new picture.
  const sa = await sketch(a);
  t.log(`alice: sketch-fit acked at version ${sa.ack.version}`);
  await b.waitVersion(sa.ack.version);
  const bm = await b.settle('#model-view', sa.ack.version);
  const bModel1 = await b.grid('#model-view');
  const d1 = gridDiff(bModel0, bModel1);
  t.log(`bob at version ${await b.version()}, model view at ${bm.version}: ${describeDiff(d1)}`);
  assert(d1.changed > 0 && d1.max > 15, `alice's sketch did not change bob's 3D view: ${describeDiff(d1)}`);
  await b.shot('sees-alice-sketch');
  const opMsg = b.receivedOfType('op').find((m) => m.version === sa.ack.version);
  assert(opMsg && opMsg.name === 'alice', `bob received no op from alice at version ${sa.ack.version}: ${JSON.stringify(opMsg)}`);

  // Bob brushes the colour layer: Alice sees it.
  const aPlane0 = await a.grid('#plane-view');
  const bb = await brush(b);
  t.log(`bob: brush-stroke acked at version ${bb.ack.version}`);
  await a.waitVersion(bb.ack.version);
  await a.settle('#plane-view', bb.ack.version);
  const aPlane1 = await a.grid('#plane-view');
  const dp = gridDiff(aPlane0, aPlane1);
  t.log(`alice's plane view after bob's brush: ${describeDiff(dp)}`);
  assert(dp.changed > 0, 'bob\'s brush stroke did not change alice\'s plane view');
  const doc2 = await env.server.doc(d.id, d.view_token);
  await a.shot('sees-bob-brush');

  // Alice undoes (the #undo button): her sketch goes, Bob's brush stays.
  const before = a.sent.length;
  await a.page.locator('#undo').click();
  await waitUntil(() => a.sent.slice(before).some((e) => e.msg.type === 'undo'), { what: 'the page to send undo', timeout: 5000 });
  const v3 = doc2.version + 1;
  await a.waitVersion(v3);
  await b.waitVersion(v3);
  const doc3 = await env.server.doc(d.id, d.view_token);
  const log = (await env.server.ops(d.id, d.view_token)).ops;
  t.log(`ops log: ${log.map((o) => `${o.version}:${o.kind}:${o.op.kind}:${whoseEntry(o)}`).join(' ')}`);
  assert(doc3.version === v3, `REST version ${doc3.version} after alice's undo, expected ${v3}`);
  assert(log.at(-1).kind === 'undo' && whoseEntry(log.at(-1)) === 'alice', `the last log entry is not alice's undo: ${JSON.stringify(log.at(-1))}`);
  assert(sameJSON(curvesOf(doc3), curvesOf(doc0)), 'alice\'s undo did not restore the curve she replaced');
  assert(layerOf(doc3, 0, 'color') === layerOf(doc2, 0, 'color'), 'alice\'s undo changed bob\'s brush stroke (colour layer)');
  assert(layerOf(doc3, 0, 'color') !== layerOf(doc0, 0, 'color'), 'bob\'s brush stroke is gone after alice\'s undo');
  await a.settle('#model-view', v3);
  await b.settle('#model-view', v3);
  await a.shot('after-alice-undo');
  await b.shot('after-alice-undo');
  const mirrorA = await a.page.evaluate(() => window.glintStudio?.mirror?.doc?.highlight.configs[0].points.map((p) => p.radius));
  if (mirrorA) assert(sameJSON(mirrorA, radii(doc3)), 'alice\'s page shows another curve than the server holds after the undo');

  // Bob undoes with Ctrl+Z: his brush goes; the curve stays as it is.
  await b.page.evaluate(() => document.activeElement?.blur?.());
  await b.page.keyboard.press('Control+z');
  await b.waitVersion(v3 + 1);
  await a.waitVersion(v3 + 1);
  const doc4 = await env.server.doc(d.id, d.view_token);
  const last = (await env.server.ops(d.id, d.view_token, v3)).ops.at(-1);
  t.log(`after bob's Ctrl+Z: last log entry ${last.version}:${last.kind}:${last.op.kind}:${whoseEntry(last)}`);
  assert(last.kind === 'undo' && whoseEntry(last) === 'bob', `Ctrl+Z on bob's page did not undo bob's op: ${JSON.stringify({ kind: last.kind, author: last.author, name: last.name })}`);
  assert(layerOf(doc4, 0, 'color') === layerOf(doc0, 0, 'color'), 'bob\'s undo did not restore the colour layer');
  assert(sameJSON(curvesOf(doc4), curvesOf(doc0)), 'bob\'s undo changed the curve');
  await a.settle('#model-view', v3 + 1);
  await a.shot('after-bob-undo');

  // Nothing left for alice to undo: the page says so in plain words (the server answers
  // nothing-to-undo), and the document does not change.
  await a.page.locator('#undo').click();
  await waitUntil(() => a.receivedOfType('reject').some((m) => m.code === 'nothing-to-undo'), { what: 'nothing-to-undo', timeout: 5000 });
  await sleep(300);
  const msg = await a.page.locator('#messages').innerText();
  t.log(`alice's #messages after a third undo: ${JSON.stringify(msg)}`);
  t.check(/nothing to undo/i.test(msg), `#messages does not say there is nothing to undo: ${JSON.stringify(msg)}`);
  assert((await env.server.doc(d.id, d.view_token)).version === v3 + 1, 'a refused undo changed the document');
});

// ---- the view-only link ------------------------------------------------------------------------

runner.test('presence: the other editor\'s cursor shows over the 3D view and on the sketching plane', async (t) => {
  const d = await env.server.newDoc('default', 'presence');
  const a = await open(t, d, d.edit_token, 'alice');
  const b = await open(t, d, d.edit_token, 'bob');
  await a.settle('#model-view', 0);
  await b.settle('#model-view', 0);
  await waitUntil(async () => (await a.page.locator('#presence [data-client]').count()) === 2, { timeout: 10000, what: 'alice to see two avatars' });
  // Bob's pointer over his 3D view, ending at 30% across and 40% down.
  const box = await b.box('#model-view');
  for (let k = 0; k <= 6; k++) await b.page.mouse.move(box.x + box.width * (0.1 + 0.2 * k / 6), box.y + box.height * (0.2 + 0.2 * k / 6));
  await b.page.mouse.move(box.x + box.width * 0.3, box.y + box.height * 0.4);
  await a.page.waitForFunction(() => {
    const { width: w, height: h } = window.glintStudio.modelView;
    return window.glintStudio.cursors('model').some((c) => c.name === 'bob' && Math.abs(c.x / w - 0.3) < 0.02 && Math.abs(c.y / h - 0.4) < 0.02);
  }, null, { timeout: 5000 }).catch(() => {});
  const seen = await a.page.evaluate(() => {
    const c = window.glintStudio.cursors('model').find((q) => q.name === 'bob');
    const overlay = document.querySelector('#model-overlay');
    const { width: w, height: h } = window.glintStudio.modelView;
    const px = overlay.getContext('2d').getImageData(0, 0, overlay.width, overlay.height).data;
    // Where the overlay has marks: their bounding box, as fractions of the frame.
    let x0 = 1, y0 = 1, x1 = 0, y1 = 0, n = 0;
    for (let y = 0; y < overlay.height; y++)
      for (let x = 0; x < overlay.width; x++)
        if (px[(y * overlay.width + x) * 4 + 3] > 0) { n++; x0 = Math.min(x0, x / w); x1 = Math.max(x1, x / w); y0 = Math.min(y0, y / h); y1 = Math.max(y1, y / h); }
    return { cursor: [c.x / w, c.y / h], overlay: [overlay.width, overlay.height], frame: [w, h], marked: n, bbox: [x0, y0, x1, y1] };
  });
  t.log(`alice sees bob's 3D-view cursor at ${seen.cursor.map((v) => v.toFixed(3))} of the frame; her overlay ${seen.overlay.join('x')} (frame ${seen.frame.join('x')}) has ${seen.marked} marked pixels in [${seen.bbox.map((v) => v.toFixed(2))}]`);
  await a.shot('bob-cursor-on-3d-view');
  assert(Math.abs(seen.cursor[0] - 0.3) < 0.02 && Math.abs(seen.cursor[1] - 0.4) < 0.02, `bob's cursor is at ${seen.cursor}, not where his pointer stopped (0.3, 0.4)`);
  assert(seen.overlay[0] === seen.frame[0] && seen.overlay[1] === seen.frame[1], 'the 3D view\'s overlay is not the frame\'s size');
  assert(seen.marked > 20 && seen.bbox[0] > 0.25 && seen.bbox[0] < 0.3 && seen.bbox[1] < 0.4 && seen.bbox[1] > 0.3,
    `the overlay's marks [${seen.bbox}] are not around bob's cursor (0.3, 0.4)`);
  const model = await a.grid('#model-view');
  assert(model.how === 'drawImage(canvas)', `the 3D view was read by ${model.how}`);

  // Bob's pointer over his shape area: alice's shape area has his cursor on the plane.
  const E = await planeExtent(b);
  const sb = await b.box('#shape-canvas');
  const [fx, fy] = planeToFrac(E)([0.1, -0.05]);
  await b.page.mouse.move(sb.x + sb.width * (fx - 0.05), sb.y + sb.height * fy);
  await b.page.mouse.move(sb.x + sb.width * fx, sb.y + sb.height * fy);
  // The last position always goes out (presence is throttled to one message per 50 ms).
  await a.page.waitForFunction(() => window.glintStudio.cursors('plane').some((c) => c.name === 'bob' && Math.abs(c.x - 0.1) < 0.02), null, { timeout: 5000 })
    .catch(() => {});
  const onPlane = await a.page.evaluate(() => window.glintStudio.cursors('plane').find((c) => c.name === 'bob'));
  t.log(`alice sees bob's plane cursor at (${onPlane.x.toFixed(3)}, ${onPlane.y.toFixed(3)})`);
  assert(Math.abs(onPlane.x - 0.1) < 0.02 && Math.abs(onPlane.y + 0.05) < 0.02, `bob's plane cursor is at (${onPlane.x}, ${onPlane.y}), not (0.1, -0.05)`);
  await a.shot('bob-cursor-on-plane');
});

runner.test('view-only link: no tools, ops refused, still follows edits', async (t) => {
  const d = await env.server.newDoc('default', 'view only');
  const v = await open(t, d, d.view_token, 'viewer');
  await v.page.waitForFunction(() => document.body.dataset.role === 'view', null, { timeout: 10000 });
  const v0 = await v.version();
  await v.settle('#model-view', v0);
  await v.shot('opened');

  // No editing control can be used: absent, hidden or disabled.
  const usable = await v.page.evaluate(() => {
    const sel = '#shape-tools button, #shape-tools input, #colour-tools button, #colour-tools input, #colour-tools select, ' +
      '#undo, #redo, #key-add, #key-remove, #share-edit, #mesh-upload, #mesh-select, #diffuse-color, #control-count, #import-image';
    return [...document.querySelectorAll(sel)].filter((e) => {
      const r = e.getBoundingClientRect();
      const st = getComputedStyle(e);
      const shown = r.width > 0 && r.height > 0 && st.visibility !== 'hidden' && st.display !== 'none';
      const inert = e.disabled || e.closest('[inert]') || st.pointerEvents === 'none' || e.getAttribute('aria-disabled') === 'true';
      return shown && !inert;
    }).map((e) => e.id || `${e.closest('[id]')?.id} ${e.dataset.tool || e.dataset.layer || e.textContent.trim()}`);
  });
  t.log(`editing controls a viewer can use: ${JSON.stringify(usable)}`);
  assert(usable.length === 0, `the view-only page offers editing controls: ${usable.join(', ')}`);
  const toolsShown = await v.page.locator('#shape-tools [data-tool], #colour-tools [data-tool]').evaluateAll((els) => els.filter((e) => e.getBoundingClientRect().width > 0).length);
  t.log(`tool buttons visible to the viewer: ${toolsShown}`);

  // Strokes in the areas send nothing.
  const from = v.sent.length;
  await v.stroke('#shape-canvas', polarStroke(() => 0.3, 0, 2 * Math.PI, 30).map(planeToFrac(await planeExtent(v))), { steps: 2 });
  await v.stroke('#colour-canvas', [[0.2, 0.5], [0.4, 0.5], [0.6, 0.5]], { steps: 4 });
  await sleep(500);
  const sentOps = v.sent.slice(from).filter((e) => ['op', 'undo', 'redo'].includes(e.msg.type));
  assert(sentOps.length === 0, `the viewer's page sent ${sentOps.length} edits: ${JSON.stringify(sentOps.map((e) => e.msg.op?.kind ?? e.msg.type))}`);
  await v.shot('after-strokes');

  // An op sent anyway is refused: through the studio's own connection when it exposes one, and
  // through a raw WebSocket from the page with the view token.
  const viaStudio = await v.page.evaluate(async () => {
    const s = window.glintStudio;
    if (!s?.sendOp) return { skipped: 'window.glintStudio.sendOp is not exposed' };
    try {
      const ack = await s.sendOp({ kind: 'scale-curve', config: 0, factor: 0.5 });
      return { acked: ack };
    } catch (e) {
      return { rejected: e };
    }
  });
  t.log(`glintStudio.sendOp as a viewer: ${JSON.stringify(viaStudio)}`);
  if (!viaStudio.skipped) assert(viaStudio.rejected?.code === 'read-only', `a viewer's op through glintStudio.sendOp was not refused as read-only: ${JSON.stringify(viaStudio)}`);
  const raw = await v.page.evaluate(async ({ doc, token }) => {
    const cfg = await (await fetch('/api/config')).json();
    const url = new URL(cfg.ws_url, location.href);
    return new Promise((resolve) => {
      const ws = new WebSocket(url);
      const got = [];
      const timer = setTimeout(() => resolve({ timeout: true, got }), 10000);
      ws.onopen = () => ws.send(JSON.stringify({ type: 'hello', protocol: 1, doc, token, name: 'raw-viewer' }));
      ws.onmessage = (e) => {
        if (typeof e.data !== 'string') return;
        const m = JSON.parse(e.data);
        got.push(m.type);
        if (m.type === 'welcome') {
          ws.send(JSON.stringify({ type: 'op', seq: 1, op: { kind: 'scale-curve', config: 0, factor: 0.5 } }));
          ws.send(JSON.stringify({ type: 'undo', seq: 2 }));
        }
        if (m.type === 'reject' && m.seq === 2) { clearTimeout(timer); ws.close(); resolve({ role: got.role, rejects: [...(got.rejects ?? []), m] }); }
        if (m.type === 'welcome') got.role = m.role;
        if (m.type === 'reject' && m.seq === 1) got.rejects = [m];
      };
    });
  }, { doc: d.id, token: d.view_token });
  t.log(`raw WebSocket with the view token: ${JSON.stringify(raw)}`);
  assert(raw.role === 'view', `the view token's welcome has role ${raw.role}`);
  assert(raw.rejects?.length === 2 && raw.rejects.every((m) => m.code === 'read-only'), `a viewer's op and undo were not both refused read-only: ${JSON.stringify(raw)}`);
  const after = await env.server.doc(d.id, d.view_token);
  assert(after.version === v0, `the document changed (version ${after.version}) though only a viewer sent ops`);
  assert(await v.version() === v0, 'the viewer\'s page shows another version though nothing changed');
  const msg = await v.page.locator('#messages').innerText();
  t.log(`viewer's #messages: ${JSON.stringify(msg)}`);
  await v.shot('after-refused-ops');

  // The viewer still sees others' edits (an op over REST with the edit token).
  const before = await v.grid('#model-view');
  const posted = await env.server.postOps(d.id, d.edit_token, { kind: 'scale-curve', config: 0, factor: 0.6 });
  await v.waitVersion(posted.version);
  await v.settle('#model-view', posted.version);
  const dm = gridDiff(before, await v.grid('#model-view'));
  t.log(`viewer after an edit at version ${posted.version}: ${describeDiff(dm)}`);
  assert(dm.changed > 0, 'the viewer\'s 3D view did not follow the edit');
  await v.shot('follows-edit');
});

// ---- losing the server -------------------------------------------------------------------------

runner.test('server goes away: the page shows it, reconnects and catches up', async (t) => {
  const d = await env.server.newDoc('default', 'reconnect');
  const s = await open(t, d, d.edit_token, 'editor');
  const v0 = await s.version();
  await s.settle('#model-view', v0);
  const model0 = await s.grid('#model-view');
  await s.shot('connected');
  const { port, wsPort } = env.server;

  // Stop the server: the page says it is not connected.
  const stopped = Date.now();
  await env.server.stop();
  await s.page.waitForFunction(() => ['offline', 'connecting'].includes(document.querySelector('#connection').dataset.state), null, { timeout: 15000 });
  const state = await s.connectionState();
  t.log(`#connection[data-state] = ${state} ${Date.now() - stopped} ms after the server stopped; #save-status: ${JSON.stringify(await s.page.locator('#save-status').innerText())}`);
  await s.shot('server-stopped');

  // An edit the page cannot see happen: over REST on a second server on the same data folder.
  const made = await env.server.withSideServer((base) => env.server.postOps(d.id, d.edit_token, { kind: 'scale-curve', config: 0, factor: 0.7 }, base));
  t.log(`edit made while the page was away: version ${made.version}`);
  assert(made.version === v0 + 1, `the side server made version ${made.version}`);
  // An edit tried on the page while it is away is not lost silently: it is refused in words.
  const from = s.sent.length;
  await chooseTool(s, '#colour-tools', 'brush');
  await s.stroke('#colour-canvas', [[0.2, 0.3], [0.3, 0.3], [0.4, 0.3]], { steps: 3 });
  await sleep(300);
  const offlineMsg = await s.page.locator('#messages').innerText();
  t.log(`#messages after a stroke while offline: ${JSON.stringify(offlineMsg)}; ops sent ${s.sent.slice(from).filter((e) => e.msg.type === 'op').length}`);
  t.check(/not connected|offline|not sent/i.test(offlineMsg), `a stroke made while offline is not reported: ${JSON.stringify(offlineMsg)}`);

  // The server comes back on the same ports: the page reconnects and shows the new version.
  await env.server.start({ port, wsPort });
  const restarted = Date.now();
  await s.waitConnected(30000);
  t.log(`reconnected ${Date.now() - restarted} ms after the restart`);
  const v1 = await s.waitVersion(made.version, 10000);
  const m1 = await s.settle('#model-view', made.version);
  const dm = gridDiff(model0, await s.grid('#model-view'));
  t.log(`after the reconnect: page version ${v1}, model view version ${m1.version}: ${describeDiff(dm)}`);
  assert(dm.changed > 0, 'the 3D view does not show the edit made while the page was away');
  const rest = await env.server.doc(d.id, d.view_token);
  const mirror = await s.page.evaluate(() => window.glintStudio?.mirror?.doc?.highlight.configs[0].points.map((p) => p.radius));
  if (mirror) assert(sameJSON(mirror, radii(rest)), 'the page\'s curve differs from the server\'s after the catch-up');
  await s.shot('caught-up');

  // And editing works again.
  const b = await brush(s, 0.4);
  await s.waitVersion(b.ack.version);
  t.log(`edit after the reconnect acked at version ${b.ack.version}`);
  assert(b.ack.version === made.version + 1, `the first edit after the reconnect got version ${b.ack.version}`);
  await s.settle('#model-view', b.ack.version);
  await s.shot('edit-after-reconnect');
});

// A follow names a client id, and a client id lasts one connection (in a cluster, one server): after
// a reconnect, the follower's or the followed person's, the page finds the person again by their
// author id and follows them under their new client id.
runner.test('following survives reconnects of either side', async (t) => {
  const d = await env.server.newDoc('default', 'following');
  const a = await open(t, d, d.edit_token, 'alice');
  const b = await open(t, d, d.edit_token, 'bob');
  const studio = (s) => s.page.evaluate(() => ({ me: window.glintStudio.me, following: window.glintStudio.following }));
  await waitUntil(async () => (await b.page.locator('#presence [data-client]').count()) >= 2, { what: 'bob to see alice', timeout: 10000 });
  const alice0 = (await studio(a)).me;
  await b.page.locator(`#presence [data-client="${alice0}"]`).click();
  await waitUntil(async () => (await studio(b)).following === alice0, { what: 'bob to follow alice', timeout: 5000 });
  await b.shot('following');

  // A reconnect is done once the page has a new client id (the state may still read
  // "connected" for a moment after the drop).
  const reconnect = async (s, was, who) => {
    await s.page.evaluate(() => window.glintStudio.conn.drop());
    await waitUntil(async () => { const now = (await studio(s)).me; return now !== was && now !== null; }, { what: `${who} to be welcomed again under a new client id`, timeout: 15000 });
    await s.waitConnected(15000);
    return (await studio(s)).me;
  };
  const alice1 = await reconnect(a, alice0, 'alice');
  await waitUntil(async () => (await studio(b)).following === alice1, { what: `bob to follow alice again (client ${alice1}) after her reconnect`, timeout: 10000 });
  t.log(`alice reconnected as client ${alice1} (was ${alice0}); bob follows ${(await studio(b)).following}`);

  const bob0 = (await studio(b)).me;
  const bob = await reconnect(b, bob0, 'bob');
  await waitUntil(async () => (await studio(b)).following === alice1, { what: 'bob to follow alice after his own reconnect', timeout: 10000 });
  // The server agrees: a newcomer's welcome says whom bob follows.
  const c = await open(t, d, d.view_token, 'carol');
  await waitUntil(async () => (await c.page.evaluate((id) => window.glintStudio.clients.get(id)?.following ?? null, bob)) === alice1,
    { what: 'carol to be told bob follows alice', timeout: 10000 });
  await b.shot('following-after-reconnects');
});

// ---- presenter mode (issue 15) -----------------------------------------------------------------

runner.test('presenter mode: a late joiner follows at once, breaks away and comes back with one click', async (t) => {
  const d = await env.server.newDoc('fig7-trefoil', 'presenting');
  const a = await open(t, d, d.edit_token, 'alice');
  const state = (s) => s.page.evaluate(() => ({ me: window.glintStudio.me, following: window.glintStudio.following, presenter: window.glintStudio.presenter }));
  const orbit = async (keys) => {
    await a.page.locator('#model-view').focus();
    for (const k of keys) await a.page.keyboard.press(k);
  };
  // How far apart two pictures of the 3D view are (a coarse grid of mean colours).
  const apart = async () => gridDiff(await a.grid('#model-view', 32), await b.grid('#model-view', 32), { threshold: 8 });
  await a.waitConnected();
  await a.page.locator('#present').click();
  await waitUntil(async () => { const s = await state(a); return s.presenter !== null && s.presenter === s.me; }, { what: 'alice to present', timeout: 10000 });
  assert(await a.attr('#present', 'aria-pressed') === 'true', 'the Present button is not pressed while alice presents');
  await orbit(['ArrowLeft', 'ArrowLeft', 'ArrowLeft', 'ArrowLeft', 'ArrowUp', 'ArrowUp']);
  await a.settle('#model-view');

  // Bob joins late, with the view link (a reviewer): he follows alice at once.
  const b = await open(t, d, d.view_token, 'bob');
  const alice = (await state(a)).me;
  await waitUntil(async () => (await state(b)).following === alice, { what: 'bob, who joined late, to follow the presenter', timeout: 10000 });
  await waitUntil(async () => (await b.attr('#presenter-banner', 'hidden')) === null, { what: 'the banner on bob\'s page', timeout: 5000 });
  const bannerText = await b.page.locator('#presenter-text').textContent();
  assert(/alice is presenting/.test(bannerText), `bob's banner says "${bannerText}"`);
  assert((await b.page.locator('#presenter-follow').textContent()) === 'Stop following', 'the banner offers no way to break away');
  assert(!(await b.page.locator('#present').isVisible()), 'a viewer is offered Present');
  await b.settle('#model-view');
  const d0 = await apart();
  t.log(`bob follows alice: ${describeDiff(d0)}`);
  await b.shot('late-joiner-follows');
  await a.shot('presenting');
  assert(d0.changed === 0, `bob's 3D view is not alice's: ${describeDiff(d0)}`);
  const before = await b.grid('#model-view', 32);
  // Alice turns her view: bob's moves with it.
  await orbit(['ArrowRight', 'ArrowRight', 'ArrowRight', 'ArrowRight', 'ArrowRight', 'ArrowRight', 'ArrowRight', 'ArrowRight', 'ArrowDown', 'ArrowDown', 'ArrowDown', 'ArrowDown']);
  await a.settle('#model-view');
  await b.settle('#model-view');
  const moved = gridDiff(before, await b.grid('#model-view', 32), { threshold: 8 });
  t.log(`bob's view after alice's orbit: ${describeDiff(moved)}; against alice's ${describeDiff(await apart())}`);
  assert(moved.changed > 0, 'bob\'s view did not move with alice\'s');
  assert((await apart()).changed === 0, 'bob\'s view moved, but not to alice\'s');
  await axeScan(t, b.page, 'following the presenter');

  // He breaks away with one click: his own view again, and it stays his while alice moves.
  await b.page.locator('#presenter-follow').click();
  await waitUntil(async () => (await state(b)).following === null, { what: 'bob to break away', timeout: 5000 });
  assert((await b.attr('#presenter-banner', 'data-following')) === 'false', 'the banner still says bob follows');
  await b.settle('#model-view');
  const away = await apart();
  t.log(`bob broke away: ${describeDiff(away)}`);
  assert(away.changed > 0, 'bob broke away but still sees alice\'s view');
  await b.shot('broke-away');
  // A reconnect of his page keeps him away.
  const bob0 = (await state(b)).me;
  await b.page.evaluate(() => window.glintStudio.conn.drop());
  await waitUntil(async () => { const now = (await state(b)).me; return now !== bob0 && now !== null; }, { what: 'bob to be welcomed again', timeout: 15000 });
  await b.waitConnected(15000);
  await sleep(500);
  const again = await state(b);
  assert(again.presenter === alice && again.following === null, `after his reconnect bob ${again.following === null ? '' : 'follows again'} (presenter ${again.presenter})`);
  // One click brings him back.
  await b.page.locator('#presenter-follow').click();
  await waitUntil(async () => (await state(b)).following === alice, { what: 'bob to follow alice again', timeout: 5000 });
  await b.settle('#model-view');
  const back = await apart();
  t.log(`bob came back: ${describeDiff(back)}`);
  assert(back.changed === 0, `bob follows alice again but does not see her view: ${describeDiff(back)}`);
  await b.shot('came-back');

  // Alice stops: the presentation ends for everyone, and bob follows nobody.
  await a.page.locator('#present').click();
  await waitUntil(async () => (await state(b)).presenter === null && (await state(b)).following === null, { what: 'the presentation to end on bob\'s page', timeout: 5000 });
  assert((await b.attr('#presenter-banner', 'hidden')) !== null, 'the banner stays after the presentation ended');
  // Alice's page learns it from the same broadcast, which may reach her after bob.
  await waitUntil(async () => (await a.attr('#present', 'aria-pressed')) === 'false', { what: 'the Present button to be released on alice\'s page', timeout: 5000 });
});

process.exitCode = await runner.run();
