// The history panel and version compare (issue 13's history panel, issue 15's named versions and
// compare in the studio), against a real `glint serve` on free loopback ports: the list of
// versions with author, op and time, newest first and live; a version previewed over the 3D view
// (the server's still of it under the page's light and camera); restore as a new version and one
// undo step; names given and taken off, live on another page; compare of two versions side by
// side, with a wipe and with the heat map of their difference; the keyboard, the layout at
// 1280 x 800 with the drawer open and an axe-core scan. Screenshots of every step go to
// ARTIFACTS/history/TEST/.
//
//   node tests/web/history.test.mjs --glint build/cli/glint [--source .] [--artifacts DIR]
//                                   [--only REGEX] [--keep]
import { Studio, assert, gridDiff, sleep, studioSuite, waitUntil } from './harness.mjs';
import { areaReport, axeScan, sameJSON } from './common.mjs';

const { args, runner, env } = studioSuite('history');

const SMALL = { width: 1280, height: 800 };

async function openStudio(t, d, { label = 'editor', token = d.edit_token, viewport = SMALL, role = 'edit' } = {}) {
  const s = await Studio.open(t, env.browser, env.server, { doc: d.id, token, label, viewport, name: label });
  await s.page.waitForFunction((r) => document.body.dataset.role === r, role, { timeout: 10000 });
  return s;
}

const row = (v) => `#history-list li[data-version="${v}"]`;

/** Opens the drawer on the history and waits for the row of the version the page shows. */
async function openHistory(s) {
  await s.page.locator('#drawer-open-history').click();
  const v = await s.version();
  await s.page.waitForSelector(row(v), { timeout: 15000 });
  return v;
}

/** An op sent from the page, over its WebSocket, by its author; resolves with the ack. */
async function pageOp(s, op) {
  return s.page.evaluate((o) => window.glintStudio.sendOp(o), op);
}

/** A brush stroke of pure blue across part of key 1's colour layer: some of the highlight turns blue. */
const BLUE_STROKE = {
  kind: 'brush-stroke', config: 0, layer: 'color', points: [[0.2, 0.55], [0.35, 0.55]], radius: 0.12,
  hardness: 1, opacity: 1, color: [0, 0, 1],
};

/** A document's content without its name and version (what a restore brings back). */
const content = (doc) => ({ scene: doc.scene, highlight: doc.highlight, description: doc.description ?? '' });

/** The preview's picture and the 3D view's frame as full-resolution grids. */
async function previewAndLive(s, n = 32) {
  return { preview: await s.grid('#history-preview', n), live: await s.grid('#model-view', n) };
}

// ---- the list -----------------------------------------------------------------------------------

