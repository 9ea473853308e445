"""Shared helpers of the black-box tests of `glint serve` (tests/server/test_*.py).

Each test module starts its own server on free loopback ports with a fresh data folder, talks
to it as a client would (REST over http.client, WebSocket over the `websockets` package, raw
sockets where a test needs to misbehave) and stops it afterwards.

Scripts are run as: /usr/bin/python3 test_x.py --glint PATH/TO/glint --source REPO_ROOT [unittest args]
"""
import argparse
import asyncio
import base64
import glob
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
import time
import unittest

import websockets
import websockets.exceptions

GLINT = None
SOURCE = None

EXAMPLE_IDS = ("fig7-trefoil", "fig8-dispersion", "fig9-smiley", "fig10-colours", "default")

MiB = 1024 * 1024


def main():
    """Parses --glint/--source, then runs unittest with the remaining arguments."""
    global GLINT, SOURCE
    parser = argparse.ArgumentParser()
    parser.add_argument("--glint", required=True)
    parser.add_argument("--source", required=True)
    args, rest = parser.parse_known_args()
    GLINT, SOURCE = os.path.abspath(args.glint), os.path.abspath(args.source)
    unittest.main(module="__main__", argv=[sys.argv[0], "-v", *rest])


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def short(value, limit=600):
    """A value as text, cut to `limit` characters for failure messages."""
    text = value if isinstance(value, str) else json.dumps(value) if not isinstance(
        value, bytes) else repr(value)
    return text if len(text) <= limit else text[:limit] + "... (%d chars)" % len(text)


# ---- the server process ---------------------------------------------------------------------

