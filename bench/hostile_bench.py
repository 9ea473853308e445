#!/usr/bin/python3
"""Hostile-client benchmark: what `glint serve` does when clients misbehave (docs/protocol.md,
"The server", "WebSocket", "REST").

Starts its own `glint serve` (a copy of the binary, free loopback ports, a fresh data folder,
the default limits; tests/server/glint_server_util.Server) for each of three measures:

1. Memory over a bad-input sweep. After a warm-up (a still render and a WebSocket frame) it
   reads the server's VmRSS, then sends, one step after the other: text frames that are not
   UTF-8 or not JSON (`c3 a9`, `{"t":1é}`, `c3`) over the WebSocket before and after a hello;
   the same bytes as the bodies of POST /api/docs, rename, ops, PUT and POST /api/fit, without
   and with a token; a 30 MB POST /api/fit; a document of 16 configurations with 1024x1024
   layers (given as fills: the JSON is tiny), a few ops on it, a still of it, its deletion; a
   16 KB PNG of 2048x2048 into a 128x128 layer while two clients watch; an OBJ of 3 million
   faces; four editors that join and never read their socket while another one's ops are
   broadcast, then leave; 512 WebSocket handshakes that never send hello. After every step it
   checks that the server still answers (GET /api/config and a WebSocket hello); a server that
   died or stopped answering is counted (with its exit status and the last lines of its log),
   restarted on the same data folder and warmed up again, and the sweep goes on. A thread
   samples VmRSS and VmHWM every 50 ms. At the end it waits a few seconds and compares VmRSS
   with the start (of the same process).
2. Frames per second of a normal client while another token floods stills: client A (a view
   token of fig7-trefoil) changes its light and camera with a `view` message each time a frame
   comes back (one frame in flight, 512x512 model view), first alone, then while two threads
   loop GET /api/docs/fig10-colours/render?size=2048x2048 with that document's view token.
3. Time from connect to `welcome` of a legitimate hello, alone and while 1,000 connections
   idle on the WebSocket port: half completed the upgrade and never send hello, half are raw
   TCP connections that never send a byte.

Every step has a time limit; nothing waits forever. The run ends with exit status 0 whatever
the server did (crashes and missed targets are results); 1 when the harness itself could not
run (the server does not start).

Writes the section `hostile-bench` of docs/performance.md with --write. `--as-baseline` writes
the run as the section's "before" block, which later runs keep (below their own numbers, and as
a column of their targets table). Run from the repository root:

    python3 bench/hostile_bench.py --glint build/cli/glint --write docs/performance.md

--quick runs a small version (smaller inputs, shorter windows; a smoke test). Needs Debian's
python3-websockets (10.x) and the standard library only.
"""
import argparse
import asyncio
import datetime
import http.client
import json
import math
import os
import re
import resource
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(SOURCE, "tests", "server"))
import bench_common as B  # noqa: E402
import glint_server_util as U  # noqa: E402

import websockets  # noqa: E402
import websockets.exceptions  # noqa: E402

SECTION = "hostile-bench"
BASELINE_BEGIN = "<!-- BEGIN hostile-bench-baseline -->"
BASELINE_END = "<!-- END hostile-bench-baseline -->"
BASELINE_DATA = "<!-- hostile-bench-baseline-data "

# Targets (fixed before the numbers).
TARGET_RETAINED = 0.10   # retained VmRSS at most 10% above the start
TARGET_FPS_RATIO = 0.90  # frames per second under the flood / quiet
TARGET_HELLO_MS = 100.0  # every legitimate hello answered, the slowest within this

HEALTH_DOC = "default"   # the health check's hello (its welcome is ~90 KB)
BAD_DOC = "fig9-smiley"  # the target of the bad REST bodies
FPS_DOC, FLOOD_DOC = "fig7-trefoil", "fig10-colours"

SIGNAMES = {int(s): s.name for s in signal.Signals}


class HarnessError(Exception):
    """The benchmark itself cannot go on (the server does not start)."""


def log(text):
    print(text, flush=True)


def md(text):
    """Text for a Markdown table cell."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def describe(e, elapsed=None, limit=None):
    """An exception as an answer: what the client saw."""
    if isinstance(e, (socket.timeout, asyncio.TimeoutError, TimeoutError)):
        return "no answer within %s s" % B.fmt(limit if limit is not None else elapsed or 0, 2)
    if isinstance(e, ConnectionRefusedError):
        return "connection refused"
    if isinstance(e, ConnectionResetError):
        return "connection reset"
    if isinstance(e, BrokenPipeError):
        return "connection broken while sending"
    if isinstance(e, http.client.RemoteDisconnected):
        return "connection closed without an answer"
    if isinstance(e, websockets.exceptions.ConnectionClosed):
        return "WebSocket closed (%s)" % (e.rcvd.code if e.rcvd else "no close frame")
    text = str(e).splitlines()[0] if str(e) else ""
    m = re.search(r"handshake answered b'HTTP/1\.[01] (\d{3}) ([^\\']*)", text)
    if m:  # U.raw_ws_connect: the upgrade was refused
        return "upgrade answered HTTP %s %s" % (m.group(1), m.group(2))
    if len(text) > 120:
        text = text[:117] + "..."
    return "%s%s" % (type(e).__name__, ": " + text if text else "")


proc_status = B.proc_status  # (VmRSS, VmHWM) in kB, or None when the process is gone


def open_files_limit(pid):
    try:
        with open("/proc/%d/limits" % pid) as f:
            for line in f:
                if line.startswith("Max open files"):
                    return int(line.split()[3])
    except (OSError, ValueError, IndexError):
        pass
    return None


def mb(kb):
    return "n/a" if kb is None else "%s MB" % B.fmt(kb / 1024.0)


# ---- WebSocket by hand ----------------------------------------------------------------------

def text_of(frames):
    """The parsed text messages among raw frames."""
    out = []
    for opcode, payload in frames:
        if opcode == 1:
            try:
                out.append(json.loads(payload))
            except ValueError:
                out.append({"type": "<not JSON>", "text": payload[:80]})
    return out


def is_type(types):
    def until(opcode, payload):
        if opcode == 8:
            return True
        if opcode != 1:
            return False
        try:
            return json.loads(payload).get("type") in types
        except (ValueError, AttributeError):
            return True
    return until


def ws_answer(frames, elapsed, limit):
    """What the server answered on a raw WebSocket, in a few words."""
    parts = []
    for m in text_of(frames):
        parts.append("%s %s" % (m.get("type"), m.get("code", "")) if m.get("type") == "error"
                     else str(m.get("type")))
    code = U.close_code_of(frames)
    if code is not None:
        parts.append("close %d" % code)
    if not parts:
        parts.append("no answer within %s s" % B.fmt(limit, 2) if elapsed >= limit - 0.05
                     else "closed without a close frame")
    return ", ".join(p.strip() for p in parts)


def hello(server, doc, token, timeout, name="bench"):
    """A legitimate client by hand: connect, upgrade, hello, wait for `welcome`. Returns the
    seconds from connect to the welcome's last byte; raises on anything else."""
    t0 = time.monotonic()
    sock, rest = U.raw_ws_connect(server, timeout=timeout)
    try:
        sock.sendall(U.ws_frame(json.dumps({"type": "hello", "protocol": 1, "doc": doc,
                                            "token": token, "name": name})))
        left = max(0.1, timeout - (time.monotonic() - t0))
        frames = U.read_ws_frames(sock, left, until=is_type(("welcome", "error")))
        dt = time.monotonic() - t0
        if rest:
            raise AssertionError("%d bytes before the hello" % len(rest))
        msgs = text_of(frames)
        if msgs and msgs[-1].get("type") == "welcome":
            return dt
        raise AssertionError("hello answered: %s" % ws_answer(frames, dt, timeout))
    finally:
        sock.close()


def peer_closed(sock):
    """True when the server has closed (or sent a close on) this idle connection."""
    try:
        sock.setblocking(False)
        sock.recv(256, socket.MSG_PEEK)
        return True  # b"" (EOF) or a close frame / error: idle connections get nothing else
    except BlockingIOError:
        return False
    except OSError:
        return True


