// Browser test harness for the Glint studio (web/): a real `glint serve` on free loopback ports,
// Debian's Chromium driven by playwright-core, a tiny sequential test runner, pixel grids of the
// studio's canvases and screenshots as artifacts.
//
// The studio's DOM contract is web/README.md; the server's is docs/protocol.md ("The server").
// Nothing here reaches outside 127.0.0.1.
//
// Command line of every test file that uses it:
//   node tests/web/FILE.test.mjs [--glint build/cli/glint] [--source .] [--artifacts DIR]
//                                [--only REGEX] [--keep] [--slowmo MS]
import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import zlib from 'node:zlib';

import { chromium } from 'playwright-core';

const HERE = path.dirname(fileURLToPath(import.meta.url));

export const CHROMIUM = '/usr/bin/chromium';
export const CHROMIUM_ARGS = ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

// ---- command line ------------------------------------------------------------------------------

export function parseArgs(argv = process.argv.slice(2)) {
  const out = { glint: null, source: path.resolve(HERE, '..', '..'), artifacts: null, only: null,
    keep: false, slowmo: 0, quick: false, markdown: null, rest: [] };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const val = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    if (a === '--glint') out.glint = path.resolve(val());
    else if (a === '--source') out.source = path.resolve(val());
    else if (a === '--artifacts') out.artifacts = path.resolve(val());
    else if (a === '--only') out.only = new RegExp(val());
    else if (a === '--keep') out.keep = true;
    else if (a === '--slowmo') out.slowmo = Number(val());
    else if (a === '--quick') out.quick = true;
    else if (a === '--markdown') out.markdown = path.resolve(val());
    else out.rest.push(a);
  }
  if (!out.glint) out.glint = path.join(out.source, 'build', 'cli', 'glint');
  if (!out.artifacts) out.artifacts = path.join(out.source, 'build', 'tests', 'web', 'artifacts');
  return out;
}

// ---- small utilities ---------------------------------------------------------------------------

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.unref();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

export async function waitUntil(fn, { timeout = 10000, interval = 100, what = 'condition' } = {}) {
  const deadline = Date.now() + timeout;
  let last;
  for (;;) {
    try {
      last = await fn();
      if (last) return last;
    } catch (e) {
      last = e;
    }
    if (Date.now() > deadline) {
      throw new Error(`timed out after ${timeout} ms waiting for ${what}` +
        (last instanceof Error ? ` (last error: ${last.message})` : ''));
    }
    await sleep(interval);
  }
}

export class AssertionError extends Error {}

export function assert(cond, message) {
  if (!cond) throw new AssertionError(message);
}

export function safeName(s) {
  return String(s).replace(/[^A-Za-z0-9._-]+/g, '-').replace(/^-+|-+$/g, '').slice(0, 80);
}

// Processes this harness started; killed on exit so a failed run leaves nothing behind.
const children = new Set();
process.on('exit', () => {
  for (const c of children) {
    try { c.kill('SIGKILL'); } catch { /* gone */ }
  }
});
for (const sig of ['SIGINT', 'SIGTERM']) {
  process.on(sig, () => {
    for (const c of children) {
      try { c.kill('SIGKILL'); } catch { /* gone */ }
    }
    process.exit(130);
  });
}

// ---- the server --------------------------------------------------------------------------------

export class GlintServer {
  // glint: the binary (copied into a temp folder: the build may replace it under us).
  constructor({ glint, source, work, extraArgs = [] }) {
    if (!fs.existsSync(glint)) throw new Error(`no glint binary at ${glint}`);
    const size = fs.statSync(glint).size;
    if (size < 4096) throw new Error(`${glint} is ${size} bytes (being linked?)`);
    this.work = work ?? fs.mkdtempSync(path.join(os.tmpdir(), 'glint-web-'));
    this.binary = path.join(this.work, 'glint');
    fs.copyFileSync(glint, this.binary);
    assert(fs.statSync(this.binary).size === size, `${glint} changed while it was copied`);
    fs.chmodSync(this.binary, 0o755);
    this.data = path.join(this.work, 'data');
    this.web = path.join(source, 'web');
    this.logPath = path.join(this.work, 'server.log');
    this.extraArgs = extraArgs;
    this.proc = null;
    this.port = 0;
    this.wsPort = 0;
    this.owner = null;
  }

  get base() { return `http://127.0.0.1:${this.port}`; }

  log() {
    try { return fs.readFileSync(this.logPath, 'utf8'); } catch { return ''; }
  }

  logTail(n = 30) { return this.log().split('\n').slice(-n).join('\n'); }

