#!/usr/bin/python3
"""Documents-as-actors benchmark (issue 16): what one heavy document costs the others, a cold
open, a restart, memory over many documents, and storage of a big layer, against one or two
`glint serve` binaries (docs/protocol.md, "The server", "WebSocket", "REST").

Every server run is a copy of the binary on free loopback ports with a fresh data folder in
/tmp and the default limits (tests/server/glint_server_util.Server), started from the
repository root as the README does. Six measures:

1. import: a 4000x4000 PNG (made here: gradients plus noise, about as incompressible as a
   photo) into the colour layer of a 1024x1024 document with POST /api/docs/{id}/layers/0/color,
   while a WebSocket client of that document watches its 512x512 model view: the time from the
   request to its answer, until the client has the op and until its frame of that version. The
   data folder (glint.db and its -wal; every file but -shm) before and after, each after a
   checkpoint of our own (PRAGMA wal_checkpoint(TRUNCATE) on a second connection), against the
   layer's compressed size: its texels packed as the store packs them (the largest blob in
   glint.db after the import; a binary without blobs is given the other's), and beside it the
   layer's 8-bit PNG from GET /api/docs/{id}/export.
2. isolation: op-to-frame latency of one client on document B (fig7-trefoil, 512x512 model view,
   a closed loop of set-diffuse and brush-stroke ops) with document A idle, then while a thread
   imports that PNG into A again and again, then idle again. Latency: op sent -> the first
   binary frame whose header's document version >= the ack's version.
3. cold open: a document of 10,000 ops (brush strokes and sketch-fits, through the REST batch
   route) is built once per binary; each round restarts a server on a copy of that data folder
   and times hello -> welcome (the first hello of the process), then a second hello.
4. restart: 100 documents, 5 of them heavy (a 1024x1024 document with the PNG imported and
   2,000 ops), built once per binary; each round starts a server on a copy and times process
   start -> the first successful GET /api/docs/{a light document}, beside the same for a data
   folder that holds only the examples.
5. memory: VmRSS after a warm-up, then 1,000 documents created over REST, each opened with a
   WebSocket hello and closed, then VmRSS again (each read 6 s after the last request: the
   server gives freed heap back every 5 s).
6. four views: 4 clients of fig7-trefoil, each with its own camera at 512x512; one edits (a
   closed loop), and each measures op sent -> its own first frame of that version.

With `--binary` given twice, every measure runs for both binaries, interleaved round by round
(the order alternating), and is printed side by side with the ratio (second / first): compare
binaries only within one run, never across runs, on this shared machine. Heavy setups are
built once per binary in a run (each round starts on a copy) and deleted at its end.

A measure the server refuses (an error status, a reject, a timeout, a dropped connection) is
printed, marked failed and the run goes on. The exit status is 0 whatever the servers did, 2
when the harness itself failed somewhere (a bug of this script: the traceback is printed), 1
when nothing could be run.

    /usr/bin/python3 bench/actor_bench.py --binary /work/baseline/glint-862bdd0 \\
        --label "baseline 862bdd0" --binary build/cli/glint --write docs/performance.md

--quick: 1,000 ops, 10 documents (2 heavy of 200 ops), 100 opens, a 1000x1000 PNG, fewer edits
(the smoke test, under 2 minutes). Needs Debian's python3-websockets (10.x) and the standard
library only.
"""
import argparse
import asyncio
import base64
import datetime
import http.client
import json
import math
import os
import random
import re
import shutil
import socket
import sqlite3
import struct
import subprocess
import sys
import tempfile
import threading
import time
import traceback

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(SOURCE, "tests", "server"))
import bench_common as B  # noqa: E402
import glint_server_util as U  # noqa: E402
import hostile_bench as H  # noqa: E402  (hello by hand, rest_answer, big_request)
import server_bench as S  # noqa: E402  (Client: frame header checks; make_op)

import websockets  # noqa: E402
import websockets.exceptions  # noqa: E402

SECTION = "actor-bench"
TITLE = "## Documents as actors (issue 16)"

EDIT_DOC = "fig7-trefoil"  # 3 configurations, 60 control points, textured layers
VIEW = 512
LAYER = 1024
THINK_S = (0.0, 0.020)
WAIT_S = 60.0

PLANS = {
    "full": {"png": 4000, "import_rounds": 5, "edits": 100, "busy_max_s": 120,
             "cold_ops": 10000, "cold_rounds": 5, "docs": 100, "heavy": 5, "heavy_ops": 2000,
             "restart_rounds": 5, "open_close": 1000, "four_edits": 100, "settle_s": 6.0},
    "quick": {"png": 1000, "import_rounds": 1, "edits": 30, "busy_max_s": 30,
              "cold_ops": 1000, "cold_rounds": 2, "docs": 10, "heavy": 2, "heavy_ops": 200,
              "restart_rounds": 2, "open_close": 100, "four_edits": 30, "settle_s": 6.0},
}

MEASURES = ("import", "isolation", "cold-open", "restart", "memory", "four")


class Refused(Exception):
    """The server refused or failed something: the measure fails, the run goes on."""


# What a server can do to a client: these mark a measure failed. Anything else is a bug here.
SERVER_FAILURES = (Refused, S.BenchError, AssertionError, OSError, http.client.HTTPException,
                   asyncio.TimeoutError, TimeoutError, EOFError,
                   websockets.exceptions.WebSocketException, sqlite3.Error)


def log(text):
    print(text, flush=True)


def md(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def ms(seconds):
    return "n/a" if seconds is None else "%s ms" % B.fmt(1000 * seconds)


def mbytes(n):
    return "n/a" if n is None else "%s MB" % B.fmt(n / 1e6)


def p95(values):
    return B.percentile(values, 95) if values else None


def med(values):
    return B.median(values) if values else None


# ---- servers --------------------------------------------------------------------------------

class Binary:
    def __init__(self, path, label, work):
        self.source = os.path.abspath(path)
        self.label = label
        self.path = os.path.join(work, "glint-%d" % abs(hash((path, label))))
        shutil.copy2(self.source, self.path)  # a copy: the build may replace it meanwhile
        self.mtime = datetime.datetime.fromtimestamp(
            os.path.getmtime(self.source)).strftime("%Y-%m-%d %H:%M")
        self.cache = {}      # heavy setups of this run: name -> (data folder, facts)
        self.renderer = None


def new_ports(s):
    """Two different free ports (free_port() may hand out the same one twice)."""
    s.port = U.free_port()
    s.ws_port = U.free_port()
    while s.ws_port == s.port:
        s.ws_port = U.free_port()


def server_for(binary, data_from=None, extra_args=()):
    """A U.Server of this binary (not started), on a copy of `data_from` when given."""
    U.GLINT = binary.path
    s = U.Server(extra_args=tuple(extra_args))
    new_ports(s)
    if data_from:
        shutil.copytree(data_from, s.data)
    return s


def could_not_listen(s):
    return "cannot listen" in s.log_text()


def start(s, timeout=120, what="glint serve does not start"):
    """s.start(), again on new ports when a port was taken meanwhile; Refused otherwise."""
    for attempt in range(3):
        try:
            return s.start(timeout=timeout)
        except AssertionError as e:
            if attempt < 2 and could_not_listen(s):
                new_ports(s)
                continue
            raise Refused("%s: %s" % (what, str(e)[:1500]))


def serve_options(binary):
    """The options `glint serve --help` of this binary lists."""
    if not hasattr(binary, "serve_help"):
        out = subprocess.run([binary.path, "serve", "--help"], capture_output=True, text=True)
        binary.serve_help = out.stdout + out.stderr
    return binary.serve_help


def started(binary, data_from=None, timeout=120, extra_args=()):
    s = server_for(binary, data_from, extra_args)
    try:
        start(s, timeout)
    except Refused:
        s.cleanup()
        raise
    if binary.renderer is None:
        for line in s.log_text().splitlines():
            if line.startswith("glint serve: renderer "):
                binary.renderer = line[len("glint serve: renderer "):].strip()
    return s


def launch(s):
    """Only the process start of U.Server.start (the caller times what follows)."""
    s.starts += 1
    s.log_path = os.path.join(s.work, "server-%d.log" % s.starts)
    cmd = [U.GLINT, "serve", "--host", "127.0.0.1", "--port", str(s.port), "--ws-port",
           str(s.ws_port), "--data", s.data, *s.extra_args]
    with open(s.log_path, "wb") as logf:
        s.proc = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT,
                                  stdin=subprocess.DEVNULL, preexec_fn=U._die_with_parent)


