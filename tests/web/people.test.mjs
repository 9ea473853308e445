// People in the studio (issue 16), against a real `glint serve` on free loopback ports: each
// person's selected key is their own (another's choice never moves it, and their edits land on
// it), the author key survives a reload (undo after a reload still undoes the op made before
// it), a display name set in the studio shows on the other page (and a renamed document's new
// name on both), and undo that never locks you out (a conflict said plainly, then the next undo
// passes over it to the earlier op, and says so). Screenshots of every step go to
// ARTIFACTS/people/TEST/.
//
//   node tests/web/people.test.mjs --glint build/cli/glint [--source .] [--artifacts DIR]
//                                  [--only REGEX] [--keep]
import {
  Studio, assert, describeDiff, gridDiff, sleep, studioSuite, waitUntil,
} from './harness.mjs';
import {
  SKETCH_R, VIEWPORT, chooseTool, layerToFrac, nextAck, planeExtent, planeToFrac, polarStroke,
  sameJSON,
} from './common.mjs';

const { args, runner, env } = studioSuite('people');

const open = (t, d, label, extra = {}) =>
  Studio.open(t, env.browser, env.server, { doc: d.id, token: d.edit_token, label, viewport: VIEWPORT, name: label, ...extra });

/** The page's client id, from the last welcome it received. */
const clientId = (s) => s.receivedOfType('welcome').at(-1)?.client;

/** The index of the page's selected key, as its key list shows it (-1: none marked). */
const shownKey = (s) => s.page.evaluate(() => [...document.querySelectorAll('#key-list li')].findIndex((li) => li.classList.contains('selected')));

async function sketch(s) {
  await chooseTool(s, '#shape-tools', 'sketch');
  const E = await planeExtent(s);
  const pts = polarStroke(SKETCH_R, 0, 2 * Math.PI, 48).map(planeToFrac(E));
  pts.push(pts[0]);
  const from = s.sent.length;
  await s.stroke('#shape-canvas', pts, { steps: 1 });
  return nextAck(s, from, { kind: 'sketch-fit' });
}

// A short horizontal brush stroke across the colour area at layer height b.
async function brush(s, b, color = null) {
  await chooseTool(s, '#colour-tools', 'brush');
  if (color) await s.page.locator('#brush-color').fill(color);
  const pts = [];
  for (let k = 0; k <= 8; k++) pts.push([0.55 + 0.03 * k, b]);
  const from = s.sent.length;
  await s.stroke('#colour-canvas', pts.map(layerToFrac), { steps: 1 });
  return nextAck(s, from, { kind: 'brush-stroke' });
}

/** Sends the next undo with Ctrl+Z and returns the server's answer to it (ack or reject). */
async function ctrlZ(s) {
  await s.page.evaluate(() => document.activeElement?.blur?.());
  const from = s.sent.length;
  const heard = s.received.length;  // a reload starts seq again at 1: older answers may share it
  await s.page.keyboard.press('Control+z');
  let seq;
  await waitUntil(() => { seq = s.sent.slice(from).find((e) => e.msg.type === 'undo')?.msg.seq; return seq !== undefined; },
    { what: 'the page to send undo after Ctrl+Z', timeout: 5000 });
  return waitUntil(() => s.received.slice(heard).map((e) => e.msg).find((m) => (m.type === 'ack' || m.type === 'reject') && m.seq === seq),
    { what: `the answer to undo seq ${seq}`, timeout: 10000 });
}

/** One texel of a layer of the REST document, at layer point (a, b). */
function texel(doc, config, layer, a, b) {
  const h = doc.document.highlight;
  const L = h.configs[config][layer];
  const channels = layer === 'color' ? 3 : 1;
  if ('fill' in L) return Array.isArray(L.fill) ? L.fill : [L.fill];
  const n = L.width ?? h.layerSize;
  const bytes = Buffer.from(L.data, 'base64');
  const f = new Float32Array(bytes.buffer, bytes.byteOffset, bytes.length / 4);
  const i = (Math.round(b * (n - 1)) * n + Math.round(a * (n - 1))) * channels;
  return Array.from(f.slice(i, i + channels));
}

const near = (p, q, tol = 1e-3) => p.length === q.length && p.every((v, i) => Math.abs(v - q[i]) <= tol);
const messages = (s) => s.page.locator('#messages').innerText();

// ---- per-user selection ------------------------------------------------------------------------