  // Starts on new free ports, or on the given ones (a restart keeps them: the page reconnects).
  async start({ port, wsPort, timeout = 60000 } = {}) {
    for (let attempt = 0; attempt < 3; attempt++) {
      this.port = port ?? await freePort();
      this.wsPort = wsPort ?? await freePort();
      const proc = this._spawn(this.port, this.wsPort);
      try {
        await this._waitReady(proc, timeout);
        this.proc = proc;
        this.owner = fs.readFileSync(path.join(this.data, 'owner-token'), 'utf8').trim();
        return this;
      } catch (e) {
        if (proc.exitCode === null) await stopProc(proc);
        const inUse = /already in use/i.test(this.log());
        if (!inUse || attempt === 2) throw e;
        if (port !== undefined) await sleep(1000); // same ports: wait for the old sockets
      }
    }
    throw new Error('unreachable');
  }

  _spawn(port, wsPort, logPath = this.logPath) {
    this.cmd = [this.binary, 'serve', '--host', '127.0.0.1', '--port', String(port),
      '--ws-port', String(wsPort), '--data', this.data, '--web', this.web, ...this.extraArgs];
    const fd = fs.openSync(logPath, 'a');
    const proc = spawn(this.cmd[0], this.cmd.slice(1), { stdio: ['ignore', fd, fd] });
    fs.closeSync(fd);
    children.add(proc);
    proc.on('exit', () => children.delete(proc));
    proc.logPath = logPath;
    proc.port = port;
    return proc;
  }

  async _waitReady(proc, timeout) {
    const deadline = Date.now() + timeout;
    const logText = () => { try { return fs.readFileSync(proc.logPath, 'utf8'); } catch { return ''; } };
    const mark = logText().split('studio: ').length;
    for (;;) {
      if (proc.exitCode !== null) {
        throw new Error(`glint serve exited with ${proc.exitCode} at start-up: ` +
          `${this.cmd.join(' ')}\nlog:\n${logText().split('\n').slice(-20).join('\n')}`);
      }
      if (logText().split('studio: ').length > mark) {
        try {
          const r = await fetch(`http://127.0.0.1:${proc.port}/api/config`);
          if (r.ok) return;
        } catch { /* not yet */ }
      }
      if (Date.now() > deadline) {
        throw new Error(`glint serve did not answer within ${timeout} ms: ${this.cmd.join(' ')}`);
      }
      await sleep(100);
    }
  }

  alive() { return this.proc !== null && this.proc.exitCode === null; }

  async stop() {
    if (this.proc) await stopProc(this.proc);
    this.proc = null;
  }

  pause() { this.proc.kill('SIGSTOP'); }
  resume() { this.proc.kill('SIGCONT'); }

  // Runs `fn(base)` against a second server on other ports sharing the data folder, while the
  // main one is stopped (an edit the studio's page cannot see happen).
  async withSideServer(fn) {
    assert(!this.alive(), 'withSideServer needs the main server stopped');
    const port = await freePort();
    const wsPort = await freePort();
    const proc = this._spawn(port, wsPort, path.join(this.work, 'side-server.log'));
    try {
      await this._waitReady(proc, 60000);
      return await fn(`http://127.0.0.1:${port}`);
    } finally {
      await stopProc(proc);
    }
  }

  async request(method, p, { body, token, base = this.base, raw = false } = {}) {
    const headers = {};
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    if (token) headers.Authorization = `Bearer ${token}`;
    const r = await fetch(base + p, { method, headers,
      body: body === undefined ? undefined : JSON.stringify(body) });
    const text = await r.text();
    if (raw) return { status: r.status, text };
    let json = null;
    try { json = JSON.parse(text); } catch { /* not JSON */ }
    return { status: r.status, json, text };
  }

  async json(method, p, opts = {}) {
    const expect = opts.expect ?? 200;
    const r = await this.request(method, p, opts);
    if (r.status !== expect) {
      throw new Error(`${method} ${p} answered ${r.status}, expected ${expect}: ${r.text.slice(0, 400)}`);
    }
    return r.json;
  }

  // GET /api/docs with the owner token: {id: {id, name, version, edit_token, view_token}}.
  async docs() {
    const j = await this.json('GET', '/api/docs', { token: this.owner });
    return Object.fromEntries(j.documents.map((d) => [d.id, d]));
  }