runner.test('the list: versions newest first with author, op and time, live, from the keyboard; the layout fits at 1280x800; axe-core finds nothing serious', async (t) => {
  const d = await env.server.newDoc('fig10-colours', 'history list');
  const ann = await openStudio(t, d, { label: 'Ann' });
  await pageOp(ann, { kind: 'sketch-fit', config: 1, points: [[0.3, 0], [0, 0.3], [-0.3, 0], [0, -0.3], [0.21, -0.21]] });
  await pageOp(ann, BLUE_STROKE);
  await env.server.json('POST', `/api/docs/${d.id}/ops`, { token: d.edit_token, body: { ops: [{ kind: 'set-diffuse', color: [0.1, 0.2, 0.1] }], author: 'Scripty' } });
  await ann.waitVersion(3);
  const v = await openHistory(ann);
  t.check(v === 3, `the page shows version ${v}, expected 3`);
  const rows = () => ann.page.evaluate(() => [...document.querySelectorAll('#history-list li')].map((li) => ({
    version: Number(li.dataset.version), author: li.dataset.author, what: li.querySelector('.history-what')?.textContent,
    time: li.querySelector('time')?.getAttribute('datetime') ?? null, current: li.classList.contains('current'),
  })));
  let list = await rows();
  t.log(`rows: ${JSON.stringify(list)}`);
  t.check(sameJSON(list.map((r) => r.version), [3, 2, 1, 0]), `the rows are not versions 3, 2, 1, 0 newest first: ${list.map((r) => r.version)}`);
  const at = (ver) => list.find((r) => r.version === ver) ?? {};
  t.check(at(1).author === 'Ann' && at(1).what === 'sketch fit on key 2', `version 1 should read Ann, "sketch fit on key 2": ${JSON.stringify(at(1))}`);
  t.check(at(2).author === 'Ann' && at(2).what === 'brush on colour layer of key 1', `version 2 should read Ann, "brush on colour layer of key 1": ${JSON.stringify(at(2))}`);
  t.check(at(3).author === 'Scripty' && at(3).what === 'diffuse colour changed', `version 3 (REST) should read Scripty, "diffuse colour changed": ${JSON.stringify(at(3))}`);
  t.check(at(3).current && !at(2).current, 'the current version is not marked as such');
  t.check(list.filter((r) => r.version > 0).every((r) => r.time && Math.abs(Date.parse(r.time) - Date.now()) < 5 * 60e3), 'a row has no time, or a wrong one');
  await ann.shot('history open');
  // Live: another person's edit arrives at the top, with their name.
  const bob = await openStudio(t, d, { label: 'Bob' });
  await pageOp(bob, { kind: 'rename-configuration', config: 2, name: 'rim' });
  await ann.page.waitForSelector(row(4), { timeout: 10000 });
  list = await rows();
  t.check(list[0].version === 4 && list[0].author === 'Bob' && list[0].what === 'key 3 renamed "rim"' && list[0].current,
    `the live row for Bob's rename: ${JSON.stringify(list[0])}`);
  // The keyboard: the rows are one tab stop; Up and Down move, Enter previews.
  await ann.page.locator(`${row(4)} .history-entry`).focus();
  await ann.page.keyboard.press('ArrowDown');
  await ann.page.keyboard.press('ArrowDown');
  const focused = await ann.page.evaluate(() => document.activeElement.closest('li')?.dataset.version);
  t.check(focused === '2', `ArrowDown twice from version 4 focuses version ${focused}, expected 2`);
  const stops = await ann.page.evaluate(() => [...document.querySelectorAll('#history-list .history-entry')].filter((b) => b.tabIndex === 0).length);
  t.check(stops === 1, `${stops} rows are tab stops: the list should be one (roving tabindex)`);
  await ann.page.keyboard.press('Enter');
  await ann.page.waitForSelector('#history-preview[data-state="shown"][data-version="2"]', { timeout: 15000 });
  const outline = await ann.page.evaluate(() => { const st = getComputedStyle(document.activeElement); return `${st.outlineStyle} ${st.outlineWidth}`; });
  t.check(!outline.startsWith('none'), `the focused row shows no focus (outline ${outline})`);
  await ann.shot('keyboard preview of version 2');
  // Everything of Figure 3 on screen with the drawer open and a preview shown, at 1280 x 800 (as
  // comfort.test.mjs measures it: one person here, a second one's avatar may wrap the top bar).
  await bob.close();
  await waitUntil(() => ann.page.evaluate(() => document.querySelectorAll('#presence .avatar').length === 1), { timeout: 10000, what: 'Bob gone from the people' });
  await sleep(300);
  const rep = await areaReport(ann.page);
  t.writeJSON('areas-1280x800-drawer.json', rep);
  for (const a of rep.areas)
    t.check(!a.missing && a.inWindow && a.covered === 0 && (!/canvas|view|widget/.test(a.sel) || Math.min(a.w, a.h) >= 150),
      `1280x800 with the history open: ${a.name} (${a.sel}) is cut off or too small: ${JSON.stringify(a)}`);
  t.check(rep.scroll <= 0, `the page scrolls by ${rep.scroll} px with the history open`);
  const drawer = await ann.box('#drawer');
  t.check(drawer.x + drawer.width <= SMALL.width + 0.5 && drawer.height > 300, `the drawer is cut off: ${JSON.stringify(drawer)}`);
  await axeScan(t, ann.page, 'history open, a preview shown');
  await ann.page.locator(`${row(2)} [data-action="compare"]`).click();
  await ann.page.waitForSelector('#compare-dialog[data-state="shown"]', { timeout: 20000 });
  await axeScan(t, ann.page, 'compare dialog');
  await ann.page.keyboard.press('Escape');
  // H closes the drawer again; a reload keeps it as it was left.
  await ann.page.locator('#model-view').focus();
  await ann.page.keyboard.press('h');
  await waitUntil(() => ann.page.evaluate(() => document.getElementById('drawer').hidden), { timeout: 5000, what: 'H to close the drawer' });
  // From the keyboard, the rail's button opens it with the focus on its tab (the rail hides).
  await ann.page.locator('#drawer-open-history').focus();
  await ann.page.keyboard.press('Enter');
  await waitUntil(() => ann.page.evaluate(() => !document.getElementById('drawer').hidden), { timeout: 5000, what: 'the rail button to open the drawer' });
  const focusAfterRail = await ann.page.evaluate(() => document.activeElement?.id);
  t.check(focusAfterRail === 'drawer-tab-history', `after the rail's button the focus is on ${focusAfterRail || 'nothing'}, not the history's tab`);
  await ann.page.reload();
  await ann.waitConnected();
  await ann.page.waitForSelector(row(4), { timeout: 15000 });
});

