"""glint serve against hostile clients (docs/protocol.md, "Limits"): no input crashes it, every
budget is checked before the work, and every request is answered.

Each class is one class of attack found by an independent test of the server:
* text that breaks a UTF-8 character inside the JSON parser's error message (it crashed the
  process with no token needed), over the WebSocket and over every REST route with a body;
* floods past the message rate: every op, undo and redo still gets its ack or reject with its
  seq, and requests with a seq get their errors with it;
* budgets checked before the work: body sizes per route, JSON values per message, a document's
  layer memory, imports resampled to the layer before they become an op, OBJ size, header count;
* connections: idle handshakes never lock a newcomer out; a client that does not read is told
  `too-slow` with close code 4008.
"""
import asyncio
import base64
import json
import os
import socket
import struct
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

DOC = "fig7-trefoil"

# Bodies that are not UTF-8 JSON: a character the parser's message would cut in two ("é" is
# c3 a9 and nlohmann quotes c3 alone), the same inside an object, and bytes that are no UTF-8.
BROKEN_TEXTS = ["\u00e9", '{"t":1\u00e9}', '["\u20ac"x]']
BROKEN_BYTES = [b"\xc3\xa9", b'{"t":1\xc3\xa9}', b'{"name": "\xff"}', b"\xc3", b'{"a":"\xed\xa0\x80"}']


class Utf8(U.SharedServerCase):
    """The JSON parser's errors stay valid UTF-8, so an error reply can always be written."""

    def test_websocket_before_and_after_hello(self):
        U.run_async(self._websocket())

    async def _websocket(self):
        s = self.server
        edit = self.docs[DOC]["edit_token"]
        for text in BROKEN_TEXTS:
            c = await U.WsClient.connect(s, "before hello")
            await c.send(text)
            msg = await c.wait_type("error", 10)
            self.assertEqual(msg["code"], "bad-json", U.short(msg))
            self.assertEqual(msg["pointer"], "")
            self.assertIn("invalid JSON at line 1", msg["message"])
            # The connection and the process both survive: a hello still works on it.
            await c.send({"type": "hello", "protocol": 1, "doc": DOC, "token": edit, "name": "u"})
            await c.wait_type("welcome", 10)
            await c.send(text)
            await c.wait_msg(lambda m: m.get("type") == "error" and m.get("code") == "bad-json",
                             10, 1)
            await c.ping()
            await c.close()
        self.assertServerAlive(s)

    def test_rest_bodies(self):
        s = self.server
        edit = self.docs[DOC]["edit_token"]
        routes = [("POST", "/api/docs", None), ("POST", "/api/docs/%s/rename" % DOC, edit),
                  ("POST", "/api/docs/%s/ops" % DOC, edit), ("PUT", "/api/docs/%s" % DOC, edit),
                  ("POST", "/api/fit", None), ("POST", "/api/docs/%s/duplicate" % DOC, edit),
                  ("POST", "/api/docs/%s/pick" % DOC, edit)]
        before = s.document(DOC)
        for method, path, token in routes:
            for body in BROKEN_BYTES + [t.encode() for t in BROKEN_TEXTS]:
                status, got = s.json(method, path, body=body, token=token,
                                     headers={"Content-Type": "application/json"})
                what = "%s %s %r: %d %s" % (method, path, body, status, U.short(got))
                self.assertEqual(status, 400, what)
                self.assertEqual(got["error"]["code"], "bad-json", what)
                self.assertEqual(got["error"]["pointer"], "", what)
                self.assertIn("invalid JSON at line 1, column ", got["error"]["message"], what)
        for body in BROKEN_BYTES[2:]:
            _, got = s.json("POST", "/api/fit", body=body)
            self.assertIn("invalid UTF-8", got["error"]["message"])
        after = s.document(DOC)
        self.assertEqual(after["version"], before["version"])
        self.assertEqual(after["name"], before["name"])