  // A fresh document (an example's copy), with its tokens as GET /api/docs lists them.
  async newDoc(example, name) {
    const made = await this.json('POST', '/api/docs', { body: { example, name }, expect: 201 });
    const listed = (await this.docs())[made.id];
    assert(listed, `POST /api/docs made ${made.id} but GET /api/docs does not list it`);
    assert(listed.edit_token === made.edit_token && listed.view_token === made.view_token,
      `tokens of ${made.id} differ between POST /api/docs and GET /api/docs`);
    return listed;
  }

  async doc(id, token) {
    return this.json('GET', `/api/docs/${id}`, { token });
  }

  async ops(id, token, since = 0) {
    return this.json('GET', `/api/docs/${id}/ops?since=${since}&limit=10000`, { token });
  }

  async postOps(id, token, ops, base) {
    return this.json('POST', `/api/docs/${id}/ops`,
      { token, base, body: Array.isArray(ops) ? { ops } : { op: ops } });
  }
}

async function stopProc(proc) {
  if (proc.exitCode !== null || proc.signalCode !== null) return;
  const done = new Promise((r) => proc.once('exit', r));
  try { proc.kill('SIGCONT'); } catch { /* ignore */ }
  proc.kill('SIGTERM');
  const t = setTimeout(() => { try { proc.kill('SIGKILL'); } catch { /* gone */ } }, 15000);
  await done;
  clearTimeout(t);
}

// ---- the browser -------------------------------------------------------------------------------

export async function launchBrowser({ slowmo = 0 } = {}) {
  return chromium.launch({ executablePath: CHROMIUM, args: CHROMIUM_ARGS, headless: true,
    slowMo: slowmo || undefined });
}

// One studio page in its own browser context (a fresh profile: no shared storage).
export class Studio {
  constructor(t, context, page, label) {
    this.t = t;
    this.context = context;
    this.page = page;
    this.label = label;
    this.sent = [];       // JSON messages the page sent over its WebSocket(s), {t, msg}
    this.received = [];   // JSON messages it received, {t, msg}
    this.binaryFrames = 0;
    this.pageErrors = [];
    this.consoleErrors = [];
    this.sockets = [];
  }

  // Opens `/?doc=ID#token=TOKEN` and waits for #connection[data-state=connected].
  static async open(t, browser, server, { doc, token, label = 'page', viewport = { width: 1400, height: 900 },
    name = null, waitConnected = true, initScript = null, deviceScaleFactor = 1 } = {}) {
    const context = await browser.newContext({ viewport, deviceScaleFactor });
    if (initScript) await context.addInitScript(initScript);
    const page = await context.newPage();
    const s = new Studio(t, context, page, label);
    t?.track(s);
    page.on('pageerror', (e) => s.pageErrors.push(String(e && e.stack || e)));
    page.on('console', (m) => {
      if (m.type() === 'error') s.consoleErrors.push(m.text());
    });
    page.on('websocket', (ws) => {
      s.sockets.push(ws);
      ws.on('framesent', (f) => s._frame(s.sent, f));
      ws.on('framereceived', (f) => s._frame(s.received, f));
    });
    s.url = `${server.base}/?doc=${encodeURIComponent(doc)}` +
      (name ? `&name=${encodeURIComponent(name)}` : '') + `#token=${encodeURIComponent(token)}`;
    await page.goto(s.url, { waitUntil: 'load' });
    if (waitConnected) await s.waitConnected();
    return s;
  }

  _frame(list, f) {
    if (typeof f.payload !== 'string') {
      if (list === this.received) this.binaryFrames++;
      return;
    }
    try {
      list.push({ t: Date.now(), msg: JSON.parse(f.payload) });
    } catch {
      list.push({ t: Date.now(), msg: { unparsed: f.payload.slice(0, 200) } });
    }
    if (list.length > 5000) list.splice(0, list.length - 5000);
  }

  sentOfType(type) { return this.sent.filter((e) => e.msg.type === type).map((e) => e.msg); }
  receivedOfType(type) { return this.received.filter((e) => e.msg.type === type).map((e) => e.msg); }

  async waitConnected(timeout = 30000) {
    await this.page.waitForSelector('#connection[data-state=connected]', { timeout, state: 'attached' });
  }

  async connectionState() {
    return this.page.evaluate(() => document.querySelector('#connection')?.dataset.state ?? null);
  }

  // The document version the page shows (#save-status[data-version]).
  async version() {
    return this.page.evaluate(() => {
      const v = document.querySelector('#save-status')?.dataset.version;
      return v === undefined ? null : Number(v);
    });
  }