def keep_data(s, binary, name, facts):
    """Stops the server (SIGTERM: SQLite folds its WAL back in) and keeps its data folder as
    this binary's cached setup `name`."""
    code = s.stop(timeout=60)
    if code != 0:
        raise Refused("glint serve exited with %s on SIGTERM after building %s: %s" % (
            code, name, H.last_words(s.log_text())))
    dest = os.path.join(os.path.dirname(binary.path), "cache-%s-%d" % (name, id(binary)))
    shutil.rmtree(dest, ignore_errors=True)
    shutil.copytree(s.data, dest)
    facts["bytes"] = sum(B.folder_sizes(dest).values())
    binary.cache[name] = (dest, facts)
    return binary.cache[name]


def rest(s, method, path, body=None, token=None, expect=(200,), timeout=120, what=None,
         content_type=None, parse=True):
    """A REST request that must be answered with `expect`: the parsed JSON (or None; the raw
    body when not `parse`)."""
    if content_type:
        status, data = H.big_request(s, method, path, body, token, content_type, timeout)
    else:
        status, _, data = s.request(method, path, body, token, timeout=timeout)
    if status not in expect:
        message = ""
        try:
            message = json.loads(data)["error"]["message"]
        except (ValueError, KeyError, TypeError):
            pass
        raise Refused("%s answered %s%s" % (what or "%s %s" % (method, path.split("?")[0]),
                                            H.rest_answer(status, data),
                                            ": " + message[:300] if message else ""))
    if not parse:
        return data
    try:
        return json.loads(data) if data else None
    except ValueError:
        raise Refused("%s answered %d with a body that is not JSON" % (what or path, status))


def create(s, body, what="POST /api/docs"):
    return rest(s, "POST", "/api/docs", body, expect=(201,), what=what)


def tokens(s, doc):
    entry = s.docs().get(doc)
    if not entry:
        raise Refused("no document %s in GET /api/docs" % doc)
    return entry


def layer_doc(name, side=LAYER):
    """One configuration with fill layers of side x side texels (the JSON is tiny)."""
    n = 24
    return {"v": 1, "name": name, "highlight": {
        "angles": [2 * math.pi * k / n for k in range(n)], "layerSize": side,
        "configs": [{"name": "c0", "key": [0, 0, 1], "points": [{"radius": 0.3}] * n,
                     "color": {"fill": [1, 1, 1]}, "intensity": {"fill": 1}}]}}


def upload(s, doc, token, png, layer="color", timeout=180):
    return rest(s, "POST", "/api/docs/%s/layers/0/%s" % (doc, layer), png, token,
                content_type="image/png", timeout=timeout,
                what="POST /api/docs/{id}/layers/0/%s (%s)" % (layer, mbytes(len(png))))


def small_ops(rng, gen, n, side):
    """n ops valid in any state of a 1-configuration document of 24 control points: four in
    five short brush strokes (1 to 4 points within a few texels of each other, radius 2 to 12
    texels, so that each touches a few 16x16 tiles whatever the layer size), one in five a
    sketch-fit of a closed loop."""
    out = []
    for _ in range(n):
        if rng.random() < 0.2:
            out.append(gen.op("sketch-fit"))
            continue
        op = gen.op("brush-stroke")
        x, y = rng.uniform(0.05, 0.95), rng.uniform(0.05, 0.95)
        step = 8.0 / side
        op["points"] = [[round(min(1, max(0, x + k * step * rng.uniform(-1, 1))), 5),
                         round(min(1, max(0, y + k * step * rng.uniform(-1, 1))), 5)]
                        for k in range(rng.randint(1, 4))]
        op["radius"] = round(rng.uniform(2, 12) / side, 6)
        out.append(op)
    return out


def post_ops(s, doc, token, ops, batch=1000):
    """The ops through POST /api/docs/{id}/ops, `batch` at a time; returns the last version."""
    version = None
    for k in range(0, len(ops), batch):
        got = rest(s, "POST", "/api/docs/%s/ops" % doc, {"ops": ops[k:k + batch]}, token,
                   timeout=600, what="POST /api/docs/{id}/ops (ops %d-%d)" % (
                       k + 1, min(len(ops), k + batch)))
        version = got.get("version")
    return version


def run_async(coro, limit):
    return asyncio.run(asyncio.wait_for(coro, limit))


async def join(s, doc, token, label, camera=None, view=True):
    c = await S.Client.join(s, doc, token, label)
    if camera is not None:
        c.camera = camera
    if view:
        await c.first_frames(VIEW, VIEW)
    return c


def frame_problems(clients):
    problems = [(c.label, p) for c in clients for p in c.problems]
    if problems:
        raise Refused("frames against the protocol: %s" % problems[:5])


async def one_edit(editor, rng, i, watchers=()):
    """op -> ack -> each client's first frame of that version. Returns (t0, ack_s, [s per
    client: the editor first, then the watchers])."""
    kind = S.KINDS[i % len(S.KINDS)]
    editor.seq += 1
    seq = editor.seq
    clients = [editor] + list(watchers)
    marks = [len(c.frames) for c in clients]
    t0 = time.monotonic()
    await editor.send({"type": "op", "seq": seq, "op": S.make_op(kind, rng, i)})
    reply = await editor.wait_for(lambda: editor.replies.get(seq), WAIT_S, "ack of seq %d" % seq)
    if reply["type"] != "ack":
        raise Refused("op seq %d (%s) answered %s" % (seq, kind, U.short(reply, 300)))
    v = reply["version"]

    async def frame_of(c, mark):
        f = await c.wait_for(lambda: next((f for f in c.frames[mark:]
                                           if f["view"] == 0 and f["version"] >= v), None),
                             WAIT_S, "frame showing version %d" % v)
        return f["t"] - t0
    got = await asyncio.gather(*(frame_of(c, m) for c, m in zip(clients, marks)))
    return t0, reply["_t"] - t0, list(got)


# ---- 1. import ------------------------------------------------------------------------------

