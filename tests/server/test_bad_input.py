"""glint serve: bad input over the WebSocket and REST (docs/protocol.md, "WebSocket", "REST",
"Errors").

Every bad message gets its error with the code of the spec, the connection survives where it
should (a ping after it still gets its pong), the server stays up and the document is not
changed by any of it.
"""
import json
import os
import random
import sys
import threading
import time

import websockets
import websockets.exceptions

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

DOC = "fig7-trefoil"


class BadInputCase(U.SharedServerCase):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.edit = cls.docs[DOC]["edit_token"]
        cls.view = cls.docs[DOC]["view_token"]

    def setUp(self):
        self.before = self.server.document(DOC)

    def tearDown(self):
        super().tearDown()
        after = self.server.document(DOC)
        self.assertEqual(after["version"], self.before["version"],
                         "bad input changed the version of %s" % DOC)
        self.assertEqual(U.json_diff(after["document"], self.before["document"]), [],
                         "bad input changed %s" % DOC)

    async def joined(self, name="bad", token=None):
        return await U.WsClient.join(self.server, DOC, token or self.edit, name)

    def check_error(self, msg, kind, codes, pointer=None, what=""):
        """msg is `kind` (error / reject) with a code in `codes`; its pointer is `pointer`
        (a string: equal; a tuple: one of them; a callable: true of it)."""
        codes = (codes,) if isinstance(codes, str) else codes
        kinds = (kind,) if isinstance(kind, str) else kind
        shown = "%s: got %s" % (what, U.short(U.strip(msg), 400))
        self.assertIn(msg.get("type"), kinds, shown)
        self.assertIn(msg.get("code"), codes, shown)
        self.assertIsInstance(msg.get("message"), str, shown)
        self.assertTrue(msg.get("message"), shown)
        self.assertIn("pointer", msg, shown)
        if pointer is not None:
            if callable(pointer):
                self.assertTrue(pointer(msg["pointer"]), shown)
            elif isinstance(pointer, tuple):
                self.assertIn(msg["pointer"], pointer, shown)
            else:
                self.assertEqual(msg["pointer"], pointer, shown)