  async waitVersion(min, timeout = 20000) {
    await this.page.waitForFunction((m) => {
      const v = Number(document.querySelector('#save-status')?.dataset.version);
      return Number.isFinite(v) && v >= m;
    }, min, { timeout, polling: 50 });
    return this.version();
  }

  // {frames, version} of a frame canvas (data-frames, data-version).
  async frameState(sel) {
    return this.page.evaluate((s) => {
      const e = document.querySelector(s);
      if (!e) return null;
      return { frames: Number(e.dataset.frames), version: Number(e.dataset.version) };
    }, sel);
  }

  // Waits for a frame of the view at version >= min, then for the view to rest: no new frame for
  // `quiet` ms (the server sends the colour-exact frame 250 ms after the last change).
  async settle(sel, min = 0, { timeout = 20000, quiet = 700 } = {}) {
    await this.page.waitForFunction(([s, m]) => {
      const e = document.querySelector(s);
      return e && Number(e.dataset.version) >= m && Number(e.dataset.frames) > 0;
    }, [sel, min], { timeout, polling: 50 });
    const deadline = Date.now() + timeout;
    let last = await this.frameState(sel);
    let since = Date.now();
    while (Date.now() - since < quiet) {
      if (Date.now() > deadline) break;
      await sleep(100);
      const now = await this.frameState(sel);
      if (now.frames !== last.frames) { last = now; since = Date.now(); }
    }
    return last;
  }

  async box(sel) {
    const b = await this.page.locator(sel).first().boundingBox();
    assert(b, `${sel} is not visible (no bounding box)`);
    return b;
  }

  // Drags the mouse through `pts`, fractions [fx, fy] of the element's box (0,0 top left).
  async stroke(sel, pts, { steps = 1, pauseMs = 0, modifiers = [] } = {}) {
    const b = await this.box(sel);
    const xy = ([fx, fy]) => [b.x + fx * b.width, b.y + fy * b.height];
    const m = this.page.mouse;
    for (const k of modifiers) await this.page.keyboard.down(k);
    const [x0, y0] = xy(pts[0]);
    await m.move(x0, y0);
    await m.down();
    for (const p of pts.slice(1)) {
      const [x, y] = xy(p);
      await m.move(x, y, { steps });
      if (pauseMs) await sleep(pauseMs);
    }
    await m.up();
    for (const k of modifiers) await this.page.keyboard.up(k);
  }

  // Clicks a tool button if it is not already pressed/selected.
  async pickTool(area, tool) {
    const sel = `${area} [data-tool="${tool}"]`;
    const loc = this.page.locator(sel).first();
    await loc.waitFor({ state: 'visible', timeout: 10000 });
    await loc.click();
    return loc;
  }

  // A coarse picture of an element: n x m cells of mean RGB (0..255), from the canvas's own
  // pixels when it is a 2D canvas (or a canvas/img it can draw), else from a screenshot.
  async grid(sel, n = 48) {
    const res = await this.page.evaluate(([s, n]) => {
      const e = document.querySelector(s);
      if (!e) return { error: `no ${s}` };
      let w, h, data, how;
      try {
        if (e instanceof HTMLCanvasElement) {
          w = e.width; h = e.height;
          if (!w || !h) return { error: `${s} is ${w}x${h}` };
          let ctx = null;
          try { ctx = e.getContext('2d'); } catch { ctx = null; }
          if (ctx) {
            data = ctx.getImageData(0, 0, w, h).data; how = 'getImageData';
          } else {
            const c = document.createElement('canvas');
            c.width = w; c.height = h;
            const cx = c.getContext('2d');
            cx.drawImage(e, 0, 0);
            data = cx.getImageData(0, 0, w, h).data; how = 'drawImage(canvas)';
          }
        } else if (e instanceof HTMLImageElement) {
          w = e.naturalWidth; h = e.naturalHeight;
          const c = document.createElement('canvas');
          c.width = w; c.height = h;
          const cx = c.getContext('2d');
          cx.drawImage(e, 0, 0);
          data = cx.getImageData(0, 0, w, h).data; how = 'drawImage(img)';
        } else {
          return { fallback: true };
        }
      } catch (err) {
        return { fallback: true, why: String(err) };
      }
      const cells = new Array(n * n * 3).fill(0);
      const counts = new Array(n * n).fill(0);
      for (let y = 0; y < h; y++) {
        const cy = Math.min(n - 1, Math.floor(y * n / h));
        for (let x = 0; x < w; x++) {
          const cxi = Math.min(n - 1, Math.floor(x * n / w));
          const i = (y * w + x) * 4, c = cy * n + cxi;
          cells[c * 3] += data[i]; cells[c * 3 + 1] += data[i + 1]; cells[c * 3 + 2] += data[i + 2];
          counts[c]++;
        }
      }
      for (let c = 0; c < n * n; c++) {
        for (let k = 0; k < 3; k++) cells[c * 3 + k] /= Math.max(1, counts[c]);
      }
      return { w, h, n, cells, how };
    }, [sel, n]);
    if (res.error) throw new AssertionError(res.error);
    if (!res.fallback) return res;
    const png = await this.page.locator(sel).first().screenshot();
    return gridFromImage(decodePNG(png), n, 'screenshot');
  }

