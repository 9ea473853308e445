// The artist's tools around the keys, the camera and the brush colour (issue 13), against a real
// `glint serve` on free loopback ports: keys named and renamed from the key list (live on another
// page and in the light widget), a new key added as a copy, blank or the default key, the 3D
// view's camera reset and framed (buttons and keys), and the eyedropper on the plane view and the
// 3D view. Screenshots of every step go to ARTIFACTS/artist-tools/TEST/.
//
//   node tests/web/artist_tools.test.mjs --glint build/cli/glint [--source .] [--artifacts DIR]
//                                        [--only REGEX] [--keep]
import {
  Runner, Studio, assert, environment, parseArgs, sleep, waitUntil,
} from './harness.mjs';
import { VIEWPORT, nextAck } from './common.mjs';

const args = parseArgs();
const runner = new Runner('artist-tools', args);
let env;

runner.beforeAll = async () => {
  env = await environment(args);
  console.log(`# glint serve ${env.server.base} (ws ${env.server.wsPort}), Chromium ${env.chromiumVersion}`);
  assert(env.indexStatus === 200, `GET / answered ${env.indexStatus}: the server does not serve the studio from ${env.server.web}`);
};
runner.afterAll = async () => env?.close();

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

process.exitCode = await runner.run();