class EveryRequestAnswered(U.SharedServerCase):
    """A flood past the message rate still answers every op by its seq."""

    def test_flood_of_ops_and_undos(self):
        U.run_async(self._flood(), timeout=120)

    async def _flood(self):
        s = self.server
        scratch = s.new_doc("default", name="flood")
        c = await U.WsClient.join(s, scratch["id"], scratch["edit_token"], "flood")
        n = 3000
        for i in range(n):
            if i % 10 == 9:
                msg = {"type": "undo" if i % 20 == 9 else "redo", "seq": i + 1}
            else:
                msg = {"type": "op", "seq": i + 1,
                       "op": {"kind": "rename-configuration", "config": 0, "name": "n%d" % i}}
            await c.send(msg)
        await c.wait_until(lambda: len(c.replies) == n or c.closed, 90,
                           "a reply to each of %d messages" % n)
        self.assertFalse(c.closed, "closed with %s" % c.close_code)
        unseq = [m for m in c.messages if m.get("type") == "error"]
        self.assertEqual(unseq, [], "errors without a seq: %s" % U.short(unseq[:3]))
        codes = {r.get("code") for r in c.replies.values() if r["type"] == "reject"}
        self.assertIn("rate-limited", codes)
        self.assertLessEqual(codes, {"rate-limited", "nothing-to-undo", "nothing-to-redo"})
        await c.ping()
        await c.close()

    def test_errors_of_requests_with_a_seq_carry_it(self):
        U.run_async(self._seq_errors())

    async def _seq_errors(self):
        s = self.server
        c = await U.WsClient.join(s, DOC, self.docs[DOC]["view_token"], "seq")
        cases = [
            {"type": "weights", "seq": 71, "light": [0, 0, 0]},
            {"type": "weights", "seq": 72, "light": [0, 0, "up"]},
            {"type": "pick", "seq": 73, "x": -1, "y": 0},
            {"type": "pick", "seq": 74, "x": 0, "y": 0, "extra": 1},
            {"type": "op", "seq": 75, "op": {"kind": "teleport"}},
        ]
        for case in cases:
            start = len(c.messages)
            await c.send(case)
            msg = await c.wait_msg(lambda m: m.get("type") in ("error", "reject", "pick", "weights"),
                                   10, start)
            self.assertEqual(msg.get("seq"), case["seq"], "%s got %s" % (case, U.short(msg)))
            self.assertIn(msg["type"], ("error", "reject"), U.short(msg))
        await c.close()