runner.test('B picks another key: A\'s key and areas stay, A\'s sketch lands on A\'s key', async (t) => {
  const d = await env.server.newDoc('fig7-trefoil', 'two keys');
  const doc0 = await env.server.doc(d.id, d.view_token);
  assert(doc0.document.highlight.configs.length >= 2, 'fig7-trefoil has fewer than two keys');
  const a = await open(t, d, 'alice');
  const b = await open(t, d, 'bob');
  await a.settle('#model-view', doc0.version);
  await waitUntil(async () => (await a.page.locator('#presence [data-client]').count()) >= 2, { what: 'alice to see bob', timeout: 10000 });
  const start = a.receivedOfType('welcome').at(-1).selected;
  t.log(`welcome.selected = ${start}; alice shows key ${await shownKey(a)}, bob ${await shownKey(b)}`);
  assert(await shownKey(a) === (start ?? 0), `alice does not start on the document's saved key ${start}`);
  const shape0 = await a.grid('#shape-canvas');
  const colour0 = await a.grid('#colour-canvas');
  const light0 = await a.grid('#light-widget');

  // Bob picks key 2 with the keyboard, then key 3 in the key list.
  const bFrom = b.sent.length;
  await b.page.evaluate(() => document.activeElement?.blur?.());
  await b.page.keyboard.press('2');
  await b.page.locator('#key-list li:nth-child(3)').click();
  const bId = clientId(b);
  await a.page.waitForSelector(`#presence [data-client="${bId}"][data-config="2"]`, { timeout: 5000 }).catch(() => {});
  await sleep(300);
  const bSent = b.sent.slice(bFrom).map((e) => e.msg);
  t.log(`bob sent ${JSON.stringify(bSent.map((m) => m.type === 'op' ? `op:${m.op.kind}` : m.type === 'presence' ? `presence:${m.config}` : m.type))}`);
  t.check(!bSent.some((m) => m.type === 'op' && m.op.kind === 'select-configuration'), 'picking a key sent select-configuration (it sets the document\'s saved key for everyone)');
  t.check(bSent.some((m) => m.type === 'presence' && m.config === 2), 'bob\'s presence does not say he is on key 3 (config 2)');
  assert(await shownKey(b) === 2, `bob's key list marks key ${await shownKey(b)}, not the one he picked (2)`);
  await a.shot('bob-on-key-3');
  await b.shot('bob-on-key-3');

  // Alice's page: still on her key, the areas untouched, bob shown on his.
  assert(await shownKey(a) === (start ?? 0), `bob's pick moved alice's selected key to ${await shownKey(a)}`);
  const dShape = gridDiff(shape0, await a.grid('#shape-canvas'));
  const dColour = gridDiff(colour0, await a.grid('#colour-canvas'));
  const dLight = gridDiff(light0, await a.grid('#light-widget'));
  t.log(`alice's areas after bob's pick: shape ${describeDiff(dShape)}; colour ${describeDiff(dColour)}; light ${describeDiff(dLight)}`);
  assert(dShape.changed === 0 && dColour.changed === 0, 'bob\'s pick changed alice\'s shape or colour area');
  assert(dLight.changed === 0, 'bob\'s pick moved the ring on alice\'s light widget');
  const badge = await a.page.locator(`#presence [data-client="${bId}"]`).getAttribute('title');
  const chip = await a.page.locator('#key-list li:nth-child(3) .here').allInnerTexts();
  t.log(`alice's people list says of bob: ${JSON.stringify(badge)}; key 3 in her key list lists ${JSON.stringify(chip)}`);
  assert(/key 3/.test(badge ?? ''), `alice's people list does not say bob is on key 3: ${badge}`);
  assert(chip.includes('bob'), 'alice\'s key list does not show bob beside key 3');

  // Alice's sketch lands on her key, bob's brush on his; the saved key stays.
  const sa = await sketch(a);
  t.log(`alice's sketch-fit went to config ${sa.op.config}, acked at version ${sa.ack.version}`);
  assert(sa.op.config === (start ?? 0), `alice's sketch went to config ${sa.op.config}, not her key ${start ?? 0}`);
  const bb = await brush(b, 0.5);
  assert(bb.op.config === 2, `bob's brush went to config ${bb.op.config}, not his key 2`);
  const doc1 = await env.server.doc(d.id, d.view_token);
  const pts = (doc, k) => doc.document.highlight.configs[k].points;
  assert(!sameJSON(pts(doc1, start ?? 0), pts(doc0, start ?? 0)), 'alice\'s key\'s curve did not change');
  for (let k = 0; k < doc0.document.highlight.configs.length; k++)
    if (k !== (start ?? 0)) assert(sameJSON(pts(doc1, k), pts(doc0, k)), `alice's sketch changed config ${k}'s curve`);
  assert(doc1.document.highlight.selected === doc0.document.highlight.selected, `the document's saved key moved to ${doc1.document.highlight.selected}`);
  await a.waitVersion(bb.ack.version);
  assert(await shownKey(a) === (start ?? 0), 'alice\'s key moved after the edits');
  await a.shot('after-edits');
});

