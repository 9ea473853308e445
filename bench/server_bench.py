#!/usr/bin/python3
"""Server benchmark: what a user of `glint serve` waits for (docs/protocol.md, "The server").

Starts its own `glint serve` (a copy of the binary, free loopback ports, a fresh data folder,
`--ops-per-second 100000 --max-clients 16`) and measures, as a client sees it:

1. op to frame latency: from an op sent over the WebSocket to the first binary frame whose
   header shows a document version >= the op's acknowledged version, received by that client;
   1, 4 and 8 active clients, all on one document or each on its own, at 512x512 and
   1280x1024. Closed loop: each client waits for its frame, thinks 0 to 20 ms, sends the next.
2. frames per second while one client drags the light (a `view` message at 60 Hz for ~5 s),
   with the mean size of a frame;
3. REST still renders (`GET /api/docs/{id}/render`, JPEG and PNG at 512x512) with 1 and 4
   keep-alive clients: requests per second and latency.

Every frame header is checked against the protocol (version, view, format, flags, frame
numbers from 1 without gaps, size, payload magic, server time not in the future); a server
that crashes, stops sending frames or sends a wrong header fails the run with the evidence,
and nothing is written.

Writes the section `server-bench` of docs/performance.md (between its BEGIN and END markers,
or appended) when --markdown is given. Run from the repository root:

    /usr/bin/python3 bench/server_bench.py --glint build/cli/glint --markdown docs/performance.md

--quick runs a tiny subset (a smoke test, well under a minute). Needs Debian's
python3-websockets (10.x) and the standard library only.
"""
import argparse
import asyncio
import datetime
import http.client
import json
import math
import os
import random
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time

import websockets
import websockets.exceptions

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_common  # noqa: E402
from bench_common import (  # noqa: E402
    CpuMeter, arc_light, command_line, cpu_summary, fmt, git_summary, loadavg, median,
    os_summary, percentile, plural)

SECTION = "server-bench"
EXAMPLE = "fig7-trefoil"  # 3 configurations, 60 control points, textured layers
SIZES = ((512, 512), (1280, 1024))
THINK_S = (0.0, 0.020)
WAIT_S = 60.0  # longest wait for an ack or a frame before the run fails

# Targets (fixed before the numbers): p95 of op to frame latency at 512x512.
TARGET_ONE_MS = 60.0
TARGET_FOUR_MS = 100.0

FRAME_HEADER = struct.Struct("<BBBBIQQHH")  # docs/protocol.md, "Binary frames"
assert FRAME_HEADER.size == 28
FORMAT_NAMES = {0: "WebP lossy", 1: "WebP lossless", 2: "JPEG", 3: "PNG"}
FORMAT_MAGIC = {0: b"RIFF", 1: b"RIFF", 2: b"\xff\xd8\xff", 3: b"\x89PNG"}


class BenchError(Exception):
    """The server misbehaved (or could not be driven); the message carries the evidence."""


# ---- statistics and formatting ----------------------------------------------------------------

def kib(n):
    return "%s KB" % fmt(n / 1000.0)


# ---- the server ---------------------------------------------------------------------------------

def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, glint, work):
        self.work = work
        # A copy: the build may replace the binary while the benchmark runs.
        self.binary = os.path.join(work, "glint")
        shutil.copy2(glint, self.binary)
        self.data = os.path.join(work, "data")
        self.log_path = os.path.join(work, "server.log")
        self.proc = None
        self.renderer = None
        self.extra_args = []  # more `glint serve` flags (bench/cluster_bench.py: --store)

    def start(self, timeout=60.0):
        for attempt in range(3):  # a port taken between free_port() and bind: try new ones
            self.port, self.ws_port = free_port(), free_port()
            self.cmd = [self.binary, "serve", "--host", "127.0.0.1", "--port", str(self.port),
                        "--ws-port", str(self.ws_port), "--data", self.data,
                        "--ops-per-second", "100000", "--max-clients", "16", *self.extra_args]
            with open(self.log_path, "wb") as log:
                self.proc = subprocess.Popen(self.cmd, stdout=log, stderr=subprocess.STDOUT,
                                             stdin=subprocess.DEVNULL)
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline:
                if self.proc.poll() is not None:
                    break
                if "studio: " in self.log_text():
                    try:
                        status, _, _ = self.request("GET", "/api/config", timeout=5)
                        if status == 200:
                            for line in self.log_text().splitlines():
                                if line.startswith("glint serve: renderer "):
                                    self.renderer = line[len("glint serve: renderer "):].strip()
                            with open(os.path.join(self.data, "owner-token")) as f:
                                self.owner = f.read().strip()
                            return
                    except (OSError, http.client.HTTPException):
                        pass
                time.sleep(0.1)
            if self.proc.poll() is None:
                self.stop()
                raise BenchError("glint serve did not answer GET /api/config within %.0f s: %s\n"
                                 "log:\n%s" % (timeout, " ".join(self.cmd), self.log_tail()))
            if "Address already in use" not in self.log_text() or attempt == 2:
                raise BenchError("glint serve exited with %s at start-up: %s\nlog:\n%s" % (
                    self.proc.returncode, " ".join(self.cmd), self.log_tail()))

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def check_alive(self, when):
        if not self.alive():
            raise BenchError("glint serve died %s (exit status %s); log:\n%s"
                             % (when, self.proc.returncode, self.log_tail()))

    def stop(self):
        if self.proc is None or self.proc.poll() is not None:
            return self.proc.returncode if self.proc else None
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(10)
            return None

    def log_text(self):
        try:
            with open(self.log_path, "rb") as f:
                return f.read().decode("utf-8", "replace")
        except OSError:
            return ""

    def log_tail(self, lines=30):
        return "\n".join(self.log_text().splitlines()[-lines:])

    @property
    def ws_url(self):
        return "ws://127.0.0.1:%d/ws" % self.ws_port

    def request(self, method, path, body=None, token=None, timeout=60):
        headers = {}
        if body is not None:
            body = json.dumps(body).encode()
            headers["Content-Type"] = "application/json"
        if token:
            headers["Authorization"] = "Bearer " + token
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            conn.request(method, path, body=body, headers=headers)
            resp = conn.getresponse()
            return resp.status, dict(resp.getheaders()), resp.read()
        finally:
            conn.close()

    def json(self, method, path, body=None, token=None, expect=200):
        status, _, data = self.request(method, path, body, token)
        if status != expect:
            raise BenchError("%s %s answered %d, expected %d: %s"
                             % (method, path, status, expect, data[:500]))
        return json.loads(data)

    def docs(self):
        listing = self.json("GET", "/api/docs", token=self.owner)
        return {d["id"]: d for d in listing["documents"]}

    def new_doc(self, example, name):
        return self.json("POST", "/api/docs", {"example": example, "name": name}, expect=201)


# ---- WebSocket clients --------------------------------------------------------------------------

