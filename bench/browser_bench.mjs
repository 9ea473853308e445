#!/usr/bin/env node
// Browser benchmark: what a person using the studio (web/) waits for, measured inside the page.
//
// Starts its own `glint serve` (a copy of the binary, free loopback ports, a fresh data folder)
// and Debian's Chromium (playwright-core from tests/web/node_modules, headless, software
// compositing), opens the studio on a fresh copy of an example, sets the studio's frame size
// (#view-size: 512x512, then 1280x1024) and measures:
//
// 1. stroke to frame: from the pointerup that ends a stroke (taken in the page, in a capturing
//    listener, before the studio's own handler) to the moment #model-view is drawn with a frame
//    whose document version (its data-version, from the frame header) is at least the version
//    the op was acknowledged with (a MutationObserver on #model-view, taking the time at which
//    the studio's frame worker drew it, FrameView.drawnAt; the next animation frame after it is
//    reported too). Brush strokes in the colour area (#colour-canvas, tool brush)
//    and closed sketches in the shape area (#shape-canvas, tool sketch); the page rests (no frame
//    for 400 ms: the colour-exact frame has come) before each stroke. Split into pointerup to ack
//    (#save-status[data-version] reaching the version) and ack to frame.
// 2. frames per second while the light is dragged: the mouse held down on #light-widget and moved
//    along a sweeping path at about 60 moves a second for the time given; frames are the
//    increases of #model-view[data-frames] inside the drag.
// 3. the strokes of 1. again, with no driver attached to the browser (selfDrivenCells below): the
//    targets are judged on these, as an artist's browser has no DevTools session.
//
// Writes the section `browser-bench` of docs/performance.md (between its BEGIN and END markers,
// or appended; the rest of the file is kept byte for byte) when --markdown is given. Run from the
// repository root:
//
//     node bench/browser_bench.mjs --glint build/cli/glint --markdown docs/performance.md
//
// --quick: 5 strokes of each kind and a 2 s drag per size (a smoke run, about a minute).
//
// --drags: only the live drags (issue 13), written to their own section `browser-drag-bench`:
// frames per second on the 3D view while a control point of the shape area is dragged (its ops
// stream, web/js/op_stream.js) and while the light is dragged, at each size, each with the quality
// ladder on and off in the same run (issue 18: reduced frames while moving); how far the handle
// is from the pointer when the page has handled each move; and how old the pointer position is
// that each frame drawn during the drag shows (from the send of the op it reflects).
//
//     node bench/browser_bench.mjs --glint build/cli/glint --drags --markdown docs/performance.md
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

import {
  CHROMIUM, CHROMIUM_ARGS, GlintServer, Studio, assert, cpuSummary, gitSummary, launchBrowser,
  parseArgs, sleep, waitUntil,
} from '../tests/web/harness.mjs';

const SECTION = 'browser-bench';
const DRAG_SECTION = 'browser-drag-bench';
const DRAG_TARGET_FPS = { '512x512': 20, '1280x1024': 10 };        // a control point (issue 13)
const LIGHT_TARGET_FPS = { '512x512': 60, '1280x1024': 30 };       // the light (issue 18)
const PERFORMANCE_HEAD =
  '# Performance\n' +
  '\n' +
  'Every number on this page is written by a benchmark program, not by hand. Each section is\n' +
  'owned by one benchmark, sits between its `<!-- BEGIN name -->` and `<!-- END name -->`\n' +
  'markers (a run rewrites only its own), and names the machine, compiler, build type and the\n' +
  'exact command that produced it. Rerun that command to refresh it.\n';

const SIZES = [[512, 512], [1280, 1024]];
// p95 of stroke to frame: issue 18's (issue 12 had set 50 and 100 ms).
const TARGET_MS = { '512x512': 30, '1280x1024': 60 };
const VIEWPORT = { width: 1400, height: 1250 };
const EXAMPLE = 'default';

// ---- statistics --------------------------------------------------------------------------------

function percentile(values, q) {
  if (!values.length) return NaN;
  const v = [...values].sort((a, b) => a - b);
  if (v.length === 1) return v[0];
  const pos = ((v.length - 1) * q) / 100;
  const lo = Math.floor(pos), hi = Math.min(lo + 1, v.length - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - lo);
}

function fmt(x, digits = 3) {
  if (x === null || x === undefined || Number.isNaN(x)) return 'n/a';
  if (x === 0) return '0';
  if (Math.abs(x) >= 10 ** digits) return x.toFixed(0);
  const decimals = Math.max(0, digits - 1 - Math.floor(Math.log10(Math.abs(x))));
  return x.toFixed(decimals);
}

// ---- in the page -------------------------------------------------------------------------------

// Installs the probes: pointerup times, #save-status versions, #model-view frames.
async function installProbes(page) {
  await page.evaluate(() => {
    if (window.__bench) return;
    const b = window.__bench = { up: [], save: [], model: [], moves: 0, sent: [], acks: [], arrived: [] };
    // The studio's connection (window.glintStudio.conn, web/js/connection.js), where exposed: when
    // the op leaves, when its ack and the frames arrive.
    const conn = window.glintStudio?.conn;
    if (conn) {
      const send = conn.send.bind(conn);
      conn.send = (m) => { if (m && m.type === 'op') b.sent.push([performance.now(), m.seq]); return send(m); };
      // Before the studio handles the ack (its mirror, redraws): wrap onText, which onmessage calls.
      const onText = conn.onText.bind(conn);
      conn.onText = (m) => { if (m.type === 'ack') b.acks.push([performance.now(), m.seq, m.version]); return onText(m); };
      conn.addEventListener('frame', (e) => { if (e.detail.header.view === 0) b.arrived.push([performance.now(), e.detail.header.version]); });
    }
    addEventListener('pointerup', () => b.up.push(performance.now()), true);
    addEventListener('pointermove', () => { b.moves++; }, true);
    const save = document.querySelector('#save-status');
    new MutationObserver(() => {
      b.save.push([performance.now(), Number(save.dataset.version)]);
    }).observe(save, { attributes: true, attributeFilter: ['data-version'] });
    const model = document.querySelector('#model-view');
    new MutationObserver(() => {
      // When the frame decoder's worker drew the frame on the canvas (web/js/frames.js, drawnAt).
      const t = window.glintStudio?.modelView?.drawnAt ?? performance.now();
      // [drawn, frames, version, next animation frame, ladder rung (1: full size)]
      const entry = [t, Number(model.dataset.frames), Number(model.dataset.version), 0, Number(model.dataset.rung ?? 1)];
      b.model.push(entry);
      requestAnimationFrame(() => { entry[3] = performance.now(); });
    }).observe(model, { attributes: true, attributeFilter: ['data-version'] });
  });
}

