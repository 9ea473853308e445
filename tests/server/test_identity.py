"""glint serve: who an edit is by, whose selection is whose, and a registry that never blocks
(docs/protocol.md, "Identity" and "Undo"; docs/architecture.md, "The server").

- Undo is keyed by the author key a client holds, not by the name it chose: two clients with one
  name have two undo lists, and the same key on a second connection is the same author.
- A client's selected configuration is its own: another's choice moves nothing and costs no
  version; a newcomer starts on the saved one.
- A conflicting undo is said once; the next undo passes over it to the author's older ops.
- A cold document loading does not hold up a hello to another document.
- Another document's edits go on while a 4000 x 4000 image is imported, and the import arrives
  whole; idle documents leave memory (--evict-after) and their memory returns.
"""
import asyncio
import json
import math
import os
import sys
import threading
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402
from glint_server_util import Server  # noqa: E402


async def hello(server, doc, token, name, key=None, label=None):
    """A client that said hello (with `key` as author_key when given) and got its welcome."""
    client = await U.WsClient.connect(server, label or name)
    message = {"type": "hello", "protocol": 1, "doc": doc, "token": token, "name": name}
    if key is not None:
        message["author_key"] = key
    await client.send(message)
    welcome = await client.wait_type(("welcome", "error"), timeout=60)
    assert welcome["type"] == "welcome", "%s: hello got %s" % (client.label, U.short(welcome))
    client.welcome = welcome
    return client


async def request(client, message):
    """Sends an op/undo/redo with the client's next seq and returns its ack or reject."""
    client.seq += 1
    await client.send(dict(message, seq=client.seq))
    return await client.wait_reply(client.seq)


def brush(x, y, color=(1, 0, 0)):
    return {"kind": "brush-stroke", "config": 0, "layer": "color", "points": [[x, y]],
            "radius": 0.03, "color": list(color)}


def layer_doc(name, side):
    """One configuration with fill layers of side x side texels (the JSON is tiny)."""
    n = 24
    return {"v": 1, "name": name, "highlight": {
        "angles": [2 * math.pi * k / n for k in range(n)], "layerSize": side,
        "configs": [{"name": "c0", "key": [0, 0, 1], "points": [{"radius": 0.3}] * n,
                     "color": {"fill": [1, 1, 1]}, "intensity": {"fill": 1}}]}}


def srgb_to_linear(v):
    return v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4


