// Comments pinned to a look (issue 15) in the studio, against a real `glint serve` on free
// loopback ports: two editors and a reviewer (the view link) on one document; the reviewer writes
// a comment at a light, a view and a picked point, and it appears on the editors' pages live;
// clicking it there puts their light and camera where it was written and marks the point; a reply
// and a resolve reach everyone live; the comments survive a restart of the server (the pages
// reconnect and read them again); the layout at 1280 x 800 with the comments open and an axe-core
// scan. Screenshots of every step go to ARTIFACTS/comments/TEST/.
//
//   node tests/web/comments.test.mjs --glint build/cli/glint [--source .] [--artifacts DIR]
//                                    [--only REGEX] [--keep]
import { Studio, assert, sleep, studioSuite, waitUntil } from './harness.mjs';
import { areaReport, axeScan } from './common.mjs';

const { args, runner, env } = studioSuite('comments');

const SMALL = { width: 1280, height: 800 };

async function openStudio(t, d, { label, token = d.edit_token, role = 'edit' }) {
  const s = await Studio.open(t, env.browser, env.server, { doc: d.id, token, label, viewport: SMALL, name: label });
  await s.page.waitForFunction((r) => document.body.dataset.role === r, role, { timeout: 10000 });
  await s.page.locator('#drawer-open-comments').click();
  await s.page.waitForSelector('#comments-panel:not([hidden])', { timeout: 10000 });
  return s;
}

/** The comments a page lists, as it shows them. */
const listed = (s) => s.page.evaluate(() => [...document.querySelectorAll('#comments-list .comment')].map((li) => ({
  id: Number(li.dataset.id), resolved: li.dataset.resolved === 'true', marked: li.classList.contains('marked'),
  text: li.querySelector('.comment-text')?.textContent, who: li.querySelector('.comment-who')?.textContent,
  replies: [...li.querySelectorAll('.comment-thread li')].map((r) => r.textContent),
})));

const view = (s) => s.page.evaluate(() => ({ light: window.glintStudio.light, camera: { ...window.glintStudio.camera } }));

const near = (a, b, eps = 1e-9) => a.length === b.length && a.every((v, i) => Math.abs(v - b[i]) <= eps);