runner.test('a long history loads a page at a time as the list scrolls to its end', async (t) => {
  const d = await env.server.newDoc('default', 'history pages');
  const ops = Array.from({ length: 130 }, (_, k) => ({ kind: 'set-diffuse', color: [k / 130, 0.2, 0.2] }));
  await env.server.json('POST', `/api/docs/${d.id}/ops`, { token: d.edit_token, body: { ops, author: 'Scripty' } });
  const s = await openStudio(t, d, { label: 'Ann' });
  await s.waitVersion(130);
  await openHistory(s);
  const versions = () => s.page.evaluate(() => [...document.querySelectorAll('#history-list li')].map((li) => Number(li.dataset.version)));
  const descending = (list) => list.every((v, k) => k === 0 || v === list[k - 1] - 1);
  let list = await versions();
  t.log(`first page: ${list.length} rows, ${list[0]} to ${list.at(-1)}`);
  t.check(list.length === 50 && list[0] === 130 && descending(list), `the first page is not versions 130 down to 81: ${list.length} rows from ${list[0]} to ${list.at(-1)}`);
  t.check(await s.page.locator('#history-more').isVisible(), 'no way to older versions');
  // Scrolling to the end of the list loads the next page.
  await s.page.evaluate(() => { const box = document.querySelector('#drawer .history-scroll'); box.scrollTop = box.scrollHeight; });
  await waitUntil(async () => (await versions()).length >= 100, { timeout: 10000, what: 'the second page after scrolling to the end' });
  await s.shot('second page');
  // Scrolled to the end again, the rest, down to version 0.
  for (let k = 0; k < 3 && !(await versions()).includes(0); k++) {
    await s.page.evaluate(() => { const box = document.querySelector('#drawer .history-scroll'); box.scrollTop = box.scrollHeight; });
    await sleep(500);
  }
  list = await versions();
  t.check(list.length === 131 && list.at(-1) === 0 && descending(list), `the whole history is not 130 down to 0 once read: ${list.length} rows, ${list.at(-1)} last`);
  t.check(await s.page.locator('#history-more').isHidden(), 'the more button stays after version 0');
});

// ---- preview and restore ------------------------------------------------------------------------