def raw_request(port, head, body=b"", timeout=10):
    """Sends raw HTTP bytes; returns (status, body) of the answer (read up to its
    Content-Length: the connection may stay open)."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        s.sendall(head + body)
        data = b""
        while True:
            try:
                chunk = s.recv(65536)
            except (ConnectionResetError, socket.timeout):
                break
            if not chunk:
                break
            data += chunk
            head_end = data.find(b"\r\n\r\n")
            if head_end >= 0:
                length = [int(line.split(b":", 1)[1]) for line in data[:head_end].split(b"\r\n")
                          if line.lower().startswith(b"content-length:")]
                if length and len(data) >= head_end + 4 + length[0]:
                    break
    status = int(data.split(b" ", 2)[1]) if data.startswith(b"HTTP/1.1 ") else 0
    return status, data.split(b"\r\n\r\n", 1)[-1]


def layer_doc(configs, side):
    """A document of `configs` configurations with fill layers of side x side (tiny as JSON)."""
    with open(os.path.join(U.SOURCE, "examples", "default.json")) as f:
        base = json.load(f)["document"]
    base["highlight"]["layerSize"] = side
    one = base["highlight"]["configs"][0]
    base["highlight"]["configs"] = []
    for k in range(configs):
        c = json.loads(json.dumps(one))
        c["key"] = [0.1 * k, 0.05, 1.0]
        c["name"] = "k%d" % k
        base["highlight"]["configs"].append(c)
    return base


class Budgets(U.SharedServerCase):
    """Every budget is checked before the work it bounds."""

    def test_body_limits_per_route_before_reading(self):
        s = self.server
        # A fit body over 8 MiB is refused from its Content-Length: nothing is sent after the
        # headers, and the answer comes at once.
        t0 = time.monotonic()
        status, body = raw_request(s.port, b"POST /api/fit HTTP/1.1\r\nHost: x\r\n"
                                   b"Content-Type: application/json\r\n"
                                   b"Content-Length: 30000000\r\n\r\n")
        self.assertEqual(status, 413, body)
        self.assertEqual(json.loads(body)["error"]["code"], "too-large")
        self.assertLess(time.monotonic() - t0, 5)
        edit = self.docs[DOC]["edit_token"].encode()
        status, body = raw_request(s.port, b"POST /api/docs/" + DOC.encode() + b"/rename HTTP/1.1"
                                   b"\r\nHost: x\r\nAuthorization: Bearer " + edit +
                                   b"\r\nContent-Length: 1000000\r\n\r\n")
        self.assertEqual(status, 413, body)

    def test_json_value_budget(self):
        # Two million tiny numbers fit in 8 MiB but would be a tree of ~100 MB: the parser
        # stops at the budget and names where.
        body = b'{"points": [' + b",".join([b"[0,0]"] * 400000) + b"]}"
        before = self.server.rss_kb()
        status, got = self.server.json("POST", "/api/fit", body=body,
                                       headers={"Content-Type": "application/json"})
        self.assertEqual(status, 413, U.short(got))
        self.assertEqual(got["error"]["code"], "too-large")
        self.assertIn("more than 1000000 JSON values", got["error"]["message"])
        self.assertEqual(got["error"]["pointer"], "/points")
        grew = self.server.rss_kb() - before
        self.assertLess(grew, 150 * 1024, "the server grew by %d MB" % (grew // 1024))

    def test_header_count(self):
        s = self.server
        head = b"GET /api/config HTTP/1.1\r\nHost: x\r\n" + b"".join(
            b"X-H%d: v\r\n" % i for i in range(2000)) + b"\r\n"
        status, body = raw_request(s.port, head)
        self.assertEqual(status, 431, body[:200])
        self.assertEqual(json.loads(body)["error"]["code"], "too-large")

    def test_document_layer_budget(self):
        s = self.server
        # 16 configurations of 1024^2 would be 16 M texels (256 MB): refused at creation, by
        # PUT and by add-configuration, naming the field.
        before = s.rss_kb()
        status, got = s.json("POST", "/api/docs", body={"document": layer_doc(16, 1024)})
        grew = s.rss_kb() - before
        self.assertEqual(status, 413, U.short(got))
        # Refused from its JSON, before decoding would allocate the layers.
        self.assertLess(grew, 64 * 1024, "a refused document grew the server by %d MB" %
                        (grew // 1024))
        self.assertEqual(got["error"]["code"], "too-large")
        self.assertEqual(got["error"]["pointer"], "/document/highlight/configs")
        self.assertIn("at most 4194304", got["error"]["message"])
        _, made = s.json("POST", "/api/docs", body={"document": layer_doc(4, 1024)}, expect=201)
        status, got = s.json("PUT", "/api/docs/%s" % made["id"], token=made["edit_token"],
                             body={"document": layer_doc(5, 1024)})
        self.assertEqual((status, got["error"]["code"]), (413, "too-large"), U.short(got))
        status, got = s.json("POST", "/api/docs/%s/ops" % made["id"], token=made["edit_token"],
                             body={"op": {"kind": "add-configuration", "key": [0.5, 0.5, 1]}})
        self.assertEqual((status, got["error"]["code"]), (413, "too-large"), U.short(got))
        self.assertEqual(got["error"]["pointer"], "/op/highlight/configs")
        self.assertEqual(s.document(made["id"])["version"], 0)
        # 16 configurations of 512^2 fit.
        s.json("POST", "/api/docs", body={"document": layer_doc(16, 512)}, expect=201)

    def test_import_is_resampled_to_the_layer(self):
        U.run_async(self._import())

    async def _import(self):
        s = self.server
        scratch = s.new_doc("default", name="import")  # 128 x 128 layers
        watchers = [await U.WsClient.join(s, scratch["id"], scratch["view_token"], "w%d" % i)
                    for i in range(2)]
        png = U.png_bytes(2048, 2048, (10, 200, 30))
        self.assertLess(len(png), 64 * 1024)
        status, got = s.json("POST", "/api/docs/%s/layers/0/color" % scratch["id"], body=png,
                             token=scratch["edit_token"], headers={"Content-Type": "image/png"})
        self.assertEqual(status, 200, U.short(got))
        for w in watchers:
            op = await w.wait_type("op", 20)
            self.assertEqual((op["op"]["width"], op["op"]["height"]), (128, 128), U.short(op))
            self.assertLess(len(json.dumps(op)), 2 * 1024 * 1024)
            self.assertFalse(w.closed)
            await w.ping()
            await w.close()
        stored = s.all_ops(scratch["id"])[-1]["op"]
        self.assertEqual((stored["width"], stored["height"]), (128, 128))
        texels = base64.b64decode(stored["data"])
        self.assertEqual(len(texels), 128 * 128 * 3 * 4)
        # A flat image stays flat through the box filter: every texel is the PNG's colour.
        srgb = [(v / 255 + 0.055) / 1.055 for v in (10, 200, 30)]
        expected = [x ** 2.4 for x in srgb]
        for i in (0, 128 * 64 + 64, 128 * 128 - 1):
            got = struct.unpack_from("<3f", texels, 12 * i)
            for g, e in zip(got, expected):
                self.assertAlmostEqual(g, e, delta=0.002)

    def test_obj_limits(self):
        s = self.server
        scratch = s.new_doc("default", name="mesh")
        # 1.2 M triangles of one vertex triple: refused by the scan with the line past the limit.
        obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + b"f 1 2 3\n" * 1_200_000
        status, got = s.json("POST", "/api/docs/%s/mesh" % scratch["id"], body=obj,
                             token=scratch["edit_token"], headers={"Content-Type": "text/plain"})
        self.assertEqual(status, 415, U.short(got))
        self.assertEqual(got["error"]["pointer"], "/line/1000004")
        self.assertIn("more than 1,000,000 triangles", got["error"]["message"])


class Revocation(U.SharedServerCase):
    """The owner revokes a share link: its holders are closed and it never works again."""

    def test_rotate_the_view_and_the_edit_token(self):
        U.run_async(self._rotate(), timeout=60)

    async def _rotate(self):
        s = self.server
        doc = s.new_doc("default", name="shared")
        old_view, old_edit = doc["view_token"], doc["edit_token"]
        viewer = await U.WsClient.join(s, doc["id"], old_view, "viewer")
        editor = await U.WsClient.join(s, doc["id"], old_edit, "editor")
        owner = await U.WsClient.join(s, doc["id"], s.owner_token, "owner")
        # Only the owner may revoke; an editor may not.
        status, got = s.json("POST", "/api/docs/%s/tokens/view" % doc["id"], token=old_edit)
        self.assertEqual(status, 401, U.short(got))
        status, got = s.json("POST", "/api/docs/%s/tokens/both" % doc["id"], token=s.owner_token)
        self.assertEqual(status, 404, U.short(got))
        _, got = s.json("POST", "/api/docs/%s/tokens/view" % doc["id"], token=s.owner_token,
                        expect=200)
        new_view = got["view_token"]
        self.assertNotEqual(new_view, old_view)
        self.assertEqual(got["edit_token"], old_edit)
        self.assertEqual(await viewer.wait_closed(10), 4005)
        self.assertFalse(editor.closed)
        # The old link opens nothing, over REST or the WebSocket; the new one does.
        status, _ = s.json("GET", "/api/docs/%s" % doc["id"], token=old_view)
        self.assertEqual(status, 401)
        again = await U.WsClient.join(s, doc["id"], old_view, "again", expect_welcome=False)
        msg = await again.wait_type(("welcome", "error"), 10)
        self.assertEqual((msg["type"], msg["code"]), ("error", "unauthorized"))
        s.json("GET", "/api/docs/%s" % doc["id"], token=new_view, expect=200)
        # The edit link: its editor goes, the owner's own connection stays.
        _, got = s.json("POST", "/api/docs/%s/tokens/edit" % doc["id"], token=s.owner_token,
                        expect=200)
        self.assertEqual(await editor.wait_closed(10), 4005)
        await owner.ping()
        status, _ = s.json("POST", "/api/docs/%s/rename" % doc["id"], token=old_edit,
                           body={"name": "x"})
        self.assertEqual(status, 401)
        # The store holds the new tokens (what a restart reads).
        listed = s.docs()[doc["id"]]
        self.assertEqual((listed["edit_token"], listed["view_token"]),
                         (got["edit_token"], new_view))
        await owner.close()
        await again.close()


class StoredMeshes(U.ServerCase):
    """An uploaded mesh is not parsed at start, yet draws after a restart."""

    def test_an_uploaded_mesh_draws_after_a_restart(self):
        s = self.start_server()
        try:
            doc = s.new_doc("default", name="mesh")
            # A flat quad facing the camera: nothing like the sphere.
            obj = b"v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n"
            _, got = s.json("POST", "/api/docs/%s/mesh" % doc["id"], body=obj,
                            token=doc["edit_token"], headers={"Content-Type": "text/plain"},
                            expect=200)
            self.assertEqual(got["triangles"], 2)
            still = "/api/docs/%s/render?size=64x64&format=png" % doc["id"]
            status, _, quad = s.request("GET", still, token=doc["edit_token"])
            self.assertEqual(status, 200)
            s.stop()
            s.start()
            status, _, again = s.request("GET", still, token=doc["edit_token"])
            self.assertEqual(status, 200, again[:200])
            self.assertEqual(again, quad, "the mesh drew differently after the restart")
            s.json("POST", "/api/docs/%s/ops" % doc["id"], token=doc["edit_token"],
                   body={"op": {"kind": "set-mesh", "mesh": "sphere"}}, expect=200)
            _, _, sphere = s.request("GET", still, token=doc["edit_token"])
            self.assertNotEqual(sphere, quad)
        finally:
            s.cleanup()


class Connections(U.ServerCase):
    """Connections that never say hello, and clients that never read."""

    server_args = ("--ops-per-second", "1000")

    @classmethod
    def setUpClass(cls):
        cls.server = cls.start_server()
        cls.docs = cls.server.docs()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()

    def test_idle_handshakes_never_lock_a_newcomer_out(self):
        U.run_async(self._idle(), timeout=120)

    async def _idle(self):
        s = self.server
        view = self.docs[DOC]["view_token"]
        idle = []
        for i in range(300):  # upgraded, silent
            idle.append(await U.WsClient.connect(s, "idle%d" % i))
        raw = [socket.create_connection(("127.0.0.1", s.ws_port)) for _ in range(300)]
        try:
            took = []
            for _ in range(5):
                t0 = time.monotonic()
                c = await U.WsClient.join(s, DOC, view, "newcomer")
                took.append(time.monotonic() - t0)
                await c.close()
            self.assertLess(max(took), 2.0, "hello took %s" % took)
            evicted = [c for c in idle if c.closed]
            self.assertGreater(len(evicted), 200, "the oldest idle connections make room")
            codes = {c.close_code for c in evicted}
            self.assertLessEqual(codes, {1013, 1006}, codes)
        finally:
            for r in raw:
                r.close()
            await asyncio.gather(*(c.close() for c in idle))
        self.assertServerAlive(s)

    def test_a_client_that_does_not_read_is_told_too_slow(self):
        U.run_async(self._slow(), timeout=120)

    def test_a_client_that_reads_only_much_later_still_finds_the_close(self):
        # Past the 10 s in which a write in flight used to end or be cut: the close frame must
        # already be in the socket's buffers, behind the last frame written.
        U.run_async(self._slow(read_after_s=15), timeout=150)

    async def _slow(self, read_after_s=0):
        s = self.server
        scratch = s.new_doc("default", name="slow")
        # A raw WebSocket client with a small receive buffer that stops reading after welcome.
        sock = socket.socket()
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        sock.connect(("127.0.0.1", s.ws_port))
        sock.sendall(b"GET /ws HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\n"
                     b"Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                     b"Sec-WebSocket-Version: 13\r\n\r\n")
        upgrade = b""
        while b"\r\n\r\n" not in upgrade:  # RFC 6455: no frame before the 101
            upgrade += sock.recv(1)
        hello = json.dumps({"type": "hello", "protocol": 1, "doc": scratch["id"],
                            "token": scratch["view_token"], "name": "slow"}).encode()
        mask = b"\x01\x02\x03\x04"
        length = (bytes([0x80 | len(hello)]) if len(hello) < 126
                  else bytes([0x80 | 126]) + struct.pack(">H", len(hello)))
        sock.sendall(b"\x81" + length + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(hello)))
        time.sleep(0.5)
        editor = await U.WsClient.join(s, scratch["id"], scratch["edit_token"], "editor")
        # Whole-layer ops (~200 kB each with their effect) until the slow one is over 64 MiB.
        pixels = base64.b64encode(struct.pack("<f", 0.5) * (128 * 128 * 3)).decode()
        for i in range(450):
            await editor.send_op({"kind": "set-layer", "config": 0, "layer": "color",
                                  "width": 128, "height": 128, "encoding": "f32le-base64",
                                  "data": pixels})
            if i % 50 == 49:
                await editor.wait_reply(editor.seq, 30)
        await editor.wait_reply(editor.seq, 60)
        if read_after_s:
            await asyncio.sleep(read_after_s)
        # The server dropped what waited for it at once: its memory is not held.
        # Now read everything the slow client was sent: it ends with too-slow and close 4008.
        sock.settimeout(20)
        data = b""
        while True:
            try:
                chunk = sock.recv(1 << 20)
            except (socket.timeout, ConnectionResetError):
                break
            if not chunk:
                break
            data += chunk
        sock.close()
        self.assertIn(b'"code":"too-slow"', data)
        self.assertIn(b"\x88", data[-40:])
        close_at = data.rindex(b"\x88")
        code = struct.unpack(">H", data[close_at + 2:close_at + 4])[0]
        self.assertEqual(code, 4008)
        await editor.ping()
        await editor.close()
        self.assertServerAlive(s)


if __name__ == "__main__":
    U.main()