class Identity(U.SharedServerCase):
    server_args = ("--ops-per-second", "1000")

    def test_one_name_is_two_authors_and_one_key_is_one(self):
        U.run_async(self._names_and_keys())

    async def _names_and_keys(self):
        doc = self.server.new_doc("default")
        first = await hello(self.server, doc["id"], doc["edit_token"], "Sam", label="first")
        second = await hello(self.server, doc["id"], doc["edit_token"], "Sam", label="second")
        a, b = first.welcome["author"], second.welcome["author"]
        self.assertNotEqual(a["id"], b["id"], "two clients without a key got one author")
        self.assertTrue(a["key"] and a["id"].startswith("a-"), a)
        self.assertNotIn(a["key"], U.short(second.messages, 100000),
                         "one client's author key reached another")
        ack = await request(first, {"type": "op", "op": {"kind": "set-diffuse",
                                                         "color": [0.5, 0.5, 0.5]}})
        self.assertEqual(ack["type"], "ack", ack)
        refused = await request(second, {"type": "undo"})
        self.assertEqual((refused["type"], refused["code"]), ("reject", "nothing-to-undo"),
                         "a client with the same name undid another's op")
        # The other client sees who did it by id, and the log keeps id and name.
        op = await second.wait_type("op")
        self.assertEqual((op["author_id"], op["name"]), (a["id"], "Sam"))
        _, log = self.server.json("GET", "/api/docs/%s/ops" % doc["id"], token=doc["view_token"],
                                  expect=200)
        self.assertEqual((log["ops"][-1]["author"], log["ops"][-1]["name"]), (a["id"], "Sam"))
        # The same key on a new connection (a reload, another tab) is the same author.
        await first.close()
        again = await hello(self.server, doc["id"], doc["edit_token"], "Sam (tab 2)", key=a["key"])
        self.assertEqual(again.welcome["author"], a)
        undone = await request(again, {"type": "undo"})
        self.assertEqual(undone["type"], "ack", undone)
        stored = self.server.document(doc["id"], doc["view_token"])
        self.assertNotEqual(stored["document"]["scene"].get("diffuse"), [0.5, 0.5, 0.5])
        for c in (second, again):
            await c.close()

    def test_a_name_change_reaches_everyone(self):
        U.run_async(self._set_name())

    async def _set_name(self):
        doc = self.server.new_doc("default")
        ann = await hello(self.server, doc["id"], doc["edit_token"], "Ann")
        bob = await hello(self.server, doc["id"], doc["edit_token"], "Bob")
        await ann.send({"type": "set-name", "name": "Ann B."})
        for c in (ann, bob):
            m = await c.wait_type("name")
            self.assertEqual((m["client"], m["name"]), (ann.id, "Ann B."))
        await ann.send({"type": "set-name", "name": ""})
        bad = await ann.wait_type("error")
        self.assertEqual((bad["code"], bad["pointer"]), ("bad-message", "/name"))
        for c in (ann, bob):
            await c.close()

    def test_selection_is_each_clients_own(self):
        U.run_async(self._selection())

    async def _selection(self):
        doc = self.server.new_doc("fig7-trefoil")  # three configurations, the first saved
        ann = await hello(self.server, doc["id"], doc["edit_token"], "Ann")
        bob = await hello(self.server, doc["id"], doc["edit_token"], "Bob")
        saved = ann.welcome["selected"]
        version = ann.welcome["version"]
        await bob.send({"type": "presence", "config": 2, "tool": "brush"})
        seen = await ann.wait_type("presence")
        self.assertEqual((seen["client"], seen["config"]), (bob.id, 2))
        await ann.ping()
        await bob.ping()
        self.assertEqual([m for m in ann.messages if m.get("type") in ("op", "document")], [],
                         "another client's choice of key changed the document")
        stored = self.server.document(doc["id"], doc["view_token"])
        self.assertEqual(stored["version"], version, "picking a key cost a version")
        self.assertEqual(stored["document"]["highlight"]["selected"], saved)
        cy = await hello(self.server, doc["id"], doc["edit_token"], "Cy")
        self.assertEqual(cy.welcome["selected"], saved)
        bob_entry = [c for c in cy.welcome["clients"] if c["client"] == bob.id]
        self.assertEqual(bob_entry[0].get("config"), 2, cy.welcome["clients"])
        for c in (ann, bob, cy):
            await c.close()

    def test_a_conflict_does_not_lock_the_undo_history(self):
        U.run_async(self._conflict())

    async def _conflict(self):
        doc = self.server.new_doc("default")
        ann = await hello(self.server, doc["id"], doc["edit_token"], "Ann")
        bob = await hello(self.server, doc["id"], doc["edit_token"], "Bob")
        before = self.server.document(doc["id"], doc["view_token"])["document"]
        first = await request(ann, {"type": "op", "op": brush(0.1, 0.1)})
        second = await request(ann, {"type": "op", "op": brush(0.5, 0.5)})
        over = await request(bob, {"type": "op", "op": brush(0.51, 0.5, (0, 0, 1))})
        self.assertEqual([r["type"] for r in (first, second, over)], ["ack"] * 3)
        refused = await request(ann, {"type": "undo"})
        self.assertEqual((refused["type"], refused["code"]), ("reject", "conflict"), refused)
        self.assertIn("Bob", refused["message"])
        passed = await request(ann, {"type": "undo"})
        self.assertEqual(passed["type"], "ack", "the undo history stayed locked: %s"
                         % U.short(passed))
        self.assertEqual(passed["skipped"], [second["version"]])
        # Bob takes his stroke back: Ann's overwritten op is hers to undo again, and then the
        # layer is as it began.
        self.assertEqual((await request(bob, {"type": "undo"}))["type"], "ack")
        self.assertEqual((await request(ann, {"type": "undo"}))["type"], "ack")
        after = self.server.document(doc["id"], doc["view_token"])["document"]
        self.assertEqual(after["highlight"]["configs"][0]["color"],
                         before["highlight"]["configs"][0]["color"])
        for c in (ann, bob):
            await c.close()

    def test_rest_writes_are_by_their_token(self):
        doc = self.server.new_doc("default")
        path = "/api/docs/%s/ops" % doc["id"]
        self.server.json("POST", path, {"op": {"kind": "set-diffuse", "color": [0.1, 0.2, 0.3]},
                                        "author": "Sam"}, token=doc["edit_token"], expect=200)
        self.server.json("POST", path, {"op": {"kind": "set-diffuse", "color": [0.3, 0.2, 0.1]},
                                        "author": "Sam"}, token=self.server.owner_token, expect=200)
        ops = self.server.json("GET", path, token=doc["view_token"], expect=200)[1]["ops"]
        authors = [o["author"] for o in ops[-2:]]
        self.assertEqual([o["name"] for o in ops[-2:]], ["Sam", "Sam"])
        self.assertTrue(all(a.startswith("t-") for a in authors), authors)
        self.assertNotEqual(authors[0], authors[1], "two tokens wrote as one author")
        for a in authors:
            self.assertNotIn(a[2:], (doc["edit_token"], self.server.owner_token))


