#!/usr/bin/env node
// Screenshots of each area of the studio for docs/ (docs/studio.md): starts its own `glint serve`
// and Chromium (as the browser tests do), opens a fresh copy of the Figure 10 example, moves the
// light between two keys, sketches over the shape area (the stroke is shown with its fit), picks a
// point of the 3D view, and saves one PNG per area, plus the history with a version previewed,
// the document list and the help sheet.
//
//   node tests/web/area_screenshots.mjs --glint build/cli/glint --out docs/images
//
// Also the CMake target `docs-screenshots`. The pictures are what a person sees; look at them
// after a UI change and commit them with it.
import fs from 'node:fs';
import path from 'node:path';

import { GlintServer, Studio, assert, launchBrowser, parseArgs, sleep } from './harness.mjs';
import { chooseTool, nextAck, planeExtent, planeToFrac, polarStroke } from './common.mjs';

const AREAS = [
  ['studio-shape.png', '#shape-panel', 'shape area: the selected configuration\'s curve, a fresh sketch and its fit'],
  ['studio-colour.png', '#colour-panel', 'colour area: the layer in its parameterisation, brushes, gradients, filters'],
  ['studio-model.png', '#model-panel', '3D view: server frames, mesh and diffuse choice, the picked point\'s parameters'],
  ['studio-plane-and-light.png', '#side-panel', 'result on the plane, the light widget, the keys and blend weights'],
  ['studio-topbar.png', '#topbar', 'document, undo and redo, save state, share links, presence, connection'],
];

async function main() {
  const args = parseArgs();
  const o = args.rest.indexOf('--out');
  const out = path.resolve(o >= 0 && args.rest[o + 1] ? args.rest[o + 1] : path.join(args.source, 'docs', 'images'));
  fs.mkdirSync(out, { recursive: true });
  const server = new GlintServer({ glint: args.glint, source: args.source });
  let browser;
  try {
    await server.start();
    browser = await launchBrowser();
    const d = await server.newDoc('fig10-colours', 'Figure 10, being edited');
    // A common laptop window: the studio fills it, every area on screen (issue 13).
    const s = await Studio.open(null, browser, server, { doc: d.id, token: d.edit_token, label: 'docs', viewport: { width: 1600, height: 1000 }, name: 'Ada Lovelace' });
    await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
    // The light halfway between two keys: the blend weights show a mix.
    const w = await s.box('#light-widget');
    const at = ([x, y]) => [w.x + ((x * 0.9 + 1) / 2) * w.width, w.y + ((1 - y * 0.9) / 2) * w.height];
    const [x0, y0] = at([0.15, 0.1]);
    const [x1, y1] = at([0.45, 0.35]);
    await s.page.mouse.move(x0, y0);
    await s.page.mouse.down();
    await s.page.mouse.move(x1, y1, { steps: 6 });
    await s.page.mouse.up();
    // Pick a point of the highlight on the 3D view.
    await s.settle('#model-view', await s.version());
    const m = await s.box('#model-view');
    await s.page.mouse.click(m.x + m.width * 0.56, m.y + m.height * 0.42);
    await s.page.waitForFunction(() => document.querySelector('#pick-info')?.textContent.includes('dominant'), null, { timeout: 15000 }).catch(() => {});
    // A sketch: the stroke and its fit are shown together for a moment.
    await chooseTool(s, '#shape-tools', 'sketch');
    const E = await planeExtent(s);
    const stroke = polarStroke((t) => 0.3 + 0.05 * Math.cos(5 * t), 0, 2 * Math.PI, 80).map(planeToFrac(E));
    stroke.push(stroke[0]);
    const from = s.sent.length;
    await s.stroke('#shape-canvas', stroke, { steps: 2 });
    await nextAck(s, from, { kind: 'sketch-fit' });
    await s.settle('#model-view', await s.version());
    await sleep(150);
    for (const [file, sel, what] of AREAS) {
      await s.page.locator(sel).screenshot({ path: path.join(out, file) });
      console.log(`${file}: ${what}`);
    }
    await s.page.screenshot({ path: path.join(out, 'studio.png') });
    console.log('studio.png: the whole studio');
    // The history: a brush stroke after the sketch, the sketch's version named, and the version
    // before the stroke previewed over the 3D view.
    const sketched = await s.version();
    await s.page.evaluate(() => window.glintStudio.sendOp({ kind: 'brush-stroke', config: 0, layer: 'color', points: [[0.15, 0.5], [0.45, 0.5]], radius: 0.12, hardness: 1, color: [0.1, 0.3, 1] }));
    await s.settle('#model-view', sketched + 1);
    await server.json('POST', `/api/docs/${d.id}/named-versions`, { token: d.edit_token, body: { name: 'approved for shot 12', version: sketched, author: 'Ada Lovelace' }, expect: 201 });
    await s.page.locator('#drawer-open-history').click();
    await s.page.locator(`#history-list li[data-version="${sketched}"] .history-entry`).click();
    await s.page.waitForSelector(`#history-preview[data-state="shown"][data-version="${sketched}"]`, { timeout: 15000 });
    await sleep(300);
    await s.page.screenshot({ path: path.join(out, 'studio-history.png') });
    console.log('studio-history.png: the history, a version previewed over the 3D view');
    await s.page.keyboard.press('Escape');
    await s.page.locator('#drawer-close').click();
    await s.page.locator('#help-button').click();
    await s.page.locator('#help-sheet').screenshot({ path: path.join(out, 'studio-help.png') });
    console.log('studio-help.png: keyboard shortcuts');
    await s.page.keyboard.press('Escape');
    await s.page.goto(`${server.base}/#owner=${server.owner}`);
    await s.page.locator('#doc-list').waitFor({ state: 'visible', timeout: 10000 });
    await sleep(300);
    await s.page.locator('#doc-list').screenshot({ path: path.join(out, 'studio-documents.png') });
    console.log('studio-documents.png: the owner\'s document list');
    assert(fs.statSync(path.join(out, 'studio-shape.png')).size > 1000, 'the shape area screenshot is empty');
    return 0;
  } finally {
    await browser?.close();
    await server.stop();
  }
}

main().then((code) => process.exit(code), (e) => { console.error(e?.stack || e); process.exit(1); });
