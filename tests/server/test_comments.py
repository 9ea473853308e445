"""Comments pinned to a look (issue 15), over REST and the WebSocket.

- GET /api/docs/{id}/comments?state=open|resolved|all, POST .../comments {"text", "pin"},
  POST .../comments/{c}/replies {"text"}, POST .../comments/{c}/resolve {"resolved"},
  DELETE .../comments/{c}: the `comment` capability is any token of the document (the view
  token included); the author is the token's id (`t-...`) or the socket's author (`a-...`),
  never a name the request gave; deleting another person's comment takes the edit token.
- `comment`, `reply` and `resolve` messages; comment-added, comment-updated and comment-deleted
  reach every client of the document live, whoever wrote over which path.
- Bad input for every route and message: a clear error naming the field, and nothing stored.
- Comments survive a restart and an export / import round trip, and go with their document.
"""
import os
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

PIN = {"light": [0.0, 1.0, 1.0], "camera": {"yaw": 0.5, "pitch": 0.25, "distance": 2.5,
                                             "fovY": 35.0},
       "point": {"position": [0.0, 0.6, 0.8], "normal": [0.0, 0.6, 0.8]}}
PLANE_PIN = {"light": [0.3, 0.0, 1.0], "camera": {"yaw": 0.0, "pitch": 0.0, "distance": 3.0,
                                                   "fovY": 40.0},
             "plane": [0.25, -0.5]}
SET_DIFFUSE = {"kind": "set-diffuse", "color": [0.6, 0.1, 0.1]}