const probes = (page) => page.evaluate(() => ({
  up: window.__bench.up.length, save: window.__bench.save.length, model: window.__bench.model.length,
  sent: window.__bench.sent.length, acks: window.__bench.acks.length, arrived: window.__bench.arrived.length,
}));

// Waits until #model-view has had no new frame for `quiet` ms.
async function rest(s, quiet = 400, timeout = 15000) {
  const deadline = Date.now() + timeout;
  let last = (await s.frameState('#model-view')).frames, since = Date.now();
  while (Date.now() - since < quiet && Date.now() < deadline) {
    await sleep(50);
    const f = (await s.frameState('#model-view')).frames;
    if (f !== last) { last = f; since = Date.now(); }
  }
}

// One stroke, measured: returns {total, ack, frame, raf, version}.
async function measuredStroke(s, sel, points, { steps = 1 } = {}) {
  const before = await probes(s.page);
  const v0 = await s.version();
  await s.stroke(sel, points, { steps });
  const target = v0 + 1;
  await s.page.waitForFunction(([n, m, v]) => {
    const b = window.__bench;
    if (b.up.length <= n) return false;
    const up = b.up[b.up.length - 1];
    return b.model.slice(m).some((e) => e[2] >= v && e[0] >= up && e[3] > 0);
  }, [before.up, before.model, target], { timeout: 30000, polling: 20 });
  const r = await s.page.evaluate(([p, v]) => {
    const b = window.__bench;
    const up = b.up[b.up.length - 1];
    const applied = b.save.slice(p.save).find((e) => e[1] >= v && e[0] >= up);
    const frame = b.model.slice(p.model).find((e) => e[2] >= v && e[0] >= up);
    const sent = b.sent.slice(p.sent).find((e) => e[0] >= up);
    const ack = sent ? b.acks.slice(p.acks).find((e) => e[1] === sent[1]) : null;
    const arrived = b.arrived.slice(p.arrived).find((e) => e[1] >= v && e[0] >= up);
    const t = (e) => (e ? e[0] : null);
    return { up, applied: t(applied), frame: frame[0], raf: frame[3], version: frame[2], sent: t(sent), ack: t(ack), arrived: t(arrived) };
  }, [before, target]);
  const d = (a, b) => (a === null || b === null ? NaN : b - a);
  return {
    total: r.frame - r.up, raf: r.raf - r.up, version: r.version,
    ack: d(r.up, r.applied), frame: d(r.applied, r.frame),
    toSend: d(r.up, r.sent), roundTrip: d(r.sent, r.ack), ackHandling: d(r.ack, r.applied),
    ackToArrival: d(r.ack, r.arrived), arrivalToDrawn: d(r.arrived, r.frame),
  };
}

function stats(samples, key) {
  const v = samples.map((x) => x[key]).filter((x) => Number.isFinite(x));
  return { n: v.length, p50: percentile(v, 50), p95: percentile(v, 95), max: v.length ? Math.max(...v) : NaN };
}

// ---- the cells ---------------------------------------------------------------------------------

async function setSize(s, w, h) {
  const views = s.sentOfType('view').length;
  await s.page.locator('#view-size').selectOption(`${w}x${h}`);
  await s.page.waitForFunction(([w, h]) => {
    const c = document.querySelector('#model-view');
    return c.width === w && c.height === h;
  }, [w, h], { timeout: 30000 });
  const sent = s.sentOfType('view').slice(views).at(-1);
  assert(sent && sent.width === w && sent.height === h, `the studio asked for ${sent?.width}x${sent?.height} frames, not ${w}x${h}`);
  await rest(s, 600);
  return sent;
}

async function strokeCell(s, kind, count, log) {
  const samples = [];
  if (kind === 'brush') {
    await s.pickTool('#colour-tools', 'brush');
  } else {
    await s.pickTool('#shape-tools', 'sketch');
  }
  const E = await s.page.evaluate(() => window.glintStudio?.planeExtent ?? 1);
  for (let k = 0; k < count + 2; k++) {
    await rest(s);
    let pts, sel;
    if (kind === 'brush') {
      // A short horizontal stroke, its row moving each time (layer space; b = 1 at the top).
      const b = 0.15 + 0.7 * ((k * 0.37) % 1), a0 = 0.1 + 0.5 * ((k * 0.61) % 1);
      pts = [];
      for (let j = 0; j <= 10; j++) pts.push([a0 + 0.025 * j, 1 - b]);
      sel = '#colour-canvas';
    } else {
      // A closed lopsided trefoil, alternately 100% and 85% of its size (a new curve each time).
      const scale = k % 2 ? 0.85 : 1;
      pts = [];
      for (let j = 0; j <= 48; j++) {
        const t = (2 * Math.PI * j) / 48;
        const r = scale * (0.27 + 0.06 * Math.cos(3 * t) + 0.04 * Math.sin(t));
        pts.push([(r * Math.cos(t) / E + 1) / 2, (1 - r * Math.sin(t) / E) / 2]);
      }
      sel = '#shape-canvas';
    }
    const m = await measuredStroke(s, sel, pts);
    if (k >= 2) samples.push(m);  // two warm-up strokes per cell
  }
  const t = stats(samples, 'total');
  log(`  ${kind}: ${t.n} strokes, p50 ${fmt(t.p50)} ms, p95 ${fmt(t.p95)} ms, max ${fmt(t.max)} ms`);
  return samples;
}

/**
 * Presses the mouse at pointAt(0) and moves it along pointAt(t) (t in seconds, page pixels), one
 * move per display frame (about 60 a second), for `seconds`, then releases it. Returns the
 * page's clock at the press and before the release.
 */
async function dragAlong(s, pointAt, seconds) {
  const [x0, y0] = pointAt(0);
  await s.page.mouse.move(x0, y0);
  await s.page.mouse.down();
  const tStart = await s.page.evaluate(() => performance.now());
  const wall0 = Date.now();
  while (Date.now() - wall0 < seconds * 1000) {
    const tick = Date.now();
    const [x, y] = pointAt((tick - wall0) / 1000);
    await s.page.mouse.move(x, y);
    const spent = Date.now() - tick;
    if (spent < 16) await sleep(16 - spent);
  }
  const tEnd = await s.page.evaluate(() => performance.now());
  await s.page.mouse.up();
  return { tStart, tEnd };
}