  async attr(sel, name) {
    return this.page.evaluate(([s, a]) => document.querySelector(s)?.getAttribute(a) ?? null, [sel, name]);
  }

  async shot(label) { return this.t?.shot(this, label); }

  async close() {
    try { await this.context.close(); } catch { /* already */ }
  }
}

// ---- pixels ------------------------------------------------------------------------------------

// Difference of two grids (same n): per cell the largest channel difference; the summary names
// the changed cells' bounding box as fractions of the element.
export function gridDiff(a, b, { threshold = 6 } = {}) {
  assert(a.n === b.n, 'grids of different sizes');
  const n = a.n;
  const d = new Array(n * n);
  let changed = 0, sum = 0, max = 0;
  let x0 = n, y0 = n, x1 = -1, y1 = -1, mx = 0, my = 0, mw = 0;
  for (let c = 0; c < n * n; c++) {
    let v = 0;
    for (let k = 0; k < 3; k++) v = Math.max(v, Math.abs(a.cells[c * 3 + k] - b.cells[c * 3 + k]));
    d[c] = v;
    sum += v;
    max = Math.max(max, v);
    if (v > threshold) {
      changed++;
      const x = c % n, y = Math.floor(c / n);
      x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y);
      mx += (x + 0.5) * v; my += (y + 0.5) * v; mw += v;
    }
  }
  return {
    n, cells: d, changed, changedShare: changed / (n * n), mean: sum / (n * n), max,
    bbox: changed ? [x0 / n, y0 / n, (x1 + 1) / n, (y1 + 1) / n] : null,
    centroid: mw ? [mx / mw / n, my / mw / n] : null,
    sizeChanged: a.w !== b.w || a.h !== b.h,
  };
}

// The mean difference inside a region [fx0, fy0, fx1, fy1] and outside it.
export function regionDiff(diff, [fx0, fy0, fx1, fy1]) {
  const n = diff.n;
  let inS = 0, inN = 0, outS = 0, outN = 0, inMax = 0, outMax = 0;
  for (let c = 0; c < n * n; c++) {
    const cx = (c % n + 0.5) / n, cy = (Math.floor(c / n) + 0.5) / n;
    const v = diff.cells[c];
    if (cx >= fx0 && cx <= fx1 && cy >= fy0 && cy <= fy1) { inS += v; inN++; inMax = Math.max(inMax, v); }
    else { outS += v; outN++; outMax = Math.max(outMax, v); }
  }
  return { inside: inS / Math.max(1, inN), outside: outS / Math.max(1, outN), inMax, outMax };
}

export function describeDiff(d) {
  const f = (x) => (x === null ? 'none' : x.map((v) => v.toFixed(2)).join(','));
  return `changed ${d.changed}/${d.n * d.n} cells (${(100 * d.changedShare).toFixed(1)}%), ` +
    `mean ${d.mean.toFixed(2)}, max ${d.max.toFixed(1)}, bbox [${f(d.bbox)}], centroid [${f(d.centroid)}]`;
}

function gridFromImage(img, n, how) {
  const { width: w, height: h, rgba } = img;
  const cells = new Array(n * n * 3).fill(0);
  const counts = new Array(n * n).fill(0);
  for (let y = 0; y < h; y++) {
    const cy = Math.min(n - 1, Math.floor(y * n / h));
    for (let x = 0; x < w; x++) {
      const c = cy * n + Math.min(n - 1, Math.floor(x * n / w));
      const i = (y * w + x) * 4;
      cells[c * 3] += rgba[i]; cells[c * 3 + 1] += rgba[i + 1]; cells[c * 3 + 2] += rgba[i + 2];
      counts[c]++;
    }
  }
  for (let c = 0; c < n * n; c++) for (let k = 0; k < 3; k++) cells[c * 3 + k] /= Math.max(1, counts[c]);
  return { w, h, n, cells, how };
}