class RawWatcher(threading.Thread):
    """A WebSocket client by hand, read on a thread of its own, that stamps each message when
    its last byte has arrived, before anything parses it. (websockets 10 hands a 34 MB message
    over about a second after its last byte came: its 64 KiB read limit pauses the transport
    over and over; a client that "has the op" should not wait for that.)"""

    def __init__(self, server, doc, token, name):
        super().__init__(daemon=True)
        self.sock, rest = U.raw_ws_connect(server, timeout=10)
        self.buf = bytearray(rest)
        self.messages = []  # {"t", "opcode", "payload"}, plus "json" or "frame" once parsed
        self.cond = threading.Condition()
        self.closed = None
        self.stopping = False
        self.send({"type": "hello", "protocol": 1, "doc": doc, "token": token, "name": name})
        self.start()
        welcome = self.wait(lambda m: m.get("type") in ("welcome", "error"), 60, "welcome")
        if welcome.get("type") != "welcome":
            self.close()
            raise Refused("hello answered %s" % U.short(welcome, 300))

    def send(self, obj):
        self.sock.sendall(U.ws_frame(json.dumps(obj)))

    def run(self):
        self.sock.settimeout(0.5)
        fragments, frag_op = [], None
        try:
            while not self.stopping:
                try:
                    chunk = self.sock.recv(1 << 20)
                except socket.timeout:
                    continue
                if not chunk:
                    self.closed = "EOF"
                    break
                self.buf += chunk
                t = time.monotonic()
                while len(self.buf) >= 2:
                    fin, opcode, n, pos = self.buf[0] & 0x80, self.buf[0] & 0x0F, \
                        self.buf[1] & 0x7F, 2
                    if n == 126:
                        if len(self.buf) < 4:
                            break
                        n, pos = struct.unpack(">H", self.buf[2:4])[0], 4
                    elif n == 127:
                        if len(self.buf) < 10:
                            break
                        n, pos = struct.unpack(">Q", self.buf[2:10])[0], 10
                    if len(self.buf) < pos + n:
                        break
                    payload = bytes(self.buf[pos:pos + n])
                    del self.buf[:pos + n]
                    if opcode == 9:
                        self.sock.sendall(U.ws_frame(payload, opcode=10))
                    elif opcode == 8:
                        self.closed = "close %s" % (struct.unpack(">H", payload[:2])[0]
                                                    if len(payload) >= 2 else "")
                    elif opcode in (1, 2) and not fin:
                        fragments, frag_op = [payload], opcode
                    elif opcode == 0 and frag_op is not None:
                        fragments.append(payload)
                        if fin:
                            self.add(t, frag_op, b"".join(fragments))
                            fragments, frag_op = [], None
                    elif opcode in (1, 2):
                        self.add(t, opcode, payload)
                if self.closed:
                    break
        except OSError as e:
            self.closed = H.describe(e)
        finally:
            with self.cond:
                self.closed = self.closed or "stopped"
                self.cond.notify_all()

    def add(self, t, opcode, payload):
        with self.cond:
            self.messages.append({"t": t, "opcode": opcode, "payload": payload})
            self.cond.notify_all()

    @staticmethod
    def parsed(m):
        if "json" not in m and "frame" not in m:
            if m["opcode"] == 2:
                m["frame"] = U.parse_frame(m["payload"])
            else:
                try:
                    m["json"] = json.loads(m["payload"])
                except ValueError:
                    m["json"] = {"type": "<not JSON>"}
            m["payload"] = None
        return m

    def wait(self, pred, timeout, what, frames=False):
        """The first message (JSON) or frame header (`frames`) for which pred is true, with its
        arrival time under "t"."""
        deadline = time.monotonic() + timeout
        seen = 0
        with self.cond:
            while True:
                while seen < len(self.messages):
                    m = self.messages[seen]
                    seen += 1
                    if (m["opcode"] == 2) != frames:
                        continue  # parse only the kind asked for
                    m = self.parsed(m)
                    x = m.get("frame") if frames else m.get("json")
                    if x is not None and pred(x):
                        return dict(x, t=m["t"])
                left = deadline - time.monotonic()
                if self.closed and seen >= len(self.messages):
                    raise Refused("the watcher's connection ended (%s) while waiting for %s" % (
                        self.closed, what))
                if left <= 0:
                    raise Refused("the watcher got no %s within %.0f s" % (what, timeout))
                self.cond.wait(min(left, 1.0))

    def close(self):
        self.stopping = True
        try:
            self.sock.sendall(U.ws_frame(struct.pack(">H", 1000), opcode=8))
        except OSError:
            pass
        self.join(5)
        self.sock.close()



def data_state(s):
    """Sizes of the data folder: raw, then after a checkpoint of our own."""
    raw = B.folder_sizes(s.data)
    ck = B.sqlite_checkpoint(os.path.join(s.data, "glint.db"))
    after = B.folder_sizes(s.data)
    db = sum(v for k, v in after.items() if k in ("glint.db", "glint.db-wal"))
    return {"raw": sum(raw.values()), "checkpoint": ck,
            "checkpointed": isinstance(ck, tuple) and ck[0] == 0,
            "total": sum(after.values()), "db": db}


def measure_import(binary, ctx, rnd):
    png = ctx.png()
    s = started(binary)
    try:
        a = create(s, {"document": layer_doc("import-a")})

        c = RawWatcher(s, a["id"], a["view_token"], "watcher")
        try:
            c.send({"type": "view", "views": ["model"], "width": VIEW, "height": VIEW})
            c.wait(lambda f: f["flags"] & 1, WAIT_S, "the resting frame", frames=True)
            before = data_state(s)
            t0 = time.monotonic()
            answer = upload(s, a["id"], a["edit_token"], png)
            t_answer = time.monotonic() - t0
            v = answer["version"]
            # The frame first: parsing the op's JSON (34 MB for 1024x1024) holds the GIL and
            # would delay the reader's stamp of a frame that comes meanwhile.
            t_frame = c.wait(lambda f: f["version"] >= v, WAIT_S, "a frame of version %d" % v,
                             frames=True)["t"] - t0
            t_op = c.wait(lambda m: m.get("type") == "op" and m.get("version") == v, WAIT_S,
                          "the op of version %d" % v)["t"] - t0
        finally:
            c.close()
        time.sleep(0.5)
        after = data_state(s)
        export = rest(s, "GET", "/api/docs/%s/export" % a["id"], token=a["view_token"],
                      what="GET /api/docs/{id}/export")
        layer_png = None
        for name, data in (export.get("images") or {}).items():
            if name == "configs/0/color.png":
                layer_png = len(base64.b64decode(data))
        growth = after["total"] - before["total"]
        blob = B.largest_blob(os.path.join(s.data, "glint.db"))
        if blob:
            LAYER_BLOB_BYTES[ctx.plan["png"]] = max(blob, LAYER_BLOB_BYTES.get(ctx.plan["png"], 0))
        r = {"answer_s": t_answer, "op_s": t_op, "frame_s": t_frame,
             "end_s": max(t_answer, t_op), "png_bytes": len(png),
             "png_side": ctx.plan["png"], "answer": answer, "before": before, "after": after,
             "growth": growth, "growth_db": after["db"] - before["db"],
             "growth_raw": after["raw"] - before["raw"], "layer_png": layer_png,
             "growth_ratio": growth / layer_png if layer_png else None}
        log("    answer %s, op at the client %s, its frame %s; data folder +%s (db +%s, "
            "raw +%s), layer PNG %s: %sx" % (
                ms(t_answer), ms(t_op), ms(t_frame), mbytes(growth), mbytes(r["growth_db"]),
                mbytes(r["growth_raw"]), mbytes(layer_png), B.fmt(r["growth_ratio"])))
        return r
    finally:
        s.cleanup()


# The layer as a store with blobs packs it (shuffle + zstd, the largest blob after an import),
# by PNG side: the denominator of the storage target, the same for every binary of a run
# (a binary without blobs borrows it from one with them).
LAYER_BLOB_BYTES = {}


