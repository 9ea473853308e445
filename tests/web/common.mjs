// What the studio tests share: where things are on the studio's canvases (web/README.md and the
// studio's own mapping, read from window.glintStudio where the contract does not fix it), strokes
// in plane and layer coordinates, and the REST comparisons.
import fs from 'node:fs';
import { createRequire } from 'node:module';

import { assert, sleep } from './harness.mjs';

export const VIEWPORT = { width: 1400, height: 1250 };  // every area on screen, no scrolling

// The sketching plane's half side shown by the shape area and the plane view (the studio picks it
// from the curves: window.glintStudio.planeExtent). Falls back to 1 (the protocol's default).
export async function planeExtent(studio) {
  return studio.page.evaluate(() => window.glintStudio?.planeExtent ?? 1);
}

// Plane point (x right, y up, origin in the middle) -> fraction of a square plane canvas.
export const planeToFrac = (E) => ([x, y]) => [(x / E + 1) / 2, (1 - y / E) / 2];

// Layer point (a across, b up; web/js/colour_area.js draws b = 1 at the top) -> fraction.
export const layerToFrac = ([a, b]) => [a, 1 - b];

// A polar stroke r(theta) from theta0 to theta1 (radians), n points, in plane coordinates.
export function polarStroke(r, theta0, theta1, n) {
  const out = [];
  for (let k = 0; k < n; k++) {
    const t = theta0 + ((theta1 - theta0) * k) / (n - 1);
    out.push([r(t) * Math.cos(t), r(t) * Math.sin(t)]);
  }
  return out;
}

export function wrap(theta) {
  const t = theta % (2 * Math.PI);
  return t < 0 ? t + 2 * Math.PI : t;
}

// Whether angle a lies on the counter-clockwise arc from begin to end.
export function inArc(a, { begin, end }) {
  const span = wrap(end - begin);
  return wrap(a - begin) <= span;
}

export function angularDistance(a, b) {
  const d = wrap(a - b);
  return Math.min(d, 2 * Math.PI - d);
}

// The polar Hermite curve is the studio's own module (checked against core's table by
// curve_table.test.mjs), not a copy of its formula.
export { curveRadius } from '../../web/js/curve.js';

// Picks a tool and checks the studio shows it as chosen (aria-pressed).
export async function chooseTool(studio, area, tool) {
  const loc = await studio.pickTool(area, tool);
  const pressed = await loc.getAttribute('aria-pressed');
  assert(pressed === 'true' || pressed === null,
    `${area} [data-tool=${tool}] clicked but aria-pressed is ${pressed}`);
}

// Waits for the WebSocket `ack` of the next op the page sends after `from` sent messages; returns
// {op, ack} (or throws with what the page sent and received).
export async function nextAck(studio, fromSent, { timeout = 30000, kind = null } = {}) {
  const deadline = Date.now() + timeout;
  for (;;) {
    const ops = studio.sent.slice(fromSent).map((e) => e.msg).filter((m) => m.type === 'op' && (!kind || m.op?.kind === kind));
    if (ops.length) {
      const op = ops[0];
      const ans = studio.received.map((e) => e.msg).find((m) => (m.type === 'ack' || m.type === 'reject') && m.seq === op.seq);
      if (ans) {
        assert(ans.type === 'ack', `the server rejected the page's ${op.op.kind}: ${JSON.stringify(ans)}`);
        return { op: op.op, seq: op.seq, ack: ans };
      }
    }
    if (Date.now() > deadline) {
      throw new Error(`no ack for an op${kind ? ` (${kind})` : ''} within ${timeout} ms; page sent ` +
        JSON.stringify(studio.sent.slice(fromSent).map((e) => e.msg.type === 'op' ? `op:${e.msg.op?.kind}` : e.msg.type)));
    }
    await sleep(50);
  }
}

export function radii(doc, config = 0) {
  return doc.document.highlight.configs[config].points.map((p) => p.radius);
}