class Registry(U.ServerCase):
    server_args = ("--ops-per-second", "1000")  # B edits as fast as it is answered
    def test_a_cold_heavy_load_does_not_hold_up_another_documents_hello(self):
        server = self.start_server()
        try:
            heavy = server.new_doc("default")
            light = server.new_doc("default")
            # 199 brush strokes after the last snapshot (one is written every 200 versions):
            # loading replays every one of them.
            ops = [dict(brush(0.05 + 0.9 * (i % 20) / 20, 0.05 + 0.9 * (i // 20) / 10),
                        radius=0.3) for i in range(199)]
            for start in range(0, len(ops), 50):
                server.json("POST", "/api/docs/%s/ops" % heavy["id"],
                            {"ops": ops[start:start + 50]}, token=heavy["edit_token"], expect=200)
            server.stop()
            server.start()
            order = U.run_async(self._two_hellos(server, heavy, light))
            self.assertEqual(order[0], "light", "a hello to a loaded-in-no-time document waited "
                             "for another document's load: %s" % order)
        finally:
            server.cleanup()

    def test_another_documents_edits_go_on_while_a_big_image_is_imported(self):
        server = self.start_server()
        try:
            a = server.json("POST", "/api/docs", {"document": layer_doc("import", 1024)},
                            expect=201)[1]
            b = server.new_doc("default")
            png = U.png_bytes(4000, 4000, (200, 100, 50))
            answer = {}

            def upload():
                answer["reply"] = server.request(
                    "POST", "/api/docs/%s/layers/0/color" % a["id"], png, token=a["edit_token"],
                    headers={"Content-Type": "image/png"}, timeout=120)

            acks_during = U.run_async(self._edit_while(server, b, upload, answer))
            status, body = answer["reply"][0], answer["reply"][2]
            self.assertEqual(status, 200, U.short(body))
            reply = json.loads(body)
            self.assertEqual((reply["width"], reply["height"]), (4000, 4000))
            # Edits of B were answered while the import was under way, not after it.
            self.assertGreaterEqual(acks_during, 3, "B's edits waited for A's import")
            # The layer is the file's colour, linearised (sRGB 200, 100, 50), all over.
            layer = server.document(a["id"], a["edit_token"])["document"]["highlight"][
                "configs"][0]["color"]
            texels = U.decode_layer(layer, 3, 1024)
            self.assertEqual(len(texels), 1024 * 1024 * 3)
            expected = [srgb_to_linear(c / 255) for c in (200, 100, 50)]
            for i in (0, 1024 * 512 + 511, 1024 * 1024 - 1):
                for c, want in enumerate(expected):
                    self.assertAlmostEqual(texels[3 * i + c], want, places=5)
            self.assertServerAlive(server)
        finally:
            server.cleanup()

    async def _edit_while(self, server, doc, upload, answer):
        c = await hello(server, doc["id"], doc["edit_token"], "editor-b")
        try:
            thread = threading.Thread(target=upload, daemon=True)
            thread.start()
            during, i = 0, 0
            while thread.is_alive() and i < 2000:
                reply = await request(c, {"type": "op", "op": brush(0.1 + 0.8 * (i % 9) / 9,
                                                                    0.5)})
                self.assertEqual(reply["type"], "ack", U.short(reply))
                if thread.is_alive():
                    during += 1
                i += 1
            await asyncio.to_thread(thread.join, 120)
            self.assertIn("reply", answer, "the import never answered")
            return during
        finally:
            await c.close()

    def test_idle_documents_leave_memory(self):
        server = Server(extra_args=self.server_args + ("--evict-after", "1"))
        server.start()
        try:
            docs = [server.json("POST", "/api/docs", {"document": layer_doc("big-%d" % i, 1024)},
                                expect=201)[1] for i in range(24)]
            U.run_async(self._open_and_close(server, docs[:2]))  # warm-up
            time.sleep(7)  # evicted (1 s idle, checked every 5 s), heap given back
            start = server.rss_kb()
            peak = U.run_async(self._open_and_close(server, docs))
            # 1024 x 1024 layers: 16 MB a document while it is open.
            self.assertGreater(peak - start, 24 * 8 * 1024, "the documents never took memory")
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and server.rss_kb() > start + 0.1 * (peak - start):
                time.sleep(0.5)
            self.assertLessEqual(server.rss_kb(), start + 0.1 * (peak - start),
                                 "closed documents kept their memory: %d KB at the start, %d KB "
                                 "with them open, %d KB 30 s after" % (start, peak,
                                                                        server.rss_kb()))
            # An evicted document comes back whole.
            c = U.run_async(hello(server, docs[3]["id"], docs[3]["view_token"], "again"))
            self.assertEqual(c.welcome["document"]["highlight"]["layerSize"], 1024)
            U.run_async(c.close())
        finally:
            server.cleanup()

    async def _open_and_close(self, server, docs):
        """Opens every document at once, then closes them; the server's VmRSS while they were
        all open."""
        clients = [await hello(server, d["id"], d["view_token"], "opener") for d in docs]
        open_kb = server.rss_kb()
        for c in clients:
            await c.close()
        return open_kb

    async def _two_hellos(self, server, heavy, light):
        order = []

        async def one(doc, label):
            c = await hello(server, doc["id"], doc["edit_token"], label)
            order.append(label)
            await c.close()

        heavy_task = asyncio.ensure_future(one(heavy, "heavy"))
        await asyncio.sleep(0.02)  # the heavy hello goes first
        await one(light, "light")
        await heavy_task
        return order


if __name__ == "__main__":
    U.main()
