"""glint serve: collaboration over the WebSocket (docs/protocol.md, "WebSocket").

- Two editors send hundreds of random valid ops concurrently while a viewer watches: every
  client's document (welcome document + every op it saw, in version order, through
  `glint apply`) equals the server's stored copy; versions are consecutive; the viewer's ops are
  rejected with read-only; frames arrive for each requested view.
- Per-user undo: an undo keeps the other user's edits; a conflicting undo is refused.
- Follow: a follower gets frames when the followed client changes its view.
"""
import asyncio
import os
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

DOC = "fig7-trefoil"  # 3 configurations, 60 control points, 128 x 128 layers
OPS_PER_EDITOR = 250
WINDOW = 8  # unacked ops per editor


def versions_seen(client):
    """(version, op, source) of every op a client saw: its acks (with the op it sent) and the
    `op` broadcasts, in arrival order."""
    sent = client.sent_ops
    out = []
    for m in client.messages:
        if m.get("type") == "ack" and m.get("seq") in sent:
            out.append((m["version"], sent[m["seq"]], "ack seq %d" % m["seq"]))
        elif m.get("type") == "op":
            out.append((m["version"], m["op"], "op from %s" % m.get("author")))
    return out


class Collab(U.SharedServerCase):
    server_args = ("--ops-per-second", "1000")

    # ---- concurrent editing --------------------------------------------------------------------

    def test_concurrent_editors_and_viewer_converge(self):
        U.run_async(self._concurrent(), timeout=240)

    async def _concurrent(self):
        s = self.server
        entry = self.docs[DOC]
        a = await U.WsClient.join(s, DOC, entry["edit_token"], "editor-a")
        b = await U.WsClient.join(s, DOC, entry["edit_token"], "editor-b")
        v = await U.WsClient.join(s, DOC, entry["view_token"], "viewer")
        for c in (a, b, v):
            c.sent_ops = {}
        self.assertEqual(a.welcome["role"], "edit")
        self.assertEqual(v.welcome["role"], "view")
        for c in (a, b, v):
            w = c.welcome
            for key in ("protocol", "client", "role", "document", "version", "clients", "limits"):
                self.assertIn(key, w, "welcome of %s lacks %s" % (c.label, key))
            self.assertEqual(w["protocol"], 1)
            self.assertEqual(w["document"].get("version"), w["version"],
                             "welcome.document.version differs from welcome.version")
        self.assertEqual(len({a.id, b.id, v.id}), 3, "client ids are not distinct")
        # The viewer joined last: the others hear of it, and it sees them in welcome.clients.
        names = {c.get("name") for c in v.welcome["clients"]}
        self.assertTrue({"editor-a", "editor-b"} <= names, v.welcome["clients"])
        await a.wait_msg(lambda m: m.get("type") == "joined" and m.get("client") == v.id, 10,
                         what="joined of the viewer")

        # Views: the viewer watches both, editor b only the plane.
        await v.send({"type": "view", "views": ["model", "plane"], "width": 64, "height": 48})
        await b.send({"type": "view", "views": ["plane"], "width": 32, "height": 32})

        gens = {a: U.OpGen(1, 3, 60), b: U.OpGen(2, 3, 60)}

        async def editor(c):
            gen = gens[c]
            for _ in range(OPS_PER_EDITOR):
                await c.wait_until(lambda: len(c.sent_ops) - self._replied(c) < WINDOW, 60,
                                   "a free slot in the window")
                op = gen.op()
                seq = await c.send_op(op)
                c.sent_ops[seq] = op
            await c.wait_until(lambda: self._replied(c) == len(c.sent_ops), 120,
                               "the replies to all ops")

        async def viewer():
            for i in range(5):
                op = {"kind": "set-diffuse", "color": [0.9, 0.1, 0.1]}
                seq = await v.send_op(op)
                reply = await v.wait_reply(seq)
                self.assertEqual((reply["type"], reply.get("code")), ("reject", "read-only"),
                                 "viewer's op got %s" % U.short(U.strip(reply)))
            for kind in ("undo", "redo"):
                v.seq += 1
                await v.send({"type": kind, "seq": v.seq})
                reply = await v.wait_reply(v.seq)
                self.assertEqual((reply["type"], reply.get("code")), ("reject", "read-only"),
                                 "viewer's %s got %s" % (kind, U.short(U.strip(reply))))

        await asyncio.gather(editor(a), editor(b), viewer())

        for c in (a, b):
            errors = [U.strip(m) for m in c.messages if m.get("type") in ("reject", "error")]
            self.assertEqual(errors, [], "%s's valid ops were refused" % c.label)
        # Final state: the server's stored copy.
        stored = s.document(DOC)
        final = stored["version"]
        self.assertEqual(stored["document"].get("version"), final)
        v0 = a.welcome["version"]
        self.assertEqual(final, v0 + 2 * OPS_PER_EDITOR,
                         "stored version after %d acked ops from version %d"
                         % (2 * OPS_PER_EDITOR, v0))

        for c in (a, b, v):
            await c.wait_until(lambda: any(ver == final for ver, _, _ in versions_seen(c)), 30,
                               "version %d" % final)
        order_problems = []
        for c in (a, b, v):
            seen = versions_seen(c)
            vers = [ver for ver, _, _ in seen]
            start = c.welcome["version"]
            self.assertEqual(sorted(vers), list(range(start + 1, final + 1)),
                             "%s: the versions seen (acks + broadcasts) are not %d..%d, each once: "
                             "first irregularity near %s" % (
                                 c.label, start + 1, final, self._irregular(sorted(vers), start + 1)))
            late = [i for i in range(1, len(seen)) if seen[i][0] < seen[i - 1][0]]
            if late:
                i = late[0]
                order_problems.append(
                    "%s: %d of %d ops arrive after an op of a higher version; the first: version "
                    "%d (%s) arrived after version %d (%s)" % (
                        c.label, len(late), len(seen), seen[i][0], seen[i][2], seen[i - 1][0],
                        seen[i - 1][2]))
            replayed = U.glint_apply(c.welcome["document"],
                                     [op for _, op, _ in sorted(seen, key=lambda x: x[0])])
            diff = U.json_diff(replayed, stored["document"])
            self.assertEqual(diff, [], "%s: welcome document + %d ops through glint apply differs "
                             "from GET /api/docs/%s" % (c.label, len(seen), DOC))
        # Broadcasts name their author and are not undos.
        for m in v.of_type("op"):
            self.assertIn(m["author"], (a.id, b.id))
            self.assertIn("name", m)
            self.assertFalse(m.get("undo"), U.strip(m))
        # Other clients' ops reach each editor as broadcasts, its own as acks only.
        self.assertEqual(len(a.of_type("op")), OPS_PER_EDITOR)
        self.assertTrue(all(m["author"] == b.id for m in a.of_type("op")))

        # Frames: once the views rest, the last frame of each view is the colour-exact one.
        def rests(c, view):
            frames = [f for f in c.frames if f["view"] == view]
            return frames and frames[-1]["flags"] & 1
        await asyncio.sleep(0.6)
        await v.wait_until(lambda: rests(v, 0) and rests(v, 1), 30,
                           "colour-exact frames of both views once edits stopped")
        await b.wait_until(lambda: rests(b, 1), 30, "a colour-exact plane frame")
        model = [f for f in v.frames if f["view"] == 0]
        self.assertEqual(model[-1]["version"], final,
                         "the viewer's last model frame shows version %d, not the final %d"
                         % (model[-1]["version"], final))
        self.check_frames(v, {0: (64, 48), 1: (64, 48)})
        self.check_frames(b, {1: (32, 32)})
        self.assertFalse(a.frames, "editor a asked for no view but got %d frames" % len(a.frames))
        for c in (a, b, v):
            await c.close()
        self.assertFalse(order_problems, "docs/protocol.md: every client sees every op in "
                         "version order (its acks and the others' op messages):\n"
                         + "\n".join(order_problems))

    @staticmethod
    def _replied(c):
        return sum(1 for seq in c.replies if seq in c.sent_ops)

    @staticmethod
    def _irregular(vers, first):
        for i, ver in enumerate(vers):
            if ver != first + i:
                return "index %d: %s" % (i, vers[max(0, i - 3):i + 4])
        return "the end (%d versions)" % len(vers)

    def check_frames(self, c, sizes):
        views = {f["view"] for f in c.frames}
        self.assertEqual(views, set(sizes), "%s: frames for views %s, asked for %s"
                         % (c.label, views, set(sizes)))
        numbers = [f["number"] for f in c.frames]
        self.assertGreaterEqual(numbers[0], 1)
        self.assertEqual(numbers, sorted(set(numbers)),
                         "%s: frame numbers not increasing: %s" % (c.label, numbers[:40]))
        last_version = {}
        for f in c.frames:
            what = "%s frame %d %s" % (c.label, f["number"],
                                       {k: f[k] for k in f if k not in ("payload", "t")})
            self.assertEqual(f["header_version"], 1, what)
            self.assertEqual((f["width"], f["height"]), sizes[f["view"]], what)
            self.assertIn(f["format"], U.FRAME_MAGIC, what)
            magic, name = U.FRAME_MAGIC[f["format"]]
            self.assertTrue(f["payload"].startswith(magic), "%s: payload is not %s: %r"
                            % (what, name, f["payload"][:16]))
            if f["format"] in (0, 1):
                self.assertEqual(f["payload"][8:12], b"WEBP", what)
            if f["flags"] & 1:
                self.assertEqual(f["format"], 1, "the colour-exact frame is WebP lossless: " + what)
            self.assertLess(abs(f["server_us"] / 1e6 - time.time()), 600, what)
            self.assertGreaterEqual(f["version"], last_version.get(f["view"], 0),
                                    "frame versions go back: " + what)
            last_version[f["view"]] = f["version"]

    # ---- undo ------------------------------------------------------------------------------

    def test_undo_is_per_user(self):
        U.run_async(self._undo(), timeout=120)

    async def _undo(self):
        s = self.server
        created = s.new_doc("default", name="undo test")
        doc, tok = created["id"], created["edit_token"]
        a = await U.WsClient.join(s, doc, tok, "undo-a")
        b = await U.WsClient.join(s, doc, tok, "undo-b")
        doc0 = a.welcome["document"]

        async def op(c, body):
            seq = await c.send_op(body)
            reply = await c.wait_reply(seq)
            self.assertEqual(reply["type"], "ack", "%s: %s got %s" % (c.label, body["kind"],
                                                                       U.short(U.strip(reply))))
            return reply

        async def undo(c):
            c.seq += 1
            await c.send({"type": "undo", "seq": c.seq})
            return await c.wait_reply(c.seq)

        def stroke(x, y):
            return {"kind": "brush-stroke", "config": 0, "layer": "color", "space": "layer",
                    "points": [[x, y], [x + 0.02, y]], "radius": 0.04, "hardness": 0.8,
                    "opacity": 1, "color": [1, 0, 0], "value": 1, "eraser": False}

        # 1. Different parts: a paints the top-left tiles, b the bottom-right tiles and renames.
        a_op = stroke(0.1, 0.1)
        b_op = stroke(0.85, 0.85)
        b_rename = {"kind": "rename-configuration", "config": 0, "name": "b was here"}
        await op(a, a_op)
        await op(b, b_op)
        await op(b, b_rename)
        start = len(b.messages)
        reply = await undo(a)
        self.assertEqual(reply["type"], "ack", "a's undo after b's unrelated ops: %s"
                         % U.short(U.strip(reply)))
        bc = await b.wait_msg(lambda m: m.get("type") == "op" and m.get("version") == reply["version"],
                              10, start, "the broadcast of a's undo")
        self.assertTrue(bc.get("undo"), "the broadcast of an undo has undo: true: %s" % U.strip(bc))
        self.assertEqual(bc.get("author"), a.id)
        got = s.document(doc)["document"]
        expected = U.glint_apply(doc0, [b_op, b_rename])
        self.assertEqual(got["version"], doc0["version"] + 4)
        expected["version"] = got["version"]
        self.assertEqual(U.json_diff(got, expected, tol=1e-6), [],
                         "after a's undo the document should be b's two ops only")
        self.assertEqual(got["highlight"]["configs"][0]["name"], "b was here")

        # 2. Same part: a sets the diffuse colour, b sets it too, a's undo conflicts.
        await op(a, {"kind": "set-diffuse", "color": [0.5, 0.1, 0.1]})
        await op(b, {"kind": "set-diffuse", "color": [0.1, 0.5, 0.1]})
        before = s.document(doc)
        reply = await undo(a)
        self.assertEqual((reply["type"], reply.get("code")), ("reject", "conflict"),
                         "a's undo of set-diffuse after b's set-diffuse: %s" % U.short(U.strip(reply)))
        after = s.document(doc)
        self.assertEqual(after["version"], before["version"], "a refused undo changed the version")
        self.assertEqual(U.json_diff(after["document"], before["document"]), [])

        # 3. Same tiles: a paints, b paints over the same tiles, a's undo conflicts.
        await op(a, stroke(0.5, 0.5))
        await op(b, stroke(0.52, 0.5))
        before = s.document(doc)
        reply = await undo(a)
        self.assertEqual((reply["type"], reply.get("code")), ("reject", "conflict"),
                         "a's undo of a stroke that b painted over: %s" % U.short(U.strip(reply)))
        after = s.document(doc)
        self.assertEqual(after["version"], before["version"])
        self.assertEqual(U.json_diff(after["document"], before["document"]), [])

        # b can still undo its own last stroke; then nothing conflicts for b's redo.
        reply = await undo(b)
        self.assertEqual(reply["type"], "ack", U.short(U.strip(reply)))
        b.seq += 1
        await b.send({"type": "redo", "seq": b.seq})
        reply = await b.wait_reply(b.seq)
        self.assertEqual(reply["type"], "ack", "b's redo: %s" % U.short(U.strip(reply)))
        # A fresh client (new name) has nothing to undo.
        c = await U.WsClient.join(s, doc, tok, "undo-c")
        reply = await undo(c)
        self.assertEqual((reply["type"], reply.get("code")), ("reject", "nothing-to-undo"),
                         U.short(U.strip(reply)))
        c.seq += 1
        await c.send({"type": "redo", "seq": c.seq})
        reply = await c.wait_reply(c.seq)
        self.assertEqual((reply["type"], reply.get("code")), ("reject", "nothing-to-redo"),
                         U.short(U.strip(reply)))
        for x in (a, b, c):
            await x.close()

    # ---- follow ------------------------------------------------------------------------------

    def test_follow_gets_the_followed_view(self):
        U.run_async(self._follow(), timeout=90)

    async def _follow(self):
        s = self.server
        entry = self.docs["fig9-smiley"]
        leader = await U.WsClient.join(s, "fig9-smiley", entry["edit_token"], "leader")
        fan = await U.WsClient.join(s, "fig9-smiley", entry["view_token"], "fan")
        await leader.send({"type": "view", "views": ["model"], "width": 48, "height": 40,
                           "camera": {"yaw": 0, "pitch": 0, "distance": 3, "fovY": 40}})
        await leader.wait_until(lambda: leader.frames, 20, "the leader's first frame")
        await fan.send({"type": "follow", "client": leader.id})
        await asyncio.sleep(0.5)
        n = len(fan.frames)
        for yaw in (20, 40, 60):
            await leader.send({"type": "view", "views": ["model"], "width": 48, "height": 40,
                               "camera": {"yaw": yaw, "pitch": 0, "distance": 3, "fovY": 40}})
            await asyncio.sleep(0.1)
        await fan.wait_until(lambda: len(fan.frames) > n, 20,
                             "frames of the followed client's view")
        for f in fan.frames[n:]:
            self.assertEqual((f["view"], f["width"], f["height"]), (0, 48, 40),
                             "a follower's frame shows the followed view")
        errors = [U.strip(m) for m in fan.messages if m.get("type") == "error"]
        self.assertEqual(errors, [])
        # A client joining now sees who follows whom in welcome.clients.
        late = await U.WsClient.join(s, "fig9-smiley", entry["view_token"], "late")
        fans = [c for c in late.welcome["clients"] if c.get("client") == fan.id]
        self.assertEqual(len(fans), 1, late.welcome["clients"])
        self.assertEqual(fans[0].get("following"), leader.id, late.welcome["clients"])
        await late.close()
        # Stop following: the leader's later view changes send the fan nothing.
        await fan.send({"type": "follow"})
        await asyncio.sleep(1.0)  # let frames in flight land
        n = len(fan.frames)
        m = len(leader.frames)
        await leader.send({"type": "view", "views": ["model"], "width": 48, "height": 40,
                           "camera": {"yaw": 90, "pitch": 0, "distance": 3, "fovY": 40}})
        await leader.wait_until(lambda: len(leader.frames) > m, 20,
                                "the leader's frames after its view changed")
        await asyncio.sleep(1.0)
        self.assertEqual(len(fan.frames), n, "frames after the fan stopped following")
        await leader.close()
        await fan.close()

    # ---- presenting (issue 15) ---------------------------------------------------------------

    def test_presenting_over_the_socket(self):
        U.run_async(self._presenting(), timeout=90)

    async def _presenting(self):
        s = self.server
        created = s.new_doc("default", name="presenting")
        doc, edit, view = created["id"], created["edit_token"], created["view_token"]
        ann = await U.WsClient.join(s, doc, edit, "ann")
        viewer = await U.WsClient.join(s, doc, view, "viewer")
        # Bad messages name the field, and change nothing.
        for bad, pointer in (({"type": "present"}, "/on"),
                             ({"type": "present", "on": "yes"}, "/on"),
                             ({"type": "present", "on": True, "who": 1}, "/who")):
            start = len(ann.messages)
            await ann.send(bad)
            e = await ann.wait_type("error", 10, start=start)
            self.assertEqual((e.get("code"), e.get("pointer")), ("bad-message", pointer), bad)
        # A viewer may not present.
        await viewer.send({"type": "present", "on": True})
        e = await viewer.wait_type("error", 10)
        self.assertEqual((e.get("code"), e.get("pointer")), ("read-only", "/on"), U.strip(e))
        await ann.ping()
        self.assertFalse(ann.of_type("presenter"), "a refused present was broadcast")
        # An editor presents: everyone hears it, and a late joiner's welcome names her.
        await ann.send({"type": "present", "on": True})
        for c in (ann, viewer):
            p = await c.wait_type("presenter", 10)
            self.assertEqual(p.get("client"), ann.id, U.strip(p))
        late = await U.WsClient.join(s, doc, view, "late")
        self.assertEqual(late.welcome.get("presenter"), ann.id)
        # She leaves: the presentation ends for everyone.
        start = len(late.messages)
        await ann.close()
        p = await late.wait_msg(lambda m: m.get("type") == "presenter", 10, start=start)
        self.assertNotIn("client", p)
        again = await U.WsClient.join(s, doc, view, "later")
        self.assertNotIn("presenter", again.welcome)
        for c in (viewer, late, again):
            await c.close()


    # ---- presence, pick, document replaced -------------------------------------------------

    def test_presence_pick_and_replace(self):
        U.run_async(self._presence(), timeout=90)

    async def _presence(self):
        s = self.server
        created = s.new_doc("fig9-smiley", name="presence test")
        doc, tok = created["id"], created["edit_token"]
        a = await U.WsClient.join(s, doc, tok, "pres-a")
        b = await U.WsClient.join(s, doc, created["view_token"], "pres-b")
        # presence reaches the others, not the sender.
        await a.send({"type": "presence", "cursor": {"area": "plane", "x": 0.25, "y": -0.5},
                      "config": 0, "tool": "brush"})
        p = await b.wait_type("presence", 10)
        self.assertEqual(p.get("client"), a.id, U.strip(p))
        self.assertEqual(p.get("name"), "pres-a")
        self.assertEqual(p.get("cursor"), {"area": "plane", "x": 0.25, "y": -0.5})
        self.assertEqual(p.get("tool"), "brush")
        await a.ping()
        self.assertFalse(a.of_type("presence"), "the sender got its own presence back")
        # At most 20 presence messages per second per client are passed on.
        t0 = time.monotonic()
        for i in range(100):
            await a.send({"type": "presence", "cursor": {"area": "model", "x": i, "y": 1}})
        await asyncio.sleep(1.0)
        took = time.monotonic() - t0
        got = len(b.of_type("presence")) - 1
        self.assertLessEqual(got, 20 * took + 21, "%d presence messages passed on in %.2f s"
                             % (got, took))
        self.assertGreaterEqual(got, 1)
        # pick: the centre of the model view hits the mesh.
        await a.send({"type": "view", "views": ["model"], "width": 64, "height": 64})
        await a.send({"type": "pick", "seq": 77, "x": 32, "y": 32})
        pick = await a.wait_msg(lambda m: m.get("type") == "pick" and m.get("seq") == 77, 20,
                                what="the pick answer")
        self.assertIs(pick.get("hit"), True, U.strip(pick))
        for key in ("position", "normal", "tangent", "dominant", "weights", "plane", "inside",
                    "color", "intensity", "highlight"):
            self.assertIn(key, pick, "pick answer lacks %s: %s" % (key, U.strip(pick)))
        await a.send({"type": "pick", "seq": 78, "x": 0, "y": 0})
        pick = await a.wait_msg(lambda m: m.get("type") == "pick" and m.get("seq") == 78, 20,
                                what="the pick answer of a corner")
        self.assertIs(pick.get("hit"), False, "the corner of a sphere's view: %s" % U.strip(pick))
        # An op, then the document replaced over REST: everyone gets `document`, undo lists end.
        seq = await a.send_op({"kind": "set-diffuse", "color": [0.4, 0.4, 0.4]})
        self.assertEqual((await a.wait_reply(seq))["type"], "ack")
        replacement = U.glint_apply(a.welcome["document"], [])
        replacement["name"] = "replaced"
        st, got = s.json("PUT", "/api/docs/%s" % doc, body={"document": replacement}, token=tok)
        self.assertIn(st, (200, 204), U.short(got))
        for c in (a, b):
            m = await c.wait_type("document", 10)
            self.assertIn("reason", m)
            self.assertEqual(m["document"]["name"], "replaced")
            self.assertEqual(m["version"], s.document(doc)["version"])
            self.assertEqual(m["document"]["version"], m["version"])
        a.seq += 1
        await a.send({"type": "undo", "seq": a.seq})
        reply = await a.wait_reply(a.seq)
        self.assertEqual((reply["type"], reply.get("code")), ("reject", "nothing-to-undo"),
                         "undo after the document was replaced: %s" % U.short(U.strip(reply)))
        for c in (a, b):
            await c.close()
        # `left` when a client goes.
        c = await U.WsClient.join(s, doc, tok, "pres-c")
        d = await U.WsClient.join(s, doc, tok, "pres-d")
        await d.close()
        m = await c.wait_msg(lambda m: m.get("type") == "left" and m.get("client") == d.id, 10,
                             what="left of pres-d")
        self.assertEqual(m.get("name"), "pres-d")
        await c.close()


if __name__ == "__main__":
    U.main()