runner.test('two editors and a reviewer: a comment written at a light, a view and a point appears for the others, clicking it moves their view, replies and resolve are live, and it survives a restart', async (t) => {
  const d = await env.server.newDoc('default', 'comments');
  const ann = await openStudio(t, d, { label: 'Ann' });
  const bob = await openStudio(t, d, { label: 'Bob' });
  const cy = await openStudio(t, d, { label: 'Cy', token: d.view_token, role: 'view' });

  // The reviewer turns the light and the camera, and picks a point in the middle of the model.
  const light = [0.45, -0.3, 0.84];
  await cy.page.evaluate((l) => {
    const s = window.glintStudio;
    s.camera.yaw = 35; s.camera.pitch = 20; s.showCamera();
    s.setLight(l);
  }, light);
  const frame = await cy.page.evaluate(() => window.glintStudio.frameSize());
  await cy.page.evaluate(([w, h]) => window.glintStudio.pick(Math.round(w / 2), Math.round(h / 2)), frame);
  await waitUntil(() => cy.page.evaluate(() => !!window.glintStudio.comments.picked), { timeout: 20000, what: 'the pick of the middle of the model' });
  const pinText = await cy.page.locator('#comment-pin').innerText();
  t.check(/point of the model/.test(pinText), `the pin readout does not name the picked point: ${JSON.stringify(pinText)}`);
  const written = await view(cy);
  await cy.page.locator('#comment-text').fill('The rim is too hot under this light');
  await cy.page.locator('#comment-send').click();
  await waitUntil(async () => (await listed(cy)).length === 1, { timeout: 10000, what: 'the reviewer\'s own comment in the list' });
  t.check(await cy.page.locator('#comment-text').inputValue() === '', 'the text box is not emptied once the comment is saved');
  await cy.shot('reviewer-wrote');

  // It appears on both editors' pages, by the reviewer.
  for (const s of [ann, bob]) {
    await waitUntil(async () => (await listed(s)).length === 1, { timeout: 10000, what: `the comment on ${s.label}'s page` });
    const [c] = await listed(s);
    t.check(c.text === 'The rim is too hot under this light' && c.who === 'Cy' && !c.resolved, `${s.label} lists ${JSON.stringify(c)}`);
  }
  const [stored] = (await env.server.json('GET', `/api/docs/${d.id}/comments`, { token: d.view_token })).comments;
  t.check(near(stored.pin.light, written.light) && stored.pin.camera.yaw === 35 && stored.pin.camera.pitch === 20 && !!stored.pin.point,
    `the stored pin is not the reviewer's light, camera and point: ${JSON.stringify(stored.pin)} (the page had ${JSON.stringify(written)})`);
  t.check(/^a-/.test(stored.author), `the comment's author is not the reviewer's author id: ${stored.author}`);

  // Clicking it on Ann's page puts her light and camera where it was written, and marks the point.
  const before = await view(ann);
  t.check(!near(before.light, written.light, 1e-3), 'Ann\'s light was the reviewer\'s already: the test shows nothing');
  await ann.shot('before-go');
  await ann.page.locator('#comments-list .comment-go').first().click();
  const after = await view(ann);
  t.check(near(after.light, written.light) && after.camera.yaw === 35 && after.camera.pitch === 20 && after.camera.distance === written.camera.distance,
    `after the click Ann's view is ${JSON.stringify(after)}, the comment was written at ${JSON.stringify(written)}`);
  t.check((await listed(ann))[0].marked, 'the clicked comment is not marked in the list');
  const mark = await ann.page.evaluate(() => {
    const s = window.glintStudio;
    const c = s.comments.marked;
    return c ? { id: c.id, shown: !!c.pin.point } : null;
  });
  t.check(mark?.id === stored.id && mark.shown, `no point is marked on Ann's 3D view: ${JSON.stringify(mark)}`);
  // The mark is drawn over the 3D view: the overlay holds the pin's colours near the middle.
  await sleep(300);
  const marked = await ann.page.evaluate(() => {
    const o = document.getElementById('model-overlay');
    const px = o.getContext('2d').getImageData(0, 0, o.width, o.height).data;
    let n = 0;
    for (let i = 3; i < px.length; i += 4) if (px[i] > 0) n++;
    return n;
  });
  t.check(marked > 50, `the 3D view's overlay shows no mark (${marked} painted pixels)`);
  await ann.shot('went-to-comment');

  // Bob replies, Ann resolves; the reviewer sees both live.
  await bob.page.locator('#comments-list .comment-reply input').first().fill('Softer in the next version');
  await bob.page.locator('#comments-list .comment-reply button').first().click();
  await waitUntil(async () => (await listed(cy))[0]?.replies.length === 1, { timeout: 10000, what: 'Bob\'s reply on the reviewer\'s page' });
  t.check(/Bob/.test((await listed(cy))[0].replies[0]) && /Softer/.test((await listed(cy))[0].replies[0]), `the reply reads ${JSON.stringify((await listed(cy))[0].replies)}`);
  await ann.page.locator('#comments-list .comment-resolve').first().click();
  await cy.page.selectOption('#comments-filter', 'all');
  await waitUntil(async () => (await listed(cy))[0]?.resolved === true, { timeout: 10000, what: 'the resolve on the reviewer\'s page' });
  // Ann's list shows open comments: the resolved one has left it.
  await waitUntil(async () => (await listed(ann)).length === 0, { timeout: 10000, what: 'the resolved comment leaving Ann\'s open list' });
  await cy.shot('resolved');

  // The server restarts: the pages reconnect and read the comments again, as they were.
  const { port, wsPort } = env.server;
  await env.server.stop();
  await env.server.start({ port, wsPort });
  for (const s of [ann, bob, cy]) await s.waitConnected(30000);
  await bob.page.selectOption('#comments-filter', 'resolved');
  await waitUntil(async () => (await listed(bob)).length === 1, { timeout: 15000, what: 'the comment on Bob\'s page after the restart' });
  const [kept] = await listed(bob);
  t.check(kept.resolved && kept.replies.length === 1 && kept.text === 'The rim is too hot under this light', `after the restart Bob lists ${JSON.stringify(kept)}`);
  const afterRestart = (await env.server.json('GET', `/api/docs/${d.id}/comments`, { token: d.edit_token })).comments;
  t.check(afterRestart.length === 1 && afterRestart[0].resolved && afterRestart[0].replies.length === 1, `after the restart the server has ${JSON.stringify(afterRestart)}`);
  // The reviewer reopens it after the restart, over the reconnected socket.
  await cy.page.locator('#comments-list .comment-resolve').first().click();
  await waitUntil(async () => (await listed(bob)).length === 0, { timeout: 10000, what: 'the reopened comment leaving Bob\'s resolved list' });

  // The reviewer deletes a comment of their own (never another's: no Delete is shown on Ann's).
  await cy.page.locator('#comment-text').fill('A second thought');
  await cy.page.locator('#comment-send').click();
  await waitUntil(async () => (await listed(ann)).length === 2, { timeout: 10000, what: 'the second comment on Ann\'s page' });
  const deletable = await cy.page.evaluate(() => [...document.querySelectorAll('#comments-list .comment')].map((li) => !!li.querySelector('.comment-delete')));
  t.check(deletable.filter(Boolean).length === 2, `the reviewer's own comments have no Delete: ${JSON.stringify(deletable)}`);
  await cy.page.locator('#comments-list .comment', { hasText: 'A second thought' }).locator('.comment-delete').click();
  await waitUntil(async () => (await listed(ann)).length === 1, { timeout: 10000, what: 'the deleted comment leaving Ann\'s page' });

  // The layout at 1280 x 800 with the comments open, and axe-core.
  await cy.page.selectOption('#comments-filter', 'all');
  await sleep(300);
  await ann.page.selectOption('#comments-filter', 'all');
  await ann.page.locator('#drawer-tab-history').click();
  await sleep(300);
  const withHistory = (await areaReport(ann.page)).areas.find((a) => a.sel === '#light-widget');
  await ann.page.locator('#drawer-tab-comments').click();
  await sleep(300);
  const rep = await areaReport(ann.page);
  t.log(`light widget with the history open ${JSON.stringify(withHistory)}, with the comments ${JSON.stringify(rep.areas.find((a) => a.sel === '#light-widget'))}`);
  t.writeJSON('areas-1280x800-comments.json', rep);
  // The comments tab takes no more room than the history's: the light widget is as large with
  // either (148 px here, where three people in the top bar take some of the height).
  t.check(withHistory && withHistory.w === rep.areas.find((a) => a.sel === '#light-widget')?.w, 'the comments tab shrinks the light widget');
  for (const a of rep.areas)
    t.check(!a.missing && a.inWindow && a.covered === 0 && (!/canvas|view|widget/.test(a.sel) || Math.min(a.w, a.h) >= 140),
      `1280x800 with the comments open: ${a.name} (${a.sel}) is cut off or too small: ${JSON.stringify(a)}`);
  t.check(rep.scroll <= 0, `the page scrolls by ${rep.scroll} px with the comments open`);
  await ann.shot('comments-1280x800');
  await cy.shot('reviewer-1280x800');
  await axeScan(t, cy.page, 'comments open, a thread shown');
  await axeScan(t, ann.page, 'comments open on an editor\'s page');
});