async function dragCell(s, seconds, log) {
  await rest(s, 600);
  const box = await s.box('#light-widget');
  const at = ([x, y]) => [box.x + ((x * 0.9 + 1) / 2) * box.width, box.y + ((1 - y * 0.9) / 2) * box.height];
  // Sweep 140 degrees of azimuth and back every 2.5 s at 45 degrees elevation, as the server
  // benchmark does; start away from the keys.
  const path = (t) => {
    const az = ((-160 + 140 * (0.5 - 0.5 * Math.cos((2 * Math.PI * t) / 2.5))) * Math.PI) / 180;
    const rad = Math.cos(Math.PI / 4);
    return [rad * Math.cos(az), rad * Math.sin(az)];
  };
  const views0 = s.sentOfType('view').length;
  const mark = await s.page.evaluate(() => ({ model: window.__bench.model.length, moves: window.__bench.moves }));
  const { tStart, tEnd } = await dragAlong(s, (t) => at(path(t)), seconds);
  const r = await s.page.evaluate(([m, mv, a, b]) => {
    const drawn = window.__bench.model.slice(m).filter((e) => e[0] >= a && e[0] <= b);
    return { frames: drawn.map((e) => e[0]), reduced: drawn.filter((e) => e[4] > 1).length, moves: window.__bench.moves - mv };
  }, [mark.model, mark.moves, tStart, tEnd]);
  const dur = (tEnd - tStart) / 1000;
  const views = s.sentOfType('view').length - views0;
  const gaps = r.frames.slice(1).map((t, i) => t - r.frames[i]);
  const perSecond = [];
  for (let k = 0; k + 1 <= Math.floor(dur); k++) perSecond.push(r.frames.filter((t) => t >= tStart + 1000 * k && t < tStart + 1000 * (k + 1)).length);
  const cell = {
    seconds: dur, frames: r.frames.length, fps: r.frames.length / dur, worst: perSecond.length ? Math.min(...perSecond) : NaN,
    views, moves: r.moves, gapP50: percentile(gaps, 50), gapP95: percentile(gaps, 95), gapMax: gaps.length ? Math.max(...gaps) : NaN,
    reduced: r.reduced,
  };
  log(`  light drag: ${fmt(cell.fps)} frames/s over ${fmt(dur)} s (${views} view messages, ${r.moves} pointer moves, ${r.reduced} frames reduced)`);
  return cell;
}