// ---- the author survives a reload --------------------------------------------------------------

runner.test('a reload keeps the author: Ctrl+Z after it undoes the op made before it', async (t) => {
  const d = await env.server.newDoc('default', 'reload');
  const doc0 = await env.server.doc(d.id, d.view_token);
  const s = await open(t, d, 'editor');
  const welcome = s.receivedOfType('welcome').at(-1);
  t.log(`welcome.author: ${JSON.stringify({ id: welcome.author?.id, key: welcome.author?.key ? `${welcome.author.key.length} chars` : null })}`);
  assert(welcome.author && typeof welcome.author.key === 'string' && typeof welcome.author.id === 'string', `the welcome has no author {id, key}: ${JSON.stringify(welcome.author)}`);
  const stored = await s.page.evaluate(() => localStorage.getItem('glint.authorKey'));
  t.check(stored === welcome.author.key, 'the page did not keep the welcome\'s author key in localStorage (glint.authorKey)');
  const op = await brush(s, 0.5);
  t.log(`brush acked at version ${op.ack.version}`);
  await s.shot('painted');

  const helloFrom = s.sent.length;
  await s.page.reload({ waitUntil: 'load' });
  await s.waitConnected();
  await s.waitVersion(op.ack.version);
  const hello = s.sent.slice(helloFrom).map((e) => e.msg).find((m) => m.type === 'hello');
  const again = s.receivedOfType('welcome').at(-1);
  t.log(`hello after the reload carries author_key: ${hello?.author_key === welcome.author.key}; welcome author id ${again.author?.id} (before: ${welcome.author.id})`);
  t.check(hello?.author_key === welcome.author.key, 'the hello after the reload does not send the author key back');
  t.check(again.author?.id === welcome.author.id, `the server made another author after the reload: ${again.author?.id} vs ${welcome.author.id}`);

  const answer = await ctrlZ(s);
  t.log(`Ctrl+Z after the reload: ${answer.type}${answer.code ? ` ${answer.code}: ${answer.message}` : ` version ${answer.version}`}`);
  assert(answer.type === 'ack', `undo after the reload was refused: ${JSON.stringify(answer)}`);
  const doc2 = await env.server.doc(d.id, d.view_token);
  assert(near(texel(doc2, 0, 'color', 0.67, 0.5), texel(doc0, 0, 'color', 0.67, 0.5)), 'the undo did not take back the brush stroke made before the reload');
  await s.waitVersion(answer.version);
  await s.shot('undone-after-reload');
});

// ---- display names and the document's name -----------------------------------------------------

runner.test('a name set in the studio shows on the other page; a renamed document on both', async (t) => {
  const d = await env.server.newDoc('default', 'names');
  const a = await open(t, d, 'alice');
  const b = await open(t, d, 'bob');
  const aId = clientId(a);
  await b.page.waitForSelector(`#presence [data-client="${aId}"]`, { timeout: 10000 });

  const field = a.page.locator('#my-name');
  const label = await a.page.evaluate(() => [...(document.querySelector('#my-name')?.labels ?? [])].map((l) => l.textContent.trim()));
  t.log(`alice's name field: ${JSON.stringify(await field.inputValue().catch(() => null))}, labelled ${JSON.stringify(label)}`);
  assert(label.includes('Your name'), `the name field has no label "Your name": ${JSON.stringify(label)}`);
  assert(await field.inputValue() === 'alice', 'the name field does not show the page\'s name');
  await field.fill('Alice Liddell');
  await field.press('Enter');
  await waitUntil(() => a.sentOfType('set-name').length > 0, { what: 'alice to send set-name', timeout: 5000 });
  t.log(`alice sent ${JSON.stringify(a.sentOfType('set-name'))}`);
  await b.page.waitForFunction((id) => document.querySelector(`#presence [data-client="${id}"]`)?.textContent.includes('Alice Liddell'), aId, { timeout: 5000 }).catch(() => {});
  const onB = await b.page.locator(`#presence [data-client="${aId}"]`).innerText();
  const onA = await a.page.locator(`#presence [data-client="${aId}"]`).innerText();
  t.log(`bob's people list shows alice as ${JSON.stringify(onB)}; alice's own chip ${JSON.stringify(onA)}; bob got ${JSON.stringify(b.receivedOfType('name'))}`);
  assert(onB.includes('Alice Liddell'), `bob's people list does not show alice's new name: ${JSON.stringify(onB)}`);
  assert(onA.includes('Alice Liddell'), 'alice\'s own chip does not show her new name');
  assert(await a.page.evaluate(() => localStorage.getItem('glint-name')) === 'Alice Liddell', 'the new name is not kept in localStorage');
  await a.shot('named');
  await b.shot('sees-new-name');

  // The document renamed over REST: both pages show the new name.
  await env.server.json('POST', `/api/docs/${d.id}/rename`, { token: d.edit_token, body: { name: 'Velvet study' } });
  for (const s of [a, b]) {
    await s.page.waitForFunction(() => document.querySelector('#doc-title').textContent === 'Velvet study', null, { timeout: 5000 }).catch(() => {});
    const title = await s.page.locator('#doc-title').innerText();
    t.log(`${s.label}'s #doc-title after the rename: ${JSON.stringify(title)}; tab title ${JSON.stringify(await s.page.title())}`);
    assert(title === 'Velvet study', `${s.label}'s page does not show the document's new name`);
  }
  await b.shot('renamed');
});