// A comment's point is marked where the 3D view shows it, also in a panned view: the mark's
// projection (comments_panel.js projectToFrame) must place the eye as core/camera.h does, about
// the camera's target, or the pin lands beside the point it names.
runner.test('a picked point projects back onto the pixel it was picked at, in a panned and orbited view', async (t) => {
  const d = await env.server.newDoc('default', 'comment mark in a panned view');
  const s = await openStudio(t, d, { label: 'Ann' });
  await s.page.evaluate(() => {
    const st = window.glintStudio;
    st.camera.yaw = 30; st.camera.pitch = 15; st.camera.distance = 2.6; st.camera.target = [0.3, -0.2, 0.1];
    st.showCamera();
    st.sendView();
  });
  const [w, h] = await s.page.evaluate(() => window.glintStudio.frameSize());
  let worst = 0;
  for (const [fx, fy] of [[0.5, 0.5], [0.38, 0.45], [0.6, 0.62]]) {
    const px = [Math.round(w * fx), Math.round(h * fy)];
    await s.page.evaluate(() => { window.glintStudio.comments.picked = null; });
    await s.page.evaluate(([x, y]) => window.glintStudio.pick(x, y), px);
    await waitUntil(() => s.page.evaluate(() => !!window.glintStudio.comments.picked), { timeout: 20000, what: `the pick at ${px}` });
    const at = await s.page.evaluate(async ([wd, ht]) => {
      const { projectToFrame } = await import('/js/comments_panel.js');
      const st = window.glintStudio;
      return projectToFrame(st.comments.picked.position, st.camera, wd, ht);
    }, [w, h]);
    assert(at, `the picked point at ${px} projects behind the eye`);
    const miss = Math.hypot(at[0] - px[0] - 0.5, at[1] - px[1] - 0.5);
    t.log(`picked pixel ${px} in a ${w}x${h} frame: the mark lands at ${at.map((v) => v.toFixed(1))}, ${miss.toFixed(2)} px from its centre`);
    worst = Math.max(worst, miss);
  }
  // The pick reads the pixel's centre; the mark is computed in floating point: within 1.5 px.
  assert(worst <= 1.5, `a comment's mark lands ${worst.toFixed(1)} px from the point it was picked at in a panned view`);
  await s.shot('panned-marks');
});

runner.run();