runner.test('preview shows the old picture over the 3D view; restore makes a new version equal to the old one, one undo step', async (t) => {
  const d = await env.server.newDoc('default', 'history restore');
  const s = await openStudio(t, d, { label: 'Ann' });
  await s.settle('#model-view', 0);
  await pageOp(s, BLUE_STROKE);
  await s.settle('#model-view', 1);
  await openHistory(s);
  await s.page.locator(`${row(0)} .history-entry`).click();
  await s.page.waitForSelector('#history-preview[data-state="shown"][data-version="0"]', { timeout: 15000 });
  const banner = await s.page.locator('#history-preview-banner').textContent();
  t.log(`banner: ${banner}`);
  t.check(/preview/i.test(banner) && /version 0/.test(banner), `the preview is not marked as one: "${banner}"`);
  await s.shot('preview of version 0');
  // The preview is version 0 (white highlight), the live view version 1 (part of it blue): they
  // differ where the stroke changed the highlight, and nowhere else.
  const { preview, live } = await previewAndLive(s);
  const diff = gridDiff(preview, live, { threshold: 12 });
  t.log(`preview vs live: ${diff.changed} of ${32 * 32} cells differ, largest ${diff.max.toFixed(0)}`);
  t.check(diff.changed > 0, 'the preview of version 0 shows the same picture as the current version');
  t.check(diff.changed < 0.25 * 32 * 32, `the preview differs from the live view in ${diff.changed} cells: more than where the paint changed`);
  const blueish = (g) => { let n = 0; for (let c = 0; c < g.n * g.n; c++) if (g.cells[3 * c + 2] > g.cells[3 * c] + 40) n++; return n; };
  t.check(blueish(live) > 0 && blueish(preview) === 0, `blue cells: live ${blueish(live)}, preview ${blueish(preview)} (the preview should have none)`);
  // It follows the camera: an orbit renders it again.
  const src = await s.attr('#history-preview', 'src');
  await s.page.locator('#model-view').focus();
  await s.page.keyboard.press('ArrowLeft');
  await waitUntil(async () => (await s.attr('#history-preview', 'src')) !== src, { timeout: 15000, what: 'the preview rendered again after an orbit' });
  // Escape leaves the preview.
  await s.page.keyboard.press('Escape');
  await waitUntil(() => s.page.evaluate(() => document.getElementById('history-preview').hidden && document.getElementById('history-preview-banner').hidden), { timeout: 5000, what: 'Escape to leave the preview' });
  // Restore version 0 from its row: a new version, equal to version 0; one undo takes it back.
  await s.page.locator(`${row(0)} .history-entry`).click();
  await s.page.locator(`${row(0)} [data-action="restore"]`).click();
  await s.waitVersion(2);
  const [now, old, before] = await Promise.all([env.server.doc(d.id, d.edit_token),
    env.server.json('GET', `/api/docs/${d.id}/versions/0`, { token: d.edit_token }),
    env.server.json('GET', `/api/docs/${d.id}/versions/1`, { token: d.edit_token })]);
  t.check(now.version === 2, `the restore made version ${now.version}, expected 2`);
  t.check(sameJSON(content(now.document), content(old.document)), 'version 2 (the restore) is not the document of version 0');
  await s.page.waitForSelector(row(2), { timeout: 10000 });
  const what = await s.page.locator(`${row(2)} .history-what`).textContent();
  t.check(what === 'an earlier version restored', `the restore's row reads "${what}"`);
  t.check(await s.page.evaluate(() => document.getElementById('history-preview').hidden), 'the preview stays after the restore');
  await s.settle('#model-view', 2);
  await s.shot('version 0 restored');
  await s.page.locator('#model-view').focus();
  await s.page.keyboard.press('Control+z');
  await s.waitVersion(3);
  const undone = await env.server.doc(d.id, d.edit_token);
  t.check(sameJSON(content(undone.document), content(before.document)), 'one undo does not bring back version 1');
});

// ---- names --------------------------------------------------------------------------------------