export function sameJSON(a, b) {
  return JSON.stringify(a) === JSON.stringify(b);
}

// The layer's data string (or fill) as the REST document holds it: compared as a whole.
export function layerOf(doc, config, layer) {
  return JSON.stringify(doc.document.highlight.configs[config][layer]);
}

// The closed sketch the shape tests draw: a lopsided trefoil (not symmetric under a flip of
// either axis, so a flipped mapping shows in the fitted radii).
export const SKETCH_R = (t) => 0.27 + 0.06 * Math.cos(3 * t) + 0.04 * Math.sin(t);

/** The paper's Figure 3: the five areas, each by the element an artist must see whole. */
export const AREAS = [
  ['sketching plane view (result on the plane)', '#plane-view'],
  ['3D view', '#model-view'],
  ['light widget', '#light-widget'],
  ['shape and curve tools', '#shape-canvas'],
  ['shape tools', '#shape-tools'],
  ['colour and intensity painting area', '#colour-canvas'],
  ['colour tools (layer and tool)', '#colour-tools .tool-row'],
];

/**
 * Where each area is and whether a person sees all of it: inside the window, and on top at its
 * corners and middle (elementFromPoint: not under another element, not scrolled away inside a
 * panel).
 */
export async function areaReport(page) {
  return page.evaluate((areas) => {
    const out = [];
    for (const [name, sel] of areas) {
      const e = document.querySelector(sel);
      if (!e) { out.push({ name, sel, missing: true }); continue; }
      const r = e.getBoundingClientRect();
      const inset = 3;
      const pts = [[r.left + inset, r.top + inset], [r.right - inset, r.top + inset], [r.left + inset, r.bottom - inset],
        [r.right - inset, r.bottom - inset], [(r.left + r.right) / 2, (r.top + r.bottom) / 2]];
      const hidden = pts.filter(([x, y]) => {
        const at = document.elementFromPoint(x, y);
        return !at || !(at === e || e.contains(at) || at.closest('.frame-stack')?.contains(e));
      });
      out.push({ name, sel, x: Math.round(r.left), y: Math.round(r.top), w: Math.round(r.width), h: Math.round(r.height),
        inWindow: r.left >= 0 && r.top >= 0 && r.right <= innerWidth + 0.5 && r.bottom <= innerHeight + 0.5, covered: hidden.length });
    }
    return { areas: out, scroll: document.scrollingElement.scrollHeight - innerHeight };
  }, AREAS);
}

/**
 * An axe-core scan of the page (axe-core injected from tests/web/node_modules): every violation is
 * logged and written to the test's artifacts (axe-STATE.json); a serious or critical one fails
 * the test (a soft check: the test goes on).
 */
export async function axeScan(t, page, state) {
  const require = createRequire(import.meta.url);
  if (!(await page.evaluate(() => !!window.axe))) await page.addScriptTag({ content: fs.readFileSync(require.resolve('axe-core/axe.min.js'), 'utf8') });
  const result = await page.evaluate(async () => {
    const r = await window.axe.run(document, { resultTypes: ['violations'] });
    return r.violations.map((v) => ({ id: v.id, impact: v.impact, help: v.help, nodes: v.nodes.slice(0, 4).map((n) => n.target.join(' ')), why: v.nodes.slice(0, 2).map((n) => n.failureSummary) }));
  });
  t.writeJSON(`axe-${state.replace(/\W+/g, '-')}.json`, result);
  for (const v of result) t.log(`axe (${state}): ${v.impact} ${v.id} (${v.help}): ${v.nodes.join(', ')}`);
  const bad = result.filter((v) => v.impact === 'serious' || v.impact === 'critical');
  t.log(`axe-core ${await page.evaluate(() => window.axe.version)}, ${state}: ${result.length} violations, ${bad.length} serious or critical`);
  t.check(bad.length === 0, `axe-core (${state}): ${bad.map((v) => `${v.impact} ${v.id}: ${v.nodes.join(', ')}`).join('; ')}`);
}