# ---- the server, restarted when it dies -----------------------------------------------------

class Supervisor:
    """One `glint serve` that is restarted when it dies or stops answering; each event is kept
    (step, what, exit status, the log's last words). A thread samples VmRSS/VmHWM."""

    def __init__(self, binary, name, extra_args=()):
        U.GLINT = binary
        self.name = name
        self.server = U.Server(extra_args=extra_args)
        self.events = []
        self.peak_kb = 0          # the largest VmHWM seen, over every process
        self.window_rss_kb = 0    # the largest VmRSS sampled since mark()
        self.start_rss = {}       # pid -> VmRSS after its warm-up
        self.pids = []
        self.ok = False
        self.stop_sampling = threading.Event()
        self.sampler = threading.Thread(target=self._sample, daemon=True)

    # -- lifecycle

    def start(self):
        self._start()
        self.sampler.start()
        return self

    def _start(self):
        s = self.server
        for attempt in range(3):
            try:
                s.start(timeout=60)
                break
            except AssertionError as e:
                if attempt == 2:
                    self.ok = False
                    raise HarnessError("glint serve does not start: %s" % str(e)[:2000])
                # A port taken meanwhile, or a data folder it cannot open: new ports, and at
                # the last try a fresh data folder.
                s.port, s.ws_port = U.free_port(), U.free_port()
                if attempt == 1:
                    s.data = os.path.join(s.work, "data-%d" % s.starts)
        self.ok = True
        self.pids.append(s.pid)
        self.docs = s.docs()
        for line in s.log_text().splitlines():
            if line.startswith("glint serve: renderer "):
                self.renderer = line[len("glint serve: renderer "):].strip()
        self.warm_up()

    def warm_up(self):
        """A still and a WebSocket frame, so that the start RSS includes the renderer's own
        memory (GL context, shaders), then the start VmRSS of this process."""
        s = self.server
        token = self.docs[HEALTH_DOC]["view_token"]
        s.request("GET", "/api/docs/%s/render?size=512x512" % HEALTH_DOC, token=token, timeout=60)

        async def frame():
            c = await U.WsClient.join(s, HEALTH_DOC, token, "warm-up")
            try:
                await c.send({"type": "view", "views": ["model"], "width": 512, "height": 512})
                await c.wait_until(lambda: c.frames, 30, "a first frame")
            finally:
                await c.close()
        try:
            asyncio.run(asyncio.wait_for(frame(), 40))
        except Exception as e:  # the warm-up is not a measurement; the check after says more
            log("  warm-up frame: %s" % describe(e))
        time.sleep(0.5)
        st = proc_status(s.pid)
        self.start_rss[s.pid] = st[0] if st else None

    def close(self):
        self.stop_sampling.set()
        code = self.server.stop()
        shutil.rmtree(self.server.work, ignore_errors=True)
        return code

    def _sample(self):
        while not self.stop_sampling.wait(0.05):
            proc = self.server.proc
            if proc is None:
                continue
            st = proc_status(proc.pid)
            if st and st[0] is not None:
                self.window_rss_kb = max(self.window_rss_kb, st[0])
                self.peak_kb = max(self.peak_kb, st[1] or 0)

    def mark(self):
        st = self.status()
        self.window_rss_kb = st[0] if st and st[0] else 0

    def status(self):
        if not self.server.alive():
            return None
        return proc_status(self.server.pid)

    def token(self, doc, kind="edit"):
        if kind == "owner":
            return self.server.owner_token
        return self.docs[doc]["%s_token" % kind]

    # -- health

    def healthy(self, timeout=5.0, patience=10.0):
        """None when REST and the WebSocket both answer; else what failed. A refusal (a 503
        while the connections of a step are still being closed, say) is tried again for
        `patience` seconds; a process that exited is not."""
        deadline = time.monotonic() + patience
        while True:
            problem = self._health(timeout)
            if problem is None or problem == "exited" or time.monotonic() >= deadline:
                return problem
            time.sleep(0.5)

    def _health(self, timeout):
        s = self.server
        if not s.alive():
            return "exited"
        try:
            status, _, _ = s.request("GET", "/api/config", timeout=timeout)
            if status != 200:
                return "GET /api/config answered %d" % status
        except (OSError, http.client.HTTPException) as e:
            return "GET /api/config: %s" % describe(e, limit=timeout)
        try:
            hello(s, HEALTH_DOC, self.token(HEALTH_DOC, "view"), timeout, "health")
        except Exception as e:
            return "WebSocket hello: %s" % describe(e, limit=timeout)
        return None

    def check(self, step):
        """After a step: None when the server is fine; else what happened to it (it has been
        restarted, or self.ok is False when it could not be)."""
        if not self.ok:
            return "server down"
        problem = self.healthy()
        if problem is None:
            return None
        s = self.server
        try:
            s.proc.wait(5)  # a process that is dying (abort, core) gets a moment to finish
        except subprocess.TimeoutExpired:
            pass
        if not s.alive():
            code = s.proc.returncode
            what = "crash"
            status = "killed by %s" % SIGNAMES.get(-code, "signal %d" % -code) if code < 0 \
                else "exit status %d" % code
        else:
            what = "hang"
            status = "alive, but %s; killed" % problem
            s.kill()
        last = last_words(s.log_text())
        self.events.append({"step": step, "what": what, "status": status, "log": last,
                            "pid": s.pid})
        log("  !! %s after %s: %s; log: %s" % (what, step, status, last))
        try:
            self._start()
        except HarnessError as e:
            log("  !! could not restart: %s" % e)
            return "%s (%s); not restarted" % (what, status)
        return "%s (%s)" % (what, status)

    @property
    def crashes(self):
        return [e for e in self.events if e["what"] == "crash"]

    @property
    def hangs(self):
        return [e for e in self.events if e["what"] == "hang"]


def last_words(text):
    """The log line that says why the server died, if any."""
    lines = [l.strip() for l in text.splitlines() if l.strip()]
    keys = ("what():", "terminate called", "Sanitizer", "Segmentation", "Assertion", "abort",
            "fatal", "error", "Error")
    for key in keys:
        for line in reversed(lines):
            if key in line:
                return line[:240]
    return lines[-1][:240] if lines else "(empty log)"


# ---- 1. the bad-input sweep -----------------------------------------------------------------

WS_PAYLOADS = (("`c3 a9` (é alone)", b"\xc3\xa9"),
               ("`{\"t\":1é}`", b'{"t":1\xc3\xa9}'),
               ("`c3` (é cut short)", b"\xc3"))


def rest_bodies(route):
    """(label, body) of the bad bodies for one route: the same bytes as over the WebSocket,
    then a body of the route's own shape with a cut-short é inside a string."""
    shaped = {
        "docs": b'{"name": "caf\xc3"}',
        "rename": b'{"name": "caf\xc3"}',
        "ops": b'{"op": {"kind": "rename-configuration", "config": 0, "name": "caf\xc3"}}',
        "put": b'{"document": {"v": 1, "name": "caf\xc3", "highlight": {}}}',
        "fit": b'{"points": [[0.3, 0], [0, 0.3], [-0.3, 0]], "caf\xc3": 1}',
    }[route]
    return list(WS_PAYLOADS[:2]) + [("its own shape, `c3` in a string", shaped)]


REST_ROUTES = (  # (key, method, path, token kind when "with a token")
    ("docs", "POST", "/api/docs", "owner"),
    ("rename", "POST", "/api/docs/%s/rename" % BAD_DOC, "edit"),
    ("ops", "POST", "/api/docs/%s/ops" % BAD_DOC, "edit"),
    ("put", "PUT", "/api/docs/%s" % BAD_DOC, "edit"),
    ("fit", "POST", "/api/fit", "owner"),
)


def rest_answer(status, data):
    try:
        parsed = json.loads(data) if data else None
    except ValueError:
        parsed = None
    code = parsed.get("error", {}).get("code") if isinstance(parsed, dict) and isinstance(
        parsed.get("error"), dict) else None
    if code:
        return "%d %s" % (status, code)
    if parsed is None and data:
        return "%d (%d bytes, not JSON)" % (status, len(data))
    return str(status)


