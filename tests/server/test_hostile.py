"""glint serve against hostile clients (docs/protocol.md, "Limits"): no input crashes it, every
budget is checked before the work, and every request is answered.

Each class is one class of attack found by an independent test of the server:
* text that breaks a UTF-8 character inside the JSON parser's error message (it crashed the
  process with no token needed), over the WebSocket and over every REST route with a body;
* floods past the message rate: every op, undo and redo still gets its ack or reject with its
  seq, and requests with a seq get their errors with it.
"""
import json
import os
import socket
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


if __name__ == "__main__":
    U.main()