def _die_with_parent():
    """In the child before exec: SIGTERM when the test process dies (a ctest timeout kills the
    script with SIGKILL, which would otherwise leave the server running)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class Server:
    """One `glint serve` process on free loopback ports."""

    def __init__(self, data_dir=None, extra_args=(), port=None, ws_port=None):
        self.work = tempfile.mkdtemp(prefix="glint-server-test-")
        self.data = data_dir or os.path.join(self.work, "data")
        self.extra_args = list(extra_args)
        self.port = port or free_port()
        self.ws_port = ws_port or free_port()
        self.proc = None
        self.log_path = None
        self.starts = 0
        self.openapi = None  # an OpenApiChecker every answer is checked by (check_openapi)

    # -- lifecycle

    def start(self, timeout=30.0):
        self.starts += 1
        self.log_path = os.path.join(self.work, "server-%d.log" % self.starts)
        log = open(self.log_path, "wb")
        cmd = [GLINT, "serve", "--host", "127.0.0.1", "--port", str(self.port),
               "--ws-port", str(self.ws_port), "--data", self.data, *self.extra_args]
        self.cmd = cmd
        self.proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent)
        log.close()
        deadline = time.monotonic() + timeout
        last = None
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise AssertionError("glint serve exited with %s during start-up: %s\nlog:\n%s"
                                     % (self.proc.returncode, " ".join(cmd), self.log_tail()))
            try:
                status, _, body = self.request("GET", "/api/config", timeout=2)
                if status == 200:
                    self.config = json.loads(body)
                    return self
                last = "status %d" % status
            except (OSError, http.client.HTTPException, ValueError) as e:
                last = repr(e)
            time.sleep(0.1)
        self.kill()
        raise AssertionError("GET /api/config did not answer within %.0f s (last: %s): %s\nlog:\n%s"
                             % (timeout, last, " ".join(cmd), self.log_tail()))

    def check_openapi(self):
        """From now on every REST answer is checked against /api/openapi.json (OpenApiChecker);
        returns the checker, whose `problems` a test asserts empty."""
        status, _, data = self.request("GET", "/api/openapi.json")
        assert status == 200, status
        self.openapi = OpenApiChecker(json.loads(data))
        return self.openapi

    def stop(self, timeout=10.0):
        """SIGTERM, then SIGKILL after `timeout`; returns the exit status (None if it was killed)."""
        if self.proc is None or self.proc.poll() is not None:
            return self.proc.returncode if self.proc else None
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(10)
            return None

    def kill(self):
        """kill -9."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)

    def cleanup(self):
        self.stop()
        shutil.rmtree(self.work, ignore_errors=True)

    @property
    def pid(self):
        return self.proc.pid

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def log_text(self):
        try:
            with open(self.log_path, "rb") as f:
                return f.read().decode("utf-8", "replace")
        except OSError:
            return ""

    def log_tail(self, lines=40):
        return "\n".join(self.log_text().splitlines()[-lines:])

    def rss_kb(self):
        with open("/proc/%d/status" % self.pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        raise AssertionError("no VmRSS for pid %d" % self.pid)

    @property
    def owner_token(self):
        with open(os.path.join(self.data, "owner-token")) as f:
            return f.read().strip()

    @property
    def ws_url(self):
        return "ws://127.0.0.1:%d/ws" % self.ws_port

    @property
    def origin(self):
        return "http://127.0.0.1:%d" % self.port

    def db_files(self):
        found = []
        for pattern in ("*.db", "*.sqlite", "*.sqlite3"):
            found += glob.glob(os.path.join(self.data, "**", pattern), recursive=True)
        return sorted(set(found))

    # -- REST

    def request(self, method, path, body=None, token=None, headers=None, timeout=30):
        """One HTTP request on a fresh connection: (status, headers (lowercase keys), body bytes)."""
        hdrs = dict(headers or {})
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
            hdrs.setdefault("Content-Type", "application/json")
        elif isinstance(body, str):
            body = body.encode()
        if token is not None:
            hdrs["Authorization"] = "Bearer " + token
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            conn.request(method, path, body=body, headers=hdrs)
            resp = conn.getresponse()
            data = resp.read()
            got = resp.status, {k.lower(): v for k, v in resp.getheaders()}, data
            if self.openapi is not None:
                self.openapi.check(method, path, *got, request_body=body)
            return got
        finally:
            conn.close()

    def json(self, method, path, body=None, token=None, expect=None, headers=None, timeout=60):
        """A request whose answer is JSON: (status, parsed). `expect` asserts the status."""
        status, hdrs, data = self.request(method, path, body, token, headers, timeout)
        try:
            parsed = json.loads(data) if data else None
        except ValueError:
            parsed = {"<not JSON>": data[:300].decode("latin-1")}
        if expect is not None:
            expected = expect if isinstance(expect, (tuple, list, set)) else (expect,)
            assert status in expected, "%s %s: status %d, expected %s; body %s" % (
                method, path, status, expect, short(parsed))
        return status, parsed

    def docs(self):
        """{id: entry} from GET /api/docs with the owner token."""
        _, listing = self.json("GET", "/api/docs", token=self.owner_token, expect=200)
        return {d["id"]: d for d in listing["documents"]}

    def document(self, doc_id, token=None):
        """GET /api/docs/{id}: the whole answer ({"id", "name", "version", "document"})."""
        _, got = self.json("GET", "/api/docs/%s" % doc_id, token=token or self.owner_token,
                           expect=200)
        return got

    def new_doc(self, example="default", name=None):
        body = {"example": example}
        if name is not None:
            body["name"] = name
        _, created = self.json("POST", "/api/docs", body=body, expect=201)
        return created

    def all_ops(self, doc_id, since=0, token=None, page=500):
        """Every stored op after version `since`, following ?since=&limit= pages."""
        out = []
        cursor = since
        for _ in range(10000):
            _, got = self.json("GET", "/api/docs/%s/ops?since=%d&limit=%d" % (doc_id, cursor, page),
                               token=token or self.owner_token, expect=200)
            batch = [o for o in got["ops"] if o["version"] > cursor]
            if not batch:
                return out
            out += batch
            cursor = max(o["version"] for o in batch)
        raise AssertionError("ops pagination did not end")


class OpenApiChecker:
    """Checks answers against the server's own /api/openapi.json: the status is one the route
    lists (or its `default`), an error's code is one of Error.code's, a header the answer
    promises (ETag) is there, a JSON answer is valid by its schema (jsonschema), and the JSON
    body of a request the server took (2xx) is valid by the route's request schema: the server
    accepts nothing its description refuses. Collects what it finds in `problems`."""

    def __init__(self, description):
        import re
        self.doc = description
        self.codes = set(description["components"]["schemas"]["Error"]["properties"]["error"]
                         ["properties"]["code"]["enum"])
        self.routes = []
        for path, methods in description["paths"].items():
            pattern = re.compile("^" + re.sub(r"\\\{[^}]+\\\}", "[^/]+", re.escape(path)) + "$")
            for method, op in methods.items():
                self.routes.append((method, pattern, path, op))
        self.problems = []
        self.checked = 0
        self.validated = 0  # JSON bodies checked against a schema
        self.validators = {}

    def resolve(self, obj):
        while isinstance(obj, dict) and "$ref" in obj:
            node = self.doc
            for part in obj["$ref"].lstrip("#/").split("/"):
                node = node[part]
            obj = node
        return obj

    def inline(self, schema, depth=0):
        """`schema` with every $ref replaced by what it names (the schemas hold no cycles), so
        that any jsonschema version validates it without a resolver."""
        if depth > 64:
            raise AssertionError("a $ref cycle in /api/openapi.json")
        if isinstance(schema, dict):
            if "$ref" in schema:
                return self.inline(self.resolve(schema), depth + 1)
            return {k: self.inline(v, depth + 1) for k, v in schema.items()}
        if isinstance(schema, list):
            return [self.inline(v, depth + 1) for v in schema]
        return schema

    def validate(self, where, schema, data):
        """Problems of the JSON text `data` by `schema` (OpenAPI 3.0's Schema Object, checked as
        JSON Schema draft 4, which it extends)."""
        import jsonschema
        try:
            value = json.loads(data)
        except ValueError:
            self.problems.append(where + ": not JSON: %s" % short(data, 200))
            return
        key = id(schema)
        if key not in self.validators:
            self.validators[key] = jsonschema.Draft4Validator(self.inline(schema))
        self.validated += 1
        for error in list(self.validators[key].iter_errors(value))[:3]:
            self.problems.append("%s: at /%s: %s" % (
                where, "/".join(str(p) for p in error.absolute_path), short(error.message, 300)))

    def check(self, method, target, status, headers, data, request_body=None):
        path = target.split("?", 1)[0]
        if not path.startswith("/api/"):
            return
        found = [r for r in self.routes if r[0] == method.lower() and r[1].match(path)]
        response = None
        if found:
            _, _, template, op = max(found, key=lambda r: r[2].count("/") - r[2].count("{"))
            responses = op["responses"]
            where = "%s %s (%s): %d" % (method, path, template, status)
            response = responses.get(str(status))
            if response is None and "default" not in responses:
                self.problems.append(where + " is not among its responses")
        else:
            # No route: refused before routing (a bad path, headers, a body) or not found.
            where = "%s %s (no route): %d" % (method, path, status)
            if status not in (400, 404, 405, 413, 431):
                self.problems.append(where + " from a route the description lacks")
        self.checked += 1
        if status >= 400 or status == 307:
            try:
                body = json.loads(data)
                code = body["error"]["code"]
            except (ValueError, KeyError, TypeError):
                self.problems.append(where + ": not an Error body: %s" % short(data, 200))
                return
            if code not in self.codes:
                self.problems.append(where + ": code %r is not in Error.code" % code)
            self.validate(where, {"$ref": "#/components/schemas/Error"}, data)
        elif response is not None:
            answer = self.resolve(response)
            for name in answer.get("headers", {}):
                if name.lower() not in headers:
                    self.problems.append(where + ": no %s header" % name)
            kind = headers.get("content-type", "").split(";")[0].strip()
            content = answer.get("content", {}).get(kind)
            if kind == "application/json" and content and "schema" in content and data:
                self.validate(where + " (answer)", content["schema"], data)
            body = op.get("requestBody", {}).get("content", {}).get("application/json")
            if body and "schema" in body and request_body:
                self.validate(where + " (request)", body["schema"], request_body)


class ServerCase(unittest.TestCase):
    """A test class with one server for the whole class (setUpClass) or per test."""

    server_args = ()

    @classmethod
    def start_server(cls, **kw):
        server = Server(extra_args=cls.server_args, **kw)
        try:
            server.start()
        except Exception:
            server.cleanup()
            raise
        return server

    def assertServerAlive(self, server):
        self.assertTrue(server.alive(), "the server died (exit %s); log:\n%s"
                        % (server.proc.returncode, server.log_tail()))
        status, _, _ = server.request("GET", "/api/config", timeout=5)
        self.assertEqual(status, 200)


class SharedServerCase(ServerCase):
    """One server for the whole class (with its document tokens in cls.docs), checked alive
    after every test."""

    @classmethod
    def setUpClass(cls):
        cls.server = cls.start_server()
        cls.openapi = cls.server.check_openapi()
        cls.docs = cls.server.docs()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()

    def tearDown(self):
        self.assertServerAlive(self.server)
        # Every REST answer this test got is one /api/openapi.json describes.
        problems, self.openapi.problems[:] = list(self.openapi.problems), []
        self.assertEqual(problems, [], "answers the OpenAPI description does not describe")


# ---- documents and ops ----------------------------------------------------------------------

def glint_apply(doc, ops):
    """`glint apply DOC.json OPS.json`: the document obtained by applying `ops` in order."""
    with tempfile.TemporaryDirectory() as tmp:
        doc_path, ops_path = os.path.join(tmp, "doc.json"), os.path.join(tmp, "ops.json")
        with open(doc_path, "w") as f:
            json.dump(doc, f)
        with open(ops_path, "w") as f:
            json.dump(ops, f)
        proc = subprocess.run([GLINT, "apply", doc_path, ops_path], capture_output=True,
                              timeout=300)
        if proc.returncode != 0:
            raise AssertionError("glint apply failed (%d) with %d ops: %s" % (
                proc.returncode, len(ops), proc.stderr.decode("utf-8", "replace")[-2000:]))
        return json.loads(proc.stdout)


def json_diff(a, b, path="", tol=0.0, limit=5):
    """Pointers (with both values) where two parsed JSON values differ; numbers within `tol`
    (relative) count as equal."""
    out = []

    def walk(x, y, p):
        if len(out) >= limit:
            return
        if isinstance(x, dict) and isinstance(y, dict):
            for k in sorted(set(x) | set(y)):
                if k not in x or k not in y:
                    out.append("%s/%s: %s vs %s" % (p, k, short(x.get(k, "<absent>"), 80),
                                                    short(y.get(k, "<absent>"), 80)))
                else:
                    walk(x[k], y[k], "%s/%s" % (p, k))
        elif isinstance(x, list) and isinstance(y, list):
            if len(x) != len(y):
                out.append("%s: arrays of %d vs %d items" % (p, len(x), len(y)))
            for i, (u, v) in enumerate(zip(x, y)):
                walk(u, v, "%s/%d" % (p, i))
        elif (isinstance(x, (int, float)) and isinstance(y, (int, float))
              and not isinstance(x, bool) and not isinstance(y, bool)):
            if x != y and not (tol and abs(x - y) <= tol * max(1.0, abs(x), abs(y))):
                out.append("%s: %r vs %r" % (p, x, y))
        elif x != y:
            out.append("%s: %s vs %s" % (p, short(x, 80), short(y, 80)))

    walk(a, b, path)
    return out


def subset_match(sent, stored, tol=1e-6):
    """True when every field of `sent` is in `stored` with the same value (numbers within a
    relative `tol`, for float32 fields); `stored` may carry defaults `sent` left out."""
    if isinstance(sent, dict):
        return isinstance(stored, dict) and all(
            k in stored and subset_match(v, stored[k], tol) for k, v in sent.items())
    if isinstance(sent, list):
        return isinstance(stored, list) and len(sent) == len(stored) and all(
            subset_match(u, v, tol) for u, v in zip(sent, stored))
    if isinstance(sent, bool) or isinstance(stored, bool):
        return sent is stored
    if isinstance(sent, (int, float)) and isinstance(stored, (int, float)):
        return abs(sent - stored) <= tol * max(1.0, abs(sent), abs(stored))
    return sent == stored


def decode_layer(layer, channels, size):
    """A layer as a flat list of floats (fill layers expanded)."""
    if "fill" in layer:
        fill = layer["fill"] if isinstance(layer["fill"], list) else [layer["fill"]]
        return fill * (size * size)
    raw = base64.b64decode(layer["data"])
    return list(struct.unpack("<%df" % (len(raw) // 4), raw))


class OpGen:
    """Seeded random ops that are valid in any state of an example document with `configs`
    configurations and `points` control points, whatever other clients do meanwhile."""

    def __init__(self, seed, configs, points, kinds=None):
        self.rng = random.Random(seed)
        self.configs = configs
        self.points = points
        self.scale = [1.0] * configs  # this client's outstanding product of scale-curve factors
        self.kinds = kinds or ["brush-stroke", "gradient", "filter", "edit-control-point",
                               "scale-curve", "set-diffuse", "set-key-direction", "sketch-fit",
                               "rename-configuration"]
        self.counter = 0

    def r(self, lo, hi, digits=4):
        return round(self.rng.uniform(lo, hi), digits)

    def pt(self):
        return [self.r(0, 1), self.r(0, 1)]

    def op(self, kind=None):
        self.counter += 1
        kind = kind or self.rng.choice(self.kinds)
        rng = self.rng
        c = rng.randrange(self.configs)
        if kind == "brush-stroke":
            layer = rng.choice(["color", "intensity"])
            return {"kind": kind, "config": c, "layer": layer, "space": "layer",
                    "points": [self.pt() for _ in range(rng.randint(1, 6))],
                    "radius": self.r(0.01, 0.08), "hardness": self.r(0, 1),
                    "opacity": self.r(0.2, 1), "color": [self.r(0, 1), self.r(0, 1), self.r(0, 1)],
                    "value": self.r(0, 1), "eraser": rng.random() < 0.1}
        if kind == "gradient":
            start = self.pt()
            end = [min(1.0, start[0] + self.r(0.05, 0.5)), self.r(0, 1)]
            return {"kind": kind, "config": c, "layer": rng.choice(["color", "intensity"]),
                    "space": "layer", "gradient": rng.choice(["linear", "radial", "angular"]),
                    "start": start, "end": end,
                    "stops": [{"position": 0, "color": [self.r(0, 1), self.r(0, 1), self.r(0, 1)]},
                              {"position": 1, "color": [self.r(0, 1), self.r(0, 1), self.r(0, 1)]}],
                    "opacity": self.r(0.2, 1)}
        if kind == "filter":
            f = rng.choice(["gain", "gamma", "blur"])
            amount = {"gain": self.r(0.5, 1.0), "gamma": self.r(0.5, 2.0),
                      "blur": self.r(0.2, 1.5)}[f]
            return {"kind": kind, "config": c, "filter": f, "amount": amount}
        if kind == "edit-control-point":
            op = {"kind": kind, "config": c, "index": rng.randrange(self.points),
                  "radius": self.r(0.1, 0.8)}
            if rng.random() < 0.5:
                op["tangentLeft"] = self.r(-1, 1)
            if rng.random() < 0.5:
                op["tangentRight"] = self.r(-1, 1)
            return op
        if kind == "scale-curve":
            # Alternate f and 1/f per configuration so radii stay in range (0.001..2) whatever
            # the interleaving with the other client.
            if abs(self.scale[c] - 1.0) < 1e-12:
                factor = self.r(0.8, 1.25)
            else:
                factor = 1.0 / self.scale[c]
            self.scale[c] = 1.0 if abs(self.scale[c] - 1.0) > 1e-12 else factor
            return {"kind": kind, "config": c, "factor": factor}
        if kind == "set-diffuse":
            return {"kind": kind, "color": [self.r(0, 1), self.r(0, 1), self.r(0, 1)]}
        if kind == "set-key-direction":
            x, y, z = self.r(-1, 1), self.r(-1, 1), self.r(0.2, 1)
            n = math.sqrt(x * x + y * y + z * z)
            return {"kind": kind, "config": c, "key": [x / n, y / n, z / n]}
        if kind == "sketch-fit":
            radius = self.r(0.2, 0.45)
            cx, cy = self.r(-0.03, 0.03), self.r(-0.03, 0.03)
            n = rng.randint(12, 24)
            pts = [[round(cx + radius * math.cos(2 * math.pi * i / n) + self.r(-0.01, 0.01), 5),
                    round(cy + radius * math.sin(2 * math.pi * i / n) + self.r(-0.01, 0.01), 5)]
                   for i in range(n)]
            return {"kind": kind, "config": c, "points": pts, "closed": True}
        if kind == "rename-configuration":
            return {"kind": kind, "config": c, "name": "cfg-%d-%d" % (c, self.counter)}
        if kind == "set-lights":
            x, y = self.r(-1, 1), self.r(-1, 1)
            return {"kind": kind, "lights": [{"direction": [x, y, 1.0], "color": [1, 1, 1]}]}
        raise ValueError(kind)


def circle_stroke(n=16, radius=0.3):
    return [[round(radius * math.cos(2 * math.pi * i / n), 6),
             round(radius * math.sin(2 * math.pi * i / n), 6)] for i in range(n)]


# ---- WebSocket ------------------------------------------------------------------------------

FRAME_HEADER = struct.Struct("<BBBBIQQHH")  # 28 bytes, section "Binary frames"
assert FRAME_HEADER.size == 28

FRAME_MAGIC = {0: (b"RIFF", "WebP"), 1: (b"RIFF", "WebP"), 2: (b"\xff\xd8", "JPEG"),
               3: (b"\x89PNG", "PNG")}


def parse_frame(data):
    if len(data) < 28:
        raise AssertionError("binary message of %d bytes: shorter than the 28-byte header"
                             % len(data))
    hv, view, fmt, flags, number, version, server_us, width, height = FRAME_HEADER.unpack_from(data)
    return {"header_version": hv, "view": view, "format": fmt, "flags": flags, "number": number,
            "version": version, "server_us": server_us, "width": width, "height": height,
            "payload": data[28:]}


class WsClient:
    """A WebSocket client that reads every message in the background: JSON messages go to
    `messages`, binary frames (parsed headers) to `frames`."""

    def __init__(self, ws, label):
        self.ws = ws
        self.label = label
        self.messages = []
        self.frames = []
        self.arrival = []  # (monotonic time, message) for text messages
        self.closed = False
        self.close_code = None
        self.close_reason = None
        self.cond = asyncio.Condition()
        self.seq = 0
        self.replies = {}  # seq -> first ack or reject
        self.welcome = None
        self.reader = asyncio.ensure_future(self._read())

    @classmethod
    async def connect(cls, server, label="client", origin=None, headers=None, max_size=64 * MiB):
        ws = await websockets.connect(server.ws_url, origin=origin, extra_headers=headers,
                                      max_size=max_size, ping_interval=None, compression=None,
                                      max_queue=None, open_timeout=10, close_timeout=5)
        return cls(ws, label)

    @classmethod
    async def join(cls, server, doc, token, name, label=None, expect_welcome=True):
        client = await cls.connect(server, label or name)
        await client.send({"type": "hello", "protocol": 1, "doc": doc, "token": token,
                           "name": name})
        if expect_welcome:
            msg = await client.wait_type(("welcome", "error"), timeout=20)
            assert msg["type"] == "welcome", "%s: hello got %s" % (client.label, short(msg))
            client.welcome = msg
        return client

    @property
    def id(self):
        return self.welcome["client"]

    async def _read(self):
        try:
            async for msg in self.ws:
                now = time.monotonic()
                if isinstance(msg, bytes):
                    frame = parse_frame(msg)
                    frame["t"] = now
                    self.frames.append(frame)
                else:
                    try:
                        parsed = json.loads(msg)
                    except ValueError:
                        parsed = {"type": "<not JSON>", "text": msg[:200]}
                    parsed["_t"] = now
                    self.messages.append(parsed)
                    if parsed.get("type") in ("ack", "reject") and "seq" in parsed:
                        self.replies.setdefault(parsed["seq"], parsed)
                async with self.cond:
                    self.cond.notify_all()
        except websockets.exceptions.ConnectionClosed:
            pass
        except Exception as e:  # a bad frame header, ...: keep it for the test to see
            self.messages.append({"type": "<reader error>", "error": repr(e)})
        finally:
            self.closed = True
            self.close_code = self.ws.close_code
            self.close_reason = self.ws.close_reason
            async with self.cond:
                self.cond.notify_all()

    async def send(self, obj):
        await self.ws.send(obj if isinstance(obj, (str, bytes)) else json.dumps(obj))

    async def send_op(self, op):
        self.seq += 1
        await self.send({"type": "op", "seq": self.seq, "op": op})
        return self.seq

    async def wait_until(self, pred, timeout, what="condition"):
        """Waits until pred() is true; returns its value. Fails on timeout."""
        deadline = time.monotonic() + timeout
        async with self.cond:
            while True:
                value = pred()
                if value:
                    return value
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError("%s: timed out after %.1f s waiting for %s; last messages: %s"
                                         % (self.label, timeout, what,
                                            short([strip(m) for m in self.messages[-5:]], 1500)))
                try:
                    await asyncio.wait_for(self.cond.wait(), left)
                except asyncio.TimeoutError:
                    pass

    def find(self, pred, start=0):
        for m in self.messages[start:]:
            if pred(m):
                return m
        return None

    async def wait_msg(self, pred, timeout=10, start=0, what="message"):
        return await self.wait_until(lambda: self.find(pred, start), timeout, what)

    async def wait_type(self, types, timeout=10, start=0):
        types = (types,) if isinstance(types, str) else tuple(types)
        return await self.wait_msg(lambda m: m.get("type") in types, timeout, start,
                                   "a message of type %s" % (types,))

    async def wait_reply(self, seq, timeout=20, start=0):
        """The ack or reject of `seq` (or an error)."""
        return await self.wait_msg(
            lambda m: (m.get("type") in ("ack", "reject") and m.get("seq") == seq)
            or m.get("type") == "error", timeout, start, "the ack/reject of seq %d" % seq)

    async def wait_closed(self, timeout=10):
        await self.wait_until(lambda: self.closed, timeout, "the connection to close")
        return self.close_code

    async def ping(self, timeout=10):
        """ping -> pong; returns the pong."""
        t = random.random() * 1000
        start = len(self.messages)
        await self.send({"type": "ping", "t": t})
        return await self.wait_msg(lambda m: m.get("type") == "pong" and m.get("t") == t, timeout,
                                   start, "the pong of t=%r" % t)

    async def close(self):
        try:
            await self.ws.close()
        except Exception:
            pass
        try:
            await asyncio.wait_for(self.reader, 5)
        except Exception:
            pass

    def of_type(self, t):
        return [m for m in self.messages if m.get("type") == t]


def strip(msg):
    """A message without its big fields, for failure messages."""
    out = {k: v for k, v in msg.items() if k != "_t"}
    if "document" in out:
        out["document"] = "<document>"
    return out


def run_async(coro, timeout=240):
    return asyncio.run(asyncio.wait_for(coro, timeout))


# ---- raw sockets ----------------------------------------------------------------------------

def raw_http(port, data, timeout=5.0, read_all=True):
    """Sends raw bytes to the REST port and returns (status or None, raw response bytes)."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        s.sendall(data)
        return read_http_response(s, timeout, read_all)


def read_http_response(sock, timeout=5.0, read_all=True):
    sock.settimeout(timeout)
    buf = b""
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            chunk = sock.recv(65536)
            if not chunk:
                break
            buf += chunk
            if not read_all and b"\r\n\r\n" in buf:
                break
            head, sep, rest = buf.partition(b"\r\n\r\n")
            if sep:
                length = None
                for line in head.split(b"\r\n")[1:]:
                    k, _, v = line.partition(b":")
                    if k.strip().lower() == b"content-length":
                        length = int(v.strip())
                if length is not None and len(rest) >= length:
                    break
    except (socket.timeout, ConnectionResetError):
        pass
    status = None
    if buf.startswith(b"HTTP/"):
        try:
            status = int(buf.split(b" ", 2)[1])
        except (IndexError, ValueError):
            pass
    return status, buf


def ws_key():
    return base64.b64encode(os.urandom(16)).decode()


def ws_frame(payload, opcode=1, mask=True):
    """One client-to-server WebSocket frame (masked, FIN set)."""
    if isinstance(payload, str):
        payload = payload.encode()
    head = bytes([0x80 | opcode])
    n = len(payload)
    mbit = 0x80 if mask else 0
    if n < 126:
        head += bytes([mbit | n])
    elif n < 65536:
        head += bytes([mbit | 126]) + struct.pack(">H", n)
    else:
        head += bytes([mbit | 127]) + struct.pack(">Q", n)
    if not mask:
        return head + payload
    key = os.urandom(4)
    masked = bytes(b ^ key[i % 4] for i, b in enumerate(payload)) if n < 4096 else _mask(payload, key)
    return head + key + masked


def _mask(payload, key):
    k = int.from_bytes(key * ((len(payload) + 3) // 4), "little")
    padded = payload + b"\0" * ((4 - len(payload) % 4) % 4)
    out = (int.from_bytes(padded, "little") ^ k).to_bytes(len(padded), "little")
    return out[:len(payload)]


def raw_ws_connect(server, rcvbuf=None, origin=None, timeout=10):
    """A WebSocket handshake by hand; returns (socket, bytes read past the 101 headers)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.settimeout(timeout)
    s.connect(("127.0.0.1", server.ws_port))
    req = ("GET /ws HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
           "Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n" % (server.ws_port, ws_key()))
    if origin:
        req += "Origin: %s\r\n" % origin
    s.sendall((req + "\r\n").encode())
    buf = b""
    while b"\r\n\r\n" not in buf:
        chunk = s.recv(4096)
        if not chunk:
            raise AssertionError("WebSocket handshake: connection closed after %r" % buf)
        buf += chunk
    head, _, rest = buf.partition(b"\r\n\r\n")
    if not head.startswith(b"HTTP/1.1 101"):
        raise AssertionError("WebSocket handshake answered %r" % head[:200])
    return s, rest


# ---- images ---------------------------------------------------------------------------------

def png_bytes(width, height, rgb=(200, 100, 50)):
    """A valid 8-bit RGB PNG."""
    import zlib

    def chunk(tag, data):
        body = tag + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xffffffff)

    row = b"\0" + bytes(rgb) * width
    raw = row * height
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def read_ws_frames(sock, timeout=10.0, stop_on_close=True, until=None):
    """Server-to-client WebSocket frames from a raw socket: [(opcode, payload)] until a close
    frame (then its payload starts with the close code), until(opcode, payload) is true, EOF or
    `timeout`."""
    sock.settimeout(timeout)
    deadline = time.monotonic() + timeout
    buf = bytearray()
    out = []

    def need(n):
        while len(buf) < n:
            if time.monotonic() > deadline:
                raise socket.timeout()
            chunk = sock.recv(65536)
            if not chunk:
                raise EOFError()
            buf.extend(chunk)

    try:
        while True:
            need(2)
            opcode, n = buf[0] & 0x0F, buf[1] & 0x7F
            pos = 2
            if n == 126:
                need(4)
                n = struct.unpack(">H", bytes(buf[2:4]))[0]
                pos = 4
            elif n == 127:
                need(10)
                n = struct.unpack(">Q", bytes(buf[2:10]))[0]
                pos = 10
            need(pos + n)
            fin = buf[0] & 0x80
            if opcode == 0 and out:  # a continuation: the rest of the message before it
                out[-1] = (out[-1][0], out[-1][1] + bytes(buf[pos:pos + n]))
            else:
                out.append((opcode, bytes(buf[pos:pos + n])))
            del buf[:pos + n]
            if not fin and opcode != 8:
                continue
            opcode = out[-1][0] if opcode == 0 else opcode  # the whole message's
            if opcode == 8 and stop_on_close:
                break
            if until is not None and until(opcode, out[-1][1]):
                break
    except (socket.timeout, EOFError, ConnectionResetError, BrokenPipeError):
        pass
    return out


def close_code_of(frames):
    for opcode, payload in frames:
        if opcode == 8:
            return struct.unpack(">H", payload[:2])[0] if len(payload) >= 2 else 1005
    return None