class CommentsCase(U.SharedServerCase):
    def fresh(self, example="default"):
        """A new document: (id, edit token, view token)."""
        made = self.server.new_doc(example)
        return made["id"], made["edit_token"], made["view_token"]

    def comment(self, doc, token, body, expect=201):
        return self.server.json("POST", "/api/docs/%s/comments" % doc, body, token=token,
                                expect=expect)[1]

    def listed(self, doc, token, state=None):
        query = "?state=%s" % state if state else ""
        return self.server.json("GET", "/api/docs/%s/comments%s" % (doc, query), token=token,
                                expect=200)[1]

    def error_of(self, parsed):
        self.assertIsInstance(parsed, dict)
        self.assertIn("error", parsed, U.short(parsed))
        return parsed["error"]

    # ---- REST -----------------------------------------------------------------------------

    def test_a_reviewer_with_the_view_token_comments_replies_and_resolves(self):
        doc, edit, view = self.fresh()
        _, done = self.server.json("POST", "/api/docs/%s/ops" % doc, {"op": SET_DIFFUSE},
                                   token=edit, expect=200)
        v1 = done["version"]
        made = self.comment(doc, view, {"text": "the rim is too hot", "pin": PIN,
                                        "author": "Cy"})
        self.assertEqual(made["text"], "the rim is too hot")
        self.assertEqual(made["version"], v1)  # written on the version now
        self.assertEqual(made["pin"], PIN)
        self.assertEqual(made["author_name"], "Cy")
        self.assertTrue(made["author"].startswith("t-"), made)  # the token's, not the body's
        self.assertGreater(made["time_ms"], 1.6e12)
        self.assertEqual((made["resolved"], made["replies"]), (False, []))
        self.assertNotIn("resolution", made)
        # Commenting makes no version; the view token still cannot edit.
        self.assertEqual(self.server.document(doc, edit)["version"], v1)
        self.server.json("POST", "/api/docs/%s/ops" % doc, {"op": SET_DIFFUSE}, token=view,
                         expect=403)
        second = self.comment(doc, edit, {"text": "plane point", "pin": PLANE_PIN})
        self.assertEqual(second["pin"]["plane"], [0.25, -0.5])
        self.assertNotEqual(second["author"], made["author"])
        self.assertEqual(second["author_name"], "rest")
        # A thread, then resolved by the editor, then reopened by the reviewer.
        cid = made["id"]
        _, replied = self.server.json("POST", "/api/docs/%s/comments/%d/replies" % (doc, cid),
                                      {"text": "softer in v2", "author": "Ann"}, token=edit,
                                      expect=201)
        self.assertEqual([(r["text"], r["author_name"]) for r in replied["replies"]],
                         [("softer in v2", "Ann")])
        self.assertEqual(replied["replies"][0]["author"], second["author"])
        _, resolved = self.server.json("POST", "/api/docs/%s/comments/%d/resolve" % (doc, cid),
                                       {}, token=edit, expect=200)
        self.assertTrue(resolved["resolved"])
        self.assertEqual(resolved["resolution"]["author"], second["author"])
        self.assertEqual([c["id"] for c in self.listed(doc, view, "resolved")["comments"]], [cid])
        self.assertEqual([c["id"] for c in self.listed(doc, view, "open")["comments"]],
                         [second["id"]])
        _, reopened = self.server.json("POST", "/api/docs/%s/comments/%d/resolve" % (doc, cid),
                                       {"resolved": False, "author": "Cy"}, token=view,
                                       expect=200)
        self.assertFalse(reopened["resolved"])
        self.assertEqual(reopened["resolution"]["author"], made["author"])
        self.assertEqual(reopened["resolution"]["author_name"], "Cy")
        everything = self.listed(doc, view)
        self.assertEqual(everything["version"], v1)
        self.assertEqual(everything["comments"], [reopened, second])
        self.assertEqual(self.listed(doc, view, "all"), everything)

    def test_only_the_author_or_the_edit_token_deletes_a_comment(self):
        doc, edit, view = self.fresh()
        by_editor = self.comment(doc, edit, {"text": "editor's", "pin": PIN})
        by_viewer = self.comment(doc, view, {"text": "viewer's", "pin": PIN})
        _, refused = self.server.json("DELETE", "/api/docs/%s/comments/%d" % (doc, by_editor["id"]),
                                      token=view, expect=403)
        self.assertEqual((refused["error"]["code"], refused["error"]["pointer"]),
                         ("forbidden", "/comment"))
        self.assertEqual(len(self.listed(doc, view)["comments"]), 2)
        self.server.json("DELETE", "/api/docs/%s/comments/%d" % (doc, by_viewer["id"]),
                         token=view, expect=204)
        self.server.json("DELETE", "/api/docs/%s/comments/%d" % (doc, by_editor["id"]),
                         token=self.server.owner_token, expect=204)
        self.assertEqual(self.listed(doc, edit)["comments"], [])
        _, gone = self.server.json("DELETE", "/api/docs/%s/comments/%d" % (doc, by_viewer["id"]),
                                   token=edit, expect=404)
        self.assertEqual(gone["error"]["pointer"], "/comment")

    def test_bad_input_is_refused_with_its_field_and_stores_nothing(self):
        doc, edit, view = self.fresh()
        other, other_edit, _ = self.fresh()
        kept = self.comment(doc, view, {"text": "kept", "pin": PIN})
        limits = self.server.config["limits"]
        self.assertEqual((limits["max_comment_bytes"], limits["max_comments"],
                          limits["max_comment_replies"]), (4000, 1000, 200))
        longest = "x" * limits["max_comment_bytes"]

        def pin(**changes):
            out = dict(PIN)
            for key, value in changes.items():
                if value is None:
                    out.pop(key)
                else:
                    out[key] = value
            return out

        cases = [
            ({"pin": PIN}, "/text"),
            ({"text": "", "pin": PIN}, "/text"),
            ({"text": " \n\t", "pin": PIN}, "/text"),
            ({"text": longest + "x", "pin": PIN}, "/text"),
            ({"text": "\u00e9" * 2001, "pin": PIN}, "/text"),  # 4002 bytes of UTF-8
            ({"text": 12, "pin": PIN}, "/text"),
            ({"text": "x"}, "/pin"),
            ({"text": "x", "pin": "up"}, "/pin"),
            ({"text": "x", "pin": pin(light=None)}, "/pin/light"),
            ({"text": "x", "pin": pin(light=[0, 0, 0])}, "/pin/light"),
            ({"text": "x", "pin": pin(light=[0, 1])}, "/pin/light"),
            ({"text": "x", "pin": pin(camera=None)}, "/pin/camera"),
            ({"text": "x", "pin": pin(camera={"yaw": "left"})}, "/pin/camera/yaw"),
            ({"text": "x", "pin": pin(point={"position": [0, 0, 1]})}, "/pin/point/normal"),
            ({"text": "x", "pin": pin(point={"position": [0, 0, 1], "normal": [0, 0, 0]})},
             "/pin/point/normal"),
            ({"text": "x", "pin": pin(plane=[0, 0])}, "/pin/plane"),
            ({"text": "x", "pin": pin(author="someone else")}, "/pin/author"),
            ({"text": "x", "pin": PIN, "author_id": "t-0000"}, "/author_id"),
            ({"text": "x", "pin": PIN, "author": "a" * 65}, "/author"),
        ]
        for body, pointer in cases:
            got, parsed = self.server.json("POST", "/api/docs/%s/comments" % doc, body,
                                           token=view)
            error = self.error_of(parsed)
            self.assertEqual((got, error["code"], error["pointer"]), (400, "bad-message", pointer),
                             "%s: %s" % (U.short(body), U.short(parsed)))
            self.assertTrue(error["message"])
        _, parsed = self.server.json("POST", "/api/docs/%s/comments" % doc,
                                     {"text": longest + "x", "pin": PIN}, token=view, expect=400)
        self.assertIn("4000", parsed["error"]["message"])
        # The longest text is one.
        longest_made = self.comment(doc, view, {"text": longest, "pin": PIN})
        # Replies and resolves: bad bodies, unknown comments, another document's comment.
        cid = kept["id"]
        for path, body, status, code, pointer in (
                ("comments/%d/replies" % cid, {}, 400, "bad-message", "/text"),
                ("comments/%d/replies" % cid, {"text": ""}, 400, "bad-message", "/text"),
                ("comments/%d/replies" % cid, {"text": "x", "pin": PIN}, 400, "bad-message",
                 "/pin"),
                ("comments/999999/replies", {"text": "x"}, 404, "not-found", "/comment"),
                ("comments/zero/replies", {"text": "x"}, 404, "not-found", "/comment"),
                ("comments/%d/resolve" % cid, {"resolved": "yes"}, 400, "bad-message",
                 "/resolved"),
                ("comments/999999/resolve", {}, 404, "not-found", "/comment")):
            got, parsed = self.server.json("POST", "/api/docs/%s/%s" % (doc, path), body,
                                           token=view)
            error = self.error_of(parsed)
            self.assertEqual((got, error["code"], error["pointer"]), (status, code, pointer),
                             "%s %s: %s" % (path, U.short(body), U.short(parsed)))
        self.server.json("POST", "/api/docs/%s/comments/%d/replies" % (other, cid),
                         {"text": "misfiled"}, token=other_edit, expect=404)
        self.server.json("POST", "/api/docs/%s/comments/%d/resolve" % (other, cid), {},
                         token=other_edit, expect=404)
        self.server.json("DELETE", "/api/docs/%s/comments/%d" % (other, cid), token=other_edit,
                         expect=404)
        # Another document's token, no token, a wrong one, no document, not JSON, a bad filter.
        for token, status in ((other_edit, 401), (None, 401), ("nope", 401)):
            got, _ = self.server.json("POST", "/api/docs/%s/comments" % doc,
                                      {"text": "x", "pin": PIN}, token=token)
            self.assertEqual(got, status)
            got, _ = self.server.json("GET", "/api/docs/%s/comments" % doc, token=token)
            self.assertEqual(got, status)
        self.server.json("POST", "/api/docs/nosuchdoc/comments", {"text": "x", "pin": PIN},
                         token=edit, expect=404)
        status, _, _ = self.server.request("POST", "/api/docs/%s/comments" % doc, "{",
                                           token=view)
        self.assertEqual(status, 400)
        _, parsed = self.server.json("GET", "/api/docs/%s/comments?state=done" % doc, token=view,
                                     expect=400)
        self.assertEqual(parsed["error"]["pointer"], "/state")
        # Nothing of that was stored, in either document.
        now = self.listed(doc, edit)["comments"]
        self.assertEqual([c["id"] for c in now], [cid, longest_made["id"]])
        self.assertEqual(now[0]["replies"], [])
        self.assertFalse(now[0]["resolved"])
        self.assertEqual(self.listed(other, other_edit)["comments"], [])

    # ---- WebSocket ---------------------------------------------------------------------------

    def test_comments_are_heard_live_and_a_viewer_comments_over_the_socket(self):
        doc, edit, view = self.fresh()

        async def run():
            ann = await U.WsClient.join(self.server, doc, edit, "ann")
            cy = await U.WsClient.join(self.server, doc, view, "cy")
            # A reviewer's comment message: everyone hears it, the writer too.
            await cy.send({"type": "comment", "seq": 1, "text": "too hot", "pin": PIN})
            heard_message = await ann.wait_type("comment-added")
            own_message = await cy.wait_type("comment-added")
            # The writer's copy answers its message by seq; the others' have none.
            self.assertEqual(own_message.get("seq"), 1)
            self.assertNotIn("seq", heard_message)
            heard, own = heard_message["comment"], own_message["comment"]
            self.assertEqual(heard, own)
            self.assertEqual((heard["text"], heard["author_name"], heard["pin"]),
                             ("too hot", "cy", PIN))
            self.assertEqual(heard["author"], cy.welcome["author"]["id"])
            # A reply by message, a resolve over REST, a reopen by message.
            await ann.send({"type": "reply", "seq": 2, "comment": heard["id"], "text": "on it"})
            replied = (await cy.wait_type("comment-updated"))["comment"]
            self.assertEqual((await ann.wait_type("comment-updated")).get("seq"), 2)
            self.assertEqual([(r["text"], r["author"]) for r in replied["replies"]],
                             [("on it", ann.welcome["author"]["id"])])
            start = len(cy.messages)
            self.server.json("POST", "/api/docs/%s/comments/%d/resolve" % (doc, heard["id"]),
                             {"author": "lead"}, token=edit, expect=200)
            resolved = (await cy.wait_type("comment-updated", start=start))["comment"]
            self.assertTrue(resolved["resolved"])
            self.assertEqual(resolved["resolution"]["author_name"], "lead")
            start = len(ann.messages)
            await cy.send({"type": "resolve", "seq": 3, "comment": heard["id"],
                           "resolved": False})
            reopened = (await ann.wait_type("comment-updated", start=start))["comment"]
            self.assertFalse(reopened["resolved"])
            # Refused messages: a reject by seq to the sender alone, nothing stored or heard.
            for seq, message, code, pointer in (
                    (4, {"type": "comment", "text": "", "pin": PIN}, "bad-message", "/text"),
                    (5, {"type": "comment", "text": "x", "pin": {"light": [0, 0, 0],
                                                                 "camera": {}}},
                     "bad-message", "/pin/light"),
                    (6, {"type": "reply", "comment": 999999, "text": "x"}, "not-found",
                     "/comment"),
                    (7, {"type": "resolve", "comment": heard["id"]}, "bad-message",
                     "/resolved")):
                await cy.send(dict(message, seq=seq))
                reply = await cy.wait_reply(seq)
                self.assertEqual((reply["type"], reply["code"], reply["pointer"]),
                                 ("reject", code, pointer), U.short(reply))
            # A reviewer's delete-comment: another's is refused, their own goes for everyone.
            start = len(ann.messages)
            self.server.json("POST", "/api/docs/%s/comments" % doc, {"text": "by rest",
                                                                     "pin": PIN},
                             token=edit, expect=201)
            other = (await ann.wait_type("comment-added", start=start))["comment"]
            await cy.send({"type": "delete-comment", "seq": 8, "comment": other["id"]})
            reply = await cy.wait_reply(8)
            self.assertEqual((reply["type"], reply["code"]), ("reject", "forbidden"))
            start = len(ann.messages)
            await cy.send({"type": "delete-comment", "seq": 9, "comment": heard["id"]})
            own_gone = await cy.wait_msg(lambda m: m.get("type") == "comment-deleted"
                                         and m.get("seq") == 9)
            self.assertEqual(own_gone["id"], heard["id"])
            self.assertEqual((await ann.wait_type("comment-deleted", start=start))["id"],
                             heard["id"])
            # Deleting over REST: everyone hears it.
            start = len(cy.messages)
            self.server.json("DELETE", "/api/docs/%s/comments/%d" % (doc, other["id"]),
                             token=edit, expect=204)
            gone = await cy.wait_type("comment-deleted", start=start)
            self.assertEqual(gone["id"], other["id"])
            await ann.ping()
            self.assertEqual(len(ann.of_type("comment-added")), 2)
            self.assertEqual(len(ann.of_type("comment-updated")), 3)
            self.assertEqual(self.listed(doc, edit)["comments"], [])
            await ann.close()
            await cy.close()

        U.run_async(run(), 60)

    # ---- export and import -----------------------------------------------------------------

    def test_comments_survive_an_export_round_trip(self):
        doc, edit, view = self.fresh()
        made = self.comment(doc, view, {"text": "\u00e9t\u00e9: warmer?", "pin": PIN,
                                        "author": "Cy"})
        self.server.json("POST", "/api/docs/%s/comments/%d/replies" % (doc, made["id"]),
                         {"text": "agreed"}, token=edit, expect=201)
        self.server.json("POST", "/api/docs/%s/comments/%d/resolve" % (doc, made["id"]), {},
                         token=edit, expect=200)
        self.comment(doc, edit, {"text": "open one", "pin": PLANE_PIN})
        before = self.listed(doc, edit)["comments"]
        _, bundle = self.server.json("GET", "/api/docs/%s/export" % doc, token=view, expect=200)
        self.assertEqual(bundle["comments"], before)
        _, imported = self.server.json("POST", "/api/docs",
                                       {"document": bundle["document"],
                                        "comments": bundle["comments"]}, expect=201)
        after = self.listed(imported["id"], imported["edit_token"])["comments"]

        def portable(c):
            """What an import keeps as it was: all but the id, the version (the copy has only
            version 0) and the author ids (marked as imported)."""
            out = {k: v for k, v in c.items() if k not in ("id", "version", "author")}
            if "resolution" in out:
                out["resolution"] = {k: v for k, v in out["resolution"].items() if k != "author"}
            out["replies"] = [{k: v for k, v in r.items() if k != "author"}
                              for r in out["replies"]]
            return out

        self.assertEqual([portable(c) for c in after], [portable(c) for c in before])
        self.assertEqual([c["version"] for c in after], [0, 0])
        self.assertEqual([c["author"] for c in after],
                         ["imported:" + c["author"] for c in before])
        self.assertEqual(after[0]["replies"][0]["author"],
                         "imported:" + before[0]["replies"][0]["author"])
        # An imported comment is nobody's own: the view token cannot delete it.
        self.server.json("DELETE", "/api/docs/%s/comments/%d" % (imported["id"], after[0]["id"]),
                         token=imported["view_token"], expect=403)
        # A bad comment in an import: nothing is made.
        count = len(self.server.docs())
        broken = [dict(before[0], text=""), before[1]]
        _, parsed = self.server.json("POST", "/api/docs",
                                     {"document": bundle["document"], "comments": broken},
                                     expect=400)
        self.assertEqual(parsed["error"]["pointer"], "/comments/0/text")
        _, parsed = self.server.json("POST", "/api/docs", {"example": "default",
                                                           "comments": []}, expect=400)
        self.assertEqual(parsed["error"]["pointer"], "/comments")
        _, parsed = self.server.json("POST", "/api/docs", {"document": bundle["document"],
                                                           "comments": {}}, expect=400)
        self.assertEqual(parsed["error"]["pointer"], "/comments")
        self.assertEqual(len(self.server.docs()), count)