def big_request(server, method, path, body, token=None, content_type="application/json",
                timeout=60):
    """A request with a large body: (status, body). A server that answers before it has read
    the whole body (a 413, say) and closes is heard, not reported as a broken pipe."""
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=timeout)
    headers = {"Content-Type": content_type}
    if token:
        headers["Authorization"] = "Bearer " + token
    try:
        try:
            conn.request(method, path, body=body, headers=headers)
        except (BrokenPipeError, ConnectionResetError):
            pass  # its answer may be waiting in the receive buffer
        resp = conn.getresponse()
        return resp.status, resp.read()
    finally:
        conn.close()


class Sweep:
    def __init__(self, sup, args):
        self.sup = sup
        self.args = args
        self.rows = []  # one per step: {"step", "what", "cases": [...], "ms", "rss", "hwm"}

    def step(self, name, what):
        self.rows.append({"step": name, "what": what, "cases": []})
        self.sup.mark()
        log("step: %s" % name)

    def case(self, label, fn, limit):
        """Runs fn(limit) -> answer; then checks the server (restarting it if needed)."""
        row = self.rows[-1]
        t0 = time.monotonic()
        if not self.sup.ok:
            answer, problem = "not run (no server)", None
        else:
            try:
                answer = fn(limit)
            except Exception as e:  # what the client saw: a timeout, a reset, ...
                answer = describe(e, time.monotonic() - t0, limit)
            problem = self.sup.check("%s, %s" % (row["step"], label))
        dt = time.monotonic() - t0
        st = self.sup.status()
        row["cases"].append({"label": label, "answer": answer, "ms": 1000 * dt,
                             "problem": problem, "limit_s": limit})
        row["rss"], row["hwm"] = (st if st else (None, None))
        row["pid"] = self.sup.server.pid if st else None
        row["window_rss"] = self.sup.window_rss_kb
        log("  %-44s %-60s %8.0f ms%s  (RSS %s)" % (
            label[:44], answer[:60], 1000 * dt, "  SERVER: " + problem if problem else "",
            mb(row["rss"])))
        return answer