def summary_import(rounds):
    layer_blob = LAYER_BLOB_BYTES.get(rounds[0]["png_side"])
    growth = med([r["growth"] for r in rounds])
    return {"layer_blob": layer_blob,
            "growth_over_blob": growth / layer_blob if layer_blob else None,
            "end_s": med([r["end_s"] for r in rounds]),
            "answer_s": med([r["answer_s"] for r in rounds]),
            "op_s": med([r["op_s"] for r in rounds]),
            "frame_s": med([r["frame_s"] for r in rounds]),
            "growth": med([r["growth"] for r in rounds]),
            "growth_db": med([r["growth_db"] for r in rounds]),
            "growth_raw": med([r["growth_raw"] for r in rounds]),
            "layer_png": med([r["layer_png"] for r in rounds if r["layer_png"]]),
            "growth_ratio": med([r["growth_ratio"] for r in rounds if r["growth_ratio"]]),
            "png_bytes": rounds[0]["png_bytes"], "png_side": rounds[0]["png_side"],
            "checkpointed": all(r["before"]["checkpointed"] and r["after"]["checkpointed"]
                                for r in rounds),
            "rounds": len(rounds)}


# ---- 2. isolation ---------------------------------------------------------------------------

class Importer(threading.Thread):
    """Uploads the PNG into document A again and again until stopped; keeps each upload's
    [sent, answered] interval."""

    def __init__(self, s, doc, token, png):
        super().__init__(daemon=True)
        self.s, self.doc, self.token, self.png = s, doc, token, png
        self.stop = threading.Event()
        self.first = threading.Event()
        self.intervals, self.errors = [], []
        self.current = None

    def run(self):
        while not self.stop.is_set():
            t0 = time.monotonic()
            self.current = t0
            self.first.set()
            try:
                upload(self.s, self.doc, self.token, self.png)
                self.intervals.append((t0, time.monotonic()))
            except SERVER_FAILURES as e:
                self.errors.append(H.describe(e) if not isinstance(e, Refused) else str(e))
                if len(self.errors) >= 3:
                    break
                time.sleep(0.5)
            finally:
                self.current = None

    def importing(self, t):
        return any(a <= t <= b for a, b in self.intervals) or (
            self.current is not None and t >= self.current)