class CommentsRestartCase(U.ServerCase):
    """Comments are kept across a restart and go with their document."""

    def test_comments_survive_a_restart_and_go_with_the_document(self):
        s = self.start_server()
        try:
            made = s.new_doc("default")
            doc, edit, view = made["id"], made["edit_token"], made["view_token"]
            _, first = s.json("POST", "/api/docs/%s/comments" % doc,
                              {"text": "first", "pin": PIN}, token=view, expect=201)
            s.json("POST", "/api/docs/%s/comments/%d/replies" % (doc, first["id"]),
                   {"text": "a reply"}, token=edit, expect=201)
            s.json("POST", "/api/docs/%s/comments/%d/resolve" % (doc, first["id"]), {},
                   token=edit, expect=200)
            s.json("POST", "/api/docs/%s/comments" % doc, {"text": "second", "pin": PLANE_PIN},
                   token=edit, expect=201)
            _, before = s.json("GET", "/api/docs/%s/comments" % doc, token=view, expect=200)
            self.assertEqual(len(before["comments"]), 2)
            self.assertEqual(s.stop(), 0, s.log_tail())
            s.start()
            _, after = s.json("GET", "/api/docs/%s/comments" % doc, token=view, expect=200)
            self.assertEqual(after, before)
            # Still the viewer's own after the restart: the same token deletes it.
            s.json("DELETE", "/api/docs/%s/comments/%d" % (doc, first["id"]), token=view,
                   expect=204)
            s.json("DELETE", "/api/docs/%s" % doc, token=edit, expect=204)
            s.json("GET", "/api/docs/%s/comments" % doc, token=edit, expect=404)
            self.assertServerAlive(s)
        finally:
            s.cleanup()


if __name__ == "__main__":
    U.main()