// A minimal PNG decoder (8-bit greyscale, RGB, RGBA, grey+alpha; not interlaced): enough for
// Chromium's screenshots.
export function decodePNG(buf) {
  let p = 8;
  let width = 0, height = 0, depth = 0, type = 0, interlace = 0;
  const idat = [];
  while (p < buf.length) {
    const len = buf.readUInt32BE(p);
    const kind = buf.toString('ascii', p + 4, p + 8);
    const body = buf.subarray(p + 8, p + 8 + len);
    if (kind === 'IHDR') {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4);
      depth = body[8]; type = body[9]; interlace = body[12];
    } else if (kind === 'IDAT') idat.push(body);
    else if (kind === 'IEND') break;
    p += 12 + len;
  }
  assert(depth === 8 && !interlace && [0, 2, 4, 6].includes(type), `unsupported PNG (depth ${depth}, type ${type})`);
  const ch = { 0: 1, 2: 3, 4: 2, 6: 4 }[type];
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * ch;
  const out = Buffer.alloc(width * height * ch);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)];
    const src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const row = out.subarray(y * stride, (y + 1) * stride);
    const prev = y ? out.subarray((y - 1) * stride, y * stride) : null;
    for (let i = 0; i < stride; i++) {
      const a = i >= ch ? row[i - ch] : 0;
      const b = prev ? prev[i] : 0;
      const c = prev && i >= ch ? prev[i - ch] : 0;
      let v = src[i];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) {
        const pp = a + b - c, pa = Math.abs(pp - a), pb = Math.abs(pp - b), pc = Math.abs(pp - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      row[i] = v & 255;
    }
  }
  const rgba = Buffer.alloc(width * height * 4);
  for (let i = 0; i < width * height; i++) {
    const s = out.subarray(i * ch, i * ch + ch);
    if (ch === 1 || ch === 2) { rgba[i * 4] = rgba[i * 4 + 1] = rgba[i * 4 + 2] = s[0]; rgba[i * 4 + 3] = ch === 2 ? s[1] : 255; }
    else { rgba[i * 4] = s[0]; rgba[i * 4 + 1] = s[1]; rgba[i * 4 + 2] = s[2]; rgba[i * 4 + 3] = ch === 4 ? s[3] : 255; }
  }
  return { width, height, rgba };
}

// ---- accessibility -----------------------------------------------------------------------------

// Every button, input, select and textarea inside `roots`, with its accessible name as a
// browser computes it for the common cases: aria-labelledby, aria-label, <label>, the text of a
// button, value of an input button, alt of an image inside, title.
export async function controlsWithNames(page, roots) {
  return page.evaluate((roots) => {
    const out = [];
    const visible = (e) => {
      const r = e.getBoundingClientRect();
      const st = getComputedStyle(e);
      return r.width > 0 && r.height > 0 && st.visibility !== 'hidden' && st.display !== 'none';
    };
    const name = (e) => {
      const by = e.getAttribute('aria-labelledby');
      if (by) {
        const t = by.split(/\s+/).map((id) => document.getElementById(id)?.textContent ?? '').join(' ').trim();
        if (t) return { name: t, via: 'aria-labelledby' };
      }
      const al = e.getAttribute('aria-label');
      if (al && al.trim()) return { name: al.trim(), via: 'aria-label' };
      if (e.labels && e.labels.length) {
        const t = [...e.labels].map((l) => l.textContent).join(' ').trim();
        if (t) return { name: t, via: 'label' };
      }
      if (e.tagName === 'BUTTON' || e.getAttribute('role') === 'button') {
        const t = e.textContent.trim();
        if (t) return { name: t, via: 'text' };
        const img = e.querySelector('img[alt]');
        if (img && img.alt.trim()) return { name: img.alt.trim(), via: 'img alt' };
      }
      if (e.tagName === 'INPUT' && ['button', 'submit', 'reset'].includes(e.type) && e.value.trim()) {
        return { name: e.value.trim(), via: 'value' };
      }
      const ti = e.getAttribute('title');
      if (ti && ti.trim()) return { name: ti.trim(), via: 'title' };
      return { name: '', via: null };
    };
    for (const r of roots) {
      const root = document.querySelector(r);
      if (!root) { out.push({ root: r, missing: true }); continue; }
      const els = root.matches('button, input, select, textarea, [role=button]') ? [root] : [];
      els.push(...root.querySelectorAll('button, input, select, textarea, [role=button], [role=slider], [role=radio]'));
      for (const e of els) {
        const n = name(e);
        out.push({ root: r, tag: e.tagName.toLowerCase(), id: e.id || null, tool: e.dataset.tool || null,
          type: e.type || null, name: n.name, via: n.via, visible: visible(e),
          disabled: !!e.disabled || e.getAttribute('aria-disabled') === 'true',
          html: e.outerHTML.slice(0, 160) });
      }
    }
    return out;
  }, roots);
}