class Client:
    """One WebSocket connection; a background task files every message as it arrives and checks
    each frame header."""

    def __init__(self, ws, label):
        self.ws = ws
        self.label = label
        self.frames = []     # parsed headers with arrival times
        self.messages = []   # parsed JSON with arrival time
        self.replies = {}    # seq -> ack or reject
        self.problems = []   # header problems: the server sent something the protocol forbids
        self.expect_size = None
        self.camera = None   # sent with every view when set
        self.seq = 0
        self.closed = False
        self.cond = asyncio.Condition()
        self.reader = asyncio.ensure_future(self._read())

    @classmethod
    async def join(cls, server, doc, token, label):
        try:
            ws = await websockets.connect(server.ws_url, max_size=64 * 1024 * 1024,
                                          ping_interval=None, compression=None, max_queue=None,
                                          open_timeout=20, close_timeout=5)
        except (OSError, websockets.exceptions.WebSocketException, asyncio.TimeoutError) as e:
            raise BenchError("%s: WebSocket connect to %s failed: %r" % (label, server.ws_url, e))
        c = cls(ws, label)
        await c.send({"type": "hello", "protocol": 1, "doc": doc, "token": token, "name": label})
        msg = await c.wait_for(lambda: next((m for m in c.messages
                                             if m.get("type") in ("welcome", "error")), None),
                               20, "welcome")
        if msg["type"] != "welcome":
            raise BenchError("%s: hello to %s answered %s" % (label, doc, msg))
        c.welcome = msg
        return c

    async def _read(self):
        number = 0
        try:
            async for msg in self.ws:
                mono, wall = time.monotonic(), time.time()
                if isinstance(msg, bytes):
                    f = self._check_frame(msg, wall)
                    number += 1
                    if f["number"] != number:
                        self.problem("frame number %d where %d was due" % (f["number"], number))
                        number = f["number"]
                    f["t"], f["wall"] = mono, wall
                    self.frames.append(f)
                else:
                    try:
                        m = json.loads(msg)
                    except ValueError:
                        m = {"type": "<not JSON>", "text": msg[:300]}
                    m["_t"] = mono
                    self.messages.append(m)
                    if m.get("type") in ("ack", "reject") and "seq" in m:
                        self.replies.setdefault(m["seq"], m)
                    if m.get("type") == "error":
                        self.problem("error message: %s" % json.dumps(m)[:300])
                async with self.cond:
                    self.cond.notify_all()
        except websockets.exceptions.ConnectionClosed:
            pass
        except Exception as e:  # keep it for the run to report
            self.problem("reader failed: %r" % e)
        finally:
            self.closed = True
            async with self.cond:
                self.cond.notify_all()

    def problem(self, text):
        if len(self.problems) < 20:
            self.problems.append(text)

    def _check_frame(self, data, wall):
        if len(data) < FRAME_HEADER.size:
            self.problem("binary message of %d bytes, shorter than the 28-byte header" % len(data))
            return {"header_version": None, "view": None, "format": None, "flags": 0,
                    "number": 0, "version": 0, "server_us": 0, "width": 0, "height": 0,
                    "bytes": len(data)}
        hv, view, fmt_, flags, number, version, server_us, w, h = FRAME_HEADER.unpack_from(data)
        f = {"header_version": hv, "view": view, "format": fmt_, "flags": flags, "number": number,
             "version": version, "server_us": server_us, "width": w, "height": h,
             "bytes": len(data)}
        head = "frame %d (%s)" % (number, data[:28].hex())
        if hv != 1:
            self.problem("%s: header version %d" % (head, hv))
        if view not in (0, 1):
            self.problem("%s: view %d" % (head, view))
        if fmt_ not in FORMAT_MAGIC:
            self.problem("%s: format %d" % (head, fmt_))
        elif not data[28:].startswith(FORMAT_MAGIC[fmt_]):
            self.problem("%s: payload starts %r, not %s" % (head, data[28:36], FORMAT_NAMES[fmt_]))
        if flags & ~7:
            self.problem("%s: unknown flag bits 0x%02x" % (head, flags))
        if bool(flags & 1) != (fmt_ == 1):
            self.problem("%s: flags %d with format %s" % (head, flags, FORMAT_NAMES.get(fmt_)))
        # Bits 1-2: the quality ladder's rung; a moving frame may be 1/d of each side, rounded up.
        divisor = ((flags >> 1) & 3) + 1
        if divisor > 1 and flags & 1:
            self.problem("%s: a colour-exact frame at rung 1/%d" % (head, divisor))
        if self.expect_size:
            want = tuple(-(-side // divisor) for side in self.expect_size)
            if (w, h) != want:
                self.problem("%s: %dx%d at rung 1/%d, the view asked %dx%d"
                             % ((head, w, h, divisor) + self.expect_size))
        lag = wall - server_us / 1e6
        if lag < -0.005 or lag > 30:
            self.problem("%s: server time %.6f is %.1f ms from the client's clock at arrival"
                         % (head, server_us / 1e6, 1000 * lag))
        return f

    async def send(self, obj):
        try:
            await self.ws.send(json.dumps(obj))
        except websockets.exceptions.ConnectionClosed as e:
            raise BenchError("%s: the server closed the connection (%s); last messages: %s"
                             % (self.label, e, self.messages[-3:]))

    async def wait_for(self, pred, timeout, what):
        deadline = time.monotonic() + timeout
        async with self.cond:
            while True:
                value = pred()
                if value:
                    return value
                left = deadline - time.monotonic()
                if self.closed:
                    raise BenchError("%s: connection closed (code %s) while waiting for %s; "
                                     "last messages: %s" % (self.label, self.ws.close_code, what,
                                                           self.brief_messages()))
                if left <= 0:
                    raise BenchError("%s: no %s within %.0f s; %d frames so far, last: %s; "
                                     "last messages: %s" % (
                                         self.label, what, timeout, len(self.frames),
                                         self.frames[-1:] and strip_frame(self.frames[-1]),
                                         self.brief_messages()))
                try:
                    await asyncio.wait_for(self.cond.wait(), left)
                except asyncio.TimeoutError:
                    pass

    def brief_messages(self):
        return [{k: v for k, v in m.items() if k not in ("_t", "document")}
                for m in self.messages[-4:]]

    async def view(self, width, height, light=None):
        self.expect_size = (width, height)
        msg = {"type": "view", "views": ["model"], "width": width, "height": height}
        if self.camera is not None:
            msg["camera"] = self.camera
        if light is not None:
            msg["light"] = light
        await self.send(msg)

    async def first_frames(self, width, height, light=None):
        """Asks for the model view, waits for its first frame and its resting colour-exact
        frame, so that a measurement starts with the stream at rest."""
        start = len(self.frames)
        await self.view(width, height, light)
        await self.wait_for(lambda: len(self.frames) > start, WAIT_S, "first frame")
        await self.wait_for(lambda: any(f["flags"] & 1 for f in self.frames[start:]), WAIT_S,
                            "resting colour-exact frame (flag bit 0)")

    async def close(self):
        try:
            await self.ws.close()
        except Exception:
            pass
        try:
            await asyncio.wait_for(self.reader, 5)
        except Exception:
            pass


def strip_frame(f):
    return {k: v for k, v in f.items() if k in ("number", "view", "format", "flags", "version",
                                                "width", "height", "bytes")}


def make_op(kind, rng, i):
    if kind == "set-diffuse":
        h = (i * 0.137) % 1.0
        return {"kind": "set-diffuse", "color": [round(0.2 + 0.6 * abs(math.sin(math.pi * (h + k / 3))), 4)
                                                 for k in range(3)]}
    x, y = round(rng.uniform(0.1, 0.85), 4), round(rng.uniform(0.1, 0.9), 4)
    return {"kind": "brush-stroke", "config": 0, "layer": "color",
            "points": [[x, y], [round(x + 0.05, 4), y]], "radius": 0.05,
            "color": [round(rng.uniform(0.3, 1), 3), round(rng.uniform(0, 0.5), 3), 0.1]}


KINDS = ("set-diffuse", "brush-stroke")


async def op_loop(c, ops, warmup, rng, samples):
    """Closed loop: op, its ack, the first frame showing it; think; again."""
    for i in range(warmup + ops):
        await asyncio.sleep(rng.uniform(*THINK_S))
        kind = KINDS[i % len(KINDS)]
        c.seq += 1
        seq = c.seq
        mark = len(c.frames)
        t0, w0 = time.monotonic(), time.time()
        await c.send({"type": "op", "seq": seq, "op": make_op(kind, rng, i)})
        reply = await c.wait_for(lambda: c.replies.get(seq), WAIT_S, "ack of seq %d" % seq)
        if reply["type"] != "ack":
            raise BenchError("%s: op seq %d (%s) answered %s" % (c.label, seq, kind, reply))
        v = reply["version"]
        f = await c.wait_for(
            lambda: next((f for f in c.frames[mark:] if f["view"] == 0 and f["version"] >= v),
                         None), WAIT_S, "frame showing version %d (op seq %d)" % (v, seq))
        if i >= warmup:
            samples.append({"kind": kind, "ms": 1000 * (f["t"] - t0),
                            "ack_ms": 1000 * (reply["_t"] - t0),
                            "stamp_ms": 1000 * (f["server_us"] / 1e6 - w0),
                            "deliver_ms": 1000 * (f["wall"] - f["server_us"] / 1e6),
                            "frame_before_ack": f["t"] < reply["_t"],
                            "exact": bool(f["flags"] & 1)})


async def latency_cell(server, docs, width, height, ops, warmup, seed, cameras=False):
    """len(docs) clients, client k on docs[k] (all the same id for one document); with
    `cameras`, client k looks from its own camera (yaw 10 k degrees), else all share the
    document's."""
    clients = []
    try:
        for k, (doc_id, token) in enumerate(docs):
            clients.append(await Client.join(server, doc_id, token, "bench-%d" % k))
            if cameras:
                clients[-1].camera = {"yaw": 10.0 * k}
        await asyncio.gather(*(c.first_frames(width, height) for c in clients))
        marks = [len(c.frames) for c in clients]
        samples = []
        meter = CpuMeter(server.proc.pid).start()
        t0 = time.monotonic()
        tasks = [op_loop(c, ops, warmup, random.Random(seed * 100 + k), samples)
                 for k, c in enumerate(clients)]
        await asyncio.gather(*tasks)
        wall = time.monotonic() - t0
        cpu = meter.stop()
        frames = [f for c, m in zip(clients, marks) for f in c.frames[m:]]
        # A frame sent to several clients carries one server stamp: distinct stamps are encodes.
        encodes = len({(f["version"], f["server_us"], f["flags"], f["width"], f["height"])
                       for f in frames})
        problems = [(c.label, p) for c in clients for p in c.problems]
        if problems:
            raise BenchError("frame header problems: %s" % problems[:10])
        return {"samples": samples, "wall": wall, "cpu": cpu, "frames": len(frames),
                "encodes": encodes,
                "ops_sent": len(clients) * (ops + warmup),
                "exact_frames": sum(1 for f in frames if f["flags"] & 1),
                "frame_bytes": sum(f["bytes"] for f in frames) / max(1, len(frames))}
    finally:
        for c in clients:
            await c.close()


async def drag_cell(server, doc_id, token, width, height, seconds, rate=60.0):
    c = await Client.join(server, doc_id, token, "bench-drag")
    try:
        period = 2.5
        await c.first_frames(width, height, arc_light(0, period))
        mark = len(c.frames)
        meter = CpuMeter(server.proc.pid).start()
        t0 = time.monotonic()
        sent = 0
        while True:
            tick = t0 + sent / rate
            now = time.monotonic()
            if tick - t0 >= seconds:
                break
            if tick > now:
                await asyncio.sleep(tick - now)
            sent += 1
            await c.view(width, height, arc_light(sent / rate, period))
            last_sent = time.monotonic()
        t_end = t0 + seconds
        await asyncio.sleep(max(0.0, t_end - time.monotonic()))
        cpu = meter.stop()
        window = [f for f in c.frames[mark:] if t0 <= f["t"] <= t_end]
        # After the last view message the stream rests: one colour-exact frame ~250 ms later.
        rest = await c.wait_for(lambda: next((f for f in c.frames[mark:]
                                              if f["flags"] & 1 and f["t"] > last_sent), None),
                                WAIT_S, "resting frame after the drag")
        if c.problems:
            raise BenchError("frame header problems: %s" % c.problems[:10])
        lossy = [f for f in window if not f["flags"] & 1]
        bins = [0] * max(1, int(seconds))  # whole seconds of the drag
        for f in lossy:
            k = int(f["t"] - t0)
            if k < len(bins):
                bins[k] += 1
        gaps = [1000 * (b["t"] - a["t"]) for a, b in zip(window, window[1:])]
        return {"seconds": seconds, "views": sent, "frames": len(window), "lossy": len(lossy),
                "exact_in_window": len(window) - len(lossy),
                "fps": len(lossy) / seconds, "worst_second": min(bins),
                "bytes": sum(f["bytes"] for f in lossy) / max(1, len(lossy)),
                "formats": sorted({FORMAT_NAMES.get(f["format"], "?") for f in lossy}),
                "gap_p50": median(gaps), "gap_p95": percentile(gaps, 95),
                "gap_max": max(gaps) if gaps else float("nan"),
                "deliver_ms": median([1000 * (f["wall"] - f["server_us"] / 1e6) for f in lossy]),
                "rest_ms": 1000 * (rest["t"] - last_sent), "rest_bytes": rest["bytes"],
                "cpu": cpu}
    finally:
        await c.close()


# ---- REST ---------------------------------------------------------------------------------------

def rest_cell(server, doc_id, token, fmt_, clients, seconds, size="512x512"):
    path = "/api/docs/%s/render?size=%s&format=%s" % (doc_id, size, fmt_)
    magic = {"jpeg": b"\xff\xd8\xff", "png": b"\x89PNG"}[fmt_]
    barrier = threading.Barrier(clients + 1)
    results = [dict(lat=[], bytes=0, errors=[], reconnects=0) for _ in range(clients)]
    window = {}

    def worker(k):
        r = results[k]
        conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=60)
        headers = {"Authorization": "Bearer " + token}

        def one():
            conn.request("GET", path, headers=headers)
            resp = conn.getresponse()
            body = resp.read()
            if resp.status != 200 or not body.startswith(magic):
                r["errors"].append("status %d, %d bytes: %r" % (resp.status, len(body), body[:200]))
            if resp.will_close:
                r["reconnects"] += 1
            return len(body)

        try:
            for _ in range(2):  # warm-up: the connection and the renderer's document
                one()
        except (OSError, http.client.HTTPException) as e:
            r["errors"].append("warm-up: %r" % e)
        try:
            barrier.wait(120)
        except threading.BrokenBarrierError:
            r["errors"].append("the other clients did not start")
            return
        while time.monotonic() < window["end"]:
            t = time.monotonic()
            try:
                n = one()
            except (OSError, http.client.HTTPException) as e:
                r["errors"].append(repr(e))
                conn.close()
                continue
            done = time.monotonic()
            if done <= window["end"]:
                r["lat"].append(1000 * (done - t))
                r["bytes"] += n
        conn.close()

    threads = [threading.Thread(target=worker, args=(k,), daemon=True) for k in range(clients)]
    for t in threads:
        t.start()
    meter = CpuMeter(server.proc.pid)
    window["end"] = float("inf")
    try:
        barrier.wait(120)
    except threading.BrokenBarrierError:
        raise BenchError("GET %s: the clients' warm-up requests did not finish within 120 s" % path)
    meter.start()
    window["end"] = time.monotonic() + seconds
    for t in threads:
        t.join(seconds + 120)
    cpu = meter.stop()
    errors = [e for r in results for e in r["errors"]]
    if errors:
        raise BenchError("GET %s: %d failed requests, e.g. %s" % (path, len(errors), errors[:3]))
    lat = [x for r in results for x in r["lat"]]
    return {"format": fmt_, "clients": clients, "seconds": seconds, "requests": len(lat),
            "rps": len(lat) / seconds, "p50": median(lat), "p95": percentile(lat, 95),
            "bytes": sum(r["bytes"] for r in results) / max(1, len(lat)),
            "reconnects": sum(r["reconnects"] for r in results), "cpu": cpu}


# ---- the plan -----------------------------------------------------------------------------------

MODES = ("one", "cams", "own")
MODE_SHORT = {"one": "one", "cams": "one, own cameras", "own": "separate"}
MODE_LONG = {"one": "one document", "cams": "one document, own cameras",
             "own": "separate documents"}


def plan(quick, scale):
    """(width, height, clients, mode, ops per client) for the latency cells; mode "one": every
    client on one document with the same view, "cams": one document, each client its own
    camera, "own": each client on its own document."""
    if quick:
        return [(512, 512, 1, "one", 8), (512, 512, 2, "cams", 6), (512, 512, 2, "own", 6)], 2, \
            [(512, 512, 1.5)], [("jpeg", 1, 1.0), ("png", 1, 1.0)]
    ops = {(512, 1): 150, (512, 4): 100, (512, 8): 80, (1280, 1): 120, (1280, 4): 80,
           (1280, 8): 60}
    cells = []
    for w, h in SIZES:
        for n in (1, 4, 8):
            for mode in MODES:
                if n > 1 or mode != "cams":  # one client: its own camera changes nothing
                    cells.append((w, h, n, mode, max(5, int(round(ops[(w, n)] * scale)))))
    drags = [(w, h, 5.0) for w, h in SIZES]
    rests = [(f, n, 5.0) for f in ("jpeg", "png") for n in (1, 4)]
    return cells, 3, drags, rests


def other_cpu(server, seconds=1.0):
    """The share of one core that processes other than the server and this one used."""
    meter = CpuMeter(server.proc.pid).start()
    time.sleep(seconds)
    return meter.stop()["other"]


def wait_quiet(server, args, log, what):
    """Waits (up to --quiet-wait seconds, and 180 s over the whole run) until other processes
    use less than --max-other-cpu of a core for two seconds in a row; returns the seconds
    waited."""
    t0 = time.monotonic()
    limit = min(args.quiet_wait, args.wait_left)
    calm = 0
    while time.monotonic() - t0 < limit:
        calm = calm + 1 if other_cpu(server) < args.max_other_cpu else 0
        if calm >= 2:
            break
    waited = time.monotonic() - t0
    args.wait_left = max(0.0, args.wait_left - waited)
    if waited > 3:
        log("  waited %.0f s for other processes to calm down before %s%s" % (
            waited, what, "" if calm >= 2 else " (gave up)"))
    return waited


def retake(args, log, what, takes):
    """After a take: True when it should be taken again (other processes were busy)."""
    other = takes[-1]["cpu"]["other"]
    if other <= args.max_other_cpu or len(takes) > args.retries or args.wait_left <= 0:
        return False
    log("  %s: other processes used %.0f%% of a core; measuring again" % (what, other))
    return True


def least_disturbed(takes):
    """The take during which other processes used the least CPU, and how many were retaken."""
    return min(takes, key=lambda t: t["cpu"]["other"]), len(takes) - 1


def measure(server, args, log, what, run):
    """Runs a measurement; when other processes used more than --max-other-cpu of a core during
    it, waits for quiet and runs it again (at most --retries times). Returns the least disturbed
    take and the number of retakes."""
    takes = [run()]
    while retake(args, log, what, takes):
        wait_quiet(server, args, log, what)
        takes.append(run())
    return least_disturbed(takes)


async def measure_async(server, args, log, what, run):
    takes = [await run()]
    while retake(args, log, what, takes):
        wait_quiet(server, args, log, what)  # no client is connected between measurements
        takes.append(await run())
    return least_disturbed(takes)


async def run_ws(server, args, log):
    cells, warmup, drags, _ = plan(args.quick, args.scale)
    docs = server.docs()
    if EXAMPLE not in docs:
        raise BenchError("GET /api/docs has no %s: %s" % (EXAMPLE, sorted(docs)))
    shared = (EXAMPLE, docs[EXAMPLE]["edit_token"])
    most = max([n for _, _, n, mode, _ in cells if mode == "own"] or [0])
    own = []
    for k in range(most):
        created = server.new_doc(EXAMPLE, "bench-%d" % k)
        own.append((created["id"], created["edit_token"]))
    latency = []
    for i, (w, h, n, mode, ops) in enumerate(cells):
        targets = own[:n] if mode == "own" else [shared] * n
        t = time.monotonic()
        what = "latency %dx%d, %s, %s" % (w, h, plural(n, "client"), MODE_LONG[mode])
        cell, redone = await measure_async(
            server, args, log, what,
            lambda: latency_cell(server, targets, w, h, ops, warmup, args.seed + i,
                                 cameras=mode == "cams"))
        server.check_alive("after the latency cell %dx%d, %d clients" % (w, h, n))
        cell.update(width=w, height=h, clients=n, mode=mode, ops=ops, redone=redone)
        latency.append(cell)
        ms = [s["ms"] for s in cell["samples"]]
        log("latency %4dx%-4d %d client(s) %-16s %4d samples: p50 %6.1f  p95 %6.1f  p99 %6.1f ms"
            "  (ack %.1f, stamp %.1f, deliver %.1f; %d frames, %d encodes, %d resting, %d before"
            " their ack;"
            " server CPU %.0f%%, llvmpipe %.0f%%, client %.0f%%, other processes %.0f%%;"
            " busiest other threads %s) %.1f s" % (
                w, h, n, MODE_SHORT[mode], len(ms), median(ms), percentile(ms, 95),
                percentile(ms, 99), median([s["ack_ms"] for s in cell["samples"]]),
                median([s["stamp_ms"] for s in cell["samples"]]),
                median([s["deliver_ms"] for s in cell["samples"]]), cell["frames"],
                cell["encodes"], cell["exact_frames"], sum(s["frame_before_ack"] for s in cell["samples"]),
                cell["cpu"]["server"],
                cell["cpu"]["llvmpipe"], cell["cpu"]["client"], cell["cpu"]["other"],
                ", ".join("+%d %.0f%%" % (d, c) for d, _, c in cell["cpu"]["busiest"]),
                time.monotonic() - t))
    drag = []
    for w, h, seconds in drags:
        d, redone = await measure_async(
            server, args, log, "light drag %dx%d" % (w, h),
            lambda: drag_cell(server, EXAMPLE, docs[EXAMPLE]["view_token"], w, h, seconds))
        server.check_alive("after the light drag at %dx%d" % (w, h))
        d.update(width=w, height=h, redone=redone)
        drag.append(d)
        log("drag    %4dx%-4d %d views, %d frames (%d lossy): %.1f frames/s (worst second %d), "
            "%.0f bytes/frame, "
            "gap p50 %.1f p95 %.1f max %.1f ms, deliver %.1f ms, rest frame after %.0f ms "
            "(server CPU %.0f%%, llvmpipe %.0f%%, client %.0f%%, other %.0f%%; busiest %s)" % (
                w, h, d["views"], d["frames"], d["lossy"], d["fps"], d["worst_second"], d["bytes"],
                d["gap_p50"],
                d["gap_p95"], d["gap_max"], d["deliver_ms"], d["rest_ms"], d["cpu"]["server"],
                d["cpu"]["llvmpipe"], d["cpu"]["client"], d["cpu"]["other"],
                ", ".join("+%d %.0f%%" % (dt, c) for dt, _, c in d["cpu"]["busiest"])))
    return latency, drag


def run_rest(server, args, log):
    _, _, _, rests = plan(args.quick, args.scale)
    docs = server.docs()
    out = []
    for fmt_, n, seconds in rests:
        r, redone = measure(
            server, args, log, "REST %s, %s" % (fmt_, plural(n, "client")),
            lambda: rest_cell(server, EXAMPLE, docs[EXAMPLE]["view_token"], fmt_, n, seconds))
        r["redone"] = redone
        server.check_alive("after REST %s with %d clients" % (fmt_, n))
        out.append(r)
        log("rest    %-4s %d client(s): %d requests, %.1f/s, p50 %.1f p95 %.1f ms, %.0f bytes "
            "(%d reconnects; server CPU %.0f%%, llvmpipe %.0f%%, client %.0f%%, other %.0f%%)" % (
                fmt_, n, r["requests"], r["rps"], r["p50"], r["p95"], r["bytes"], r["reconnects"],
                r["cpu"]["server"], r["cpu"]["llvmpipe"], r["cpu"]["client"], r["cpu"]["other"]))
    return out


# ---- the report ---------------------------------------------------------------------------------

def cell_of(latency, w, n, mode):
    for c in latency:
        if c["width"] == w and c["clients"] == n and c["mode"] == mode:
            return c
    return None


def p95_of(cell):
    return percentile([s["ms"] for s in cell["samples"]], 95) if cell else None


def verdict(value, limit):
    if value is None or math.isnan(value):
        return "not measured"
    return "met" if value < limit else "NOT met"


def report(info, latency, drag, rest, quick):
    L = []
    cpu, cores = info["cpu"], info["cores"]
    L.append("## Server: op to frame latency, frame rate, REST renders")
    L.append("")
    if quick:
        L.append("**A `--quick` smoke run: a tiny subset with few samples; these are not the "
                 "benchmark's numbers.**")
        L.append("")
    commit = (" Source tree at %s." % info["git"]) if info["git"] else ""
    L.append(
        "Written by `bench/server_bench.py`, run as `%s` from the repository root on %s: %s, %d "
        "cores, %s; GL: %s. The script starts its own `glint serve --ops-per-second 100000 "
        "--max-clients 16` (a copy of the binary, free loopback ports, a fresh data folder) and "
        "drives it from one Python process (asyncio, websockets %s; http.client threads for "
        "REST) on the same %d cores, so every number includes the clients' own CPU time.%s "
        "1-minute load average %.2f at the start of the run and %.2f at the end; the run took "
        "%.0f s." % (info["command"], info["date"], cpu, cores, info["os"], info["renderer"],
                     websockets.__version__, cores, commit, info["load0"], info["load1"],
                     info["elapsed"]))
    L.append("")
    measured = latency + drag + rest
    redone = sum(1 for m in measured if m.get("redone"))
    if info["retries"] > 0:
        L.append(
            "The machine is shared. A measurement during which other processes used more than "
            "%s%% of a core (column *other CPU*, from /proc/stat less the server and this "
            "script) was taken again once they had calmed down (at most %s, and at most 3 "
            "minutes of waiting in all): %d of the %d measurements were retaken; the tables show "
            "the least disturbed take." % (
                fmt(info["max_other"]),
                {1: "once", 2: "twice"}.get(info["retries"], "%d times" % info["retries"]),
                redone, len(measured)))
    else:
        L.append("No measurement was retaken when other processes were busy (column *other "
                 "CPU*): `--retries 0`.")
    L.append("")
    # Targets.
    one1, own1 = cell_of(latency, 512, 1, "one"), cell_of(latency, 512, 1, "own")
    one4, cams4, own4 = (cell_of(latency, 512, 4, m) for m in MODES)
    L.append("### Targets")
    L.append("")
    L.append("| target | measured | verdict |")
    L.append("|---|---:|---|")
    for label, cell, limit in (
            ("op to frame p95 < %.0f ms, 512x512, 1 active client" % TARGET_ONE_MS, one1 or own1,
             TARGET_ONE_MS),
            ("the same, a second 1-client run (its own document)", own1 if one1 else None,
             TARGET_ONE_MS),
            ("op to frame p95 < %.0f ms, 512x512, 4 active clients on one document"
             % TARGET_FOUR_MS, one4, TARGET_FOUR_MS),
            ("op to frame p95 < %.0f ms, 512x512, 4 active clients on one document, each with "
             "its own camera" % TARGET_FOUR_MS, cams4, TARGET_FOUR_MS),
            ("op to frame p95 < %.0f ms, 512x512, 4 active clients on separate documents"
             % TARGET_FOUR_MS, own4, TARGET_FOUR_MS)):
        if cell is None and label.startswith("the same"):
            continue
        v = p95_of(cell)
        L.append("| %s | %s | %s |" % (label, "%s ms" % fmt(v) if cell else "not measured",
                                       verdict(v, limit)))
    L.append("")
    # Latency.
    L.append("### Op to frame latency")
    L.append("")
    L.append(
        "Each active client sends `view` (model, the size given, WebP lossy frames: the "
        "server's default) and waits for its first frame and the resting colour-exact one; then, "
        "in its own closed loop, concurrently with the others: think 0 to 20 ms (uniform), send an "
        "op (alternately `set-diffuse` with a new colour and a 2-point `brush-stroke` of radius "
        "0.05 on configuration 0's colour layer), wait for its `ack`, and take the time from "
        "sending the op to the arrival of the first binary frame whose header shows a document "
        "version at or above the acknowledged one. %s is %s (3 configurations, textured layers). "
        "The first %d ops of each client are a warm-up and not counted. Percentiles interpolate "
        "between ranks; with about 100 samples a p99 is close to the largest sample." % (
            "*One document*: every client edits `%s` through the same view; *one, own "
            "cameras*: the same, but client k's view has the camera `{\"yaw\": 10 k}`; "
            "*separate*: client k edits its own copy (`POST /api/docs {\"example\": \"%s\"}`). "
            "The document" % (EXAMPLE, EXAMPLE),
            EXAMPLE, info["warmup"]))
    L.append("")
    L.append("| size | active clients | documents | samples | p50 ms | p95 ms | p99 ms | max ms "
             "| mean ms |")
    L.append("|---|---:|---|---:|---:|---:|---:|---:|---:|")
    for c in latency:
        ms = [x["ms"] for x in c["samples"]]
        L.append("| %dx%d | %d | %s | %d | %s | %s | %s | %s | %s |" % (
            c["width"], c["height"], c["clients"], MODE_SHORT[c["mode"]], len(ms),
            fmt(median(ms)), fmt(percentile(ms, 95)), fmt(percentile(ms, 99)), fmt(max(ms)),
            fmt(sum(ms) / len(ms))))
    L.append("")
    L.append(
        "Where the time goes. *ack*, *stamped* and *delivery* split the median: *ack* is op "
        "sent to `ack` received (decoding, applying, the SQLite commit); *stamped* is op sent to "
        "the frame's server time (the header's, taken after encoding, just before the frame is "
        "queued on the socket: waiting for the frame service and the render thread, drawing, "
        "read-back and encoding, which start before the commit ends, and the commit, before "
        "which no frame of the op is sent); *delivery* is that server time to the frame's "
        "arrival in the client (the socket write, the loopback and the client's own event loop; "
        "one clock, one machine). *ops/s* and *frames/s* (received) count all clients together; "
        "*encodes* are the distinct pictures among those frames (a frame sent to several "
        "clients carries one server stamp), per op (warm-up included); *resting* counts the "
        "colour-exact frames the clients received "
        "during the cell (a stream that rests 250 ms between two ops gets one). CPU is a share "
        "of one core over the cell (%d cores: at most %d%%): the server (*llvmpipe*: the part "
        "spent in Mesa's rasteriser threads), this Python process, and every other process on "
        "the machine." % (cores, 100 * cores))
    L.append("")
    L.append("| size | active clients | documents | ack p50 ms | stamped p50 ms | delivery p50 ms "
             "| ops/s | frames/s | encodes/s | encodes per op | resting | server CPU | llvmpipe "
             "| client CPU | other CPU |")
    L.append("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for c in latency:
        s_ = c["samples"]
        L.append("| %dx%d | %d | %s | %s | %s | %s | %s | %s | %s | %s | %d | %.0f%% | %.0f%% "
                 "| %.0f%% | %.0f%% |" % (
                     c["width"], c["height"], c["clients"], MODE_SHORT[c["mode"]],
                     fmt(median([x["ack_ms"] for x in s_])),
                     fmt(median([x["stamp_ms"] for x in s_])),
                     fmt(median([x["deliver_ms"] for x in s_])), fmt(len(s_) / c["wall"]),
                     fmt(c["frames"] / c["wall"]), fmt(c["encodes"] / c["wall"]),
                     fmt(c["encodes"] / c["ops_sent"], 2),
                     c["exact_frames"], c["cpu"]["server"], c["cpu"]["llvmpipe"],
                     c["cpu"]["client"], c["cpu"]["other"]))
    L.append("")
    L.append("By op kind (p50 / p95 ms):")
    L.append("")
    L.append("| size | active clients | documents | set-diffuse | brush-stroke |")
    L.append("|---|---:|---|---:|---:|")
    for c in latency:
        parts = []
        for kind in KINDS:
            ms = [x["ms"] for x in c["samples"] if x["kind"] == kind]
            parts.append("%s / %s" % (fmt(median(ms)), fmt(percentile(ms, 95))))
        L.append("| %dx%d | %d | %s | %s |" % (c["width"], c["height"], c["clients"],
                                             MODE_SHORT[c["mode"]], " | ".join(parts)))
    L.append("")
    # Drag.
    L.append("### Frames while the light is dragged")
    L.append("")
    L.append(
        "One client (view token) sends a `view` with a new `light` at 60 Hz, a world direction "
        "sweeping 140 degrees of azimuth and back every 2.5 s at 35 degrees elevation, for the "
        "time given. *frames/s* counts the lossy frames that arrived in that time, *worst second* "
        "those of its slowest whole second; *gap* is the time between consecutive frames; bytes are "
        "whole messages (28-byte header included). *rest frame* is the time from the end of the "
        "drag to the arrival of the colour-exact frame (the server waits 250 ms of rest), and "
        "its size.")
    L.append("")
    L.append("| size | seconds | views sent | frames/s | worst second | mean bytes per frame "
             "| gap p50 ms | gap p95 ms | gap max ms | delivery p50 ms | rest frame | server CPU "
             "| llvmpipe | client CPU | other CPU |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for d in drag:
        L.append("| %dx%d | %s | %d | %s | %d | %s (%s) | %s | %s | %s | %s | %s ms, %s | %.0f%% "
                 "| %.0f%% | %.0f%% | %.0f%% |" % (
                     d["width"], d["height"], fmt(d["seconds"]), d["views"], fmt(d["fps"]),
                     d["worst_second"],
                     "%.0f" % d["bytes"], ", ".join(d["formats"]) or "none", fmt(d["gap_p50"]),
                     fmt(d["gap_p95"]), fmt(d["gap_max"]), fmt(d["deliver_ms"]),
                     fmt(d["rest_ms"]), kib(d["rest_bytes"]), d["cpu"]["server"],
                     d["cpu"]["llvmpipe"], d["cpu"]["client"], d["cpu"]["other"]))
    L.append("")
    # REST.
    L.append("### REST still renders")
    L.append("")
    L.append(
        "`GET /api/docs/%s/render?size=512x512&format=F` with its view token as `Authorization: "
        "Bearer`, from 1 or 4 threads, each on its own keep-alive connection, back to back for "
        "the time given (after 2 warm-up requests each)." % EXAMPLE)
    L.append("")
    L.append("| format | clients | seconds | requests | requests/s | p50 ms | p95 ms | mean bytes "
             "| server CPU | llvmpipe | client CPU | other CPU |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rest:
        L.append("| %s | %d | %s | %d | %s | %s | %s | %.0f | %.0f%% | %.0f%% | %.0f%% | %.0f%% |" % (
            r["format"].upper() if r["format"] == "png" else "JPEG", r["clients"],
            fmt(r["seconds"]), r["requests"], fmt(r["rps"]), fmt(r["p50"]), fmt(r["p95"]),
            r["bytes"], r["cpu"]["server"], r["cpu"]["llvmpipe"], r["cpu"]["client"],
            r["cpu"]["other"]))
    L.append("")
    L.append("### What this means")
    L.append("")
    L.extend(meaning(info, latency, drag, rest))
    return "\n".join(L) + "\n"


def meaning(info, latency, drag, rest):
    """Sentences drawn from the numbers of this run (no number here is typed by hand)."""
    out = []
    cores = info["cores"]

    def p50(c):
        return median([s["ms"] for s in c["samples"]])

    def comp(c, key):
        return median([s[key] for s in c["samples"]])

    drag_fps = {d["width"]: d["fps"] for d in drag}
    one1 = cell_of(latency, 512, 1, "one")
    if one1:
        out.append(
            "- **One client.** At 512x512 an op takes %s ms at the median from the client's send "
            "to its frame: %s ms to the ack (apply and commit; the frame service is handed the "
            "applied document before the commit and draws while it runs), %s ms to the frame's "
            "server stamp, so about %s ms "
            "from the ack to the end of encoding (the draw and read-back on the render thread, "
            "then the encode on the frame service's thread), and %s ms of delivery. The server "
            "used %.0f%% of one core and the client %.0f%%, of %d%%%s." % (
                fmt(p50(one1)), fmt(comp(one1, "ack_ms")), fmt(comp(one1, "stamp_ms")),
                fmt(comp(one1, "stamp_ms") - comp(one1, "ack_ms")), fmt(comp(one1, "deliver_ms")),
                one1["cpu"]["server"], one1["cpu"]["client"], 100 * cores,
                ": one editor's loop is a chain of steps that wait for each other, not a full "
                "machine" if one1["cpu"]["server"] + one1["cpu"]["client"] < 60 * cores else
                ": even one editor keeps the machine busy"))

    def eps(c):
        return c["encodes"] / c["wall"]

    def per_op(c):
        return c["encodes"] / c["ops_sent"]

    for w in sorted({c["width"] for c in latency}):
        counts = sorted({c["clients"] for c in latency if c["width"] == w})
        if len(counts) < 2:
            continue
        h = next(c["height"] for c in latency if c["width"] == w)
        rows = []
        for mode in MODES:
            cells = [cell_of(latency, w, k, mode) or (cell_of(latency, w, k, "one")
                                                       if k == 1 and mode == "cams" else None)
                     for k in counts]
            if all(cells):
                rows.append("%s %s" % (MODE_LONG[mode], ", ".join(
                    "%s (%s)" % (fmt(p50(c)), fmt(p95_of(c))) for c in cells)))
        text = "- **%dx%d, more clients.** Median (p95) with %s active clients: %s ms." % (
            w, h, ", ".join(str(k) for k in counts), "; ".join(rows))
        n = counts[-1]
        by = {m: cell_of(latency, w, n, m) for m in MODES}
        sat = by["own"] or by["cams"] or by["one"]
        per_frame = 1000.0 / eps(sat)
        saturated = w in drag_fps and eps(sat) >= 0.75 * drag_fps[w]
        text += " With %d clients on %s %s made %s encodes/s (%s ms each)" % (
            n, MODE_LONG[sat["mode"]], "the server is the queue: it" if saturated else "the server",
            fmt(eps(sat)), fmt(per_frame))
        if w in drag_fps:
            text += ", against %s frames/s for one client dragging the light%s" % (
                fmt(drag_fps[w]), " (there capped by the 60 views a second)"
                if drag_fps[w] >= 0.95 * 60 else "")
        text += (
            ", and a client's op waits behind the frames of the others: roughly %d x %s ms = "
            "%s ms, against a measured mean of %s ms." % (
                n, fmt(per_frame), fmt(n * per_frame),
                fmt(sum(x["ms"] for x in sat["samples"]) / len(sat["samples"]))))
        if by["one"] and (by["cams"] or by["own"]):
            one = by["one"]
            share = one["frames"] / max(1, one["encodes"])
            text += (
                " On one document an op changes every client's view; there, %s, an op cost %s "
                "encodes and each encode reached %s clients%s" % (
                    "all with the same view", fmt(per_op(one), 2), fmt(share, 2),
                    " (identical views share one render and one encode)" if share > 1.5 else
                    " (each view is drawn on its own)"))
            others = []
            if by["cams"]:
                others.append("%s with their own cameras" % fmt(per_op(by["cams"]), 2))
            if by["own"]:
                others.append("%s on separate documents" % fmt(per_op(by["own"]), 2))
            text += ", against %s; the median is %s ms, against %s." % (
                " and ".join(others), fmt(p50(one)), " and ".join(
                    "%s ms (%s)" % (fmt(p50(by[m])), "own cameras" if m == "cams" else "separate")
                    for m in ("cams", "own") if by[m]))
        text += (
            " Server CPU was %.0f%% (llvmpipe %.0f%%) and the clients' %.0f%%, of %d%%; of the "
            "median, %s ms (%.0f%%) passed before the frame's server stamp and %s ms in "
            "delivery." % (sat["cpu"]["server"], sat["cpu"]["llvmpipe"], sat["cpu"]["client"],
                           100 * cores, fmt(comp(sat, "stamp_ms")),
                           100 * comp(sat, "stamp_ms") / max(1e-9, p50(sat)),
                           fmt(comp(sat, "deliver_ms"))))
        out.append(text)
    resting = [c for c in latency if c["exact_frames"]]
    if resting:
        worst = max(resting, key=lambda c: c["exact_frames"] / max(1, c["frames"]))
        out.append(
            "- **Resting frames under load.** When a stream waits more than the 250 ms rest "
            "delay between two ops, the server spends a colour-exact frame (WebP lossless, its "
            "slowest encode) on a picture the next op makes stale: %d of the %d frames of the "
            "%dx%d, %d-client cell on %s, extra work at the moment the server is already the "
            "queue." % (worst["exact_frames"], worst["frames"], worst["width"], worst["height"],
                        worst["clients"], MODE_LONG[worst["mode"]]))
    if drag:
        parts = []
        for d in drag:
            parts.append("%s frames/s at %dx%d (%s bytes a frame, %s)" % (
                fmt(d["fps"]), d["width"], d["height"], "%.0f" % d["bytes"],
                fmt(8 * d["bytes"] * d["fps"] / 1e6, 2) + " Mbit/s"))
        out.append(
            "- **Dragging the light** gives %s from 60 view messages a second%s; views that "
            "arrive while a frame is being made are merged into the next one, not queued. The "
            "frame service works in rounds: it collects every stream that changed, queues their "
            "draws on the render thread and encodes them in turn on its own thread (encoding "
            "one overlaps drawing the next), and only then looks for changes again. A single "
            "stream is one job per round, so its draw and read-back, encode and hand-off run "
            "one after the other: where the server does not keep up, the frame rate is about "
            "one over their sum." % (
                "; ".join(parts),
                "".join(" (at %dx%d the server keeps up with them)" % (d["width"], d["height"])
                        for d in drag if d["fps"] >= 0.95 * d["views"] / d["seconds"])))
    if rest:
        by = {(r["format"], r["clients"]): r for r in rest}
        parts = []
        for f in ("jpeg", "png"):
            a, b = by.get((f, 1)), by.get((f, 4))
            if a and b:
                parts.append("%s %s/s with one client and %s/s with four (p50 %s to %s ms)" % (
                    "JPEG" if f == "jpeg" else "PNG", fmt(a["rps"]), fmt(b["rps"]), fmt(a["p50"]),
                    fmt(b["p50"])))
            elif a:
                parts.append("%s %s/s with one client" % ("JPEG" if f == "jpeg" else "PNG",
                                                          fmt(a["rps"])))
        if parts:
            text = "- **REST renders**: %s." % "; ".join(parts)
            gains = [(f, by[(f, 4)]["rps"] / by[(f, 1)]["rps"]) for f in ("jpeg", "png")
                     if (f, 1) in by and (f, 4) in by]
            if gains:
                text += (
                    " A still's draw runs on the one render thread (shared with the WebSocket "
                    "frames), so only the work outside it can gain from more clients: four "
                    "clients get %s the requests of one." % " and ".join(
                        "%s x (%s)" % (fmt(g, 2), "JPEG" if f == "jpeg" else "PNG")
                        for f, g in gains))
                png = dict(gains).get("png")
                if png is not None and png > 1.3:
                    text += (" PNG gains most: its encode, the larger part of its request, "
                             "runs beside the next draw, not in the render thread's queue.")
                elif png is not None:
                    text += (" PNG gains little: its encode holds the render thread, and every "
                             "frame queued behind it.")
            out.append(text)
    cells = ([("latency %dx%d, %d client%s, %s" % (
                   c["width"], c["height"], c["clients"], "" if c["clients"] == 1 else "s",
                   MODE_LONG[c["mode"]]),
               c["cpu"]["other"]) for c in latency]
             + [("light drag %dx%d" % (d["width"], d["height"]), d["cpu"]["other"]) for d in drag]
             + [("REST %s, %d client%s" % (r["format"].upper(), r["clients"],
                                           "" if r["clients"] == 1 else "s"), r["cpu"]["other"])
                for r in rest])
    busy = [(name, other) for name, other in cells if other > 15]
    if busy:
        name, other = max(busy, key=lambda x: x[1])
        out.append(
            "- **Noise.** Other processes used more than 15%% of a core during %d of the %d "
            "measurements (most: %.0f%% during %s); those numbers are pessimistic." % (
                len(busy), len(cells), other, name))
    else:
        out.append("- **Noise.** No other process used more than 15% of a core during any "
                   "measurement (column *other CPU*).")
    return out


def write_section(path, body):
    bench_common.write_section(path, SECTION, body)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--glint", default="build/cli/glint", help="the glint binary")
    parser.add_argument("--markdown", help="docs/performance.md to rewrite the section of")
    parser.add_argument("--quick", action="store_true", help="a tiny subset (smoke test)")
    parser.add_argument("--scale", type=float, default=1.0, help="multiplies the ops per client")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--keep", action="store_true", help="keep the temporary folder")
    parser.add_argument("--max-other-cpu", type=float, default=15.0,
                        help="percent of one core other processes may use during a measurement "
                             "before it is taken again (default 15)")
    parser.add_argument("--retries", type=int,
                        help="how often a disturbed measurement is taken again (default 2; 0 "
                             "with --quick)")
    parser.add_argument("--quiet-wait", type=float,
                        help="longest wait, in seconds, for other processes to calm down before "
                             "the first measurement and before one is taken again (default 60; "
                             "0 with --quick)")
    args = parser.parse_args()
    if args.retries is None:
        args.retries = 0 if args.quick else 2
    if args.quiet_wait is None:
        args.quiet_wait = 0.0 if args.quick else 60.0
    args.wait_left = 180.0  # seconds of waiting for quiet over the whole run
    if not os.path.isfile(args.glint):
        parser.error("no glint binary at %s" % args.glint)
    source = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    started = time.monotonic()
    model, cores = cpu_summary()
    info = {"cpu": model, "cores": cores, "os": os_summary(), "git": git_summary(source),
            "date": datetime.date.today().isoformat(), "load0": loadavg(),
            "command": command_line(source),
            "warmup": plan(args.quick, args.scale)[1], "max_other": args.max_other_cpu,
            "retries": args.retries}

    def log(text):
        print(text, flush=True)

    work = tempfile.mkdtemp(prefix="glint-server-bench-")
    server = Server(args.glint, work)
    status = 1
    try:
        server.start()
        info["renderer"] = server.renderer or "unknown (no `glint serve: renderer` line)"
        log("glint serve pid %d, ports %d/%d, renderer %s, load %.2f" % (
            server.proc.pid, server.port, server.ws_port, info["renderer"], info["load0"]))
        wait_quiet(server, args, log, "the first measurement")
        latency, drag = asyncio.run(run_ws(server, args, log))
        rest = run_rest(server, args, log)
        server.check_alive("at the end of the run")
        info["load1"] = loadavg()
        info["elapsed"] = time.monotonic() - started
        body = report(info, latency, drag, rest, args.quick)
        if args.markdown:
            write_section(args.markdown, body)
            log("wrote section %s of %s" % (SECTION, args.markdown))
        else:
            print(body)
        status = 0
    except BenchError as e:
        print("server_bench: FAILED: %s" % e, file=sys.stderr)
        print("server log (tail):\n%s" % server.log_tail(), file=sys.stderr)
    finally:
        code = server.stop()
        if status == 0 and code not in (0, None):
            print("server_bench: glint serve exited with %s on SIGTERM; log:\n%s"
                  % (code, server.log_tail()), file=sys.stderr)
            status = 1
        if args.keep:
            print("kept %s" % work)
        else:
            shutil.rmtree(work, ignore_errors=True)
    return status


if __name__ == "__main__":
    sys.exit(main())