// The light moved as dragCell's path, but from inside the page at every animation frame (about 60
// a second: the studio's own setLight, which the light widget calls on each pointer move), so
// that the driver's pace (Playwright's mouse.move, a round trip each) does not bound the frames.
async function inPageLightCell(s, seconds, log) {
  await rest(s, 600);
  const mark = await s.page.evaluate(() => window.__bench.model.length);
  const r = await s.page.evaluate(([m, sec]) => new Promise((resolve) => {
    const t0 = performance.now();
    let changes = 0;
    const step = () => {
      const t = (performance.now() - t0) / 1000;
      if (t >= sec) {
        const t1 = performance.now();
        const drawn = window.__bench.model.slice(m).filter((e) => e[0] >= t0 && e[0] <= t1);
        resolve({ tStart: t0, tEnd: t1, changes, frames: drawn.map((e) => e[0]), reduced: drawn.filter((e) => e[4] > 1).length });
        return;
      }
      const az = ((-160 + 140 * (0.5 - 0.5 * Math.cos((2 * Math.PI * t) / 2.5))) * Math.PI) / 180;
      const rad = Math.cos(Math.PI / 4);
      window.glintStudio.setLight([rad * Math.cos(az), rad * Math.sin(az), Math.sqrt(1 - rad * rad)]);
      changes += 1;
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  }), [mark, seconds]);
  const dur = (r.tEnd - r.tStart) / 1000;
  const gaps = r.frames.slice(1).map((t, i) => t - r.frames[i]);
  const cell = { seconds: dur, frames: r.frames.length, fps: r.frames.length / dur, moves: r.changes, reduced: r.reduced,
    gapP50: percentile(gaps, 50), gapP95: percentile(gaps, 95), gapMax: gaps.length ? Math.max(...gaps) : NaN };
  log(`  light in the page: ${fmt(cell.fps)} frames/s over ${fmt(dur)} s (${r.changes} light changes, ${r.reduced} frames reduced)`);
  await rest(s, 600);
  return cell;
}

// A control point of the shape area dragged in and out along its own ray (Edit points), about 60
// moves a second for `seconds`: its ops stream while the button is down. Frames as in dragCell;
// `handlePx` is how far the handle the page draws is from the pointer once the page has handled
// each move (a pointermove listener on #shape-canvas registered after the studio's, so it runs
// right after the studio's handler, in the same task as its drawing); `ageMs` is, for each frame
// drawn during the drag, the time since the op whose version it shows was sent (the pointer
// position it shows), its document version known from the op's ack.
async function pointDragCell(s, seconds, log) {
  await s.pickTool('#shape-tools', 'edit');
  await rest(s, 600);
  const geo = await s.page.evaluate(() => {
    const st = window.glintStudio;
    const h = st.mirror.doc.highlight;
    return { angle: h.angles[1], radius: h.configs[st.selected].points[1].radius, E: st.planeExtent };
  });
  const box = await s.box('#shape-canvas');
  const at = (r) => {
    const x = r * Math.cos(geo.angle), y = r * Math.sin(geo.angle);
    return [box.x + ((x / geo.E + 1) / 2) * box.width, box.y + ((1 - y / geo.E) / 2) * box.height];
  };
  const path = (t) => geo.radius * (1 + 0.35 * Math.sin((2 * Math.PI * t) / 2.5));
  await s.page.evaluate(() => {
    const b = window.__bench;
    b.handle = [];
    if (b.handleProbe) return;
    b.handleProbe = true;
    const canvas = document.querySelector('#shape-canvas');
    canvas.addEventListener('pointermove', (e) => {
      const shape = window.glintStudio.shape;
      if (!shape.drag || !shape.preview) return;
      const [x, y] = shape.toPlane(e);
      const a = window.glintStudio.mirror.doc.highlight.angles[shape.drag.index];
      const want = Math.min(2, Math.max(0.001, x * Math.cos(a) + y * Math.sin(a)));
      const r = canvas.getBoundingClientRect();
      b.handle.push(Math.abs(shape.preview.point.radius - want) * (r.width / (2 * shape.extent)));
    });
  });
  const sent0 = s.sentOfType('op').length;
  const mark = await s.page.evaluate(() => ({ model: window.__bench.model.length, moves: window.__bench.moves, sent: window.__bench.sent.length, acks: window.__bench.acks.length }));
  const { tStart, tEnd } = await dragAlong(s, (t) => at(path(t)), seconds);
  await sleep(300);
  const r = await s.page.evaluate(([m, a, b]) => {
    const B = window.__bench;
    const frames = B.model.slice(m.model).filter((e) => e[0] >= a && e[0] <= b);
    const sentAt = new Map(B.sent.slice(m.sent).map(([t, seq]) => [seq, t]));
    const versionSent = new Map();
    for (const [, seq, version] of B.acks.slice(m.acks)) if (sentAt.has(seq)) versionSent.set(version, sentAt.get(seq));
    const ages = frames.filter((e) => versionSent.has(e[2])).map((e) => e[0] - versionSent.get(e[2]));
    return { frames: frames.map((e) => e[0]), reduced: frames.filter((e) => e[4] > 1).length, ages, moves: B.moves - m.moves, handle: B.handle.slice(), ops: B.sent.length - m.sent };
  }, [mark, tStart, tEnd]);
  const dur = (tEnd - tStart) / 1000;
  const ops = s.sentOfType('op').slice(sent0);
  const drags = new Set(ops.map((m) => m.drag));
  const gaps = r.frames.slice(1).map((t, i) => t - r.frames[i]);
  const perSecond = [];
  for (let k = 0; k + 1 <= Math.floor(dur); k++) perSecond.push(r.frames.filter((t) => t >= tStart + 1000 * k && t < tStart + 1000 * (k + 1)).length);
  const cell = {
    seconds: dur, frames: r.frames.length, fps: r.frames.length / dur, worst: perSecond.length ? Math.min(...perSecond) : NaN,
    moves: r.moves, ops: ops.length, dragIds: drags.size, gapP50: percentile(gaps, 50), gapP95: percentile(gaps, 95),
    gapMax: gaps.length ? Math.max(...gaps) : NaN, ageP50: percentile(r.ages, 50), ageP95: percentile(r.ages, 95),
    handleMax: r.handle.length ? Math.max(...r.handle) : NaN, handleMoves: r.handle.length, reduced: r.reduced,
  };
  log(`  point drag: ${fmt(cell.fps)} frames/s over ${fmt(dur)} s (${cell.ops} ops, ${cell.dragIds} drag id, ${r.moves} pointer moves, ${r.reduced} frames reduced); frame shows the pointer of ${fmt(cell.ageP50)} ms ago (p95 ${fmt(cell.ageP95)}); handle at most ${fmt(cell.handleMax)} px from the pointer`);
  await rest(s, 600);
  return cell;
}

/** Turns the studio's quality ladder (#frame-ladder) on or off and waits for the view to rest. */
async function setLadder(s, on) {
  const box = s.page.locator('#frame-ladder');
  if ((await box.isChecked()) !== on) await box.setChecked(on);
  await waitUntil(() => s.sentOfType('view').at(-1)?.ladder === on, { what: `a view with ladder ${on}` });
  await rest(s, 600);
}

function dragReport(info, cells) {
  const L = [];
  L.push('## Browser: frames while a control point and the light are dragged');
  L.push('');
  L.push(`Written by \`bench/browser_bench.mjs --drags\`, run as \`${info.command}\` from the repository root on ${info.date}: ` +
    `${info.cpu}, ${info.cores} cores, ${info.os}; Chromium ${info.chromium} (Debian's, headless, driven by playwright-core ${info.playwright}` +
    `, software compositing: \`--disable-gpu\`); server GL: ${info.renderer}. ` +
    `One page of the studio (viewport ${VIEWPORT.width}x${VIEWPORT.height}) on a fresh copy of the \`${EXAMPLE}\` example, its frame size set with ` +
    `\`#view-size\`; it watches the 3D view and the plane view, so every op and light move costs the server two renders. ` +
    'Each drag runs twice in a row, with the quality ladder on (`#frame-ladder`, the default: while things move the server draws ' +
    '1/2, 1/3 or 1/4 of each side to hold 16.7 ms a frame, and the page scales it up) and off (every frame full size). ' +
    `Server, browser and the driving Node process share the ${info.cores} cores. Source tree at ${info.git}. ` +
    `1-minute load average ${info.load0} at the start and ${info.load1} at the end.` +
    (info.quick ? ' **Quick run (--quick): 2 s drags.**' : ''));
  L.push('');
  L.push('**Control point**: Edit points, the mouse held down on control point 2 and moved in and out along its own ray ' +
    '(radius ±35% every 2.5 s, one `mouse.move` about every 16 ms). The studio streams the drag\'s ops (one `drag` id, at most one in ' +
    'flight, the newest position replacing the waiting one, at most one every 20 ms: docs/protocol.md, "Drags"). *frames/s* counts ' +
    '`#model-view` drawings inside the drag, *worst second* those of its slowest whole second; *frame age* is, for each frame drawn ' +
    'during the drag, the time since the op whose version it shows was sent; *handle* is the largest distance between the handle ' +
    'the page draws and the pointer, taken right after the page handled each move (0: drawn under the pointer in the same task, ' +
    'never a frame behind). **Light**: the light widget\'s drag of the section above (a `view` per move; no op). **Light from inside ' +
    'the page**: the same path, the light set by the studio\'s own `setLight` (what the widget calls on each move) at every animation ' +
    'frame, about 60 a second, so that the driver\'s pace does not bound it (*pointer moves*: the light changes made).');
  L.push('');
  L.push('| target | size | frames/s, ladder on | ladder off | on / off | verdict (ladder on) |');
  L.push('|---|---|---:|---:|---:|---|');
  for (const c of cells) {
    const key = `${c.w}x${c.h}`;
    for (const [what, d, off, target] of [['control point', c.point, c.pointOff, DRAG_TARGET_FPS[key]], ['light', c.drag, c.dragOff, LIGHT_TARGET_FPS[key]],
      ['light from inside the page', c.inPage, c.inPageOff, LIGHT_TARGET_FPS[key]]])
      L.push(`| >= ${target} frames/s dragging the ${what} | ${key} | ${fmt(d.fps)} | ${fmt(off.fps)} | ${fmt(d.fps / off.fps)}x | ` +
        `${d.fps >= target ? 'met' : `NOT met (${fmt(100 * d.fps / target)}% of it)`} |`);
  }
  L.push('');
  L.push('| drag | ladder | size | seconds | pointer moves | ops sent | frames | frames reduced | frames/s | worst second | gap p50 ms | gap p95 ms | gap max ms | frame age p50 ms | frame age p95 ms | handle max px |');
  L.push('|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|');
  for (const c of cells) {
    for (const [ladder, p] of [['on', c.point], ['off', c.pointOff]])
      L.push(`| control point | ${ladder} | ${c.w}x${c.h} | ${fmt(p.seconds)} | ${p.moves} | ${p.ops} | ${p.frames} | ${p.reduced} | ${fmt(p.fps)} | ${p.worst} | ${fmt(p.gapP50)} | ${fmt(p.gapP95)} | ${fmt(p.gapMax)} | ${fmt(p.ageP50)} | ${fmt(p.ageP95)} | ${fmt(p.handleMax)} |`);
    for (const [ladder, d] of [['on', c.inPage], ['off', c.inPageOff]])
      L.push(`| light, in the page | ${ladder} | ${c.w}x${c.h} | ${fmt(d.seconds)} | ${d.moves} | - | ${d.frames} | ${d.reduced} | ${fmt(d.fps)} | - | ${fmt(d.gapP50)} | ${fmt(d.gapP95)} | ${fmt(d.gapMax)} | - | - | - |`);
    for (const [ladder, d] of [['on', c.drag], ['off', c.dragOff]])
      L.push(`| light | ${ladder} | ${c.w}x${c.h} | ${fmt(d.seconds)} | ${d.moves} | - | ${d.frames} | ${d.reduced} | ${fmt(d.fps)} | ${d.worst} | ${fmt(d.gapP50)} | ${fmt(d.gapP95)} | ${fmt(d.gapMax)} | - | - | - |`);
  }
  L.push('');
  L.push('### What this means');
  L.push('');
  for (const c of cells) {
    const ratio = c.point.fps / c.drag.fps;
    L.push(`- **${c.w}x${c.h}**: dragging a control point gives ${fmt(c.point.fps)} frames/s, dragging the light ${fmt(c.drag.fps)} in the same run ` +
      `(the point's ${fmt(100 * ratio)}% of the light's); each frame drawn during the point drag shows where the pointer was ${fmt(c.point.ageP50)} ms ` +
      `before (p95 ${fmt(c.point.ageP95)}), and the handle is ${fmt(c.point.handleMax)} px from the pointer at most, drawn in the task that handles the move.`);
  }
  for (const c of cells) {
    const key = `${c.w}x${c.h}`, target = LIGHT_TARGET_FPS[key];
    for (const [how, d] of [['dragged', c.drag], ['moved from inside the page', c.inPage]]) {
    if (d.fps >= target) continue;
    const movesPerSecond = d.moves / d.seconds;
    L.push(`- **Light ${how} at ${key}: ${fmt(d.fps)} frames/s, ${fmt(100 * d.fps / target)}% of the ${target} targeted.** ` +
      (movesPerSecond < 1.2 * target
        ? `The light changed only ${fmt(movesPerSecond)} times a second (${d.moves} changes, at ${d === c.drag ? 'the driver\'s pace' : 'the pace of the page\'s animation frames'}), and a view draws at most one frame per ` +
          `change, so the page could not reach the target whatever the server did; `
        : `The light changed ${fmt(movesPerSecond)} times a second, enough for the target; `) +
      `${fmt(100 * d.reduced / Math.max(1, d.frames))}% of the frames came at a reduced rung, and the machine's load average went from ${info.load0} ` +
      `to ${info.load1} (the server's render thread, Chromium and the driver share ${info.cores} cores with other work).`);
    }
  }
  for (const c of cells) {
    const share = (d) => `${fmt(100 * d.reduced / Math.max(1, d.frames))}%`;
    L.push(`- **The quality ladder at ${c.w}x${c.h}**: the light drag draws ${fmt(c.drag.fps / c.dragOff.fps)}x the frames with it as without ` +
      `(${fmt(c.drag.fps)} against ${fmt(c.dragOff.fps)} frames/s, ${share(c.drag)} of them reduced), the control point ${fmt(c.point.fps / c.pointOff.fps)}x ` +
      `(${fmt(c.point.fps)} against ${fmt(c.pointOff.fps)}, ${share(c.point)} reduced).`);
  }
  L.push('- Both drags cost the server the same: a render of the 3D view and one of the plane view per change (an op of the point drag, a `view` of the ' +
    `light drag), on llvmpipe, on the ${info.cores} cores the browser and the driver share. The light drag never waits for an op (no commit, ` +
    `no ack): with the ladder off, across the sizes it gives ${fmt(100 * cells.reduce((x, c) => x + c.dragOff.fps / c.pointOff.fps, 0) / cells.length)}% of the point drag's ` +
    'frame rate. A drag can draw no more frames than it sends changes: *pointer moves* says how many the driver managed (about 60 a ' +
    'second on an idle machine). The load average says how much of the cores other work took during the run.');
  return L.join('\n') + '\n';
}

// ---- without DevTools ------------------------------------------------------------------------

// The same strokes with no driver attached to the browser: Playwright's CDP session reports every
// WebSocket message (binary frames base64-encoded) to this process, work on the page's critical
// path that no artist's browser does. A copy of web/ with bench/browser_selfdriven.js added is
// served by a second `glint serve --web COPY`, and Chromium is started on it directly; the page
// makes the strokes itself (synthetic pointer events) and logs each time on the console, which
// Chromium's --enable-logging prints on stderr. Returns {size: {brush: [ms], sketch: [ms]}}.
async function selfDrivenCells(args, source, count, log) {
  const web = fs.mkdtempSync(path.join(os.tmpdir(), 'glint-bench-web-'));
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'glint-bench-profile-'));
  fs.cpSync(path.join(source, 'web'), web, { recursive: true });
  fs.copyFileSync(path.join(source, 'bench', 'browser_selfdriven.js'), path.join(web, 'js', 'bench_selfdriven.js'));
  const index = path.join(web, 'index.html');
  const html = fs.readFileSync(index, 'utf8');
  assert(html.includes('</body>'), 'web/index.html has no </body> to add the self-driving script before');
  fs.writeFileSync(index, html.replace('</body>', '<script type="module" src="js/bench_selfdriven.js"></script>\n</body>'));
  const server = new GlintServer({ glint: args.glint, source, extraArgs: ['--web', web] });
  let chromium = null;
  try {
    await server.start();
    const d = await server.newDoc(EXAMPLE, 'browser bench, no DevTools');
    const url = `${server.base}/?doc=${encodeURIComponent(d.id)}&selfdriven=${count}#token=${encodeURIComponent(d.edit_token)}`;
    chromium = spawn(CHROMIUM, [...CHROMIUM_ARGS, '--headless', `--user-data-dir=${profile}`,
      `--window-size=${VIEWPORT.width},${VIEWPORT.height}`, '--enable-logging=stderr', '--v=0', url],
    { stdio: ['ignore', 'ignore', 'pipe'] });
    const out = {};
    let text = '', finished = null;
    chromium.stderr.on('data', (chunk) => {
      text += chunk;
      let nl;
      while ((nl = text.indexOf('\n')) >= 0) {
        const line = text.slice(0, nl);
        text = text.slice(nl + 1);
        const m = line.match(/"BENCH (\{.*\})", source:/);
        if (!m) continue;
        const r = JSON.parse(m[1]);
        if (r.error) finished = new Error(`the self-driven page failed: ${r.error}`);
        else if (r.done) finished = true;
        else ((out[r.size] ??= { brush: [], sketch: [] })[r.kind]).push(r.ms);
      }
    });
    const deadline = Date.now() + 20 * 60 * 1000;
    while (finished === null) {
      if (Date.now() > deadline) throw new Error('the self-driven page did not finish in 20 minutes');
      if (chromium.exitCode !== null) throw new Error(`Chromium exited (${chromium.exitCode}) before the self-driven page finished`);
      await sleep(200);
    }
    if (finished instanceof Error) throw finished;
    for (const [size, kinds] of Object.entries(out))
      for (const [kind, v] of Object.entries(kinds))
        log(`  ${size} ${kind} without DevTools: ${v.length} strokes, p50 ${fmt(percentile(v, 50))} ms, p95 ${fmt(percentile(v, 95))} ms`);
    return out;
  } finally {
    chromium?.kill('SIGKILL');
    await server.stop();
    fs.rmSync(web, { recursive: true, force: true });
    fs.rmSync(profile, { recursive: true, force: true });
    if (!args.keep) fs.rmSync(server.work, { recursive: true, force: true });
  }
}