// Presses Tab up to `max` times from the top of the page; returns the focused elements in order.
export async function tabSequence(page, max = 120) {
  await page.evaluate(() => { document.activeElement?.blur?.(); window.scrollTo(0, 0); });
  await page.locator('body').focus().catch(() => {});
  const seq = [];
  for (let i = 0; i < max; i++) {
    await page.keyboard.press('Tab');
    const d = await page.evaluate(() => {
      const e = document.activeElement;
      if (!e || e === document.body) return null;
      return { tag: e.tagName.toLowerCase(), id: e.id || null, tool: e.dataset?.tool || null,
        area: e.closest('#shape-tools') ? '#shape-tools' : e.closest('#colour-tools') ? '#colour-tools' : null,
        key: (e.id || '') + '|' + (e.dataset?.tool || '') + '|' + (e.closest('[id]')?.id || '') };
    });
    seq.push(d);
    if (d && seq.length > 3 && seq.slice(0, -1).some((x) => x && x.key === d.key) && seq[0] && seq[0].key === d.key) break;
  }
  return seq;
}

// ---- the runner --------------------------------------------------------------------------------

export class TestContext {
  constructor(runner, name) {
    this.runner = runner;
    this.name = name;
    this.dir = path.join(runner.args.artifacts, safeName(runner.suite), safeName(name));
    fs.rmSync(this.dir, { recursive: true, force: true });
    fs.mkdirSync(this.dir, { recursive: true });
    this.n = 0;
    this.studios = [];
    this.notes = [];
    this.shots = [];
    this.failures = [];
  }

  track(s) { this.studios.push(s); }

  // A soft assertion: recorded, the test goes on, and fails at its end.
  check(cond, message) {
    if (!cond) {
      this.failures.push(message);
      this.log(`CHECK FAILED: ${message}`);
    }
    return !!cond;
  }

  log(...a) {
    const line = a.map((x) => (typeof x === 'string' ? x : JSON.stringify(x))).join(' ');
    this.notes.push(line);
    console.log(`    ${line}`);
  }

  async shot(studio, label) {
    const file = path.join(this.dir, `${String(++this.n).padStart(2, '0')}-${safeName(studio.label)}-${safeName(label)}.png`);
    try {
      await studio.page.screenshot({ path: file, fullPage: false, timeout: 15000 });
      this.shots.push(file);
    } catch (e) {
      this.log(`screenshot ${label} failed: ${e.message}`);
    }
    return file;
  }

  writeJSON(name, obj) {
    fs.writeFileSync(path.join(this.dir, name), JSON.stringify(obj, null, 1));
  }
}

export class Runner {
  constructor(suite, args) {
    this.suite = suite;
    this.args = args;
    this.tests = [];
    this.beforeAll = null;
    this.afterAll = null;
  }

  test(name, fn, { timeout = 120000 } = {}) { this.tests.push({ name, fn, timeout }); }

