"""Named versions over REST (issue 15): name a version ("approved for shot 12"), list the names,
take one off, draw and export any named version by its name, and restore a version as a new one.

- POST /api/docs/{id}/named-versions (edit), GET .../named-versions (view),
  DELETE .../named-versions/{name} (edit): stored, unique per document, kept across a restart,
  gone with the document; every document client hears `version-named` / `version-unnamed`.
- `version=` of render, turntable, contact-sheet, export and shader, and `a` / `b` of compare,
  take a version number or a version's name.
- POST /api/docs/{id}/versions/{v}/restore (edit, If-Match), or a WebSocket client's `restore`
  message: the document at v becomes the current one as one new version, a set-document op
  acknowledged and heard live like any op, and undone by its author's undo.
- Bad input for every new route: a clear error naming the field, and nothing stored.
"""
import json
import os
import sys
import urllib.parse

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

SET_DIFFUSE = {"kind": "set-diffuse", "color": [0.6, 0.1, 0.1]}
BRUSH = {"kind": "brush-stroke", "config": 0, "layer": "intensity",
         "points": [[0.1, 0.5], [0.4, 0.5]], "radius": 0.2, "value": 0.0}


def quoted(name):
    return urllib.parse.quote(name, safe="")


class NamedVersionsCase(U.SharedServerCase):
    def fresh(self, example="default"):
        """A new document: (id, edit token, view token)."""
        made = self.server.new_doc(example)
        return made["id"], made["edit_token"], made["view_token"]

    def op(self, doc, token, op):
        _, got = self.server.json("POST", "/api/docs/%s/ops" % doc, {"op": op}, token=token,
                                  expect=200)
        return got["version"]

    def name(self, doc, token, body, expect=201, headers=None):
        return self.server.json("POST", "/api/docs/%s/named-versions" % doc, body, token=token,
                                expect=expect, headers=headers)[1]

    def names(self, doc, token):
        _, got = self.server.json("GET", "/api/docs/%s/named-versions" % doc, token=token,
                                  expect=200)
        return got

    def error_of(self, parsed):
        self.assertIsInstance(parsed, dict)
        self.assertIn("error", parsed, U.short(parsed))
        return parsed["error"]

    # ---- naming, listing, unnaming ----------------------------------------------------------

    def test_a_version_is_named_listed_and_unnamed(self):
        doc, edit, view = self.fresh()
        v1 = self.op(doc, edit, SET_DIFFUSE)
        status, headers, data = self.server.request(
            "POST", "/api/docs/%s/named-versions" % doc,
            {"name": "approved for shot 12", "version": 0, "author": "Ann"}, token=edit)
        self.assertEqual(status, 201, data)
        self.assertEqual(headers.get("etag"), '"%d"' % v1)  # naming makes no version
        named = json.loads(data)
        self.assertEqual(named["name"], "approved for shot 12")
        self.assertEqual(named["version"], 0)
        self.assertEqual(named["author_name"], "Ann")
        self.assertTrue(named["author"].startswith("t-"), named)
        self.assertGreater(named["time_ms"], 1.6e12)
        # Without a version: the one now. One version may carry several names.
        self.assertEqual(self.name(doc, edit, {"name": "latest"})["version"], v1)
        self.assertEqual(self.name(doc, edit, {"name": "first", "version": 0})["version"], 0)
        listed = self.names(doc, view)  # a viewer may list them
        self.assertEqual(listed["version"], v1)
        self.assertEqual([(n["version"], n["name"]) for n in listed["named_versions"]],
                         [(0, "approved for shot 12"), (0, "first"), (v1, "latest")])
        self.assertEqual(listed["named_versions"][0], named)
        self.assertEqual(self.server.document(doc, edit)["version"], v1)
        # Taking a name off leaves the version and the other names.
        status, _, _ = self.server.request(
            "DELETE", "/api/docs/%s/named-versions/%s" % (doc, quoted("approved for shot 12")),
            token=edit)
        self.assertEqual(status, 204)
        self.assertEqual([n["name"] for n in self.names(doc, view)["named_versions"]],
                         ["first", "latest"])

    def test_a_name_may_hold_any_printable_character_a_slash_included(self):
        doc, edit, view = self.fresh()
        name = "shot 12 / take 3 \u00e9t\u00e9 \u2713"
        self.name(doc, edit, {"name": name, "version": 0})
        self.assertEqual(self.names(doc, view)["named_versions"][0]["name"], name)
        status, _, data = self.server.request(
            "GET", "/api/docs/%s/export?version=%s" % (doc, quoted(name)), token=view)
        self.assertEqual(status, 200, data[:300])
        self.server.json("DELETE", "/api/docs/%s/named-versions/%s" % (doc, quoted(name)),
                         token=edit, expect=204)
        self.assertEqual(self.names(doc, view)["named_versions"], [])

    def test_bad_input_is_refused_with_its_field_and_stores_nothing(self):
        doc, edit, view = self.fresh()
        v1 = self.op(doc, edit, SET_DIFFUSE)
        self.name(doc, edit, {"name": "taken", "version": 0})
        # The limits table's bound, as /api/config reports it.
        limits = self.server.config["limits"]
        self.assertEqual(limits["max_version_name_bytes"], 128)
        self.assertEqual(limits["max_named_versions"], 1000)
        longest = "n" * limits["max_version_name_bytes"]
        cases = [
            ({}, 400, "bad-message", "/name"),
            ({"name": ""}, 400, "bad-message", "/name"),
            ({"name": longest + "n"}, 400, "bad-message", "/name"),
            ({"name": "\u00e9" * 65}, 400, "bad-message", "/name"),  # 130 bytes of UTF-8
            ({"name": 12}, 400, "bad-message", "/name"),
            ({"name": "line\nbreak"}, 400, "bad-message", "/name"),
            ({"name": " padded"}, 400, "bad-message", "/name"),
            ({"name": "12"}, 400, "bad-message", "/name"),
            ({"name": "ok", "version": -1}, 400, "bad-message", "/version"),
            ({"name": "ok", "version": 1.5}, 400, "bad-message", "/version"),
            ({"name": "ok", "version": "1"}, 400, "bad-message", "/version"),
            ({"name": "ok", "version": v1 + 1}, 404, "not-found", "/version"),
            ({"name": "ok", "colour": 1}, 400, "bad-message", "/colour"),
            ({"name": "ok", "author": "a" * 65}, 400, "bad-message", "/author"),
            ({"name": "taken", "version": v1}, 409, "name-taken", "/name"),
        ]
        for body, status, code, pointer in cases:
            got, parsed = self.server.json("POST", "/api/docs/%s/named-versions" % doc, body,
                                           token=edit)
            error = self.error_of(parsed)
            self.assertEqual((got, error["code"], error["pointer"]), (status, code, pointer),
                             "%s: %s" % (U.short(body), U.short(parsed)))
            self.assertTrue(error["message"])
        # The messages say what to do.
        _, parsed = self.server.json("POST", "/api/docs/%s/named-versions" % doc,
                                     {"name": "taken"}, token=edit, expect=409)
        self.assertIn("version 0", parsed["error"]["message"])
        _, parsed = self.server.json("POST", "/api/docs/%s/named-versions" % doc,
                                     {"name": longest + "n"}, token=edit, expect=400)
        self.assertIn("128 bytes", parsed["error"]["message"])
        _, parsed = self.server.json("POST", "/api/docs/%s/named-versions" % doc,
                                     {"name": "12"}, token=edit, expect=400)
        self.assertIn("version number", parsed["error"]["message"])
        # Not JSON, a view token, no token, no document, a stale If-Match.
        status, _, _ = self.server.request("POST", "/api/docs/%s/named-versions" % doc, "{",
                                           token=edit)
        self.assertEqual(status, 400)
        for token, status in ((view, 403), (None, 401), ("nope", 401)):
            got, _ = self.server.json("POST", "/api/docs/%s/named-versions" % doc,
                                      {"name": "ok"}, token=token)
            self.assertEqual(got, status)
        self.server.json("POST", "/api/docs/nosuchdoc/named-versions", {"name": "ok"},
                         token=edit, expect=404)
        status, headers, _ = self.server.request(
            "POST", "/api/docs/%s/named-versions" % doc, {"name": "ok"}, token=edit,
            headers={"If-Match": '"0"'})
        self.assertEqual(status, 412)
        self.assertEqual(headers.get("etag"), '"%d"' % v1)
        # Nothing of that was stored; the longest name there may be is one.
        self.assertEqual([n["name"] for n in self.names(doc, view)["named_versions"]], ["taken"])
        self.name(doc, edit, {"name": longest}, headers={"If-Match": '"%d"' % v1})
        self.assertEqual(len(self.names(doc, view)["named_versions"]), 2)
        # Unnaming: a name nobody has, a view token, a stale If-Match.
        _, parsed = self.server.json("DELETE", "/api/docs/%s/named-versions/nobody" % doc,
                                     token=edit, expect=404)
        self.assertEqual(parsed["error"]["pointer"], "/name")
        self.server.json("DELETE", "/api/docs/%s/named-versions/taken" % doc, token=view,
                         expect=403)
        self.server.json("DELETE", "/api/docs/%s/named-versions/taken" % doc, token=edit,
                         headers={"If-Match": '"0"'}, expect=412)
        self.server.json("GET", "/api/docs/%s/named-versions?version=1" % doc, token=view,
                         expect=400)
        self.assertEqual(len(self.names(doc, view)["named_versions"]), 2)

    def test_naming_and_unnaming_are_heard_by_the_documents_clients(self):
        doc, edit, view = self.fresh()

        async def run():
            ann = await U.WsClient.join(self.server, doc, view, "ann")
            self.name(doc, edit, {"name": "approved", "author": "lead"})
            heard = await ann.wait_type("version-named")
            self.assertEqual({k: heard[k] for k in ("name", "version", "author_name")},
                             {"name": "approved", "version": 0, "author_name": "lead"})
            self.assertTrue(heard["author"].startswith("t-"))
            self.assertIn("time_ms", heard)
            self.server.json("DELETE", "/api/docs/%s/named-versions/approved" % doc, token=edit,
                             expect=204)
            gone = await ann.wait_type("version-unnamed")
            self.assertEqual({k: gone[k] for k in ("name", "version")},
                             {"name": "approved", "version": 0})
            # A refused name is heard by nobody.
            self.server.json("POST", "/api/docs/%s/named-versions" % doc, {"name": "9"},
                             token=edit, expect=400)
            await ann.ping()
            self.assertEqual(len(ann.of_type("version-named")), 1)
            await ann.close()

        U.run_async(run(), 60)

    # ---- drawing and exporting a named version ----------------------------------------------

    def test_render_compare_and_exports_take_a_version_or_its_name(self):
        doc, edit, view = self.fresh("fig7-trefoil")
        self.name(doc, edit, {"name": "before"})
        v1 = self.op(doc, edit, BRUSH)
        self.name(doc, edit, {"name": "after paint"})

        def get(path, query):
            return self.server.request("GET", "/api/docs/%s/%s?%s" % (doc, path, query),
                                       token=view, timeout=120)
        still = "size=64x64&light=0.3,0.5,1"
        by_name = get("render", still + "&version=before")
        by_number = get("render", still + "&version=0")
        now = get("render", still)
        self.assertEqual(by_name[0], 200, by_name[2][:300])
        self.assertEqual(by_name[1]["x-glint-version"], "0")
        self.assertEqual(by_name[2], by_number[2])
        self.assertNotEqual(by_name[2], now[2])
        self.assertEqual(now[1]["x-glint-version"], str(v1))
        self.assertEqual(get("render", still + "&version=after%20paint")[2], now[2])
        # Compare two named versions: the paint changed something.
        status, headers, _ = get("compare", "a=before&b=after%20paint&size=64x64&layout=heat")
        self.assertEqual(status, 200)
        self.assertEqual(headers["x-glint-versions"], "0,%d" % v1)
        self.assertGreater(int(headers["x-glint-diff-changed"]), 0)
        # The export and the shader of a named version are those of its version.
        status, headers, data = get("export", "version=before")
        self.assertEqual(status, 200)
        self.assertEqual(headers["x-glint-version"], "0")
        _, at0 = self.server.json("GET", "/api/docs/%s/versions/0" % doc, token=view, expect=200)
        self.assertEqual(U.json_diff(json.loads(data)["document"], at0["document"]), [])
        status, headers, _ = get("shader", "version=before")
        self.assertEqual((status, headers["x-glint-version"]), (200, "0"))
        status, headers, _ = get("turntable", "version=before&frames=2&size=32x32")
        self.assertEqual((status, headers["x-glint-version"]), (200, "0"))
        status, headers, _ = get("contact-sheet", "version=before&lights=1&views=1&size=64x64")
        self.assertEqual((status, headers["x-glint-version"]), (200, "0"))
        # A render job stands for the same GET.
        _, job = self.server.json("POST", "/api/jobs",
                                  {"get": "/api/docs/%s/render?size=32x32&version=before" % doc},
                                  token=view, expect=202)
        self.assertEqual(job["status"], "queued")
        # Unknown names and versions are 404 with the parameter's pointer; what no name can be,
        # 400.
        for path, query, status, pointer in (
                ("render", "version=nobody", 404, "/version"),
                ("render", "version=%d" % (v1 + 1), 404, "/version"),
                ("render", "version=99999999999999999999999", 404, "/version"),
                ("render", "version=", 400, "/version"),
                ("render", "version=%20before", 400, "/version"),
                ("export", "version=nobody", 404, "/version"),
                ("shader", "version=nobody", 404, "/version"),
                ("turntable", "version=nobody&frames=2&size=16x16", 404, "/version"),
                ("contact-sheet", "version=nobody&lights=1&views=1", 404, "/version"),
                ("compare", "a=nobody", 404, "/a"),
                ("compare", "a=before&b=nobody", 404, "/b"),
                ("export", "versions=0", 400, "/versions")):
            got, _, data = get(path, query)
            self.assertEqual(got, status, "%s?%s: %s" % (path, query, data[:200]))
            self.assertEqual(json.loads(data)["error"]["pointer"], pointer, query)
        _, parsed = self.server.json("GET", "/api/docs/%s/render?version=nobody" % doc,
                                     token=view, expect=404)
        self.assertIn("named-versions", parsed["error"]["message"])

    # ---- restoring a version ----------------------------------------------------------------

    def test_restoring_a_version_makes_it_current_as_one_new_version_heard_live(self):
        doc, edit, view = self.fresh("fig7-trefoil")
        self.name(doc, edit, {"name": "approved for shot 12"})
        self.op(doc, edit, BRUSH)
        v2 = self.op(doc, edit, SET_DIFFUSE)
        approved = self.names(doc, view)["named_versions"][0]["version"]

        async def run():
            bob = await U.WsClient.join(self.server, doc, view, "bob")
            status, headers, data = self.server.request(
                "POST", "/api/docs/%s/versions/%d/restore" % (doc, approved),
                {"author": "lead"}, token=edit, headers={"If-Match": '"%d"' % v2})
            self.assertEqual(status, 200, data)
            answer = json.loads(data)
            self.assertEqual(answer, {"id": doc, "version": v2 + 1, "restored": approved})
            self.assertEqual(headers.get("etag"), '"%d"' % (v2 + 1))
            op = await bob.wait_type("op", timeout=30)
            self.assertEqual((op["version"], op["author"], op["name"], op["undo"]),
                             (v2 + 1, -1, "lead", False))
            self.assertEqual(op["op"]["kind"], "set-document")
            self.assertEqual(op["effect"]["kind"], "set-document")
            await bob.close()
            return op

        op = U.run_async(run(), 120)
        now = self.server.document(doc, view)
        self.assertEqual(now["version"], v2 + 1)
        _, then = self.server.json("GET", "/api/docs/%s/versions/%d" % (doc, approved),
                                   token=view, expect=200)
        for field in ("scene", "highlight", "description"):
            self.assertEqual(U.json_diff(now["document"].get(field), then["document"].get(field)),
                             [], field)
            if field != "description":
                self.assertEqual(U.json_diff(op["effect"][field], now["document"][field]), [])
        # It is in the log as one op, and the version before it is still there, whole.
        ops = self.server.all_ops(doc, since=v2, token=view)
        self.assertEqual([(o["version"], o["kind"], o["op"]["kind"]) for o in ops],
                         [(v2 + 1, "op", "set-document")])
        _, before = self.server.json("GET", "/api/docs/%s/versions/%d" % (doc, v2), token=view,
                                     expect=200)
        self.assertNotEqual(U.json_diff(before["document"]["scene"], now["document"]["scene"]),
                            [])
        # A restored document is a new version like any: drawn and named as the current one.
        status, headers, _ = self.server.request(
            "GET", "/api/docs/%s/render?size=32x32" % doc, token=view, timeout=120)
        self.assertEqual((status, headers["x-glint-version"]), (200, str(v2 + 1)))

    def test_a_client_restores_a_version_and_undoes_it_as_its_own_op(self):
        doc, edit, view = self.fresh("fig7-trefoil")
        self.name(doc, edit, {"name": "approved"})
        v1 = self.op(doc, edit, BRUSH)
        _, at0 = self.server.json("GET", "/api/docs/%s/versions/0" % doc, token=view, expect=200)
        _, at1 = self.server.json("GET", "/api/docs/%s/versions/%d" % (doc, v1), token=view,
                                  expect=200)

        async def run():
            ann = await U.WsClient.join(self.server, doc, edit, "ann")
            bob = await U.WsClient.join(self.server, doc, view, "bob")
            await ann.send({"type": "restore", "seq": 1, "version": 0})
            ack = await ann.wait_reply(1, timeout=30)
            self.assertEqual((ack["type"], ack["version"]), ("ack", v1 + 1), U.strip(ack))
            self.assertEqual(ack["effect"]["kind"], "set-document")
            self.assertEqual(U.json_diff(ack["effect"]["highlight"],
                                         at0["document"]["highlight"]), [])
            heard = await bob.wait_type("op", timeout=30)
            self.assertEqual((heard["version"], heard["author_id"]),
                             (v1 + 1, ann.welcome["author"]["id"]))
            # Ann's undo takes it back, to version v1's content.
            await ann.send({"type": "undo", "seq": 2})
            undone = await ann.wait_reply(2, timeout=30)
            self.assertEqual((undone["type"], undone["version"]), ("ack", v1 + 2), U.strip(undone))
            self.assertEqual(U.json_diff(undone["effect"]["highlight"],
                                         at1["document"]["highlight"]), [])
            # Refused with a reject by seq: a version to come, a bad version, a viewer.
            await ann.send({"type": "restore", "seq": 3, "version": v1 + 5})
            reject = await ann.wait_reply(3)
            self.assertEqual((reject["type"], reject["code"], reject["pointer"]),
                             ("reject", "not-found", "/version"))
            await ann.send({"type": "restore", "seq": 4, "version": "approved"})
            reject = await ann.wait_reply(4)
            self.assertEqual((reject["type"], reject["code"], reject["pointer"]),
                             ("reject", "bad-message", "/version"))
            await bob.send({"type": "restore", "seq": 1, "version": 0})
            reject = await bob.wait_reply(1)
            self.assertEqual((reject["type"], reject["code"]), ("reject", "read-only"))
            await ann.close()
            await bob.close()

        U.run_async(run(), 120)
        self.assertEqual(self.server.document(doc, view)["version"], v1 + 2)

    def test_restore_refuses_bad_input_and_changes_nothing(self):
        doc, edit, view = self.fresh()
        v1 = self.op(doc, edit, SET_DIFFUSE)
        cases = [
            ("versions/%d/restore" % (v1 + 1), None, edit, None, 404, "not-found", "/version"),
            ("versions/99999999999999999999999/restore", None, edit, None, 404, "not-found",
             "/version"),
            ("versions/0/restore", {"colour": 1}, edit, None, 400, "bad-message", "/colour"),
            ("versions/0/restore", {"author": 5}, edit, None, 400, "bad-message", "/author"),
            ("versions/0/restore", [], edit, None, 400, "bad-message", ""),
            ("versions/0/restore", None, view, None, 403, "read-only", ""),
            ("versions/0/restore", None, None, None, 401, "unauthorized", ""),
            ("versions/0/restore", None, edit, {"If-Match": '"0"'}, 412, "precondition-failed",
             ""),
            ("versions/0/restore", None, edit, {"If-Match": "0"}, 400, "bad-request", ""),
        ]
        for path, body, token, headers, status, code, pointer in cases:
            got, parsed = self.server.json("POST", "/api/docs/%s/%s" % (doc, path), body,
                                           token=token, headers=headers)
            error = self.error_of(parsed)
            self.assertEqual((got, error["code"]), (status, code), "%s %s: %s"
                             % (path, U.short(body), U.short(parsed)))
            if pointer:
                self.assertEqual(error["pointer"], pointer, path)
        status, _, _ = self.server.request("POST", "/api/docs/%s/versions/x/restore" % doc,
                                           token=edit)
        self.assertEqual(status, 404)  # no such route
        self.server.json("POST", "/api/docs/nosuchdoc/versions/0/restore", token=edit,
                         expect=404)
        self.assertEqual(self.server.document(doc, view)["version"], v1)
        self.assertEqual(len(self.server.all_ops(doc, token=view)), 1)
        # With no body, and If-Match of the version now: restored.
        _, done = self.server.json("POST", "/api/docs/%s/versions/0/restore" % doc, token=edit,
                                   headers={"If-Match": '"%d"' % v1}, expect=200)
        self.assertEqual((done["version"], done["restored"]), (v1 + 1, 0))