// ---- the report --------------------------------------------------------------------------------

function commandLine(source) {
  const rel = (a) => {
    const full = path.resolve(a);
    if (full === source) return '.';
    return fs.existsSync(full) && full.startsWith(source + path.sep) ? path.relative(source, full) : a;
  };
  return ['node', ...process.argv.slice(1).map(rel)].join(' ');
}

// A table with one row per frame size and stroke kind: `columns` after those two, and
// row(cell, kind) gives their values.
function strokeTable(L, cells, columns, row) {
  L.push(`| size | stroke | ${columns.join(' | ')} |`);
  L.push(`|---|---|${columns.map(() => '---:').join('|')}|`);
  for (const c of cells)
    for (const kind of ['brush', 'sketch']) L.push(`| ${c.w}x${c.h} | ${kind} | ${row(c, kind).join(' | ')} |`);
}

function report(info, cells) {
  const L = [];
  L.push('## Browser: stroke to frame, frames while the light is dragged');
  L.push('');
  L.push(`Written by \`bench/browser_bench.mjs\`, run as \`${info.command}\` from the repository root on ${info.date}: ` +
    `${info.cpu}, ${info.cores} cores, ${info.os}; Chromium ${info.chromium} (Debian's, headless, driven by playwright-core ${info.playwright}` +
    `, software compositing: \`--disable-gpu\`); server GL: ${info.renderer}. ` +
    `The script starts its own \`glint serve\` (a copy of the binary, free loopback ports, a fresh data folder) and one page of the studio ` +
    `(viewport ${VIEWPORT.width}x${VIEWPORT.height}) on a fresh copy of the \`${EXAMPLE}\` example, and sets the studio's frame size with its ` +
    `\`#view-size\` control (the page asks the server for frames of that size; the canvas is scaled to fit its box on screen). ` +
    `The studio watches both the 3D view and the plane view, so every op and every light move costs the server two renders. ` +
    `Server, browser and the driving Node process share the ${info.cores} cores. Source tree at ${info.git}. ` +
    `1-minute load average ${info.load0} at the start and ${info.load1} at the end; the run took ${fmt(info.seconds)} s.` +
    (info.quick ? ' **Quick run (--quick): too few samples to judge the targets.**' : ''));
  L.push('');
  L.push('### Targets');
  L.push('');
  L.push('Judged on the browser as an artist has it, with no driver attached (*without DevTools*, below); the same strokes driven by ' +
    'Playwright, whose DevTools session receives a copy of every WebSocket message, are alongside.');
  L.push('');
  L.push('| target | without DevTools | verdict | driven by Playwright |');
  L.push('|---|---:|---|---:|');
  for (const c of cells) {
    const key = `${c.w}x${c.h}`;
    for (const kind of ['brush', 'sketch']) {
      const t = stats(c[kind], 'total');
      const free = percentile(c.free[kind], 95);
      const ok = free <= TARGET_MS[key];
      L.push(`| stroke to frame p95 <= ${TARGET_MS[key]} ms at ${c.w}x${c.h}, ${kind === 'brush' ? 'brush stroke (colour area)' : 'sketch (shape area)'} | ${fmt(free)} ms | ${ok ? 'met' : 'NOT met'} | ${fmt(t.p95)} ms |`);
    }
  }
  L.push('');
  L.push('### Without DevTools attached');
  L.push('');
  L.push('The same strokes (the same counts, warm-up and rests) made by the page itself: a copy of `web/` with `bench/browser_selfdriven.js` ' +
    'added, served by a second `glint serve --web COPY` on a fresh copy of the example, in a Chromium started directly (same flags, ' +
    `window ${VIEWPORT.width}x${VIEWPORT.height}) that no driver is attached to. The page dispatches synthetic pointer events on the canvases and takes ` +
    'the time from its pointerup to the drawing of `#model-view` with the stroke\'s version, as in the table below; the results come back as ' +
    'console lines. Synthetic events skip the browser process\'s input routing (about a millisecond); everything after the page\'s pointerup ' +
    'handler is the real path.');
  L.push('');
  strokeTable(L, cells, ['strokes', 'p50 ms', 'p95 ms', 'max ms', 'Playwright-driven p50', 'Playwright-driven p95'], (c, kind) => {
    const v = c.free[kind], t = stats(c[kind], 'total');
    return [v.length, fmt(percentile(v, 50)), fmt(percentile(v, 95)), fmt(v.length ? Math.max(...v) : NaN), fmt(t.p50), fmt(t.p95)];
  });
  L.push('');
  L.push('### Stroke to frame, driven by Playwright');
  L.push('');
  L.push('Time from the pointerup that ends a stroke to the first drawing of `#model-view` with a frame of a document version at or above the ' +
    'stroke\'s acknowledged one, measured in the page with `performance.now()` (a capturing pointerup listener; a MutationObserver on ' +
    '`#model-view[data-version]`, which the studio sets when its frame worker reports the decoded frame drawn on the canvas; the time ' +
    'taken is the worker\'s, `FrameView.drawnAt`, a message earlier). *+rAF* is the same to the next ' +
    'animation frame after that drawing (when the compositor can show it). *ack* is pointerup to `#save-status[data-version]` reaching the ' +
    'version (the op sent, fitted or painted, committed, acknowledged and applied to the page\'s mirror); *ack to frame* is the rest ' +
    '(render, encode, delivery, `createImageBitmap` decode, draw). Brush: an 11-point horizontal stroke of the default brush (radius 0.05) ' +
    'in the colour area, a new row and column each time; sketch: a closed 49-point trefoil in the shape area, alternately at 100% and 85% ' +
    'of its size (the server fits it). Before each stroke the page rests (no new frame for 400 ms). The first two strokes of each cell are ' +
    'a warm-up and not counted. Percentiles interpolate between ranks.');
  L.push('');
  strokeTable(L, cells, ['strokes', 'p50 ms', 'p95 ms', 'max ms', '+rAF p50', '+rAF p95', 'ack p50', 'ack p95', 'ack to frame p50', 'ack to frame p95'], (c, kind) => {
    const t = stats(c[kind], 'total'), r = stats(c[kind], 'raf'), a = stats(c[kind], 'ack'), f = stats(c[kind], 'frame');
    return [t.n, fmt(t.p50), fmt(t.p95), fmt(t.max), fmt(r.p50), fmt(r.p95), fmt(a.p50), fmt(a.p95), fmt(f.p50), fmt(f.p95)];
  });
  L.push('');
  L.push('Where the median goes, from the studio\'s own connection object (`window.glintStudio.conn`: its `send`, its `onText` before the ' +
    'studio handles a message, its `frame` event): *pointerup to send* is the page\'s handling of the stroke\'s end until the op is handed to the WebSocket; ' +
    '*send to ack* the round trip to the server (apply, commit, ack) until the page starts handling the ack; *ack to frame in* the server\'s render, encode and delivery ' +
    'until the binary frame of that version arrives in the page; *ack handled* the page\'s handling of the ack (its mirror, the redraw ' +
    'of the areas) until `#save-status` shows the version; *frame in to drawn* the decode (`createImageBitmap`) and drawing in the studio\'s frame worker.');
  L.push('');
  strokeTable(L, cells, ['pointerup to send p50', 'send to ack p50', 'send to ack p95', 'ack handled p50', 'ack to frame in p50', 'ack to frame in p95', 'frame in to drawn p50', 'frame in to drawn p95'], (c, kind) => {
    const g = (k) => stats(c[kind], k);
    return [fmt(g('toSend').p50), fmt(g('roundTrip').p50), fmt(g('roundTrip').p95), fmt(g('ackHandling').p50), fmt(g('ackToArrival').p50), fmt(g('ackToArrival').p95), fmt(g('arrivalToDrawn').p50), fmt(g('arrivalToDrawn').p95)];
  });
  L.push('');
  L.push('### Frames while the light is dragged');
  L.push('');
  L.push('The mouse held down on `#light-widget` and moved (one `mouse.move` about every 16 ms) along a sweep of 140 degrees of azimuth and ' +
    'back every 2.5 s at 45 degrees from the pole; the studio sends a `view` with the new light (at most one per animation frame) and the ' +
    'server renders the 3D view and the plane view. *frames/s* counts `#model-view` drawings with a new frame inside the drag, ' +
    '*worst second* those of its slowest whole second; *gap* is the time between consecutive frames drawn.');
  L.push('');
  L.push('| size | seconds | pointer moves | view messages | frames | frames/s | worst second | gap p50 ms | gap p95 ms | gap max ms |');
  L.push('|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|');
  for (const c of cells) {
    const d = c.drag;
    L.push(`| ${c.w}x${c.h} | ${fmt(d.seconds)} | ${d.moves} | ${d.views} | ${d.frames} | ${fmt(d.fps)} | ${d.worst} | ${fmt(d.gapP50)} | ${fmt(d.gapP95)} | ${fmt(d.gapMax)} |`);
  }
  L.push('');
  L.push('### What this means');
  L.push('');
  for (const c of cells) {
    const key = `${c.w}x${c.h}`;
    const fb = { p50: percentile(c.free.brush, 50), p95: percentile(c.free.brush, 95) };
    const fs_ = { p50: percentile(c.free.sketch, 50), p95: percentile(c.free.sketch, 95) };
    const b = stats(c.brush, 'total'), sk = stats(c.sketch, 'total');
    L.push(`- **${key}**: with no driver attached, a brush stroke shows in the 3D view ${fmt(fb.p50)} ms after the pointer is lifted at the ` +
      `median (p95 ${fmt(fb.p95)} ms), a sketch ${fmt(fs_.p50)} ms (p95 ${fmt(fs_.p95)} ms, the fit included); the target of ${TARGET_MS[key]} ms at p95 is ` +
      `${fb.p95 <= TARGET_MS[key] && fs_.p95 <= TARGET_MS[key] ? 'met for both' : fb.p95 <= TARGET_MS[key] ? 'met for brush strokes only' :
        fs_.p95 <= TARGET_MS[key] ? 'met for sketches only' : 'NOT met'}. Driven by Playwright the same strokes take ${fmt(b.p50)} and ` +
      `${fmt(sk.p50)} ms (p95 ${fmt(b.p95)} and ${fmt(sk.p95)} ms). Dragging the light gives ${fmt(c.drag.fps)} frames/s.`);
  }
  for (const c of cells) {
    const g = (kind, k) => fmt(stats(c[kind], k).p50);
    L.push(`- **Where the ${c.w}x${c.h} median goes** (brush / sketch): pointerup to send ${g('brush', 'toSend')} / ${g('sketch', 'toSend')} ms, ` +
      `send to ack ${g('brush', 'roundTrip')} / ${g('sketch', 'roundTrip')} ms, ack to frame in ${g('brush', 'ackToArrival')} / ${g('sketch', 'ackToArrival')} ms ` +
      `(the server's render and encode), frame in to drawn ${g('brush', 'arrivalToDrawn')} / ${g('sketch', 'arrivalToDrawn')} ms (decoding and drawing in the page).`);
  }
  L.push('- **Why the two differ.** Playwright keeps a DevTools session on the page, and DevTools receives a copy of every WebSocket ' +
    'message, binary frames base64-encoded, from the page\'s own threads and sends it on to the driving process: per stroke an ack, a plane ' +
    'frame and a 3D frame, on the same 2 cores, on the path every frame takes. An artist\'s browser has no such session.');
  L.push('- Compare the server benchmark above (op to frame as a WebSocket client sees it, no browser): its *ack* is the server\'s apply ' +
    'and commit alone; *send to ack* here adds the way through Chromium (renderer, network process) and the page\'s event loop, ' +
    'on the same 2 cores on which the server starts rendering as soon as the op is applied. The page\'s own decode and draw of a ' +
    'frame grows with its size and is part of every number above.');
  return L.join('\n') + '\n';
}