  async run() {
    fs.mkdirSync(path.join(this.args.artifacts, safeName(this.suite)), { recursive: true });
    const results = [];
    const started = Date.now();
    let setupError = null;
    try {
      if (this.beforeAll) await this.beforeAll();
    } catch (e) {
      setupError = e;
    }
    for (const t of this.tests) {
      if (this.args.only && !this.args.only.test(t.name)) continue;
      if (setupError) {
        results.push({ name: t.name, ok: false, error: `setup failed: ${setupError.stack || setupError}` });
        continue;
      }
      console.log(`# ${this.suite}: ${t.name}`);
      const ctx = new TestContext(this, t.name);
      const t0 = Date.now();
      let error = null;
      let timer;
      try {
        await Promise.race([
          t.fn(ctx),
          new Promise((_, rej) => { timer = setTimeout(() => rej(new Error(`test timed out after ${t.timeout} ms`)), t.timeout); }),
        ]);
        if (ctx.failures.length) throw new AssertionError(ctx.failures.join('\n'));
        const errs = ctx.studios.flatMap((s) => s.pageErrors.map((e) => `${s.label}: ${e}`));
        if (errs.length) throw new AssertionError(`uncaught errors in the page:\n  ${errs.join('\n  ')}`);
      } catch (e) {
        error = e;
      } finally {
        clearTimeout(timer);
      }
      if (error) {
        for (const s of ctx.studios) {
          await ctx.shot(s, 'at-failure');
          try {
            fs.writeFileSync(path.join(ctx.dir, `${safeName(s.label)}-ws.json`), JSON.stringify(
              { sent: s.sent.slice(-200), received: s.received.slice(-200), binaryFrames: s.binaryFrames,
                consoleErrors: s.consoleErrors, pageErrors: s.pageErrors }, null, 1));
          } catch { /* ignore */ }
        }
      }
      for (const s of ctx.studios) {
        if (s.consoleErrors.length) ctx.log(`${s.label} console errors: ${s.consoleErrors.slice(0, 5).join(' | ')}`);
        await s.close();
      }
      fs.writeFileSync(path.join(ctx.dir, 'notes.txt'), ctx.notes.join('\n') + '\n' +
        (error ? `\nFAILED: ${error.stack || error}\n` : '\nok\n'));
      const ms = Date.now() - t0;
      results.push({ name: t.name, ok: !error, ms, error: error && (error instanceof AssertionError ? error.message : error.stack || String(error)), dir: ctx.dir });
      console.log(error ? `not ok - ${t.name} (${ms} ms)\n    ${String(results.at(-1).error).split('\n').join('\n    ')}` : `ok - ${t.name} (${ms} ms)`);
    }
    try {
      if (this.afterAll) await this.afterAll(results);
    } catch (e) {
      console.log(`teardown failed: ${e.stack || e}`);
    }
    const failed = results.filter((r) => !r.ok);
    console.log(`\n${this.suite}: ${results.length - failed.length} passed, ${failed.length} failed ` +
      `(${((Date.now() - started) / 1000).toFixed(1)} s); artifacts in ${path.join(this.args.artifacts, safeName(this.suite))}`);
    for (const f of failed) console.log(`  FAILED ${f.name}: ${String(f.error).split('\n')[0]}`);
    if (!results.length) console.log('no test ran');
    fs.writeFileSync(path.join(this.args.artifacts, safeName(this.suite), 'results.json'), JSON.stringify(results, null, 1));
    return failed.length || !results.length ? 1 : 0;
  }
}

// The usual set-up of a test file: a server with the studio, one browser.
/**
 * The set-up every browser test file shares: its command line (parseArgs), a Runner named
 * `name`, and `env`, which holds environment()'s fields (a `glint serve` serving the studio on
 * free loopback ports and a Chromium) from before the first test until after the last. `env` is
 * the same object throughout, so tests may take it at module level and read it when they run.
 */
export function studioSuite(name, { serverArgs = [] } = {}) {
  const args = parseArgs();
  const runner = new Runner(name, args);
  const env = {};
  runner.beforeAll = async () => {
    Object.assign(env, await environment(args, { serverArgs }));
    console.log(`# glint serve ${env.server.base} (ws ${env.server.wsPort}), Chromium ${env.chromiumVersion}`);
    assert(env.indexStatus === 200, `GET / answered ${env.indexStatus}: the server does not serve the studio from ${env.server.web}`);
  };
  runner.afterAll = async () => env.close?.();
  return { args, runner, env };
}

export async function environment(args, { serverArgs = [] } = {}) {
  const env = { args };
  env.server = new GlintServer({ glint: args.glint, source: args.source, extraArgs: serverArgs });
  await env.server.start();
  env.browser = await launchBrowser({ slowmo: args.slowmo });
  env.chromiumVersion = env.browser.version();
  const index = await env.server.request('GET', '/', { raw: true });
  env.indexStatus = index.status;
  env.close = async () => {
    try { await env.browser.close(); } catch { /* ignore */ }
    await env.server.stop();
    if (!args.keep) fs.rmSync(env.server.work, { recursive: true, force: true });
    else console.log(`kept ${env.server.work}`);
  };
  return env;
}

export function cpuSummary() {
  let model = 'unknown CPU';
  try {
    const m = fs.readFileSync('/proc/cpuinfo', 'utf8').match(/^model name\s*:\s*(.+)$/m);
    if (m) model = m[1].trim();
  } catch { /* ignore */ }
  return { model, cores: os.cpus().length };
}

export function gitSummary(source) {
  try {
    const head = execFileSync('git', ['-C', source, 'rev-parse', '--short', 'HEAD'], { encoding: 'utf8' }).trim();
    const dirty = execFileSync('git', ['-C', source, 'status', '--porcelain'], { encoding: 'utf8' }).trim();
    return `${head}${dirty ? ' with uncommitted changes' : ''}`;
  } catch {
    return 'unknown';
  }
}