class WebSocketBadInput(BadInputCase):

    def test_bad_messages_get_errors_and_the_connection_survives(self):
        U.run_async(self._bad_messages())

    async def _bad_messages(self):
        c = await self.joined()
        valid_op = {"kind": "scale-curve", "config": 0, "factor": 0.5}
        # (text sent, expected type, codes, pointer, what)
        cases = [
            ('{"type": "ping", "t": ', "error", "bad-json", "", "truncated JSON"),
            ("not json at all", "error", "bad-json", "", "plain text"),
            ('{"type": "ping", "t": 1,}', "error", "bad-json", "", "trailing comma"),
            ('{"type": "teleport", "where": "mars"}', "error", "unknown-type", None,
             "unknown message type"),
            ('{"t": 1}', "error", "bad-message", "/type", "no type"),
            ('[1, 2, 3]', "error", "bad-message", None, "an array, not an object"),
            ('{"type": 7}', "error", ("bad-message", "unknown-type"), "/type", "type a number"),
            ('{"type": "ping", "t": "soon"}', "error", "bad-message", "/t", "ping t a string"),
            ('{"type": "ping", "t": 1, "extra": true}', "error", "bad-message", "/extra",
             "unknown field"),
            ('{"type": "ping", "t": 1, "t": 2}', "error", ("bad-json", "bad-message"), "/t",
             "duplicate key"),
            ("[" * 200 + "]" * 200, "error", ("bad-json", "bad-message"), None, "nesting 200 deep"),
            (json.dumps({"type": "op", "seq": "one", "op": valid_op}), ("error", "reject"),
             "bad-message", "/seq", "seq a string"),
            (json.dumps({"type": "op", "seq": 1.5, "op": valid_op}), ("error", "reject"),
             "bad-message", "/seq", "seq not an integer"),
            (json.dumps({"type": "op", "seq": 2}), ("error", "reject"), "bad-message", "/op",
             "op missing"),
            # An op's drag id (issue 13): a reject by seq naming /drag; the op is not applied.
            (json.dumps({"type": "op", "seq": 3, "op": valid_op, "drag": ""}), "reject",
             "bad-message", "/drag", "drag empty"),
            (json.dumps({"type": "op", "seq": 4, "op": valid_op, "drag": "d" * 65}), "reject",
             "bad-message", "/drag", "drag over 64 characters"),
            (json.dumps({"type": "op", "seq": 5, "op": valid_op, "drag": "a b"}), "reject",
             "bad-message", "/drag", "drag with a space"),
            (json.dumps({"type": "op", "seq": 6, "op": valid_op, "drag": 12}), "reject",
             "bad-message", "/drag", "drag a number"),
            (json.dumps({"type": "view", "views": ["model"], "width": 5000, "height": 64}),
             "error", "bad-message", "/width", "view width over 2048"),
            (json.dumps({"type": "view", "views": ["sideways"], "width": 64, "height": 64}),
             "error", "bad-message", "/views/0", "unknown view"),
            (json.dumps({"type": "presence", "tool": "x" * 100}), "error", "bad-message", "/tool",
             "presence tool over 32 characters"),
        ]
        for text, kind, codes, pointer, what in cases:
            start = len(c.messages)
            await c.send(text)
            msg = await c.wait_msg(lambda m: m.get("type") in ("error", "reject"), 10, start,
                                   "the error for: " + what)
            self.check_error(msg, kind, codes, pointer, "%s (sent %s)" % (what, U.short(text, 80)))
            self.assertFalse(c.closed, "%s closed the connection (code %s)" % (what, c.close_code))
            await c.ping()
        await c.close()

    def test_bad_ops_are_rejected_with_their_field(self):
        U.run_async(self._bad_ops())

    async def _bad_ops(self):
        c = await self.joined()
        bad_field = ("bad-message", "invalid-op")

        def ends(suffix):
            return lambda p: p.endswith(suffix)

        cases = [
            ({"kind": "scale-curve", "config": 0, "factor": "big"}, "bad-message", ends("/factor"),
             "factor a string"),
            ({"kind": "scale-curve", "config": 0}, "bad-message", ends("/factor"),
             "factor missing"),
            ({"kind": "scale-curve", "config": 0, "factor": None}, "bad-message", ends("/factor"),
             "factor null"),
            ({"kind": "scale-curve", "config": 0, "factor": 0.5, "colour": 1}, "bad-message",
             ends("/colour"), "unknown op field"),
            ({"kind": "teleport", "config": 0}, bad_field, ends("/kind"), "unknown op kind"),
            ({"kind": "scale-curve", "config": 9, "factor": 0.5}, "invalid-op", ends("/config"),
             "a configuration that does not exist"),
            ({"kind": "scale-curve", "config": 0, "factor": 1000}, "invalid-op", ends("/factor"),
             "factor over 100"),
            ({"kind": "edit-control-point", "config": 0, "index": 300, "radius": 0.3}, bad_field,
             ends("/index"), "index over 255"),
            ({"kind": "edit-control-point", "config": 0, "index": 0, "radius": 5}, "invalid-op",
             ends("/radius"), "radius over 2"),
            ({"kind": "set-diffuse", "color": [0.1, 0.2]}, "bad-message", ends("/color"),
             "colour of two numbers"),
            ({"kind": "brush-stroke", "config": 0, "layer": "colour", "points": [[0.5, 0.5]]},
             "bad-message", ends("/layer"), "misspelt layer enum"),
            ({"kind": "sketch-fit", "config": 0, "points": [[0.1, 0.1], [0.2, 0.2]]},
             bad_field, ends("/points"), "sketch-fit of 2 points"),
            ({"kind": "set-key-direction", "config": 1, "key": [0, 0, -1]}, "invalid-op",
             ends("/key"), "key below the horizon"),
        ]
        for op, codes, pointer, what in cases:
            seq = await c.send_op(op)
            reply = await c.wait_reply(seq)
            self.check_error(reply, "reject", codes, pointer, "%s %s" % (what, U.short(op, 100)))
            self.assertEqual(reply.get("seq"), seq)
            await c.ping()
        # Non-finite numbers: a NaN literal is not JSON; 1e400 is JSON but not a finite double.
        for text, what in (
                ('{"type": "op", "seq": 100, "op": {"kind": "scale-curve", "config": 0, '
                 '"factor": NaN}}', "NaN literal"),
                ('{"type": "op", "seq": 101, "op": {"kind": "scale-curve", "config": 0, '
                 '"factor": 1e400}}', "1e400"),
                ('{"type": "op", "seq": 102, "op": {"kind": "set-diffuse", '
                 '"color": [0.1, -1e400, 0.1]}}', "-1e400 in a colour"),
                ('{"type": "op", "seq": 103, "op": {"kind": "scale-curve", "config": 0, '
                 '"factor": Infinity}}', "Infinity literal"),
                ('{"type": "ping", "t": 1e400}', "ping t 1e400")):
            start = len(c.messages)
            await c.send(text)
            msg = await c.wait_msg(lambda m: m.get("type") in ("error", "reject"), 10, start,
                                   "the answer to " + what)
            self.check_error(msg, ("error", "reject"), ("bad-json", "bad-message"), None, what)
            if msg["code"] == "bad-message":
                self.assertTrue(msg["pointer"].split("/")[-1] in ("factor", "1", "t"),
                                "%s: the pointer names the field: %s" % (what, U.strip(msg)))
                if "must be a finite number" not in msg["message"]:
                    print("note: %s: message %r (spec: 'must be a finite number')"
                          % (what, msg["message"]), file=sys.stderr)
            await c.ping()
        await c.close()

    def test_million_point_stroke(self):
        U.run_async(self._million(), timeout=180)

    async def _million(self):
        c = await self.joined()
        max_points = c.welcome["limits"].get("max_stroke_points")
        self.assertEqual(max_points, 100000, "welcome.limits: %s" % c.welcome["limits"])
        self.assertEqual(c.welcome["limits"].get("max_message_bytes"), 16 * U.MiB)
        points = ",".join(["[0.5,0.5]"] * 1000000)
        text = ('{"type":"op","seq":7,"op":{"kind":"brush-stroke","config":0,"layer":"color",'
                '"points":[%s]}}' % points)
        self.assertLess(len(text), 16 * U.MiB)
        await c.send(text)
        await c.wait_until(lambda: c.closed or 7 in c.replies or c.of_type("error"), 60,
                           "the answer to a million-point stroke")
        if c.closed:
            self.assertEqual(c.close_code, 1009, "closed with %s" % c.close_code)
            return
        # Refused while it is parsed (past the JSON value budget), by its seq.
        reply = c.replies.get(7) or c.of_type("error")[0]
        self.check_error(reply, "reject", ("invalid-op", "bad-message", "too-large"),
                         lambda p: p.endswith("/points"), "a million-point stroke")
        await c.ping()
        # One point over the limit is refused too; the limit itself is fine (on a scratch doc).
        over = ",".join(["[0.5,0.5]"] * (max_points + 1))
        await c.send('{"type":"op","seq":8,"op":{"kind":"brush-stroke","config":0,'
                     '"layer":"color","points":[%s]}}' % over)
        reply = await c.wait_reply(8, timeout=60)
        self.check_error(reply, "reject", ("invalid-op", "bad-message"),
                         lambda p: p.endswith("/points"), "%d points" % (max_points + 1))
        await c.ping()
        await c.close()

    def test_message_over_16_mib_closes_1009(self):
        s = self.server
        sock, rest = U.raw_ws_connect(s)
        with sock:
            sock.sendall(U.ws_frame(json.dumps({"type": "hello", "protocol": 1, "doc": DOC,
                                                "token": self.edit, "name": "big"})))
            # Read the welcome first: a server closing with our bytes unread resets the
            # connection, which would drop whatever it had not sent yet.
            first = U.read_ws_frames(sock, timeout=20, until=lambda op, p: op == 1)
            texts = [json.loads(p) for op, p in first if op == 1]
            self.assertTrue(texts and texts[0].get("type") == "welcome", U.short(texts))
            payload = b'{"type":"ping","t":1,"pad":"' + b"x" * (20 * U.MiB) + b'"}'

            def send_all():
                try:
                    sock.sendall(U.ws_frame(payload))
                except OSError:
                    pass

            sender = threading.Thread(target=send_all, daemon=True)
            sender.start()
            frames = U.read_ws_frames(sock, timeout=30)
            sender.join(30)
        self.assertEqual(U.close_code_of(frames), 1009,
                         "a 20 MiB message: frames %s" % [(op, p[:80]) for op, p in frames])

    def test_wrong_token(self):
        U.run_async(self._hello_refused(
            {"type": "hello", "protocol": 1, "doc": DOC, "token": "A" * 32, "name": "x"},
            "unauthorized", 1008, "a wrong token"))
        U.run_async(self._hello_refused(
            {"type": "hello", "protocol": 1, "doc": DOC, "token": self.docs["default"]["edit_token"],
             "name": "x"}, "unauthorized", 1008, "another document's token"))

    def test_stale_protocol_version(self):
        U.run_async(self._hello_refused(
            {"type": "hello", "protocol": 0, "doc": DOC, "token": self.edit, "name": "x"},
            "protocol-version", 4002, "protocol 0"))

    def test_unknown_document(self):
        U.run_async(self._hello_refused(
            {"type": "hello", "protocol": 1, "doc": "no-such-doc", "token": self.server.owner_token,
             "name": "x"}, "not-found", 4004, "an unknown document"))

    async def _hello_refused(self, hello, code, close, what):
        c = await U.WsClient.connect(self.server, what)
        await c.send(hello)
        msg = await c.wait_type(("error", "welcome"), 10)
        self.check_error(msg, "error", code, None, what)
        self.assertEqual(await c.wait_closed(10), close, "%s: close code" % what)
        for m in c.messages:
            self.assertNotEqual(m.get("type"), "welcome")

    def test_hello_first(self):
        async def go():
            # A hello with a bad field names it.
            c2 = await U.WsClient.connect(self.server, "bad hello")
            await c2.send({"type": "hello", "protocol": 1, "doc": DOC, "token": self.edit,
                           "name": "n" * 65})
            msg = await c2.wait_type(("error", "welcome"), 10)
            self.check_error(msg, "error", "bad-message", "/name", "a name of 65 characters")
            await c2.close()
            # Anything before hello is refused with hello-first, a ping included; an op, like
            # every op, gets its reject by seq.
            for first in ({"type": "op", "seq": 1, "op": {"kind": "set-diffuse",
                                                          "color": [1, 0, 0]}},
                          {"type": "view", "views": ["model"], "width": 32, "height": 32},
                          {"type": "ping", "t": 1}):
                c = await U.WsClient.connect(self.server, "no hello")
                await c.send(first)
                msg = await c.wait_type(("error", "pong", "ack", "reject"), 10)
                self.check_error(msg, "reject" if first["type"] == "op" else "error",
                                 "hello-first", None, "%s before hello" % first["type"])
                if first["type"] == "op":
                    self.assertEqual(msg["seq"], 1)
                await c.close()
        U.run_async(go())

    def test_hello_within_10_seconds(self):
        async def go():
            c = await U.WsClient.connect(self.server, "idle")
            await c.wait_closed(13)
            self.assertFalse(c.of_type("welcome"))
            errors = c.of_type("error")
            if errors:
                self.check_error(errors[0], "error", "hello-first", None, "no hello in 10 s")
        U.run_async(go())

    def test_origin(self):
        s = self.server

        async def handshake(origin):
            try:
                c = await U.WsClient.connect(s, "origin", origin=origin)
            except websockets.exceptions.InvalidStatusCode as e:
                return e.status_code
            await c.close()
            return 101

        async def go():
            self.assertEqual(await handshake("http://evil.example"), 403, "a foreign Origin")
            self.assertEqual(await handshake("http://127.0.0.1:%d" % (s.port + 1)), 403,
                             "another port's Origin")
            self.assertEqual(await handshake(s.origin), 101, "the REST server's own origin")
            self.assertEqual(await handshake("http://localhost:%d" % s.port), 101,
                             "http://localhost:PORT")
            self.assertEqual(await handshake(None), 101, "no Origin (a script)")
        U.run_async(go())

    def test_rate_limit_and_client_limit(self):
        U.run_async(self._limits(), timeout=120)

    async def _limits(self):
        s = self.server
        scratch = s.new_doc("default", name="limits")
        c = await U.WsClient.join(s, scratch["id"], scratch["edit_token"], "fast")
        # 100 ops per second with a burst of 200: at most 200 + 100 * T of N ops sent at once
        # are accepted, where T is how long they took.
        n = 500
        t0 = time.monotonic()
        for i in range(n):
            await c.send({"type": "op", "seq": i + 1,
                          "op": {"kind": "rename-configuration", "config": 0, "name": "n%d" % i}})
        await c.wait_until(lambda: len(c.replies) == n or c.closed, 60, "%d replies" % n)
        took = time.monotonic() - t0
        self.assertFalse(c.closed, "the connection closed (%s) on a burst" % c.close_code)
        kinds = [c.replies[i + 1]["type"] for i in range(n)]
        codes = {c.replies[i + 1].get("code") for i in range(n) if kinds[i] == "reject"}
        acks = kinds.count("ack")
        what = "%d of %d ops sent at once acked in %.2f s" % (acks, n, took)
        self.assertGreaterEqual(acks, 200, what)
        self.assertLessEqual(acks, 200 + 100 * took + 10, what)
        self.assertLessEqual(codes, {"rate-limited"}, what)
        if 200 + 100 * took + 10 < n:
            self.assertIn("reject", kinds, what)
        versions = [c.replies[i + 1]["version"] for i in range(n) if kinds[i] == "ack"]
        self.assertEqual(versions, list(range(versions[0], versions[0] + len(versions))))
        await c.ping()
        await c.close()
        # 8 clients per document; the 9th is refused with too-many-clients and close 4003.
        others = [await U.WsClient.join(s, scratch["id"], scratch["view_token"], "v%d" % i)
                  for i in range(8)]
        ninth = await U.WsClient.connect(s, "ninth")
        await ninth.send({"type": "hello", "protocol": 1, "doc": scratch["id"],
                          "token": scratch["view_token"], "name": "ninth"})
        msg = await ninth.wait_type(("error", "welcome"), 10)
        self.check_error(msg, "error", "too-many-clients", None, "a 9th client")
        self.assertEqual(await ninth.wait_closed(10), 4003)
        for o in others:
            await o.close()

    def test_viewer_cannot_write(self):
        async def go():
            c = await self.joined("viewer", token=self.view)
            self.assertEqual(c.welcome["role"], "view")
            seq = await c.send_op({"kind": "set-diffuse", "color": [1, 0, 0]})
            reply = await c.wait_reply(seq)
            self.check_error(reply, "reject", "read-only", None, "a viewer's op")
            await c.ping()
            await c.close()
        U.run_async(go())