runner.test('naming a version shows live on another page, and so does taking the name off; a taken name is said plainly; a viewer has no edit action', async (t) => {
  const d = await env.server.newDoc('default', 'history names');
  const ann = await openStudio(t, d, { label: 'Ann' });
  await pageOp(ann, BLUE_STROKE);
  await pageOp(ann, { ...BLUE_STROKE, color: [1, 0, 0], points: [[0.6, 0.4]] });
  await ann.waitVersion(2);
  const viewer = await openStudio(t, d, { label: 'Viewer', token: d.view_token, role: 'view' });
  await openHistory(ann);
  await openHistory(viewer);
  const names = (s, v) => s.page.evaluate((sel) => JSON.parse(document.querySelector(sel)?.dataset.names ?? 'null'), row(v));
  await ann.page.locator(`${row(1)} .history-entry`).click();
  await ann.page.locator(`${row(1)} [data-action="name"]`).click();
  await ann.page.locator(`${row(1)} .history-name-form input`).fill('approved for shot 12');
  await ann.shot('naming version 1');
  await ann.page.keyboard.press('Enter');
  await waitUntil(async () => sameJSON(await names(viewer, 1), ['approved for shot 12']), { timeout: 10000, what: 'the name on the viewer\'s page' });
  t.check(sameJSON(await names(ann, 1), ['approved for shot 12']), 'the name is not on the namer\'s own row');
  const listed = await env.server.json('GET', `/api/docs/${d.id}/named-versions`, { token: d.view_token });
  t.check(listed.named_versions.length === 1 && listed.named_versions[0].version === 1 && listed.named_versions[0].author_name === 'Ann',
    `the server's names: ${JSON.stringify(listed.named_versions)}`);
  await viewer.shot('the name arrived');
  // The same name on another version: refused, in plain words, and nothing changes.
  await ann.page.locator(`${row(2)} .history-entry`).click();
  await ann.page.locator(`${row(2)} [data-action="name"]`).click();
  await ann.page.locator(`${row(2)} .history-name-form input`).fill('approved for shot 12');
  await ann.page.keyboard.press('Enter');
  const message = await waitUntil(() => ann.page.evaluate(() => [...document.querySelectorAll('#messages .message')].map((m) => m.textContent).find((x) => /named/.test(x))), { timeout: 10000, what: 'the refusal in words' });
  t.log(`refusal: ${message}`);
  t.check(/version 1 already has that name/.test(message) && !/DELETE|\/api\//.test(message), `the refusal is not plain: "${message}"`);
  t.check(sameJSON(await names(ann, 2), []), 'the refused name shows on version 2');
  await ann.page.keyboard.press('Escape');
  // A viewer sees the names and may preview and compare, but restores and names nothing.
  await viewer.page.locator(`${row(1)} .history-entry`).click();
  const visible = await viewer.page.evaluate((sel) => [...document.querySelectorAll(`${sel} button`)].filter((b) => b.offsetParent !== null).map((b) => b.dataset.action || b.textContent), row(1));
  t.log(`viewer's buttons on version 1: ${JSON.stringify(visible)}`);
  t.check(!visible.includes('restore') && !visible.includes('name') && !visible.includes('×'), `the viewer has edit actions: ${visible}`);
  t.check(visible.includes('preview') && visible.includes('compare'), `the viewer cannot preview or compare: ${visible}`);
  await viewer.page.waitForSelector('#history-preview[data-state="shown"][data-version="1"]', { timeout: 15000 });
  t.check(await viewer.page.locator('#history-preview-banner [class~="edit-only"]').isHidden(), 'the viewer\'s preview offers Restore');
  await viewer.shot('viewer preview');
  // Taking the name off: gone on both pages.
  await ann.page.locator(`${row(1)} .history-entry`).click();
  await ann.page.locator(`${row(1)} .unname`).click();
  await waitUntil(async () => sameJSON(await names(viewer, 1), []), { timeout: 10000, what: 'the name gone from the viewer\'s page' });
  t.check(sameJSON(await names(ann, 1), []), 'the name stays on the namer\'s row');
});

// ---- compare ------------------------------------------------------------------------------------

runner.test('compare: A and B side by side and with a wipe, the heat map non-zero where the paint changed and zero elsewhere, its max and mean', async (t) => {
  const d = await env.server.newDoc('default', 'history compare');
  const s = await openStudio(t, d, { label: 'Ann' });
  await pageOp(s, BLUE_STROKE);
  await s.waitVersion(1);
  await openHistory(s);
  await s.page.locator(`${row(0)} .history-entry`).click();
  await s.page.locator(`${row(0)} [data-action="compare"]`).click();
  await s.page.waitForSelector('#compare-dialog[data-state="shown"]', { timeout: 20000 });
  const state = await s.page.evaluate(() => ({ ...document.getElementById('compare-dialog').dataset, status: document.getElementById('compare-status').textContent }));
  t.log(`compare 0 with 1: ${JSON.stringify(state)}`);
  t.check(state.versions === '0,1', `compared versions ${state.versions}, expected 0,1`);
  t.check(Number(state.max) > 0.1 && Number(state.mean) > 0 && Number(state.mean) < Number(state.max), `max ${state.max}, mean ${state.mean}`);
  t.check(/largest difference 0\.\d+, mean 0\.\d+/i.test(state.status), `the status does not say the max and the mean: "${state.status}"`);
  await s.shot('compare side by side');
  // Per pixel: the heat map is black exactly where A and B are the same.
  const pixels = () => s.page.evaluate(() => {
    const read = (id) => { const c = document.getElementById(id); return c.getContext('2d').getImageData(0, 0, c.width, c.height).data; };
    const a = read('compare-a-view'), b = read('compare-b-view'), heat = read('compare-heat');
    let differ = 0, hotWhereSame = 0, coldWhereDiffer = 0, hot = 0;
    for (let i = 0; i < a.length; i += 4) {
      const d = Math.max(Math.abs(a[i] - b[i]), Math.abs(a[i + 1] - b[i + 1]), Math.abs(a[i + 2] - b[i + 2]));
      const h = heat[i] + heat[i + 1] + heat[i + 2];
      if (h > 0) hot++;
      if (d > 0) { differ++; if (h === 0) coldWhereDiffer++; } else if (h > 0) hotWhereSame++;
    }
    return { pixels: a.length / 4, differ, hot, hotWhereSame, coldWhereDiffer };
  });
  const p = await pixels();
  t.log(`pixels: ${JSON.stringify(p)}`);
  t.check(p.differ > 0 && p.hot > 0, 'A and B (or the heat map) show no difference');
  t.check(p.hotWhereSame === 0, `${p.hotWhereSame} heat map pixels are non-zero where A and B are the same`);
  t.check(p.coldWhereDiffer === 0, `${p.coldWhereDiffer} heat map pixels are zero where A and B differ`);
  t.check(p.differ < 0.25 * p.pixels, `${p.differ} of ${p.pixels} pixels differ: more than the painted part of the highlight`);
  // The wipe: A left of the line, B right of it.
  await s.page.locator('#compare-wipe').click();
  const w = await s.box('#compare-wipe-view');
  await s.page.mouse.move(w.x + w.width * 0.5, w.y + w.height / 2);
  await s.page.mouse.down();
  await s.page.mouse.move(w.x + w.width * 0.3, w.y + w.height / 2, { steps: 4 });
  await s.page.mouse.up();
  const wipe = await s.page.evaluate(() => {
    const read = (id) => { const c = document.getElementById(id); return { w: c.width, h: c.height, d: c.getContext('2d').getImageData(0, 0, c.width, c.height).data }; };
    const a = read('compare-a-view'), b = read('compare-b-view'), x = read('compare-wipe-view');
    const line = Math.round((Number(document.getElementById('compare-wipe-position').value) / 100) * x.w);
    let wrong = 0;
    for (let y = 0; y < x.h; y++) for (let col = 0; col < x.w; col++) {
      if (Math.abs(col - line) <= 1) continue;
      const i = 4 * (y * x.w + col), ref = col < line ? a.d : b.d;
      if (Math.abs(ref[i] - x.d[i]) + Math.abs(ref[i + 2] - x.d[i + 2]) > 0) wrong++;
    }
    return { line, width: x.w, wrong, value: document.getElementById('compare-wipe-position').value };
  });
  t.log(`wipe: ${JSON.stringify(wipe)}`);
  t.check(Number(wipe.value) >= 25 && Number(wipe.value) <= 35, `dragging the wipe to 30% left it at ${wipe.value}%`);
  t.check(wipe.wrong === 0, `${wipe.wrong} wipe pixels are neither A left of the line nor B right of it`);
  await s.shot('compare wipe');
  // A version against itself, by number and by name: no difference at all.
  await env.server.json('POST', `/api/docs/${d.id}/named-versions`, { token: d.edit_token, body: { name: 'blue', version: 1 }, expect: 201 });
  await s.page.locator('#compare-a').fill('blue');
  await s.page.locator('#compare-b').fill('1');
  await s.page.locator('#compare-form button[type="submit"]').click();
  await s.page.waitForFunction(() => document.getElementById('compare-dialog').dataset.versions === '1,1', null, { timeout: 20000 });
  const same = await s.page.evaluate(() => ({ ...document.getElementById('compare-dialog').dataset, status: document.getElementById('compare-status').textContent }));
  t.log(`compare blue with 1: ${JSON.stringify(same)}`);
  t.check(Number(same.max) === 0 && same.changed === '0' && /look the same/.test(same.status), `version 1 against its own name differs: ${JSON.stringify(same)}`);
  t.check((await pixels()).hot === 0, 'the heat map of a version against itself is not black');
  // A version that does not exist: said plainly.
  await s.page.locator('#compare-a').fill('99');
  await s.page.locator('#compare-form button[type="submit"]').click();
  await s.page.waitForFunction(() => document.getElementById('compare-dialog').dataset.state === 'failed', null, { timeout: 20000 });
  const status = await s.page.locator('#compare-status').textContent();
  t.check(/no version 99|There is no version/.test(status), `a missing version is not said plainly: "${status}"`);
  await s.shot('compare error');
});

process.exit(await runner.run());