// ---- undo that never locks you out -------------------------------------------------------------

runner.test('undo conflict: the first Ctrl+Z says so, the second undoes my earlier op', async (t) => {
  const d = await env.server.newDoc('default', 'conflict');
  const doc0 = await env.server.doc(d.id, d.view_token);
  const a = await open(t, d, 'alice');
  const b = await open(t, d, 'bob');
  const early = await brush(a, 0.2);  // alice's earlier op, away from the later strokes
  const mine = await brush(a, 0.5);
  await b.waitVersion(mine.ack.version);
  const over = await brush(b, 0.5, '#3366ff');  // bob paints over alice's last stroke
  await a.waitVersion(over.ack.version);
  t.log(`alice painted at versions ${early.ack.version} and ${mine.ack.version}; bob over the second at ${over.ack.version}`);

  const first = await ctrlZ(a);
  await sleep(200);
  const said1 = await messages(a);
  t.log(`first Ctrl+Z: ${JSON.stringify(first)}; #messages ${JSON.stringify(said1)}`);
  assert(first.type === 'reject' && first.code === 'conflict', `the first undo was not refused as a conflict: ${JSON.stringify(first)}`);
  assert(/overlaps bob's later change/.test(said1) && /Ctrl\+Z again/.test(said1), `#messages does not say the edit conflicts with bob's and to press Ctrl+Z again: ${JSON.stringify(said1)}`);
  assert((await env.server.doc(d.id, d.view_token)).version === over.ack.version, 'a refused undo changed the document');
  await a.shot('conflict-said');

  const second = await ctrlZ(a);
  await a.page.waitForFunction(() => /passed over/.test(document.querySelector('#messages').textContent), null, { timeout: 3000 }).catch(() => {});
  const said2 = await messages(a);
  t.log(`second Ctrl+Z: ${second.type} version ${second.version}, skipped ${JSON.stringify(second.skipped)}; #messages ${JSON.stringify(said2)}`);
  assert(second.type === 'ack', `the second undo was refused: ${JSON.stringify(second)}`);
  assert(Array.isArray(second.skipped) && second.skipped.includes(mine.ack.version), `the second undo's ack does not list the passed-over version ${mine.ack.version}: ${JSON.stringify(second.skipped)}`);
  assert(/passed over/.test(said2) && said2.includes(String(mine.ack.version)), `#messages does not say which edit was passed over: ${JSON.stringify(said2)}`);
  const doc = await env.server.doc(d.id, d.view_token);
  const at = (dd, bb) => texel(dd, 0, 'color', 0.67, bb);
  t.log(`texel at b = 0.2: before ${at(doc0, 0.2)}, now ${at(doc, 0.2)}; at b = 0.5: before ${at(doc0, 0.5)}, now ${at(doc, 0.5)}`);
  assert(near(at(doc, 0.2), at(doc0, 0.2)), 'the second undo did not take back alice\'s earlier stroke');
  assert(!near(at(doc, 0.5), at(doc0, 0.5)) && at(doc, 0.5)[2] > at(doc, 0.5)[0], 'bob\'s stroke over alice\'s is gone');
  await a.waitVersion(second.version);
  await a.shot('earlier-undone');
  await b.shot('after-alice-undo');
});

process.exitCode = await runner.run();