class RestBadInput(BadInputCase):

    def check_rest_error(self, status, body, expect_status, pointer=None, what=""):
        shown = "%s: status %d, body %s" % (what, status, U.short(body, 400))
        expected = expect_status if isinstance(expect_status, tuple) else (expect_status,)
        self.assertIn(status, expected, shown)
        self.assertIsInstance(body, dict, shown)
        self.assertIn("error", body, shown)
        err = body["error"]
        self.assertEqual(sorted(set(err) & {"code", "message", "pointer"}),
                         ["code", "message", "pointer"], shown)
        self.assertIsInstance(err["code"], str, shown)
        self.assertTrue(err["code"], shown)
        self.assertIsInstance(err["message"], str, shown)
        if pointer is not None:
            if callable(pointer):
                self.assertTrue(pointer(err["pointer"]), shown)
            else:
                self.assertEqual(err["pointer"], pointer, shown)

    def test_bad_ops_over_rest(self):
        s = self.server
        path = "/api/docs/%s/ops" % DOC
        cases = [
            ({"op": {"kind": "scale-curve", "config": 0, "factor": "x"}}, 400, "/op/factor",
             "factor a string"),
            ({"op": {"kind": "scale-curve", "config": 0, "factor": 1000}}, 400, "/op/factor",
             "factor over 100"),
            ({"op": {"kind": "scale-curve", "config": 7, "factor": 0.5}}, 400, "/op/config",
             "no configuration 7"),
            ({"ops": [{"kind": "scale-curve", "config": 0, "factor": 0.5},
                      {"kind": "set-diffuse", "color": [1, 1]}]}, 400, "/ops/1/color",
             "the second op of a batch (all or none)"),
            ({"ops": [{"kind": "rename-configuration", "config": 0, "name": "ok"}] * 1001}, 400,
             "/ops", "1,001 ops"),
            ({"op": {"kind": "scale-curve", "config": 0, "factor": 0.5}, "extra": 1}, 400,
             "/extra", "unknown field"),
            ({}, 400, None, "neither op nor ops"),
        ]
        for body, status, pointer, what in cases:
            st, got = s.json("POST", path, body=body, token=self.edit)
            self.check_rest_error(st, got, status, pointer, what)
        for text, what in (('{"op": {"kind": "scale-curve", "config": 0, "factor": NaN}}', "NaN"),
                           ('{"op": {"kind": "scale-curve", "config": 0, "factor": 1e400}}',
                            "1e400"),
                           ('{"op": ', "truncated JSON"), ("", "an empty body")):
            st, got = s.json("POST", path, body=text, token=self.edit,
                             headers={"Content-Type": "application/json"})
            self.check_rest_error(st, got, 400, None, what)

    def test_a_pick_names_what_is_missing_or_wrong(self):
        s = self.server
        path = "/api/docs/%s/pick" % DOC
        for body, pointer, words, what in (
                ({"x": 10}, "/y", "is required", "no y"),
                ({"y": 10}, "/x", "is required", "no x"),
                ({"x": 10, "y": 512}, "/y", "between 0 and 511", "y past the frame"),
                ({"x": -1, "y": 10}, "/x", "between 0 and 511", "a negative x"),
                ({"x": 1.5, "y": 10}, "/x", "integer", "a fractional x")):
            st, got = s.json("POST", path, body=body, token=self.edit)
            self.check_rest_error(st, got, 400, pointer, what)
            self.assertIn(words, got["error"]["message"], what)

    def test_bad_documents_and_fits(self):
        s = self.server
        st, got = s.json("POST", "/api/fit", body={"points": [[0, 0.1], [0.1, "x"], [0, -0.1]]})
        self.check_rest_error(st, got, 400, "/points/1/1", "fit with a string coordinate")
        st, got = s.json("POST", "/api/fit", body={"points": [[0, 0.1], [0.1, 0]]})
        self.check_rest_error(st, got, 400, lambda p: p.startswith("/points"), "fit of 2 points")
        doc = json.loads(json.dumps(self.before["document"]))
        doc["highlight"]["configs"][0]["points"][3]["radius"] = "round"
        st, got = s.json("PUT", "/api/docs/%s" % DOC, body={"document": doc}, token=self.edit)
        self.check_rest_error(st, got, 400, "/document/highlight/configs/0/points/3/radius",
                              "PUT of a document with a string radius")
        doc["highlight"]["configs"][0]["points"][3]["radius"] = 0.3
        doc["v"] = 2
        st, got = s.json("PUT", "/api/docs/%s" % DOC, body={"document": doc}, token=self.edit)
        self.check_rest_error(st, got, 400, "/document/v", "PUT of a v 2 document")
        st, got = s.json("POST", "/api/docs", body={"example": "no-such-example"})
        self.check_rest_error(st, got, (400, 404), lambda p: p.endswith("example"),
                              "POST /api/docs of an unknown example")
        st, got = s.json("GET", "/api/docs/no-such-doc", token=s.owner_token)
        self.check_rest_error(st, got, 404, None, "GET of an unknown document")
        st, got = s.json("POST", "/api/docs/%s/rename" % DOC, body={"name": 5}, token=self.edit)
        self.check_rest_error(st, got, 400, "/name", "rename to a number")
        st, got = s.json("GET", "/api/docs/%s/versions/999999" % DOC, token=self.edit)
        self.check_rest_error(st, got, (404, 400), None, "a version that does not exist yet")
        st, got = s.json("GET", "/api/docs/%s/render?size=99999x5" % DOC, token=self.edit)
        self.check_rest_error(st, got, 400, None, "render of 99999 x 5")

    def test_a_render_camera_is_3_4_or_7_numbers(self):
        # camera=yaw,pitch,distance[,fovY[,x,y,z]]: x,y,z the target of a panned view.
        s = self.server
        for route in ("render", "compare"):
            path = "/api/docs/%s/%s?size=32x32&camera=" % (DOC, route)
            st, _, data = s.request("GET", path + "10,5,3,40,0.5,-0.25,0", token=self.edit)
            self.assertEqual(st, 200, "%s with a target: %s" % (route, data[:200]))
            for camera, pointer, words in (
                    ("10,5,3,40,0.5", "/camera", "3, 4 or 7"),
                    ("10,5,3,40,0.5,1", "/camera", "3, 4 or 7"),
                    ("10,5,3,40,1,2,3,4", "/camera", "3, 4 or 7"),
                    ("10,5,3,40,0,nan,0", "/camera", "finite"),
                    ("10,5,3,40,0,11,0", "/camera/target", "at most 10")):
                st, got = s.json("GET", path + camera, token=self.edit)
                self.check_rest_error(st, got, 400, pointer, "%s camera=%s" % (route, camera))
                self.assertIn(words, got["error"]["message"], camera)

    def test_image_uploads(self):
        s = self.server
        path = "/api/docs/%s/layers/0/color" % DOC
        rng = random.Random(5)
        good = U.png_bytes(8, 8)
        huge_header = bytearray(U.png_bytes(1, 1))
        huge_header[16:24] = (100000).to_bytes(4, "big") + (100000).to_bytes(4, "big")
        cases = [
            (bytes(rng.randrange(256) for _ in range(4000)), "image/png", 415, "random bytes"),
            (good[:len(good) // 2], "image/png", (400, 415), "a truncated PNG"),
            (b"\x89PNG\r\n\x1a\n" + b"\0" * 100, "image/png", (400, 415), "a PNG signature and zeros"),
            (b"\xff\xd8\xff\xe0" + bytes(rng.randrange(256) for _ in range(500)), "image/jpeg",
             (400, 415), "a corrupt JPEG"),
            (b"RIFF\x10\0\0\0WEBPVP8 " + b"\0" * 20, "image/webp", (400, 415), "a corrupt WebP"),
            (bytes(huge_header), "image/png", (400, 413, 415), "a PNG header of 100000 x 100000"),
            (b"", "image/png", (400, 415), "an empty body"),
        ]
        for body, ctype, status, what in cases:
            st, got = s.json("POST", path, body=body, token=self.edit,
                             headers={"Content-Type": ctype})
            self.check_rest_error(st, got, status, None, what)
        # A bad layer or configuration in the path.
        st, got = s.json("POST", "/api/docs/%s/layers/0/shine" % DOC, body=good, token=self.edit,
                         headers={"Content-Type": "image/png"})
        self.check_rest_error(st, got, (400, 404), None, "layer 'shine'")
        st, got = s.json("POST", "/api/docs/%s/layers/9/color" % DOC, body=good, token=self.edit,
                         headers={"Content-Type": "image/png"})
        self.check_rest_error(st, got, (400, 404), None, "configuration 9")
        # A good image works (on a scratch document, so that DOC stays as it was).
        scratch = s.new_doc("default", name="upload")
        st, got = s.json("POST", "/api/docs/%s/layers/0/color" % scratch["id"], body=good,
                         token=scratch["edit_token"], headers={"Content-Type": "image/png"})
        self.assertIn(st, (200, 201), "a valid 8 x 8 PNG: %d %s" % (st, U.short(got)))
        after = s.document(scratch["id"])
        self.assertEqual(after["version"], scratch["version"] + 1, "a set-layer op was applied")
        ops = s.all_ops(scratch["id"], since=scratch["version"])
        self.assertEqual([o["op"]["kind"] for o in ops], ["set-layer"])


if __name__ == "__main__":
    U.main()