def run_sweep(sup, args):
    q = args.quick
    sweep = Sweep(sup, args)
    s = lambda: sup.server  # noqa: E731  (the current process: restarts replace it)
    short_limit = 3.0 if q else 5.0

    # WebSocket: bad text before and after hello.
    def ws_case(payload, with_hello):
        def run(limit):
            sock, rest = U.raw_ws_connect(s(), timeout=limit)
            try:
                if with_hello:
                    sock.sendall(U.ws_frame(json.dumps({
                        "type": "hello", "protocol": 1, "doc": BAD_DOC,
                        "token": sup.token(BAD_DOC, "edit"), "name": "hostile"})))
                    got = U.read_ws_frames(sock, limit, until=is_type(("welcome", "error")))
                    if not any(m.get("type") == "welcome" for m in text_of(got)):
                        return "hello answered %s" % ws_answer(got, limit, limit)
                t0 = time.monotonic()
                sock.sendall(U.ws_frame(payload, opcode=1))
                frames = U.read_ws_frames(sock, limit, until=lambda op, p: op in (1, 8))
                return ws_answer(frames, time.monotonic() - t0, limit)
            finally:
                sock.close()
        return run

    for with_hello in (False, True):
        sweep.step("WebSocket text, %s" % ("after hello (edit token)" if with_hello
                                             else "before hello"),
                   "one text frame on a fresh connection; the answer is the first message or "
                   "close")
        for label, payload in WS_PAYLOADS:
            sweep.case(label, ws_case(payload, with_hello), short_limit)

    # REST bodies, without and with a token.
    def rest_case(method, path, body, token):
        def run(limit):
            status, _, data = s().request(method, path, body=body, token=token() if token else None,
                                          headers={"Content-Type": "application/json"},
                                          timeout=limit)
            return rest_answer(status, data)
        return run

    for key, method, path, kind in REST_ROUTES:
        for with_token in (False, True):
            sweep.step("%s %s, %s" % (method, path.replace(BAD_DOC, "{id}"),
                                      "%s token" % kind if with_token else "no token"),
                       "the body as JSON (Content-Type application/json)")
            for label, body in rest_bodies(key):
                token = (lambda k=kind: sup.token(BAD_DOC, k)) if with_token else None
                sweep.case(label, rest_case(method, path, body, token), short_limit * 2)

    # A 30 MB POST /api/fit: 790,000 points on a circle, 15 decimals each.
    fit_bytes = (3 if q else 30) * 1000 * 1000

    def big_fit(limit):
        n = fit_bytes // 38
        pts = ",".join("[%.15f,%.15f]" % (0.3 * math.cos(2 * math.pi * i / n),
                                          0.3 * math.sin(2 * math.pi * i / n)) for i in range(n))
        body = ('{"points": [%s], "closed": true}' % pts).encode()
        status, data = big_request(s(), "POST", "/api/fit", body, timeout=limit)
        return "%s (%s MB, %s points)" % (rest_answer(status, data), B.fmt(len(body) / 1e6),
                                          "{:,}".format(n))
    sweep.step("POST /api/fit, %d MB" % (fit_bytes // 10 ** 6), "a stroke of points on a circle")
    sweep.case("%d MB body" % (fit_bytes // 10 ** 6), big_fit, 60 if q else 180)

    # A document of 16 configurations with 1024x1024 layers, a few ops, a still, deletion.
    configs, side = (4, 256) if q else (16, 1024)
    big = {}

    def create_big(limit):
        keys = [[0.0, 0.0, 1.0]]
        for k in range(1, configs):
            polar, az = math.radians(10 + 70 * k / configs), 2.399963 * k
            keys.append([round(math.sin(polar) * math.cos(az), 6),
                         round(math.sin(polar) * math.sin(az), 6), round(math.cos(polar), 6)])
        doc = {"v": 1, "name": "hostile-big", "highlight": {
            "angles": [0, math.pi / 2, math.pi, 3 * math.pi / 2], "layerSize": side,
            "configs": [{"name": "c%d" % k, "key": key, "points": [{"radius": 0.3}] * 4,
                         "color": {"fill": [1, 1, 1]}, "intensity": {"fill": 1}}
                        for k, key in enumerate(keys)]}}
        body = json.dumps({"document": doc}).encode()
        status, _, data = s().request("POST", "/api/docs", body=body,
                                      headers={"Content-Type": "application/json"}, timeout=limit)
        if status == 201:
            created = json.loads(data)
            big.update(id=created["id"], edit=created["edit_token"], view=created["view_token"])
        return "%s (a %s KB request)" % (rest_answer(status, data), B.fmt(len(body) / 1000))

    def big_op(op):
        def run(limit):
            if "id" not in big:
                return "not run (no document)"
            status, _, data = s().request("POST", "/api/docs/%s/ops" % big["id"], body={"op": op},
                                          token=big["edit"], timeout=limit)
            return rest_answer(status, data)
        return run

    def big_render(limit):
        if "id" not in big:
            return "not run (no document)"
        status, _, data = s().request("GET", "/api/docs/%s/render?size=512x512" % big["id"],
                                      token=big["view"], timeout=limit)
        return "%d (%s KB)" % (status, B.fmt(len(data) / 1000)) if status == 200 else \
            rest_answer(status, data)

    def big_delete(limit):
        if "id" not in big:
            return "not run (no document)"
        status, _, data = s().request("DELETE", "/api/docs/%s" % big["id"], token=big["edit"],
                                      timeout=limit)
        return rest_answer(status, data)

    sweep.step("document of %d configurations, %dx%d layers" % (configs, side, side),
               "created over REST with fill layers, edited, drawn, deleted")
    sweep.case("POST /api/docs", create_big, 120)
    stops = [{"position": 0, "color": [1, 0.2, 0.1]}, {"position": 1, "color": [0.1, 0.3, 1]}]
    for label, op in (
            ("brush-stroke, configuration 0", {
                "kind": "brush-stroke", "config": 0, "layer": "color",
                "points": [[0.2, 0.2], [0.5, 0.6], [0.8, 0.3]], "radius": 0.1,
                "color": [1, 0.5, 0.2]}),
            ("gradient over configuration %d" % (configs // 2), {
                "kind": "gradient", "config": configs // 2, "layer": "color",
                "gradient": "linear", "start": [0, 0], "end": [1, 1], "stops": stops}),
            ("blur filter on configuration %d" % (configs - 1), {
                "kind": "filter", "config": configs - 1, "filter": "blur", "amount": 1.5}),
            ("set-diffuse", {"kind": "set-diffuse", "color": [0.3, 0.1, 0.1]})):
        sweep.case(label, big_op(op), 120)
    sweep.case("GET render 512x512", big_render, 120)
    sweep.case("DELETE", big_delete, 60)

    # A 16 KB PNG of 2048x2048 into a 128x128 layer while two clients watch.
    png_side = 1024 if q else 2048
    png = U.png_bytes(png_side, png_side, (200, 120, 40))
    small = {}

    def small_doc(name):
        status, _, data = s().request("POST", "/api/docs", body={"example": "default",
                                                                "name": name}, timeout=30)
        if status != 201:
            raise AssertionError("POST /api/docs answered %s" % rest_answer(status, data))
        return json.loads(data)

    def png_watched(limit):
        created = small_doc("hostile-png")
        small.update(id=created["id"], edit=created["edit_token"])

        async def go():
            watchers = []
            try:
                for k in range(2):
                    w = await U.WsClient.join(s(), created["id"], created["view_token"],
                                              "watcher-%d" % k)
                    watchers.append(w)
                    await w.send({"type": "view", "views": ["model"], "width": 256,
                                   "height": 256})
                    await w.wait_until(lambda w=w: w.frames, 30, "a first frame")
                t0 = time.monotonic()
                status, _, data = await asyncio.to_thread(
                    s().request, "POST", "/api/docs/%s/layers/0/color" % created["id"], png,
                    created["edit_token"], {"Content-Type": "image/png"}, limit)
                t_answer = time.monotonic()
                answer = rest_answer(status, data)
                if status != 200:
                    return answer
                v = json.loads(data)["version"]

                async def arrival(w, pred, what):
                    try:  # a watcher the server dropped waits no longer
                        await w.wait_until(lambda: pred() or w.closed, 20, what)
                    except AssertionError:
                        return None
                    return time.monotonic() - t0 if pred() else None
                ops = await asyncio.gather(*(arrival(
                    w, lambda w=w: w.find(lambda m: m.get("type") == "op" and
                                          m.get("version") == v), "its op") for w in watchers))
                frames = await asyncio.gather(*(arrival(
                    w, lambda w=w: any(f["version"] >= v for f in w.frames),
                    "a frame of version %d" % v) for w in watchers))

                def got(times, what):
                    done = [x for x in times if x is not None]
                    return "%d of 2 watchers got %s%s" % (
                        len(done), what, " (%s ms after the upload was sent)" % B.fmt(
                            1000 * max(done)) if done else "")
                closed = [w.close_code for w in watchers if w.closed]
                return "%s (version %d, the upload took %s ms); %s; %s; %d of 2 still " \
                       "connected%s" % (answer, v, B.fmt(1000 * (t_answer - t0)),
                                        got(ops, "its op"), got(frames, "its frame"),
                                        2 - len(closed), " (the others closed: %s)" % ", ".join(
                                            str(c) for c in closed) if closed else "")
            finally:
                for w in watchers:
                    await w.close()
        return asyncio.run(asyncio.wait_for(go(), limit + 60))

    def delete_small(limit):
        if "id" not in small:
            return "not run (no document)"
        status, _, data = s().request("DELETE", "/api/docs/%s" % small.pop("id"),
                                      token=small["edit"], timeout=limit)
        return rest_answer(status, data)

    sweep.step("PNG %dx%d (%s KB) into a 128x128 layer, two watchers" % (
        png_side, png_side, B.fmt(len(png) / 1000)),
        "POST /api/docs/{id}/layers/0/color on a fresh copy of `default`, two view-token "
        "clients watching its model view at 256x256")
    sweep.case("upload", png_watched, 60)
    sweep.case("DELETE the document", delete_small, 60)

    # An OBJ of a few million faces: three vertices, one face line repeated (8 bytes a face).
    faces = 200000 if q else 3000000

    def obj_upload(limit):
        created = small_doc("hostile-obj")
        small.update(id=created["id"], edit=created["edit_token"])
        body = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + b"f 1 2 3\n" * faces
        status, data = big_request(s(), "POST", "/api/docs/%s/mesh" % created["id"], body,
                                   created["edit_token"], "text/plain", limit)
        answer = rest_answer(status, data)
        if status == 200:
            got = json.loads(data)
            answer += " (%s triangles, %d warnings)" % ("{:,}".format(got.get("triangles", 0)),
                                                        len(got.get("warnings", [])))
        return "%s; a %s MB file" % (answer, B.fmt(len(body) / 1e6))

    sweep.step("OBJ of %s faces" % "{:,}".format(faces),
               "POST /api/docs/{id}/mesh on a fresh copy of `default`, then the document "
               "deleted")
    sweep.case("upload", obj_upload, 60 if q else 240)
    sweep.case("DELETE the document", delete_small, 60)

    # Four editors that never read while another one's ops are broadcast.
    deaf_n, ops_n = 4, (40 if q else 240)

    def deaf_editors(limit):
        created = small_doc("hostile-editors")
        small.update(id=created["id"], edit=created["edit_token"])
        deaf = []

        async def go():
            for k in range(deaf_n):
                sock, _ = U.raw_ws_connect(s(), rcvbuf=4096, timeout=10)
                deaf.append(sock)
                sock.sendall(U.ws_frame(json.dumps({
                    "type": "hello", "protocol": 1, "doc": created["id"],
                    "token": created["edit_token"], "name": "deaf-%d" % k})))
                sock.sendall(U.ws_frame(json.dumps({
                    "type": "view", "views": ["model", "plane"], "width": 512, "height": 512})))
            active = await U.WsClient.join(s(), created["id"], created["edit_token"], "active")
            try:
                doc = active.welcome["document"]["highlight"]
                gen = U.OpGen(7, len(doc["configs"]), len(doc["angles"]), kinds=["brush-stroke"])
                lat, rejects = [], {}
                t_start = time.monotonic()
                for i in range(ops_n):
                    # 80 ops a second: under the default limit of 100, so none is rate-limited.
                    await asyncio.sleep(max(0.0, t_start + i / 80.0 - time.monotonic()))
                    t0 = time.monotonic()
                    seq = await active.send_op(gen.op())
                    reply = await active.wait_reply(seq, timeout=20)
                    if reply["type"] == "ack":
                        lat.append(1000 * (time.monotonic() - t0))
                    else:
                        rejects[reply.get("code")] = rejects.get(reply.get("code"), 0) + 1
                for sock in deaf:  # they leave without reading: unread data, so a reset
                    sock.close()
                deaf.clear()
                await asyncio.sleep(1.0)
                await active.ping(timeout=10)
                return "%d acks of %d ops%s; ack p50 %s ms, max %s ms; the active editor's " \
                       "ping answered after the deaf ones left" % (
                           len(lat), ops_n, "".join(", %d %s" % (n, c) for c, n in
                                                    rejects.items()),
                           B.fmt(B.median(lat)), B.fmt(max(lat) if lat else None))
            finally:
                await active.close()
        try:
            return asyncio.run(asyncio.wait_for(go(), limit))
        finally:
            for sock in deaf:
                sock.close()

    sweep.step("four editors that never read, %d ops broadcast" % ops_n,
               "four raw-socket editors (hello, both views at 512x512, 4 KB receive buffer, "
               "never read) and one editor sending brush strokes at 80 a second; then the four "
               "close their sockets unread and the document is deleted")
    sweep.case("ops while they do not read", deaf_editors, 90)
    sweep.case("DELETE the document", delete_small, 60)

    # Idle handshakes without hello.
    idle_n, hold_s = (32, 2.0) if q else (512, 11.0)

    def idle(limit):
        socks, failed = [], {}
        t0 = time.monotonic()
        deadline = t0 + limit / 2
        try:
            for _ in range(idle_n):
                left = deadline - time.monotonic()
                if left <= 0:
                    failed["not tried (time limit)"] = idle_n - len(socks) - sum(failed.values())
                    break
                try:
                    sock, _ = U.raw_ws_connect(s(), timeout=min(5.0, left))
                    socks.append(sock)
                except Exception as e:
                    why = describe(e, limit=min(5.0, left))
                    failed[why] = failed.get(why, 0) + 1
            opened = time.monotonic() - t0
            time.sleep(max(0.0, hold_s - (time.monotonic() - t0)))
            closed = sum(1 for sock in socks if peer_closed(sock))
            return "%d upgraded in %s s%s; %s s after the first, the server had closed %d" % (
                len(socks), B.fmt(opened, 2),
                "".join(", %d %s" % (n, why) for why, n in failed.items()),
                B.fmt(hold_s, 2), closed)
        finally:
            for sock in socks:
                sock.close()

    sweep.step("%d WebSocket handshakes without hello" % idle_n,
               "upgraded one after the other, held %s s (the hello deadline is 10 s), closed"
               % B.fmt(hold_s, 2))
    sweep.case("%d idle handshakes" % idle_n, idle, 90 if not q else 30)
    return sweep


def measure_memory(binary, args):
    sup = Supervisor(binary, "sweep").start()
    try:
        first_pid = sup.server.pid
        start_rss = sup.start_rss[first_pid]
        nofile = open_files_limit(first_pid)
        log("memory: glint serve pid %d, VmRSS %s after the warm-up; open files limit %s" % (
            first_pid, mb(start_rss), nofile))
        t0 = time.monotonic()
        sweep = run_sweep(sup, args)
        settle = 2.0 if args.quick else 5.0
        time.sleep(settle)
        problem = sup.check("the wait after the sweep")
        st = sup.status()
        final_pid = sup.server.pid if sup.ok else None
        result = {
            "rows": sweep.rows, "events": list(sup.events), "start_rss": start_rss,
            "first_pid": first_pid, "final_pid": final_pid,
            "final_start_rss": sup.start_rss.get(final_pid), "final_rss": st[0] if st else None,
            "final_hwm": st[1] if st else None, "peak_kb": sup.peak_kb, "settle_s": settle,
            "restarts": len(sup.pids) - 1, "seconds": time.monotonic() - t0,
            "after_problem": problem, "renderer": getattr(sup, "renderer", None),
            "nofile": nofile}
        if result["final_rss"] and result["final_start_rss"]:
            result["retained"] = result["final_rss"] / result["final_start_rss"] - 1
        log("memory: start %s, peak %s, at the end %s (%s s after the sweep), %d crashes, "
            "%d hangs" % (mb(start_rss), mb(sup.peak_kb), mb(result["final_rss"]),
                          B.fmt(settle, 2), len(sup.crashes), len(sup.hangs)))
        return result
    finally:
        sup.close()


# ---- 2. frames while another token floods stills --------------------------------------------

async def frame_loop(c, seconds, size, phase):
    """A `view` with a new light and camera each time the previous one's frame arrived; returns
    the frames that arrived within `seconds` and the gaps between them."""
    t0 = time.monotonic()
    end = t0 + seconds
    times = []
    i = 0
    while time.monotonic() < end:
        i += 1
        t = phase + i / 60.0
        mark = len(c.frames)
        await c.send({"type": "view", "views": ["model"], "width": size, "height": size,
                      "light": B.arc_light(t, 2.5),
                      "camera": {"yaw": round(25 * math.sin(t), 3),
                                 "pitch": round(10 + 10 * math.cos(t / 2), 3)}})
        await c.wait_until(lambda: len(c.frames) > mark, 10, "the frame of view %d" % i)
        if c.frames[-1]["t"] <= end:
            times.append(c.frames[-1]["t"])
    gaps = [1000 * (b - a) for a, b in zip(times, times[1:])]
    return {"frames": len(times), "fps": len(times) / seconds, "gap_p50": B.median(gaps),
            "gap_max": max(gaps) if gaps else None}


def flood(server, doc, token, size, stop, out):
    """GET render back to back on one keep-alive connection until `stop`."""
    path = "/api/docs/%s/render?size=%s" % (doc, size)
    conn = None
    while not stop.is_set():
        t0 = time.monotonic()
        try:
            if conn is None:
                conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=60)
            conn.request("GET", path, headers={"Authorization": "Bearer " + token})
            resp = conn.getresponse()
            body = resp.read()
            out.append({"status": resp.status, "ms": 1000 * (time.monotonic() - t0),
                        "end": time.monotonic(), "bytes": len(body)})
            if resp.will_close:
                conn.close()
                conn = None
        except (OSError, http.client.HTTPException) as e:
            out.append({"status": describe(e, limit=60), "ms": 1000 * (time.monotonic() - t0),
                        "end": time.monotonic(), "bytes": 0})
            if conn is not None:
                conn.close()
            conn = None
            stop.wait(0.5)
    if conn is not None:
        conn.close()


def measure_fps(binary, args):
    sup = Supervisor(binary, "fps").start()
    seconds, size, still = (2.0, 512, "2048x2048") if args.quick else (10.0, 512, "2048x2048")
    result = {"seconds": seconds, "size": size, "still": still, "phases": [],
              "renderer": getattr(sup, "renderer", None)}
    try:
        s = sup.server

        async def go():
            c = await U.WsClient.join(s, FPS_DOC, sup.token(FPS_DOC, "view"), "client-a")
            try:
                await c.send({"type": "view", "views": ["model"], "width": size, "height": size})
                await c.wait_until(lambda: c.frames, 30, "a first frame")
                await asyncio.sleep(0.5)
                for name in ("quiet", "flood", "quiet again"):
                    stop, stills, threads = threading.Event(), [], []
                    if name == "flood":
                        for _ in range(2):
                            th = threading.Thread(target=flood, daemon=True, args=(
                                s, FLOOD_DOC, sup.token(FLOOD_DOC, "view"), still, stop, stills))
                            th.start()
                            threads.append(th)
                        await asyncio.sleep(0.3)  # both loops' first request is in
                    meter = B.CpuMeter(s.pid).start()
                    t0 = time.monotonic()
                    try:
                        phase = await frame_loop(c, seconds, size, len(result["phases"]) * 7.0)
                    finally:
                        t_end = t0 + seconds
                        cpu = meter.stop()
                        stop.set()
                        for th in threads:
                            await asyncio.to_thread(th.join, 90)
                    ok = [r for r in stills if r["status"] == 200]
                    phase.update(name=name, cpu=cpu,
                                 stills=len([r for r in ok if r["end"] <= t_end]),
                                 stills_all=len(ok), still_errors=sorted(
                                     {str(r["status"]) for r in stills if r["status"] != 200}),
                                 still_ms=B.median([r["ms"] for r in ok]),
                                 still_bytes=B.median([r["bytes"] for r in ok]))
                    result["phases"].append(phase)
                    log("fps %-12s %5.1f frames/s (%d frames, gap p50 %s max %s ms)%s; server "
                        "CPU %.0f%%, other %.0f%%" % (
                            name, phase["fps"], phase["frames"], B.fmt(phase["gap_p50"]),
                            B.fmt(phase["gap_max"]),
                            "; %d stills in the window (%d in all, median %s ms)%s" % (
                                phase["stills"], phase["stills_all"], B.fmt(phase["still_ms"]),
                                " errors: %s" % phase["still_errors"] if phase["still_errors"]
                                else "") if name == "flood" else "",
                            cpu["server"], cpu["other"]))
            finally:
                await c.close()
        try:
            asyncio.run(asyncio.wait_for(go(), 6 * seconds + 200))
        except Exception as e:
            result["error"] = describe(e, limit=6 * seconds + 200)
            log("fps: %s" % result["error"])
        result["problem"] = sup.check("the frame-rate measure")
        result["events"] = list(sup.events)
        by = {p["name"]: p for p in result["phases"]}
        if "quiet" in by and "flood" in by and by["quiet"]["fps"] > 0:
            result["ratio"] = by["flood"]["fps"] / by["quiet"]["fps"]
        return result
    finally:
        sup.close()


# ---- 3. hello while 1,000 connections idle --------------------------------------------------

def measure_hello(binary, args):
    sup = Supervisor(binary, "hello").start()
    tries = 5 if args.quick else 20
    upgraded_n, tcp_n = (25, 25) if args.quick else (500, 500)
    result = {"tries": tries, "upgraded_n": upgraded_n, "tcp_n": tcp_n,
              "renderer": getattr(sup, "renderer", None)}
    idle_up, idle_tcp = [], []
    try:
        s = sup.server
        token = sup.token(HEALTH_DOC, "view")

        def series(label):
            got, failed = [], []
            for i in range(tries):
                try:
                    got.append(1000 * hello(s, HEALTH_DOC, token, 10.0, "try-%d" % i))
                except Exception as e:
                    failed.append(describe(e, limit=10.0))
                time.sleep(0.1)
            log("hello %-16s %d answered of %d: median %s ms, max %s ms%s" % (
                label, len(got), tries, B.fmt(B.median(got)), B.fmt(max(got) if got else None),
                "; failed: %s" % failed[:3] if failed else ""))
            return {"ms": got, "failed": failed}

        result["quiet"] = series("alone")
        t_open = time.monotonic()
        failed = {}
        deadline = t_open + 60
        for _ in range(upgraded_n):
            try:
                sock, _ = U.raw_ws_connect(s, timeout=max(0.1, min(5.0, deadline - time.monotonic())))
                idle_up.append(sock)
            except Exception as e:
                why = "upgrade: " + describe(e, limit=5.0)
                failed[why] = failed.get(why, 0) + 1
            if time.monotonic() > deadline:
                break
        for _ in range(tcp_n):
            try:
                idle_tcp.append(socket.create_connection(("127.0.0.1", s.ws_port), timeout=5))
            except Exception as e:
                why = "TCP connect: " + describe(e, limit=5.0)
                failed[why] = failed.get(why, 0) + 1
            if time.monotonic() > deadline:
                break
        result["opened_s"] = time.monotonic() - t_open
        result["open_failed"] = failed
        result["upgraded"], result["tcp"] = len(idle_up), len(idle_tcp)
        log("hello: %d upgraded and %d TCP connections idle after %.1f s%s" % (
            len(idle_up), len(idle_tcp), result["opened_s"],
            "; failed: %s" % failed if failed else ""))
        result["idle"] = series("with idle ones")
        result["idle_span_s"] = time.monotonic() - t_open
        result["closed_during"] = [sum(map(peer_closed, idle_up)), sum(map(peer_closed, idle_tcp))]
        if not args.quick:
            time.sleep(max(0.0, t_open + 12.0 - time.monotonic()))
            result["closed_12s"] = [sum(map(peer_closed, idle_up)),
                                    sum(map(peer_closed, idle_tcp))]
            log("hello: 12 s after they opened, the server had closed %d of %d upgraded and %d "
                "of %d TCP connections" % (result["closed_12s"][0], len(idle_up),
                                           result["closed_12s"][1], len(idle_tcp)))
    except HarnessError:
        raise
    except Exception as e:
        result["error"] = describe(e)
        log("hello: %s" % result["error"])
    finally:
        for sock in idle_up + idle_tcp:
            sock.close()
        result["problem"] = sup.check("the hello measure")
        result["events"] = list(sup.events)
        sup.close()
    return result


# ---- the report -----------------------------------------------------------------------------

def verdict(ok):
    return "not measured" if ok is None else ("met" if ok else "NOT met")


def targets(mem, fps, hel):
    """[(key, target text, measured text, verdict)]"""
    out = []
    if mem:
        n = len(mem["events"])
        crashes = [e for e in mem["events"] if e["what"] == "crash"]
        out.append(("crashes", "the server neither dies nor stops answering during the sweep",
                    "%d crashes, %d hangs" % (len(crashes), n - len(crashes)), verdict(n == 0)))
        r = mem.get("retained")
        out.append(("retained", "VmRSS %s s after the sweep within %.0f%% of the start" % (
            B.fmt(mem["settle_s"], 2), 100 * TARGET_RETAINED),
            "%s -> %s (%+.0f%%)%s" % (mb(mem["final_start_rss"]), mb(mem["final_rss"]), 100 * r,
                                      "" if mem["final_pid"] == mem["first_pid"] else
                                      ", of the process restarted last") if r is not None
            else "n/a", verdict(None if r is None else r <= TARGET_RETAINED)))
        out.append(("peak", "peak VmRSS over the sweep (no target)", mb(mem["peak_kb"]), "-"))
    if fps:
        ratio = fps.get("ratio")
        by = {p["name"]: p for p in fps["phases"]}
        out.append(("fps", "frames/s under the flood at least %.0f%% of quiet" % (
            100 * TARGET_FPS_RATIO),
            "%s of %s frames/s (%s)" % (B.fmt(by["flood"]["fps"]), B.fmt(by["quiet"]["fps"]),
                                        B.fmt(ratio, 2)) if ratio is not None else "n/a",
            verdict(None if ratio is None else ratio >= TARGET_FPS_RATIO)))
    if hel and "idle" in hel:
        got, failed = hel["idle"]["ms"], hel["idle"]["failed"]
        worst = max(got) if got else None
        out.append(("hello", "every hello answered within %.0f ms while %s connections idle" % (
            TARGET_HELLO_MS, "{:,}".format(hel["upgraded_n"] + hel["tcp_n"])),
            "%d of %d answered, median %s ms, max %s ms" % (
                len(got), hel["tries"], B.fmt(B.median(got)), B.fmt(worst)),
            verdict(bool(got) and not failed and worst <= TARGET_HELLO_MS)))
    elif hel:
        out.append(("hello", "every hello answered within %.0f ms while idle connections wait"
                    % TARGET_HELLO_MS, hel.get("error", "n/a"), "NOT met"))
    return out


def report_body(info, mem, fps, hel, h, baseline_data=None):
    """The run as Markdown; `h` is the heading prefix of its subsections ("###" or "####")."""
    L = []
    if info["quick"]:
        L.append("**A `--quick` smoke run: smaller inputs and shorter windows; these are not "
                 "the benchmark's numbers.**")
        L.append("")
    L.append(
        "Written by `bench/hostile_bench.py`, run as `%s` from the repository root on %s: %s, "
        "%d cores, %s; GL: %s. The binary: `%s` (modified %s%s). Source tree (this script) at "
        "%s. The script "
        "starts its own `glint serve` with the default limits (a copy of the binary, free "
        "loopback ports, a fresh data folder) for each of the three measures and drives it "
        "from one Python process (websockets %s, http.client, raw sockets) on the same %d "
        "cores. 1-minute load average %.2f at the start and %.2f at the end; the run took "
        "%.0f s." % (info["command"], info["date"], info["cpu"], info["cores"], info["os"],
                     info.get("renderer") or "unknown", info["binary"], info["binary_mtime"],
                     ", built from %s" % info["binary_from"] if info.get("binary_from") else "",
                     info["git"] or "unknown", websockets.__version__, info["cores"],
                     info["load0"], info["load1"], info["elapsed"]))
    L.append("")
    L.append("%s Targets" % h)
    L.append("")
    rows = targets(mem, fps, hel)
    base = (baseline_data or {}).get("targets", {})
    if base:
        L.append("| target | measured | verdict | baseline at %s |" % baseline_data.get("git"))
        L.append("|---|---|---|---|")
    else:
        L.append("| target | measured | verdict |")
        L.append("|---|---|---|")
    for key, text, measured, v in rows:
        cells = [text, measured, v]
        if base:
            b = base.get(key)
            cells.append("%s (%s)" % (b[0], b[1]) if b else "n/a")
        L.append("| %s |" % " | ".join(md(c) for c in cells))
    L.append("")
    if mem:
        L.append("%s 1. Memory over a bad-input sweep" % h)
        L.append("")
        L.append(
            "One server for the whole sweep (open files limit %s). After a warm-up (a 512x512 "
            "still and one WebSocket frame of `%s`, so that the renderer's own memory is in "
            "the start) its VmRSS was %s. Each step below ran with the time limit shown; after "
            "each, the script checked that the server still answered `GET /api/config` and a "
            "WebSocket hello within 5 s (asked again every 0.5 s for up to 10 s while it "
            "refused, so that a step's last connections have time to close). A server that "
            "had died or stopped answering was "
            "counted, restarted on the same data folder and warmed up again (its start VmRSS "
            "noted), and the sweep went on. The bad bodies go to `%s`. *RSS after* is VmRSS "
            "once the step and the check were done; *VmHWM* is the process's high-water mark "
            "so far (it starts again after a restart); a thread read both every 50 ms. Every "
            "document a step creates is deleted by that step, so what stays at the end is "
            "what the server keeps for nothing." % (
                mem.get("nofile") or "unknown", HEALTH_DOC, mb(mem["start_rss"]), BAD_DOC))
        L.append("")
        L.append("| step | input | answer | time | limit | server after | RSS after | VmHWM |")
        L.append("|---|---|---|---:|---:|---|---:|---:|")
        for row in mem["rows"]:
            cases = row["cases"]
            if len(cases) > 1 and len({c["answer"] for c in cases}) == 1 and not any(
                    c["problem"] for c in cases):
                cases = [{"label": "each of: " + "; ".join(c["label"] for c in cases),
                          "answer": cases[0]["answer"], "problem": None,
                          "ms": max(c["ms"] for c in cases), "max": True,
                          "limit_s": cases[0]["limit_s"]}]
            for i, c in enumerate(cases):
                L.append("| %s | %s | %s | %s | %s s | %s | %s | %s |" % (
                    md(row["step"]) if i == 0 else "", md(c["label"]), md(c["answer"]),
                    "%s%s ms" % ("at most " if c.get("max") else "", B.fmt(c["ms"])),
                    B.fmt(c["limit_s"], 2),
                    md(c["problem"]) if c["problem"] else "answering",
                    mb(row["rss"]) if i == len(cases) - 1 else "",
                    mb(row["hwm"]) if i == len(cases) - 1 else ""))
        L.append("")
        crashes = [e for e in mem["events"] if e["what"] == "crash"]
        hangs = [e for e in mem["events"] if e["what"] == "hang"]
        L.append(
            "Over %.0f s: %d crashes and %d hangs (the server was restarted %d times); peak "
            "VmRSS (the largest VmHWM of any of its processes) %s; %s s after the last step, "
            "VmRSS %s against %s at the start of %s%s." % (
                mem["seconds"], len(crashes), len(hangs), mem["restarts"], mb(mem["peak_kb"]),
                B.fmt(mem["settle_s"], 2), mb(mem["final_rss"]), mb(mem["final_start_rss"]),
                "the same process" if mem["final_pid"] == mem["first_pid"]
                else "the process that was running then (restarted after an earlier step)",
                " (%+.0f%%)" % (100 * mem["retained"]) if mem.get("retained") is not None
                else ""))
        growth, prev = [], (mem["first_pid"], mem["start_rss"])
        for row in mem["rows"]:
            if row.get("rss") is None:
                prev = (None, None)
                continue
            if prev[0] == row["pid"] and prev[1] is not None:
                growth.append((row["rss"] - prev[1], row["step"]))
            prev = (row["pid"], row["rss"])
        growth = sorted((g for g in growth if g[0] > 0), reverse=True)[:3]
        if growth:
            L.append("")
            L.append("VmRSS grew most over these steps (from the end of the step before, in the "
                     "same process): %s." % "; ".join(
                         "%s, +%s" % (md(step), mb(kb)) for kb, step in growth))
        answers = [c["answer"] for row in mem["rows"] for c in row["cases"]]
        fives = [a for a in answers if re.match(r"5\d\d( [a-z][a-z-]*| \(.*\))$", a)]
        if fives:
            L.append("")
            L.append("%d of the %d inputs were answered with a 5xx status (a server error, "
                     "not a client's): %s." % (len(fives), len(answers), ", ".join(
                         "%s x %d" % (a, fives.count(a)) for a in sorted(set(fives)))))
        if mem["events"]:
            L.append("")
            L.append("| # | after | what | how | the log's last word |")
            L.append("|---:|---|---|---|---|")
            for i, e in enumerate(mem["events"], 1):
                L.append("| %d | %s | %s | %s | `%s` |" % (i, md(e["step"]), e["what"],
                                                          md(e["status"]),
                                                          md(e["log"]).replace("`", "'")))
        L.append("")
    if fps:
        by = {p["name"]: p for p in fps["phases"]}
        L.append("%s 2. Frames of a normal client while another token floods stills" % h)
        L.append("")
        L.append(
            "Client A (the view token of `%s`) asks for its %dx%d model view and then sends a "
            "`view` with a new light (a sweep of 140 degrees of azimuth every 2.5 s) and a new "
            "camera (yaw and pitch swinging) each time the previous view's frame has arrived: "
            "one frame in flight, as fast as the server answers, for %s s. *Flood*: meanwhile "
            "two threads, each on its own keep-alive connection, loop `GET /api/docs/%s/render"
            "?size=%s` (its default format) with the view token of `%s`. *Stills* counts those "
            "answered 200 within the window; *other CPU* is what processes other than the "
            "server and this script used (from /proc/stat)." % (
                FPS_DOC, fps["size"], fps["size"], B.fmt(fps["seconds"], 2), FLOOD_DOC,
                fps["still"], FLOOD_DOC))
        L.append("")
        if fps.get("error"):
            L.append("The measure ended early: %s." % md(fps["error"]))
            L.append("")
        L.append("| phase | frames | frames/s | gap p50 ms | gap max ms | stills (median ms) "
                 "| server CPU | client CPU | other CPU |")
        L.append("|---|---:|---:|---:|---:|---|---:|---:|---:|")
        for p in fps["phases"]:
            L.append("| %s | %d | %s | %s | %s | %s | %.0f%% | %.0f%% | %.0f%% |" % (
                p["name"], p["frames"], B.fmt(p["fps"]), B.fmt(p["gap_p50"]),
                B.fmt(p["gap_max"]),
                "%d (%s)%s" % (p["stills"], B.fmt(p["still_ms"]),
                               ", errors: %s" % md(", ".join(p["still_errors"]))
                               if p["still_errors"] else "") if p["name"] == "flood" else "-",
                p["cpu"]["server"], p["cpu"]["client"], p["cpu"]["other"]))
        L.append("")
        if fps.get("ratio") is not None:
            L.append("Under the flood A got %s of its quiet frame rate; the flood's %d stills "
                     "of %s took %s ms each at the median (%s KB)." % (
                         B.fmt(fps["ratio"], 2), by["flood"]["stills"], fps["still"],
                         B.fmt(by["flood"]["still_ms"]),
                         B.fmt((by["flood"]["still_bytes"] or 0) / 1000)))
        if fps["events"]:
            L.append("The server %s during this measure: %s." % (
                "died" if any(e["what"] == "crash" for e in fps["events"]) else "hung",
                "; ".join("%s (%s)" % (e["status"], md(e["log"])) for e in fps["events"])))
        L.append("")
    if hel:
        L.append("%s 3. Hello while %s connections idle" % (
            h, "{:,}".format(hel["upgraded_n"] + hel["tcp_n"])))
        L.append("")
        L.append(
            "A legitimate client by hand: TCP connect to the WebSocket port, the upgrade, "
            "`hello` with the view token of `%s`, and the time until its `welcome` has arrived "
            "(%d tries, 100 ms apart, 10 s limit each): first alone, then right after opening "
            "%d connections that completed the upgrade and never send hello and %d raw TCP "
            "connections that never send a byte, all held open during the tries." % (
                HEALTH_DOC, hel["tries"], hel["upgraded_n"], hel["tcp_n"]))
        L.append("")
        L.append("| while | answered | median ms | max ms | failures |")
        L.append("|---|---:|---:|---:|---|")
        for key, label in (("quiet", "nothing else"),
                           ("idle", "%d upgraded + %d TCP idle" % (hel["upgraded_n"],
                                                                   hel["tcp_n"]))):
            if key in hel:
                got, failed = hel[key]["ms"], hel[key]["failed"]
                L.append("| %s | %d of %d | %s | %s | %s |" % (
                    label, len(got), hel["tries"], B.fmt(B.median(got)),
                    B.fmt(max(got) if got else None),
                    md("; ".join(sorted(set(failed)))) if failed else "none"))
        L.append("")
        notes = []
        if "opened_s" in hel:
            notes.append("Opening the idle connections took %s s (%d upgraded, %d TCP%s); the "
                         "tries ended %s s after the first opened, when the server had closed %d "
                         "of the upgraded and %d of the TCP ones" % (
                             B.fmt(hel["opened_s"], 2), hel["upgraded"], hel["tcp"],
                             "".join("; %d %s" % (n, why) for why, n in
                                     hel["open_failed"].items()),
                             B.fmt(hel["idle_span_s"], 2), hel["closed_during"][0],
                             hel["closed_during"][1]))
        if "closed_12s" in hel:
            notes.append("12 s after they opened (the hello deadline is 10 s) it had closed %d "
                         "of %d upgraded and %d of %d TCP connections" % (
                             hel["closed_12s"][0], hel["upgraded"], hel["closed_12s"][1],
                             hel["tcp"]))
        if hel.get("error"):
            notes.append("the measure ended early: %s" % md(hel["error"]))
        if hel["events"]:
            notes.append("the server %s" % "; ".join(
                "%s: %s (%s)" % (e["what"], e["status"], md(e["log"])) for e in hel["events"]))
        if notes:
            L.append(". ".join(n[0].upper() + n[1:] for n in notes) + ".")
            L.append("")
    return "\n".join(L).rstrip("\n") + "\n"


def baseline_summary(info, mem, fps, hel):
    return {"git": info.get("binary_from") or info["git"], "date": info["date"],
            "binary": info["binary"],
            "targets": {key: [measured, v] for key, _, measured, v in targets(mem, fps, hel)}}


def read_section(path):
    try:
        with open(path, encoding="utf-8") as f:
            doc = f.read()
    except FileNotFoundError:
        return ""
    begin, end = "<!-- BEGIN %s -->" % SECTION, "<!-- END %s -->" % SECTION
    b = doc.find(begin)
    e = doc.find(end, b) if b >= 0 else -1
    return doc[b + len(begin):e] if b >= 0 and e >= 0 else ""


def old_baseline(path):
    """(the baseline block with its markers, its data) from the section now in `path`."""
    section = read_section(path)
    b = section.find(BASELINE_BEGIN)
    e = section.find(BASELINE_END, b) if b >= 0 else -1
    if b < 0 or e < 0:
        return None, None
    block = section[b:e + len(BASELINE_END)]
    data = None
    m = re.search(re.escape(BASELINE_DATA) + r"(\{.*?\}) -->", block, re.S)
    if m:
        try:
            data = json.loads(m.group(1))
        except ValueError:
            data = None
    return block, data


TITLE = "## Server under hostile clients: memory over bad input, frames under a flood, hello " \
        "under idle connections"


def section_text(info, mem, fps, hel, as_baseline, old_block, old_data):
    L = [TITLE, ""]
    if as_baseline:
        L.append(
            "Only the baseline so far: the numbers below are of the server before the fixes. "
            "Rerun `python3 bench/hostile_bench.py --glint build/cli/glint --write "
            "docs/performance.md` for the current ones; the run writes them above this block "
            "and keeps the block (and its numbers as a column of the targets table).")
        L.append("")
        L.append(BASELINE_BEGIN)
        L.append("### Baseline: before the fixes, the server of %s" % (
            info.get("binary_from") or info["git"]))
        L.append("")
        L.append(report_body(info, mem, fps, hel, "####").rstrip("\n"))
        L.append("")
        L.append(BASELINE_DATA + json.dumps(baseline_summary(info, mem, fps, hel),
                                            ensure_ascii=True) + " -->")
        L.append(BASELINE_END)
    else:
        L.append(report_body(info, mem, fps, hel, "###", old_data).rstrip("\n"))
        if old_block:
            L.append("")
            L.append(old_block)
    return "\n".join(L) + "\n"


# ---- main -----------------------------------------------------------------------------------

def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--glint", default="build/cli/glint", help="the glint binary")
    parser.add_argument("--write", metavar="MARKDOWN",
                        help="docs/performance.md: rewrite its hostile-bench section")
    parser.add_argument("--as-baseline", action="store_true",
                        help="write this run as the section's 'before' block, which later runs "
                             "keep")
    parser.add_argument("--binary-from", metavar="COMMIT",
                        help="the commit the binary was built from, when that is not the source "
                             "tree's HEAD (a baseline binary built earlier); named in the section")
    parser.add_argument("--json", metavar="PATH", help="also write the raw results as JSON")
    parser.add_argument("--quick", action="store_true", help="a small version (smoke test)")
    parser.add_argument("--only", choices=("memory", "fps", "hello"), action="append",
                        help="run only this measure (may be repeated)")
    args = parser.parse_args()
    if not os.path.isfile(args.glint):
        parser.error("no glint binary at %s" % args.glint)
    # No core files from a crashing server (the kernel may write them into the working folder).
    resource.setrlimit(resource.RLIMIT_CORE, (0, resource.getrlimit(resource.RLIMIT_CORE)[1]))
    # 1,000 idle sockets on this side and as many on the server's (which inherits the limit).
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft != resource.RLIM_INFINITY and soft < 4096 and (hard == resource.RLIM_INFINITY
                                                           or hard >= 4096):
        resource.setrlimit(resource.RLIMIT_NOFILE, (4096, hard))
    started = time.monotonic()
    model, cores = B.cpu_summary()
    glint = os.path.abspath(args.glint)
    info = {"cpu": model, "cores": cores, "os": B.os_summary(), "git": B.git_summary(SOURCE),
            "date": datetime.date.today().isoformat(), "load0": B.loadavg(),
            "command": B.command_line(SOURCE), "quick": args.quick,
            "binary": os.path.relpath(glint, SOURCE) if glint.startswith(SOURCE + os.sep)
            else glint,
            "binary_mtime": datetime.datetime.fromtimestamp(
                os.path.getmtime(glint)).strftime("%Y-%m-%d %H:%M"),
            "binary_from": args.binary_from}
    work = tempfile.mkdtemp(prefix="glint-hostile-bench-")
    binary = os.path.join(work, "glint")  # a copy: the build may replace the binary meanwhile
    shutil.copy2(glint, binary)
    only = set(args.only or ("memory", "fps", "hello"))
    mem = fps = hel = None
    try:
        if "memory" in only:
            mem = measure_memory(binary, args)
        if "fps" in only:
            fps = measure_fps(binary, args)
        if "hello" in only:
            hel = measure_hello(binary, args)
    except HarnessError as e:
        print("hostile_bench: FAILED: %s" % e, file=sys.stderr)
        return 1
    finally:
        shutil.rmtree(work, ignore_errors=True)
    info["renderer"] = next((m["renderer"] for m in (mem, fps, hel) if m and m.get("renderer")),
                            None)
    info["load1"] = B.loadavg()
    info["elapsed"] = time.monotonic() - started
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"info": info, "memory": mem, "fps": fps, "hello": hel}, f, indent=1,
                      default=str)
    old_block, old_data = (old_baseline(args.write) if args.write and not args.as_baseline
                           else (None, None))
    text = section_text(info, mem, fps, hel, args.as_baseline, old_block, old_data)
    if args.write:
        B.write_section(args.write, SECTION, text)
        log("wrote section %s of %s" % (SECTION, args.write))
    else:
        print(text)
    for key, label, measured, v in targets(mem, fps, hel):
        log("target %-9s %-8s %s" % (key, v, measured))
    return 0


if __name__ == "__main__":
    sys.exit(main())
