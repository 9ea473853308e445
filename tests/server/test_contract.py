"""glint serve keeps the contract docs/protocol.md writes (issue 12): what a client coded from the
docs alone relies on, one check per promise.

- Every document answer carries its version as an ETag, and writes take If-Match (412 when stale).
- Unknown query parameters are refused with a pointer, as unknown JSON fields are; a page limit
  past its maximum is refused, not cut.
- Pointers and messages say what the docs say (`/points`, names in bytes).
- The socket: a half-closed request is answered, a refused one is closed at once, a hello that
  cannot be read is answered with an error and closed.
- The WebSocket hears REST's changes as the docs say (author -1, `renamed`, stored keys).
- Every answer is one /api/openapi.json describes: its status, its error code, its ETag.
"""
import json
import os
import socket
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

SET_DIFFUSE = {"kind": "set-diffuse", "color": [0.3, 0.2, 0.1]}


class ContractCase(U.SharedServerCase):
    def fresh(self):
        """A new document (the default example): (id, edit token)."""
        made = self.server.new_doc("default")
        return made["id"], made["edit_token"]

    def error_of(self, parsed):
        self.assertIsInstance(parsed, dict)
        self.assertIn("error", parsed, U.short(parsed))
        return parsed["error"]

    # ---- ETag and If-Match ------------------------------------------------------------------

    def test_every_document_answer_carries_its_version_as_an_etag(self):
        doc, token = self.fresh()
        status, headers, _ = self.server.request("GET", "/api/docs/" + doc, token=token)
        self.assertEqual(status, 200)
        self.assertEqual(headers.get("etag"), '"0"')
        status, headers, _ = self.server.request("POST", "/api/docs/%s/ops" % doc,
                                                 {"op": SET_DIFFUSE}, token=token)
        self.assertEqual(status, 200)
        self.assertEqual(headers.get("etag"), '"1"')
        status, headers, _ = self.server.request("GET", "/api/docs/%s/versions/0" % doc,
                                                 token=token)
        self.assertEqual(status, 200)
        self.assertEqual(headers.get("etag"), '"0"')
        status, headers, _ = self.server.request("POST", "/api/docs/%s/rename" % doc,
                                                 {"name": "tagged"}, token=token)
        self.assertEqual(status, 200)
        self.assertEqual(headers.get("etag"), '"1"')  # a rename makes no version

    def test_a_write_with_a_stale_if_match_is_refused_with_412_and_changes_nothing(self):
        doc, token = self.fresh()
        self.server.json("POST", "/api/docs/%s/ops" % doc, {"op": SET_DIFFUSE}, token=token,
                         expect=200)  # now at version 1
        before = self.server.document(doc, token)
        stale = {"If-Match": '"0"'}
        writes = [
            ("POST", "/api/docs/%s/ops" % doc, {"op": SET_DIFFUSE}),
            ("POST", "/api/docs/%s/rename" % doc, {"name": "stale"}),
            ("PUT", "/api/docs/%s" % doc, {"document": before["document"]}),
            ("DELETE", "/api/docs/%s" % doc, None),
        ]
        for method, path, body in writes:
            status, headers, data = self.server.request(method, path, body, token=token,
                                                        headers=stale)
            self.assertEqual(status, 412, "%s %s: %s" % (method, path, data[:300]))
            self.assertEqual(headers.get("etag"), '"1"', "%s %s" % (method, path))
            error = self.error_of(json.loads(data))
            self.assertEqual(error["code"], "precondition-failed")
            self.assertIn("version 1", error["message"])
        # An upload is refused before its file is read.
        status, _, data = self.server.request("POST", "/api/docs/%s/layers/0/color" % doc,
                                              b"not even an image", token=token,
                                              headers=dict(stale, **{"Content-Type": "image/png"}))
        self.assertEqual(status, 412, data[:300])
        after = self.server.document(doc, token)
        self.assertEqual(after["version"], 1)
        self.assertEqual(after["name"], before["name"])
        self.assertEqual(U.json_diff(after["document"], before["document"]), [])

    def test_a_write_whose_if_match_names_the_version_applies(self):
        doc, token = self.fresh()
        for tag, version in (('"0"', 1), ('"7", "1"', 2), ("*", 3)):
            status, headers, data = self.server.request(
                "POST", "/api/docs/%s/ops" % doc, {"op": SET_DIFFUSE}, token=token,
                headers={"If-Match": tag})
            self.assertEqual(status, 200, "If-Match %s: %s" % (tag, data[:300]))
            self.assertEqual(headers.get("etag"), '"%d"' % version)
        # Weak tags never match (If-Match compares strongly, RFC 9110 section 13.1.1).
        status, _, _ = self.server.request("POST", "/api/docs/%s/ops" % doc, {"op": SET_DIFFUSE},
                                           token=token, headers={"If-Match": 'W/"3"'})
        self.assertEqual(status, 412)
        status, _, data = self.server.request("POST", "/api/docs/%s/ops" % doc,
                                              {"op": SET_DIFFUSE}, token=token,
                                              headers={"If-Match": "3"})
        self.assertEqual(status, 400, data[:300])
        self.assertEqual(self.error_of(json.loads(data))["code"], "bad-request")

    # ---- query parameters -------------------------------------------------------------------

    def test_an_unknown_query_parameter_is_refused_with_its_pointer(self):
        doc, token = self.fresh()
        for path, name in (("/api/docs/%s/render?sise=64x64" % doc, "sise"),
                           ("/api/docs/%s?versoin=3" % doc, "versoin"),
                           ("/api/docs/%s/ops?sinse=2" % doc, "sinse"),
                           ("/api/config?a%2Fb=1", "a~1b")):
            status, parsed = self.server.json("GET", path, token=token)
            self.assertEqual(status, 400, "%s: %s" % (path, U.short(parsed)))
            error = self.error_of(parsed)
            self.assertEqual(error["code"], "bad-message")
            self.assertEqual(error["pointer"], "/" + name)
            self.assertIn("unknown query parameter", error["message"])
        # The parameters a route takes, and ?token= everywhere, are fine.
        self.server.json("GET", "/api/docs/%s?token=%s" % (doc, token), expect=200)
        self.server.json("GET", "/api/docs/%s/ops?since=0&limit=5" % doc, token=token,
                         expect=200)

    def test_a_page_limit_past_its_maximum_is_refused_not_cut(self):
        doc, token = self.fresh()
        for limit in (10001, 0):
            status, parsed = self.server.json("GET", "/api/docs/%s/ops?limit=%d" % (doc, limit),
                                              token=token)
            self.assertEqual(status, 400, U.short(parsed))
            self.assertEqual(self.error_of(parsed)["pointer"], "/limit")
        self.server.json("GET", "/api/docs/%s/ops?limit=10000" % doc, token=token, expect=200)

    # ---- the limits table -------------------------------------------------------------------

    def test_api_config_reports_the_limits_table_and_the_server_refuses_at_it(self):
        limits = self.server.config["limits"]
        for key in ("max_stroke_points", "max_brush_points", "min_frame_side", "max_frame_side",
                    "max_message_bytes", "max_json_values", "max_body_bytes",
                    "max_fit_body_bytes", "max_mesh_bytes", "max_small_body_bytes",
                    "max_image_side", "max_batch_ops", "max_ops_page", "max_name_bytes",
                    "max_display_name_bytes", "max_layer_size", "max_layer_texels",
                    "max_configurations", "max_lights", "max_control_points", "max_clients",
                    "ops_per_second", "ops_burst"):
            self.assertIn(key, limits)
        doc, token = self.fresh()
        side = limits["max_frame_side"]
        status, parsed = self.server.json(
            "GET", "/api/docs/%s/render?size=%dx16" % (doc, side + 1), token=token)
        self.assertEqual(status, 400)
        self.assertEqual(self.error_of(parsed)["pointer"], "/size")
        self.assertIn(str(side), self.error_of(parsed)["message"])
        status, parsed = self.server.json(
            "POST", "/api/docs/%s/rename" % doc, {"name": "n" * (limits["max_name_bytes"] + 1)},
            token=token)
        self.assertEqual(status, 400)
        self.server.json("POST", "/api/docs/%s/rename" % doc,
                         {"name": "n" * limits["max_name_bytes"]}, token=token, expect=200)
        status, parsed = self.server.json(
            "GET", "/api/docs/%s/ops?limit=%d" % (doc, limits["max_ops_page"] + 1), token=token)
        self.assertEqual(status, 400)
        stroke = [[0.3, 0]] * (limits["max_stroke_points"] + 1)
        status, parsed = self.server.json("POST", "/api/fit", {"points": stroke})
        self.assertEqual(status, 400)
        self.assertEqual(self.error_of(parsed)["pointer"], "/points")

    # ---- pointers and messages --------------------------------------------------------------

    def test_a_fit_error_points_at_the_bodys_own_field(self):
        status, parsed = self.server.json("POST", "/api/fit", {"points": [[0, 0], [1, 1]]})
        self.assertEqual(status, 400)
        error = self.error_of(parsed)
        self.assertEqual(error["code"], "invalid-stroke")
        self.assertEqual(error["pointer"], "/points")

    def test_a_name_is_limited_in_bytes_and_says_so(self):
        doc, token = self.fresh()
        name = "é" * 65  # 65 characters, 130 bytes of UTF-8
        status, parsed = self.server.json("POST", "/api/docs/%s/rename" % doc, {"name": name},
                                          token=token)
        self.assertEqual(status, 400, U.short(parsed))
        self.assertIn("128 bytes", self.error_of(parsed)["message"])
        self.server.json("POST", "/api/docs/%s/rename" % doc, {"name": "é" * 64}, token=token,
                         expect=200)

    def test_the_list_name_and_the_documents_name_are_one(self):
        doc, token = self.fresh()
        self.server.json("POST", "/api/docs/%s/rename" % doc, {"name": "one name"}, token=token,
                         expect=200)
        got = self.server.document(doc, token)
        self.assertEqual(got["name"], "one name")
        self.assertEqual(got["document"]["name"], "one name")
        self.assertEqual(self.server.docs()[doc]["name"], "one name")

    def test_a_document_may_name_only_its_own_uploaded_meshes(self):
        mine, mine_token = self.fresh()
        other, other_token = self.fresh()
        obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
        _, uploaded = self.server.json("POST", "/api/docs/%s/mesh" % mine, obj, token=mine_token,
                                       headers={"Content-Type": "text/plain"}, expect=200)
        name = uploaded["mesh"]
        set_mesh = {"op": {"kind": "set-mesh", "mesh": name}}
        status, parsed = self.server.json("POST", "/api/docs/%s/ops" % other, set_mesh,
                                          token=other_token)
        self.assertEqual(status, 400, U.short(parsed))
        self.assertEqual(self.error_of(parsed)["code"], "invalid-op")
        self.assertEqual(self.error_of(parsed)["pointer"], "/op/mesh")
        self.server.json("POST", "/api/docs/%s/ops" % mine,
                         {"op": {"kind": "set-mesh", "mesh": "torus"}}, token=mine_token,
                         expect=200)
        self.server.json("POST", "/api/docs/%s/ops" % mine, set_mesh, token=mine_token,
                         expect=200)

    def test_an_image_over_the_side_limit_is_415_bad_image_as_described(self):
        import struct
        import zlib
        doc, token = self.fresh()
        side = self.server.config["limits"]["max_image_side"]

        def chunk(kind, data):
            return (struct.pack(">I", len(data)) + kind + data
                    + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff))
        # A grey PNG one pixel wider than the limit, one row high: a few bytes of body.
        png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", side + 1, 1, 8, 0, 0, 0, 0))
               + chunk(b"IDAT", zlib.compress(b"\x00" + b"\x80" * (side + 1)))
               + chunk(b"IEND", b""))
        status, parsed = self.server.json("POST", "/api/docs/%s/layers/0/intensity" % doc, png,
                                          token=token, headers={"Content-Type": "image/png"})
        self.assertEqual(status, 415, U.short(parsed))
        self.assertEqual(self.error_of(parsed)["code"], "bad-image")

    # ---- the socket -------------------------------------------------------------------------

    def test_a_request_followed_by_a_half_close_is_answered(self):
        with socket.create_connection(("127.0.0.1", self.server.port), timeout=5) as s:
            s.sendall(b"GET /api/config HTTP/1.1\r\nHost: x\r\n\r\n")
            s.shutdown(socket.SHUT_WR)
            status, raw = U.read_http_response(s, 5)
        self.assertEqual(status, 200, raw[:300])

    def test_a_refused_request_is_closed_at_once_with_one_connection_header(self):
        with socket.create_connection(("127.0.0.1", self.server.port), timeout=5) as s:
            s.sendall(b"POST /api/fit HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n")
            start = time.monotonic()
            buf = b""
            s.settimeout(5)
            while True:
                chunk = s.recv(65536)
                if not chunk:
                    break
                buf += chunk
            took = time.monotonic() - start
        self.assertTrue(buf.startswith(b"HTTP/1.1 400"), buf[:200])
        self.assertLess(took, 1.0, "the server kept the refused connection open %.1f s" % took)
        head = buf.split(b"\r\n\r\n", 1)[0].lower()
        self.assertEqual(head.count(b"\r\nconnection: close"), 1, head)

    def test_a_path_with_a_nul_is_refused_not_served_as_another_type(self):
        status, raw = U.raw_http(self.server.port,
                                 b"GET /index.html%00.png HTTP/1.1\r\nHost: x\r\n\r\n")
        self.assertEqual(status, 400, raw[:300])

    # ---- the WebSocket ----------------------------------------------------------------------

    def test_a_hello_with_a_bad_field_gets_an_error_and_is_closed(self):
        doc, token = self.fresh()

        async def run():
            client = await U.WsClient.connect(self.server, "bad-hello")
            await client.send({"type": "hello", "protocol": 1, "doc": doc, "token": 5})
            error = await client.wait_type("error")
            self.assertEqual(error["code"], "bad-message")
            self.assertEqual(error["pointer"], "/token")
            self.assertEqual(await client.wait_closed(5), 1008)

        U.run_async(run(), 60)

    def test_rest_changes_reach_the_websocket_as_the_docs_say(self):
        doc, token = self.fresh()

        async def run():
            ann = await U.WsClient.join(self.server, doc, token, "ann")
            bob = await U.WsClient.join(self.server, doc, token, "bob")
            await bob.close()
            left = await ann.wait_type("left")
            self.assertEqual(left["role"], "edit")
            # A REST op: author -1 (no client of this document), the token's author id.
            key = [0, 3, 4]
            self.server.json("POST", "/api/docs/%s/ops" % doc,
                             {"op": {"kind": "set-key-direction", "config": 0, "key": key}},
                             token=token, expect=200)
            op = await ann.wait_type("op")
            self.assertEqual(op["author"], -1)
            self.assertTrue(op["author_id"].startswith("t-"), op["author_id"])
            # The effect carries the key as stored (normalised), which the document holds.
            stored = self.server.document(doc, token)["document"]["highlight"]["configs"][0]["key"]
            self.assertEqual(op["effect"]["key"], stored)
            self.assertAlmostEqual(stored[1], 0.6)
            # A REST rename is heard as `renamed`.
            self.server.json("POST", "/api/docs/%s/rename" % doc, {"name": "heard"}, token=token,
                             expect=200)
            renamed = await ann.wait_type("renamed")
            self.assertEqual(renamed["name"], "heard")
            # Deleting the document closes its clients with 4004.
            self.server.json("DELETE", "/api/docs/%s" % doc, token=token, expect=204)
            self.assertEqual(await ann.wait_closed(10), 4004)

        U.run_async(run(), 120)


if __name__ == "__main__":
    U.main()