def measure_isolation(binary, ctx, rnd):
    png = ctx.png()
    n = ctx.plan["edits"]
    s = started(binary)
    try:
        a = create(s, {"document": layer_doc("isolation-a")})
        b = tokens(s, EDIT_DOC)
        importer = Importer(s, a["id"], a["edit_token"], png)

        async def go():
            c = await join(s, EDIT_DOC, b["edit_token"], "editor-b")
            rng = random.Random(16 + rnd)
            phases = {}
            i = 0
            try:
                for _ in range(5):  # warm-up
                    await one_edit(c, rng, i)
                    i += 1
                for phase in ("quiet", "busy", "quiet again"):
                    samples = []
                    meter = B.CpuMeter(s.pid).start()
                    t_phase = time.monotonic()
                    if phase == "quiet again":
                        await asyncio.sleep(1.0)
                    if phase == "busy":
                        importer.start()
                        await asyncio.to_thread(importer.first.wait, 30)
                        await asyncio.sleep(0.2)  # the upload's body is on its way
                    while True:
                        await asyncio.sleep(rng.uniform(*THINK_S))
                        t0, ack, (dt,) = await one_edit(c, rng, i)
                        i += 1
                        if phase != "busy":
                            samples.append(dt)
                            if len(samples) >= (n if phase == "quiet" else max(10, n // 2)):
                                break
                        else:
                            if importer.importing(t0) and importer.importing(t0 + dt):
                                samples.append(dt)
                            if len(samples) >= n or time.monotonic() - t_phase > \
                                    ctx.plan["busy_max_s"] or not importer.is_alive():
                                break
                    if phase == "busy":
                        importer.stop.set()
                        await asyncio.to_thread(importer.join, 300)
                    phases[phase] = {"samples": samples, "cpu": meter.stop(),
                                     "seconds": time.monotonic() - t_phase}
                frame_problems([c])
                return phases
            finally:
                await c.close()
        phases = run_async(go(), 900)
        if not importer.intervals:
            raise Refused("no import of A succeeded: %s" % "; ".join(importer.errors[:3]))
        quiet = phases["quiet"]["samples"]  # "quiet again" only shows how the server recovers
        busy = phases["busy"]["samples"]
        if len(busy) < 5:
            raise Refused("only %d edits of B fell within an import of A (%d imports, %s each)"
                          % (len(busy), len(importer.intervals), ms(med(
                              [y - x for x, y in importer.intervals]))))
        r = {"quiet_p95": p95(quiet), "quiet_p50": med(quiet), "busy_p95": p95(busy),
             "busy_p50": med(busy), "quiet_n": len(quiet), "busy_n": len(busy),
             "ratio": p95(busy) / p95(quiet),
             "phases": {k: {"p50": med(v["samples"]), "p95": p95(v["samples"]),
                            "n": len(v["samples"]), "seconds": v["seconds"],
                            "server_cpu": v["cpu"]["server"], "other_cpu": v["cpu"]["other"]}
                        for k, v in phases.items()},
             "imports": len(importer.intervals),
             "import_s": med([y - x for x, y in importer.intervals]),
             "import_errors": importer.errors}
        log("    B op-to-frame p95: quiet %s (p50 %s, %d), during imports of A %s (p50 %s, %d; "
            "%s of %s), quiet again %s: %sx" % (
                ms(p95(phases["quiet"]["samples"])), ms(r["quiet_p50"]), len(quiet),
                ms(r["busy_p95"]), ms(r["busy_p50"]), len(busy),
                B.plural(r["imports"], "import"),
                ms(r["import_s"]), ms(p95(phases["quiet again"]["samples"])),
                B.fmt(r["ratio"])))
        return r
    finally:
        s.cleanup()


def summary_isolation(rounds):
    return rounds[0]


# ---- 3. cold open ---------------------------------------------------------------------------

def build_cold(binary, ctx):
    if "cold" in binary.cache:
        return binary.cache["cold"]
    n = ctx.plan["cold_ops"]
    log("    building a document of %s ops (once for this binary)" % "{:,}".format(n))
    s = started(binary)
    try:
        d = create(s, {"name": "cold-open"})
        size = s.document(d["id"], d["edit_token"])["document"]["highlight"]["layerSize"]
        rng = random.Random(10000)
        gen = U.OpGen(10000, 1, 24)
        t0 = time.monotonic()
        version = post_ops(s, d["id"], d["edit_token"], small_ops(rng, gen, n, size))
        built = time.monotonic() - t0
        facts = {"id": d["id"], "edit": d["edit_token"], "view": d["view_token"],
                 "version": version, "build_s": built, "ops": n, "layer": size}
        dest, facts = keep_data(s, binary, "cold", facts)
        log("    built in %s s (%s ops/s over REST), data folder %s" % (
            B.fmt(built), B.fmt(n / built), mbytes(facts["bytes"])))
        return dest, facts
    finally:
        s.cleanup()


async def timed_hello(s, doc, token, name):
    """connect, then hello -> welcome: (connect s, hello s, welcome)."""
    t0 = time.monotonic()
    c = await U.WsClient.connect(s, name)
    try:
        t1 = time.monotonic()
        await c.send({"type": "hello", "protocol": 1, "doc": doc, "token": token, "name": name})
        msg = await c.wait_type(("welcome", "error"), timeout=60)
        if msg["type"] != "welcome":
            raise Refused("hello answered %s" % U.short(U.strip(msg), 300))
        return t1 - t0, msg["_t"] - t1, msg
    finally:
        await c.close()


def measure_cold(binary, ctx, rnd):
    dest, facts = build_cold(binary, ctx)
    s = server_for(binary, dest)
    try:
        t0 = time.monotonic()
        start(s, what="glint serve does not start on the built data")
        start_s = time.monotonic() - t0
        _, cold, welcome = run_async(timed_hello(s, facts["id"], facts["edit"], "cold"), 200)
        _, warm, _ = run_async(timed_hello(s, facts["id"], facts["edit"], "warm"), 200)
        if welcome.get("version") != facts["version"]:
            raise Refused("welcome at version %s, the document was built to %s" % (
                welcome.get("version"), facts["version"]))
    finally:
        s.cleanup()
    # The reference: the first hello after a restart on the same data, to `default` (a small
    # example document), with the owner token that the folder holds.
    with open(os.path.join(dest, "owner-token")) as f:
        owner = f.read().strip()
    s = server_for(binary, dest)
    try:
        start(s, what="glint serve does not start on the built data")
        _, ref, _ = run_async(timed_hello(s, "default", owner, "reference"), 200)
    finally:
        s.cleanup()
    r = {"cold_s": cold, "warm_s": warm, "start_s": start_s, "reference_s": ref,
         "welcome_bytes": len(json.dumps(welcome)), "ops": facts["ops"],
         "build_s": facts["build_s"], "data_bytes": facts["bytes"]}
    log("    hello -> welcome %s cold, %s warm (server up in %s); the first hello of `default` "
        "after a restart %s" % (ms(cold), ms(warm), ms(start_s), ms(ref)))
    return r


def summary_cold(rounds):
    return {"cold_s": med([r["cold_s"] for r in rounds]),
            "cold_max_s": max(r["cold_s"] for r in rounds),
            "warm_s": med([r["warm_s"] for r in rounds]),
            "reference_s": med([r["reference_s"] for r in rounds]),
            "start_s": med([r["start_s"] for r in rounds]),
            "welcome_bytes": rounds[0]["welcome_bytes"], "ops": rounds[0]["ops"],
            "build_s": rounds[0]["build_s"], "data_bytes": rounds[0]["data_bytes"],
            "rounds": len(rounds)}


# ---- 4. restart -----------------------------------------------------------------------------

def build_many(binary, ctx):
    if "many" in binary.cache:
        return binary.cache["many"], binary.cache["examples"]
    plan = ctx.plan
    log("    building %d documents, %d heavy (once for this binary)" % (plan["docs"],
                                                                       plan["heavy"]))
    png = ctx.png()
    s = started(binary)
    try:
        keep_data(s, binary, "examples", {})
        start(s)
        t0 = time.monotonic()
        light, heavy = [], []
        for k in range(plan["docs"] - plan["heavy"]):
            light.append(create(s, {"name": "light-%d" % k}))
        for k in range(plan["heavy"]):
            d = create(s, {"document": layer_doc("heavy-%d" % k)})
            upload(s, d["id"], d["edit_token"], png)
            gen = U.OpGen(2000 + k, 1, 24)
            post_ops(s, d["id"], d["edit_token"],
                     small_ops(random.Random(2000 + k), gen, plan["heavy_ops"], LAYER))
            heavy.append(d)
            log("      heavy %d of %d done after %s s" % (k + 1, plan["heavy"],
                                                          B.fmt(time.monotonic() - t0)))
        probe = light[len(light) // 2]
        facts = {"probe": probe["id"], "probe_view": probe["view_token"],
                 "heavy": heavy[0]["id"] if heavy else None,
                 "heavy_view": heavy[0]["view_token"] if heavy else None,
                 "docs": plan["docs"] + len(U.EXAMPLE_IDS), "build_s": time.monotonic() - t0}
        keep_data(s, binary, "many", facts)
        log("    built in %s s, data folder %s" % (B.fmt(facts["build_s"]),
                                                   mbytes(facts["bytes"])))
        return binary.cache["many"], binary.cache["examples"]
    finally:
        s.cleanup()


def first_answer(binary, dest, path, token, timeout=120):
    """Process start -> the first 200 of GET path (asked again every 5 ms): (seconds, server)."""
    s = server_for(binary, dest)
    t0 = time.monotonic()
    launch(s)
    last = "no answer"
    retries = 0
    while time.monotonic() - t0 < timeout:
        if s.proc.poll() is not None and could_not_listen(s) and retries < 2:
            retries += 1  # a port taken meanwhile: again on new ports, timed from then
            new_ports(s)
            t0 = time.monotonic()
            launch(s)
            continue
        if s.proc.poll() is not None:
            s.cleanup()
            raise Refused("glint serve exited with %s during start-up: %s" % (
                s.proc.returncode, H.last_words(s.log_text())))
        try:
            status, _, data = s.request("GET", path, token=token, timeout=10)
            if status == 200:
                return time.monotonic() - t0, s
            last = H.rest_answer(status, data)
        except (OSError, http.client.HTTPException) as e:
            last = H.describe(e)
        time.sleep(0.005)
    s.cleanup()
    raise Refused("GET %s not answered 200 within %d s of the start (last: %s)" % (
        path, timeout, last))


def measure_restart(binary, ctx, rnd):
    (dest, facts), (examples, _) = build_many(binary, ctx)
    r = {"docs": facts["docs"], "build_s": facts["build_s"], "data_bytes": facts["bytes"]}
    first, s = first_answer(binary, dest, "/api/docs/%s" % facts["probe"], facts["probe_view"])
    try:
        r["first_s"] = first
        if facts["heavy"]:
            t0 = time.monotonic()
            rest(s, "GET", "/api/docs/%s" % facts["heavy"], token=facts["heavy_view"],
                 what="GET /api/docs/{a heavy document}")
            r["heavy_get_s"] = time.monotonic() - t0
    finally:
        s.cleanup()
    # The reference: a data folder of the examples only, process start -> GET of `default`
    # (with the owner token, which that folder already holds).
    with open(os.path.join(examples, "owner-token")) as f:
        owner = f.read().strip()
    ref, s = first_answer(binary, examples, "/api/docs/default", owner)
    s.cleanup()
    r["reference_s"] = ref
    log("    process start -> first GET of a light document %s with %d documents (%s with the "
        "examples only)%s" % (ms(first), r["docs"], ms(ref),
                              "; then a heavy one took %s" % ms(r["heavy_get_s"])
                              if "heavy_get_s" in r else ""))
    return r


def summary_restart(rounds):
    return {"first_s": med([r["first_s"] for r in rounds]),
            "first_max_s": max(r["first_s"] for r in rounds),
            "reference_s": med([r["reference_s"] for r in rounds]),
            "heavy_get_s": med([r["heavy_get_s"] for r in rounds if "heavy_get_s" in r]),
            "docs": rounds[0]["docs"], "build_s": rounds[0]["build_s"],
            "data_bytes": rounds[0]["data_bytes"], "rounds": len(rounds)}


# ---- 5. memory ------------------------------------------------------------------------------

def open_close(s, ctx, n, times):
    for k in range(n):
        t0 = time.monotonic()
        d = create(s, {"name": "m-%d" % k})
        t1 = time.monotonic()
        try:
            H.hello(s, d["id"], d["edit_token"], 30, "m-%d" % k)
        except AssertionError as e:
            raise Refused("the hello of document %d: %s" % (k + 1, e))
        times.append((t1 - t0, time.monotonic() - t1))


def measure_memory(binary, ctx, rnd):
    n, settle = ctx.plan["open_close"], ctx.plan["settle_s"]
    # A server that evicts idle documents is told to do it after 1 s (it looks every 5 s), so
    # that the settle after the loop sees what eviction gives back; one that cannot is as is.
    evicts = "--evict-after" in serve_options(binary)
    if evicts:
        settle = max(settle, 12.0)
    s = started(binary, extra_args=("--evict-after", "1") if evicts else ())
    try:
        view = tokens(s, EDIT_DOC)["view_token"]
        rest(s, "GET", "/api/docs/%s/render?size=512x512" % EDIT_DOC, token=view,
             what="GET render 512x512", parse=False)

        async def frame():
            c = await join(s, EDIT_DOC, view, "warm-up")
            await c.close()
        run_async(frame(), 120)
        warm = []
        open_close(s, ctx, 20, warm)
        time.sleep(settle)
        start = B.proc_status(s.pid)
        peak = [start[0]]
        stop = threading.Event()

        def sample():
            while not stop.wait(0.1):
                st = B.proc_status(s.pid)
                if st and st[0]:
                    peak[0] = max(peak[0], st[0])
        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        times = []
        t0 = time.monotonic()
        try:
            open_close(s, ctx, n, times)
        finally:
            stop.set()
            sampler.join(5)
        seconds = time.monotonic() - t0
        right_after = B.proc_status(s.pid)
        time.sleep(settle)
        end = B.proc_status(s.pid)
        if not s.alive() or not end:
            raise Refused("glint serve died: %s" % H.last_words(s.log_text()))
        r = {"n": n, "start_kb": start[0], "end_kb": end[0], "right_after_kb": right_after[0],
             "peak_kb": peak[0], "hwm_kb": end[1], "growth": end[0] / start[0] - 1,
             "per_doc_kb": (end[0] - start[0]) / n, "seconds": seconds,
             "create_p50": med([a for a, _ in times]), "hello_p50": med([b for _, b in times]),
             "hello_max": max(b for _, b in times)}
        log("    VmRSS %s -> %s after %d documents opened and closed (%+.0f%%, %s KB each; peak "
            "%s); create p50 %s, hello p50 %s" % (
                mbytes(1024 * r["start_kb"]), mbytes(1024 * r["end_kb"]), n,
                100 * r["growth"], B.fmt(r["per_doc_kb"]), mbytes(1024 * r["peak_kb"]),
                ms(r["create_p50"]), ms(r["hello_p50"])))
        return r
    finally:
        s.cleanup()


def summary_memory(rounds):
    return rounds[0]


# ---- 6. four views --------------------------------------------------------------------------

def measure_four(binary, ctx, rnd):
    n = ctx.plan["four_edits"]
    s = started(binary)
    try:
        t = tokens(s, EDIT_DOC)

        async def go():
            clients = []
            try:
                for k in range(4):
                    clients.append(await join(
                        s, EDIT_DOC, t["edit_token"] if k == 0 else t["view_token"],
                        "view-%d" % k, camera={"yaw": -30 + 20 * k, "pitch": 5 * k}))
                editor, watchers = clients[0], clients[1:]
                rng = random.Random(4 + rnd)
                per_client = [[] for _ in clients]
                slowest = []
                meter = B.CpuMeter(s.pid).start()
                for i in range(5 + n):
                    await asyncio.sleep(rng.uniform(*THINK_S))
                    _, _, got = await one_edit(editor, rng, i, watchers)
                    if i >= 5:
                        for k, dt in enumerate(got):
                            per_client[k].append(dt)
                        slowest.append(max(got))
                cpu = meter.stop()
                frame_problems(clients)
                return per_client, slowest, cpu
            finally:
                for c in clients:
                    await c.close()
        per_client, slowest, cpu = run_async(go(), 900)
        every = [x for c in per_client for x in c]
        r = {"p95": p95(every), "p50": med(every), "editor_p95": p95(per_client[0]),
             "watchers_p95": p95([x for c in per_client[1:] for x in c]),
             "slowest_p95": p95(slowest), "n": n, "server_cpu": cpu["server"],
             "other_cpu": cpu["other"]}
        log("    op-to-frame p95 over the 4 clients %s (p50 %s); the editor's %s, the others' "
            "%s; the last of the four %s" % (ms(r["p95"]), ms(r["p50"]), ms(r["editor_p95"]),
                                             ms(r["watchers_p95"]), ms(r["slowest_p95"])))
        return r
    finally:
        s.cleanup()


def summary_four(rounds):
    return rounds[0]


# ---- what each measure is -------------------------------------------------------------------

def import_rows(x):
    return [("import", "end_s", "a {side}x{side} PNG into a 1024x1024 layer: request -> its answer "
             "and the op at a WebSocket client of the document (the later)", "<= 2 s",
             lambda v: v <= 2.0, lambda x: "%s (answer %s, op %s, frame %s)" % (
                 ms(x["end_s"]), ms(x["answer_s"]), ms(x["op_s"]), ms(x["frame_s"]))),
            ("import", "growth_over_blob", "data folder growth of that import (after a "
             "checkpoint) over the layer's compressed size (its texels packed as the store packs "
             "them)", "<= 4x", lambda v: v <= 4.0,
             lambda x: "%sx (+%s for a %s packed layer; %sx its 8-bit PNG of %s; the upload %s)" % (
                 B.fmt(x["growth_over_blob"]), mbytes(x["growth"]), mbytes(x["layer_blob"]),
                 B.fmt(x["growth_ratio"]), mbytes(x["layer_png"]), mbytes(x["png_bytes"])))]


ROWS = {
    "import": None,  # import_rows: two rows
    "isolation": ("ratio", "op-to-frame p95 on document B while document A imports, over B's "
                  "p95 with A idle (512x512)", "<= 1.2x", lambda v: v <= 1.2,
                  lambda x: "%sx (%s vs %s)" % (B.fmt(x["ratio"]), ms(x["busy_p95"]),
                                                ms(x["quiet_p95"]))),
    "cold-open": ("cold_s", "cold open of a document of {cold} ops: hello -> welcome, first "
                  "after a restart", "<= 300 ms", lambda v: v <= 0.3,
                  lambda x: "%s (warm %s; `default` cold %s)" % (
                      ms(x["cold_s"]), ms(x["warm_s"]), ms(x["reference_s"]))),
    "restart": ("first_s", "process start -> first GET /api/docs/{{light}} with {docs} documents "
                "({heavy} heavy) and the 5 examples", "<= 1 s", lambda v: v <= 1.0,
                lambda x: "%s (examples only: %s)" % (ms(x["first_s"]), ms(x["reference_s"]))),
    "memory": ("growth", "VmRSS after {oc} documents opened and closed, over the start",
               "<= +10%", lambda v: v <= 0.10,
               lambda x: "%+.0f%% (%s -> %s)" % (100 * x["growth"], mbytes(1024 * x["start_kb"]),
                                                mbytes(1024 * x["end_kb"]))),
    "four": ("p95", "4 clients of one document, each its own camera, 512x512: op-to-frame p95",
             "<= 100 ms", lambda v: v <= 0.1,
             lambda x: "%s (editor %s, the last of four %s)" % (
                 ms(x["p95"]), ms(x["editor_p95"]), ms(x["slowest_p95"]))),
}

RUNNERS = {"import": (measure_import, summary_import, "import_rounds"),
           "isolation": (measure_isolation, summary_isolation, None),
           "cold-open": (measure_cold, summary_cold, "cold_rounds"),
           "restart": (measure_restart, summary_restart, "restart_rounds"),
           "memory": (measure_memory, summary_memory, None),
           "four": (measure_four, summary_four, None)}


def rows_of(measure, plan):
    fill = {"side": plan["png"], "cold": "{:,}".format(plan["cold_ops"]), "docs": plan["docs"],
            "heavy": plan["heavy"], "oc": "{:,}".format(plan["open_close"])}
    rows = import_rows(None) if measure == "import" else [(measure,) + ROWS[measure]]
    return [(m, key, title.format(**fill), target, ok, show) for m, key, title, target, ok, show
            in rows]


# ---- the run --------------------------------------------------------------------------------

class Context:
    def __init__(self, plan, work):
        self.plan = plan
        self.work = work
        self._png = None

    def png(self):
        if self._png is None:
            side = self.plan["png"]
            t0 = time.monotonic()
            self._png = B.photo_png(side, side)
            log("  made a %dx%d PNG of %s in %s s" % (side, side, mbytes(len(self._png)),
                                                      B.fmt(time.monotonic() - t0)))
        return self._png


def run_measure(measure, binaries, ctx, results, harness_errors):
    fn, summarise, rounds_key = RUNNERS[measure]
    rounds = ctx.plan[rounds_key] if rounds_key else 1
    got = {b.label: [] for b in binaries}
    failed = {}
    for rnd in range(rounds):
        order = binaries if rnd % 2 == 0 else list(reversed(binaries))
        for b in order:
            if b.label in failed:
                continue
            log("  %s, %s, round %d of %d" % (measure, b.label, rnd + 1, rounds))
            t0 = time.monotonic()
            try:
                got[b.label].append(fn(b, ctx, rnd))
            except SERVER_FAILURES as e:
                text = str(e) if isinstance(e, (Refused, S.BenchError, AssertionError)) \
                    else H.describe(e)
                failed[b.label] = text
                log("    FAILED: %s" % text)
            except Exception as e:  # a bug of this script: say so, go on
                failed[b.label] = "harness error: %s" % H.describe(e)
                harness_errors.append("%s, %s: %s" % (measure, b.label, traceback.format_exc()))
                log("    HARNESS ERROR:\n%s" % traceback.format_exc())
            log("    (%s s)" % B.fmt(time.monotonic() - t0))
    for b in binaries:
        if b.label in failed:
            results[measure][b.label] = {"error": failed[b.label], "rounds": got[b.label]}
        else:
            results[measure][b.label] = dict(summarise(got[b.label]), raw=got[b.label])


def cell(row, res):
    _m, key, _title, _target, ok, show = row
    if res is None:
        return "not run", None
    if "error" in res:
        return "failed: %s" % res["error"], None
    value = res.get(key)
    if value is None:
        return "n/a", None
    return "%s, %s" % (show(res), "met" if ok(value) else "NOT met"), value


def table(binaries, results, plan, measures, after_column):
    L = []
    head = ["measure", "target"] + [b.label for b in binaries]
    if len(binaries) == 2:
        head.append("ratio %s / %s" % (binaries[1].label, binaries[0].label))
    elif after_column:
        head.append("after")
    L.append("| " + " | ".join(head) + " |")
    L.append("|" + "---|" * len(head))
    for measure in measures:
        for row in rows_of(measure, plan):
            cells, values = [], []
            for b in binaries:
                text, value = cell(row, results[measure].get(b.label))
                cells.append(md(text))
                values.append(value)
            if len(binaries) == 2:
                cells.append(B.fmt(values[1] / values[0], 2) if values[0] and values[1]
                             is not None else "n/a")
            elif after_column:
                cells.append("")
            L.append("| %s | %s | %s |" % (md(row[2]), md(row[3]), " | ".join(cells)))
    return L


def details(binaries, results, plan):
    L = []

    def each(measure, fn):
        out = []
        for b in binaries:
            res = results[measure].get(b.label)
            if res and "error" not in res:
                out.append("%s: %s" % (b.label, fn(res)))
            elif res:
                out.append("%s: failed (%s)" % (b.label, md(res["error"])))
        return "; ".join(out) + "."

    if "import" in results:
        L.append("- **import**: %s" % each("import", lambda x: (
            "median of %d: answer %s, op at the watching client %s, its frame %s; data folder "
            "+%s after a checkpoint (glint.db and -wal +%s; +%s before checkpointing)%s, the "
            "layer's PNG %s, the upload %s (%dx%d)" % (
                x["rounds"], ms(x["answer_s"]), ms(x["op_s"]), ms(x["frame_s"]),
                mbytes(x["growth"]), mbytes(x["growth_db"]), mbytes(x["growth_raw"]),
                "" if x["checkpointed"] else " (a checkpoint did not complete)",
                mbytes(x["layer_png"]), mbytes(x["png_bytes"]), x["png_side"], x["png_side"]))))
    if "isolation" in results:
        def iso(x):
            ph = x["phases"]
            return ("p50/p95 quiet %s/%s (%d edits), during imports %s/%s (%d edits, %s, "
                    "%s each at the median), 1 s after the last import (not in the ratio) %s/%s; server "
                    "CPU %.0f%% / %.0f%% / %.0f%%, other processes %.0f%% / %.0f%% / %.0f%% of "
                    "a core%s" % (
                        ms(ph["quiet"]["p50"]), ms(ph["quiet"]["p95"]), ph["quiet"]["n"],
                        ms(ph["busy"]["p50"]), ms(ph["busy"]["p95"]), ph["busy"]["n"],
                        B.plural(x["imports"], "import"), ms(x["import_s"]),
                        ms(ph["quiet again"]["p50"]), ms(ph["quiet again"]["p95"]),
                        ph["quiet"]["server_cpu"], ph["busy"]["server_cpu"],
                        ph["quiet again"]["server_cpu"],
                        ph["quiet"]["other_cpu"], ph["busy"]["other_cpu"],
                        ph["quiet again"]["other_cpu"],
                        "; import errors: %s" % md("; ".join(x["import_errors"][:3]))
                        if x["import_errors"] else ""))
        L.append("- **isolation**: %s" % each("isolation", iso))
    if "cold-open" in results:
        L.append("- **cold open**: %s" % each("cold-open", lambda x: (
            "median of %d restarts %s (slowest %s), a second hello %s, the first hello of "
            "`default` after a restart on the same data %s; the server answered /api/config "
            "%s after its start; welcome %s; the %s ops took %s s over REST (%s ops/s), data "
            "folder %s" % (
                x["rounds"], ms(x["cold_s"]), ms(x["cold_max_s"]), ms(x["warm_s"]),
                ms(x["reference_s"]),
                ms(x["start_s"]), mbytes(x["welcome_bytes"]), "{:,}".format(x["ops"]),
                B.fmt(x["build_s"]), B.fmt(x["ops"] / x["build_s"]), mbytes(x["data_bytes"])))))
    if "restart" in results:
        L.append("- **restart**: %s" % each("restart", lambda x: (
            "median of %d: %s (slowest %s) with %d documents, %s with the examples only; then "
            "the first GET of a heavy document %s; building them took %s s, data folder %s" % (
                x["rounds"], ms(x["first_s"]), ms(x["first_max_s"]), x["docs"],
                ms(x["reference_s"]), ms(x["heavy_get_s"]), B.fmt(x["build_s"]),
                mbytes(x["data_bytes"])))))
    if "memory" in results:
        L.append("- **memory**: %s" % each("memory", lambda x: (
            "VmRSS %s at the start, %s right after the %s documents, %s %s s later (%s KB a "
            "document), peak %s; create p50 %s, hello p50 %s (max %s), %s s in all" % (
                mbytes(1024 * x["start_kb"]), mbytes(1024 * x["right_after_kb"]),
                "{:,}".format(x["n"]), mbytes(1024 * x["end_kb"]), B.fmt(plan["settle_s"]),
                B.fmt(x["per_doc_kb"]), mbytes(1024 * x["peak_kb"]), ms(x["create_p50"]),
                ms(x["hello_p50"]), ms(x["hello_max"]), B.fmt(x["seconds"])))))
    if "four" in results:
        L.append("- **four views**: %s" % each("four", lambda x: (
            "%d edits: p50 %s, p95 %s over all four; the editor's p95 %s, the three viewers' "
            "%s, the last of the four per edit %s; server CPU %.0f%%, other processes %.0f%%" % (
                x["n"], ms(x["p50"]), ms(x["p95"]), ms(x["editor_p95"]), ms(x["watchers_p95"]),
                ms(x["slowest_p95"]), x["server_cpu"], x["other_cpu"]))))
    return L


def section_text(info, binaries, results, plan, measures, notes):
    L = [TITLE, ""]
    L.append(
        "Written by `bench/actor_bench.py`, run as `%s` from the repository root on %s%s. "
        "Source tree (this script) at %s. GL: %s. Each server run is a copy of the binary "
        "with the default limits on free loopback ports and a fresh data folder in /tmp, "
        "driven from one Python process (websockets %s, http.client) on the same cores. "
        "1-minute load average %s at the start and %s at the end; the run took %s s." % (
            info["command"], info["date"], " (`--quick`: smaller counts, a smoke run)"
            if info["quick"] else "", info["git"], info["renderer"], websockets.__version__,
            B.fmt(info["load0"], 2), B.fmt(info["load1"], 2), B.fmt(info["elapsed"])))
    L.append("")
    L.append("The machine:")
    L.append("")
    L.append("```")
    L += info["machine"]
    L.append("```")
    L.append("")
    L.append("Binaries: %s." % "; ".join("%s = `%s` (modified %s)" % (
        b.label, os.path.relpath(b.source, SOURCE) if b.source.startswith(SOURCE + os.sep)
        else b.source, b.mtime) for b in binaries))
    L.append("")
    for n in notes:
        L.append(n)
        L.append("")
    L.append("### Targets")
    L.append("")
    L += table(binaries, results, plan, measures, after_column=len(binaries) == 1)
    L.append("")
    L.append("### What was measured")
    L.append("")
    L += details(binaries, results, plan)
    L.append("")
    L.append(
        "How (`bench/actor_bench.py` says more): *import* creates a document of one "
        "configuration with 1024x1024 fill layers, a client of its view token watches the "
        "512x512 model view, and the PNG (gradients plus 2 bits of noise a channel, made by "
        "`bench_common.photo_png`) goes to `POST /api/docs/{id}/layers/0/color`; the data "
        "folder is every file but `-shm`, measured after `PRAGMA wal_checkpoint(TRUNCATE)` "
        "from a connection of the bench's own; the layer's compressed size is its PNG in `GET "
        "/api/docs/{id}/export`. *Isolation*: one edit-token client of `%s` (512x512 model "
        "view) sends set-diffuse and brush-stroke ops in a closed loop (0 to 20 ms between "
        "a frame and the next op); an edit counts as during an import when it was sent and "
        "its frame came while an upload into A was under way (one upload at a time, back to "
        "back; nobody watches A); the quiet value is of the edits before the first upload. *Cold "
        "open* and *restart* build their data once per binary (brush strokes of 2 to 12 "
        "texels and sketch-fits, 4 to 1, over `POST /api/docs/{id}/ops` in batches of "
        "1,000) and start each round on a copy; *restart* asks `GET /api/docs/{id}` with the "
        "document's view token every 5 ms from the moment the process is started. *Memory*: "
        "warm-up (a 512x512 still, a WebSocket frame, 20 documents opened and closed), then "
        "each document is `POST /api/docs` (blank) and a hello by hand, its socket closed on "
        "the welcome. *Four views*: one edit-token and three view-token clients of `%s` with "
        "cameras 20 degrees of yaw apart; p95 over every client's op-to-frame time." % (
            EDIT_DOC, EDIT_DOC))
    return "\n".join(L) + "\n"


def default_label(path):
    m = re.match(r"glint-([0-9a-f]{7,40})$", os.path.basename(path))
    if m:
        return m.group(1)
    full = os.path.abspath(path)
    return os.path.relpath(full, SOURCE) if full.startswith(SOURCE + os.sep) else full


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--binary", action="append", required=True,
                        help="a glint binary (give it twice to compare two)")
    parser.add_argument("--label", action="append",
                        help="the name of each --binary, in order (default: the commit in a "
                             "name like glint-862bdd0, else the path)")
    parser.add_argument("--quick", action="store_true",
                        help="smaller counts (the smoke test, under 2 minutes)")
    parser.add_argument("--only", choices=MEASURES, action="append",
                        help="run only this measure (may be repeated)")
    parser.add_argument("--write", metavar="MARKDOWN",
                        help="docs/performance.md: rewrite its actor-bench section")
    parser.add_argument("--note", action="append", default=[],
                        help="a paragraph for the section (what else the machine was doing)")
    parser.add_argument("--json", metavar="PATH", help="also write the raw results as JSON")
    args = parser.parse_args()
    if len(args.binary) > 2:
        parser.error("at most two --binary")
    labels = args.label or []
    if len(labels) > len(args.binary):
        parser.error("more --label than --binary")
    labels += [default_label(p) for p in args.binary[len(labels):]]
    if len(set(labels)) != len(labels):
        parser.error("the binaries need different labels (--label)")
    for p in args.binary:
        if not os.path.isfile(p):
            parser.error("no glint binary at %s" % p)
    plan = PLANS["quick" if args.quick else "full"]
    measures = [m for m in MEASURES if not args.only or m in args.only]
    started_at = time.monotonic()
    info = {"date": datetime.date.today().isoformat(), "load0": B.loadavg(),
            "command": B.command_line(SOURCE), "quick": args.quick,
            "git": B.git_summary(SOURCE), "machine": B.machine_lines()}
    work = tempfile.mkdtemp(prefix="glint-actor-bench-")
    os.chdir(SOURCE)  # glint serve finds web/ as the README runs it
    results = {m: {} for m in measures}
    harness_errors = []
    try:
        binaries = [Binary(p, l, work) for p, l in zip(args.binary, labels)]
        ctx = Context(plan, work)
        for measure in measures:
            log("%s:" % measure)
            run_measure(measure, binaries, ctx, results, harness_errors)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    info["renderer"] = next((b.renderer for b in binaries if b.renderer), "unknown")
    info["load1"] = B.loadavg()
    info["elapsed"] = time.monotonic() - started_at
    notes = list(args.note)
    notes.append(
        "Timings on this machine are noisy (2 cores, shared): compare binaries only within "
        "one run, where this script interleaves them round by round; a column measured in "
        "another run is context, not a comparison.")
    text = section_text(info, binaries, results, plan, measures, notes)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"info": info, "labels": labels, "plan": plan, "results": results}, f,
                      indent=1, default=str)
    print()
    print("\n".join(table(binaries, results, plan, measures, after_column=False)))
    if args.write:
        B.write_section(args.write, SECTION, text)
        log("wrote section %s of %s" % (SECTION, args.write))
    ran = any("error" not in r for m in results.values() for r in m.values())
    if harness_errors:
        print("actor_bench: %d harness errors (bugs of this script):\n%s" % (
            len(harness_errors), "\n".join(harness_errors)), file=sys.stderr)
        return 2
    return 0 if ran or not measures else 1


if __name__ == "__main__":
    sys.exit(main())