class NamedVersionsRestartCase(U.ServerCase):
    """Names are kept across a restart and go with their document."""

    def test_names_survive_a_restart_and_go_with_the_document(self):
        s = self.start_server()
        try:
            made = s.new_doc("default")
            doc, edit = made["id"], made["edit_token"]
            s.json("POST", "/api/docs/%s/ops" % doc, {"op": SET_DIFFUSE}, token=edit, expect=200)
            for name, version in (("first", 0), ("approved for shot 12", 1)):
                s.json("POST", "/api/docs/%s/named-versions" % doc,
                       {"name": name, "version": version}, token=edit, expect=201)
            _, before = s.json("GET", "/api/docs/%s/named-versions" % doc, token=edit,
                               expect=200)
            self.assertEqual(s.stop(), 0, s.log_tail())
            s.start()
            _, after = s.json("GET", "/api/docs/%s/named-versions" % doc, token=edit,
                              expect=200)
            self.assertEqual(after, before)
            # Still unique after the restart, and still drawn by name.
            s.json("POST", "/api/docs/%s/named-versions" % doc, {"name": "first"}, token=edit,
                   expect=409)
            status, headers, _ = s.request(
                "GET", "/api/docs/%s/render?size=32x32&version=first" % doc, token=edit,
                timeout=120)
            self.assertEqual((status, headers["x-glint-version"]), (200, "0"))
            s.json("DELETE", "/api/docs/%s" % doc, token=edit, expect=204)
            s.json("GET", "/api/docs/%s/named-versions" % doc, token=edit, expect=404)
            self.assertServerAlive(s)
        finally:
            s.cleanup()


if __name__ == "__main__":
    U.main()