function writeSection(file, body, name = SECTION) {
  const begin = `<!-- BEGIN ${name} -->`, end = `<!-- END ${name} -->`;
  let doc = '';
  try { doc = fs.readFileSync(file, 'utf8'); } catch (e) { if (e.code !== 'ENOENT') throw e; }
  if (!doc.trim()) doc = PERFORMANCE_HEAD;
  const section = `${begin}\n${body.replace(/\n+$/, '')}\n${end}`;
  const b = doc.indexOf(begin);
  const e = b >= 0 ? doc.indexOf(end, b) : -1;
  if (b >= 0 && e >= 0) doc = doc.slice(0, b) + section + doc.slice(e + end.length);
  else doc = doc.replace(/\n+$/, '') + '\n\n' + section + '\n';
  fs.mkdirSync(path.dirname(path.resolve(file)), { recursive: true });
  const tmp = `${file}.tmp`;
  fs.writeFileSync(tmp, doc);
  fs.renameSync(tmp, file);
}

// ---- main --------------------------------------------------------------------------------------

async function main() {
  const drags = process.argv.includes('--drags');
  const args = parseArgs(process.argv.slice(2).filter((a) => a !== '--drags'));
  if (args.rest.length) {
    console.error(`unknown arguments: ${args.rest.join(' ')}`);
    return 2;
  }
  const started = Date.now();
  const source = args.source;
  const count = args.quick ? 5 : 30;
  const dragSeconds = args.quick ? 2 : 5;
  const log = (x) => console.log(x);
  const server = new GlintServer({ glint: args.glint, source });
  const load = () => os.loadavg()[0].toFixed(2);
  const info = {
    ...(() => { const c = cpuSummary(); return { cpu: c.model, cores: c.cores }; })(),
    os: (() => { try { return fs.readFileSync('/etc/os-release', 'utf8').match(/^PRETTY_NAME="?([^"\n]+)/m)[1]; } catch { return os.type(); } })(),
    git: gitSummary(source), date: new Date().toISOString().slice(0, 10), command: commandLine(source),
    load0: load(), quick: args.quick,
    playwright: JSON.parse(fs.readFileSync(path.join(source, 'tests', 'web', 'node_modules', 'playwright-core', 'package.json'), 'utf8')).version,
  };
  let browser;
  const cells = [];
  try {
    await server.start();
    info.renderer = (server.log().match(/^glint serve: renderer (.+)$/m) || [])[1] ?? 'unknown';
    browser = await launchBrowser();
    info.chromium = browser.version();
    log(`glint serve ${server.base}; Chromium ${info.chromium}; ${count} strokes of each kind per size`);
    const d = await server.newDoc(EXAMPLE, 'browser bench');
    const s = await Studio.open(null, browser, server, { doc: d.id, token: d.edit_token, label: 'bench', viewport: VIEWPORT, name: 'bench' });
    await s.page.waitForFunction(() => document.body.dataset.role === 'edit', null, { timeout: 10000 });
    await installProbes(s.page);
    for (const [w, h] of SIZES) {
      log(`${w}x${h}:`);
      await setSize(s, w, h);
      const cell = { w, h };
      if (drags) {
        // Ladder on and off, each drag twice in a row, so that both see the same machine.
        cell.point = await pointDragCell(s, dragSeconds, log);
        await setLadder(s, false);
        log('  (ladder off)');
        cell.pointOff = await pointDragCell(s, dragSeconds, log);
        await setLadder(s, true);
        cell.drag = await dragCell(s, dragSeconds, log);
        await setLadder(s, false);
        log('  (ladder off)');
        cell.dragOff = await dragCell(s, dragSeconds, log);
        await setLadder(s, true);
        cell.inPage = await inPageLightCell(s, dragSeconds, log);
        await setLadder(s, false);
        log('  (ladder off)');
        cell.inPageOff = await inPageLightCell(s, dragSeconds, log);
        await setLadder(s, true);
        cells.push(cell);
        continue;
      }
      cell.brush = await strokeCell(s, 'brush', count, log);
      cell.sketch = await strokeCell(s, 'sketch', count, log);
      cell.drag = await dragCell(s, dragSeconds, log);
      cells.push(cell);
    }
    if (s.pageErrors.length) throw new Error(`errors in the page: ${s.pageErrors.join('; ')}`);
    await s.close();
  } finally {
    if (browser) await browser.close().catch(() => {});
    await server.stop();
    if (!args.keep) fs.rmSync(server.work, { recursive: true, force: true });
  }
  if (drags) {
    info.load1 = load();
    const body = dragReport(info, cells);
    console.log('\n' + body);
    if (args.markdown) {
      writeSection(args.markdown, body, DRAG_SECTION);
      console.log(`wrote the ${DRAG_SECTION} section of ${args.markdown}`);
    }
    return 0;
  }
  log('without DevTools attached (a self-driven page):');
  const free = await selfDrivenCells(args, source, count, log);
  for (const c of cells) c.free = free[`${c.w}x${c.h}`] ?? { brush: [], sketch: [] };
  info.load1 = load();
  info.seconds = (Date.now() - started) / 1000;
  const body = report(info, cells);
  console.log('\n' + body);
  if (args.markdown) {
    writeSection(args.markdown, body);
    console.log(`wrote the ${SECTION} section of ${args.markdown}`);
  }
  return 0;
}

main().then((rc) => { process.exitCode = rc; }, (e) => { console.error(e.stack || e); process.exitCode = 1; });
