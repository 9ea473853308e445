"""glint serve: the REST server against hostile HTTP (docs/protocol.md, "REST", "Capabilities").

Raw sockets send what a browser would not: chunked bodies, duplicate or conflicting lengths,
oversized bodies, requests that never finish. Tokens: Bearer, ?token=, wrong, view-for-write.
The OpenAPI description lists routes that all exist.
"""
import json
import os
import re
import socket
import stat
import sys
import time
import urllib.parse

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

DOC = "fig8-dispersion"


class HttpHardening(U.SharedServerCase):
    def raw(self, text, timeout=5.0):
        data = text.encode() if isinstance(text, str) else text
        return U.raw_http(self.server.port, data, timeout)

    def head(self, method, path, extra=""):
        return ("%s %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n%s" % (method, path, self.server.port,
                                                                  extra))

    # ---- framing ---------------------------------------------------------------------------

    def test_chunked_body_is_refused(self):
        body = '{"points": [[0, 0.1], [0.1, 0], [0, -0.1]]}'
        req = (self.head("POST", "/api/fit", "Content-Type: application/json\r\n"
                         "Transfer-Encoding: chunked\r\n\r\n")
               + "%x\r\n%s\r\n0\r\n\r\n" % (len(body), body))
        status, resp = self.raw(req)
        self.assertEqual(status, 400, "chunked body: %r" % resp[:300])

    def test_duplicate_content_length_is_refused(self):
        body = '{"points": [[0, 0.1], [0.1, 0], [0, -0.1]]}'
        req = self.head("POST", "/api/fit", "Content-Type: application/json\r\n"
                        "Content-Length: %d\r\nContent-Length: %d\r\n\r\n" % (len(body), len(body))) + body
        status, resp = self.raw(req)
        self.assertEqual(status, 400, "two equal Content-Length headers: %r" % resp[:300])
        req = self.head("POST", "/api/fit", "Content-Type: application/json\r\n"
                        "Content-Length: %d\r\nContent-Length: 5\r\n\r\n" % len(body)) + body
        status, resp = self.raw(req)
        self.assertEqual(status, 400, "two different Content-Length headers: %r" % resp[:300])

    def test_content_length_and_transfer_encoding_is_refused(self):
        body = '{"points": [[0, 0.1], [0.1, 0], [0, -0.1]]}'
        chunked = "%x\r\n%s\r\n0\r\n\r\n" % (len(body), body)
        req = self.head("POST", "/api/fit", "Content-Type: application/json\r\n"
                        "Content-Length: %d\r\nTransfer-Encoding: chunked\r\n\r\n" % len(chunked)) + chunked
        status, resp = self.raw(req)
        self.assertEqual(status, 400, "Content-Length and Transfer-Encoding: %r" % resp[:300])
        # The well-formed request is fine (so the 400s above are about framing).
        req = self.head("POST", "/api/fit", "Content-Type: application/json\r\n"
                        "Content-Length: %d\r\n\r\n" % len(body)) + body
        status, resp = self.raw(req, timeout=30)
        self.assertEqual(status, 200, "a plain POST /api/fit: %r" % resp[:300])

    def test_oversized_body_is_refused_before_it_is_sent(self):
        with socket.create_connection(("127.0.0.1", self.server.port), timeout=10) as s:
            s.sendall(self.head("POST", "/api/docs/%s/ops" % DOC,
                                "Authorization: Bearer %s\r\nContent-Type: application/json\r\n"
                                "Content-Length: %d\r\n\r\n" % (self.docs[DOC]["edit_token"],
                                                                 40 * U.MiB)).encode())
            t0 = time.monotonic()
            status, resp = U.read_http_response(s, timeout=5, read_all=False)
            took = time.monotonic() - t0
        self.assertIn(status, (400, 413), "Content-Length of 40 MiB with no body sent, answered "
                      "after %.1f s: %r" % (took, resp[:300]))

    def test_half_sent_requests_do_not_starve_others(self):
        socks = []
        try:
            for i in range(12):
                s = socket.create_connection(("127.0.0.1", self.server.port), timeout=10)
                s.sendall(self.head("GET", "/api/config", "X-Half: %d\r\n" % i).encode())
                socks.append(s)
            time.sleep(0.3)
            worst = 0.0
            for _ in range(3):
                t0 = time.monotonic()
                status, _, body = self.server.request("GET", "/api/config", timeout=10)
                took = time.monotonic() - t0
                worst = max(worst, took)
                self.assertEqual(status, 200)
            self.assertLess(worst, 2.0, "GET /api/config took %.2f s with 12 half-sent requests "
                            "open" % worst)
        finally:
            for s in socks:
                s.close()

    # ---- tokens --------------------------------------------------------------------------------

    def test_a_path_with_a_control_character_is_refused(self):
        # "/index.html%00.png" served index.html as image/png: the file server cut the decoded
        # path at the NUL and took the type from what followed.
        for path in ("/index.html%00.png", "/js/app.js%00.png", "/api/config%00",
                     "/index.html%0A.png", "/api/docs/default%7F"):
            st, headers, body = self.server.request("GET", path)
            self.assertEqual(st, 400, "%s: %d %s" % (path, st, body[:100]))
            self.assertEqual(json.loads(body)["error"]["code"], "bad-request", path)
        st, headers, _ = self.server.request("GET", "/index.html")
        self.assertEqual(st, 200)
        self.assertTrue(headers["content-type"].startswith("text/html"), headers)

    def test_tokens(self):
        s = self.server
        entry = self.docs[DOC]
        path = "/api/docs/%s" % DOC
        st, got = s.json("GET", path, token=entry["view_token"])
        self.assertEqual(st, 200, "view token as Bearer: %s" % U.short(got))
        self.assertEqual(got["id"], DOC)
        st, got = s.json("GET", path + "?token=" + urllib.parse.quote(entry["view_token"]))
        self.assertEqual(st, 200, "view token as ?token=: %s" % U.short(got))
        for token, what in (("A" * 32, "a wrong token"), (entry["view_token"][:-1] + (
                "A" if entry["view_token"][-1] != "A" else "B"), "a token one character off"),
                            (self.docs["default"]["edit_token"], "another document's token")):
            st, got = s.json("GET", path, token=token)
            self.assertEqual(st, 401, "%s: %s" % (what, U.short(got)))
            self.assertIn("error", got)
        st, got = s.json("GET", path)
        self.assertEqual(st, 401, "no token: %s" % U.short(got))
        st, got = s.json("GET", path, headers={"Authorization": "Basic Zm9vOmJhcg=="})
        self.assertEqual(st, 401, "a Basic authorisation: %s" % U.short(got))
        # The scheme's name is case-insensitive (RFC 7235, 2.1); the token itself is not.
        for scheme in ("bearer", "BEARER", "BeArEr", "Bearer  "):
            st, got = s.json("GET", path,
                             headers={"Authorization": scheme + " " + entry["view_token"]})
            self.assertEqual(st, 200, "Authorization: %r TOKEN: %s" % (scheme, U.short(got)))
        st, got = s.json("GET", path, headers={"Authorization": "Bearer " +
                                               entry["view_token"].swapcase()})
        self.assertEqual(st, 401, "a token in the wrong case: %s" % U.short(got))
        st, got = s.json("GET", path, headers={"Authorization": "Bearer"})
        self.assertEqual(st, 401, "the scheme alone: %s" % U.short(got))
        # A view token may not write.
        for method, p, body in (("POST", path + "/rename", {"name": "hacked"}),
                                ("POST", path + "/ops", {"op": {"kind": "set-diffuse",
                                                                "color": [1, 0, 0]}}),
                                ("PUT", path, {"document": s.document(DOC)["document"]}),
                                ("DELETE", path, None)):
            st, got = s.json(method, p, body=body, token=entry["view_token"])
            self.assertEqual(st, 403, "%s %s with the view token: %s" % (method, p, U.short(got)))
            self.assertIn("error", got)
        self.assertEqual(s.document(DOC)["version"], self.docs[DOC]["version"])
        # The edit token writes; the owner token is every document's edit token.
        st, got = s.json("POST", path + "/rename", body={"name": "renamed by edit"},
                         token=entry["edit_token"])
        self.assertIn(st, (200, 204), U.short(got))
        st, got = s.json("POST", path + "/rename", body={"name": "renamed by owner"},
                         token=s.owner_token)
        self.assertIn(st, (200, 204), U.short(got))
        self.assertEqual(s.document(DOC)["name"], "renamed by owner")
        # Only the owner lists documents.
        for token in (None, entry["edit_token"], entry["view_token"], "A" * 32):
            st, got = s.json("GET", "/api/docs", token=token)
            self.assertIn(st, (401, 403), "GET /api/docs with %s: %s" % (
                "no token" if token is None else "a document token", U.short(got)))
        # Tokens: 32 characters of base64url, distinct.
        tokens = [t for d in self.docs.values() for t in (d["edit_token"], d["view_token"])]
        tokens.append(s.owner_token)
        for t in tokens:
            self.assertRegex(t, r"^[A-Za-z0-9_-]{32}$")
        self.assertEqual(len(set(tokens)), len(tokens))
        mode = stat.S_IMODE(os.stat(os.path.join(s.data, "owner-token")).st_mode)
        self.assertEqual(mode, 0o600, "owner-token mode %o" % mode)

    def test_start_up_lines(self):
        s = self.server
        log = s.log_text()
        self.assertIn("glint serve: http://127.0.0.1:%d/ (WebSocket ws://127.0.0.1:%d/ws)"
                      % (s.port, s.ws_port), log)
        self.assertIn("studio: http://127.0.0.1:%d/#owner=%s" % (s.port, s.owner_token), log)
        # No document token is written to the log.
        for d in self.docs.values():
            self.assertNotIn(d["edit_token"], log)
            self.assertNotIn(d["view_token"], log)
        _, cfg = s.json("GET", "/api/config", expect=200)
        for key in ("protocol", "ws_url", "ws_port", "ws_path", "limits"):
            self.assertIn(key, cfg)
        self.assertEqual(cfg["protocol"], 1)
        self.assertEqual(cfg["ws_port"], s.ws_port)
        self.assertEqual(cfg["ws_path"], "/ws")
        _, examples = s.json("GET", "/api/examples", expect=200)
        flat = json.dumps(examples)
        for ex in U.EXAMPLE_IDS:
            self.assertIn('"%s"' % ex, flat)

    # ---- OpenAPI -----------------------------------------------------------------------------

    def test_openapi_routes_exist(self):
        s = self.server
        status, _, body = s.request("GET", "/api/openapi.json")
        self.assertEqual(status, 200)
        spec = json.loads(body)
        self.assertTrue(str(spec.get("openapi", "")).startswith("3"), "openapi: %r"
                        % spec.get("openapi"))
        paths = spec.get("paths")
        self.assertIsInstance(paths, dict)
        routes = {(re.sub(r"\{[^}]*\}", "{}", p), m.lower()) for p, item in paths.items()
                  for m in item if m.lower() in ("get", "post", "put", "delete", "patch")}
        for route in (("/api/config", "get"), ("/api/openapi.json", "get"),
                      ("/api/examples", "get"), ("/api/docs", "get"), ("/api/docs", "post"),
                      ("/api/docs/{}", "get"), ("/api/docs/{}", "put"),
                      ("/api/docs/{}", "delete"), ("/api/docs/{}/rename", "post"),
                      ("/api/docs/{}/duplicate", "post"), ("/api/docs/{}/ops", "get"),
                      ("/api/docs/{}/ops", "post"), ("/api/docs/{}/versions/{}", "get"),
                      ("/api/docs/{}/render", "get"), ("/api/docs/{}/pick", "post"),
                      ("/api/docs/{}/layers/{}/{}", "post"), ("/api/docs/{}/export", "get"),
                      ("/api/docs/{}/shader", "get"), ("/api/fit", "post")):
            self.assertIn(route, routes, "%s %s is not in /api/openapi.json" % (
                route[1].upper(), route[0]))
        scratch = s.new_doc("default", name="openapi scratch")
        # A render job of the scratch document, for the /api/jobs/{id} routes.
        _, job = s.json("POST", "/api/jobs", token=scratch["edit_token"], expect=202,
                        body={"get": "/api/docs/%s/render?size=32x32" % scratch["id"]})

        # A document with a named version, for DELETE .../named-versions/{name} (the scratch one
        # is deleted before it: deletes go in path order).
        named = s.new_doc("default", name="openapi named")
        s.json("POST", "/api/docs/%s/named-versions" % named["id"], {"name": "kept"},
               token=named["edit_token"], expect=201)
        # And the comment routes one with a comment (its own document, for the same reason).
        commented = s.new_doc("default", name="openapi commented")
        _, comment = s.json("POST", "/api/docs/%s/comments" % commented["id"],
                            {"text": "kept", "pin": {"light": [0, 0, 1], "camera": {}}},
                            token=commented["edit_token"], expect=201)

        # And the webhook routes one with a hook (the owner's to see and delete).
        hooked = s.new_doc("default", name="openapi hooked")
        _, hook = s.json("POST", "/api/docs/%s/webhooks" % hooked["id"],
                         {"url": "http://127.0.0.1:9/hook", "events": ["version-named"]},
                         token=s.owner_token, expect=201)

        def fill(path):
            names = re.findall(r"\{([^}]*)\}", path)
            out = path
            for i, name in enumerate(names):
                low = name.lower()
                if "{name}" in path and (i == 0 or low == "name"):
                    value = named["id"] if i == 0 else "kept"
                elif "{comment}" in path and (i == 0 or low == "comment"):
                    value = commented["id"] if i == 0 else str(comment["id"])
                elif "/webhooks" in path and (i == 0 or low == "webhook"):
                    value = hooked["id"] if i == 0 else str(hook["id"])
                elif path.startswith("/api/jobs/"):
                    value = job["id"]
                elif "config" in low:
                    value = "0"
                elif "layer" in low:
                    value = "color"
                elif low in ("v", "version") or "version" in low:
                    value = str(scratch["version"])
                elif low == "kind":  # tokens/{kind}: edit or view
                    value = "view"
                elif i == 0 or "id" in low or "doc" in low:
                    value = scratch["id"]
                else:
                    self.fail("unknown path parameter {%s} in %s" % (name, path))
                out = out.replace("{%s}" % name, value, 1)
            return out

        order = {"get": 0, "post": 1, "put": 2, "patch": 3, "delete": 4}
        calls = sorted(((p, m.lower()) for p, item in paths.items() for m in item
                        if m.lower() in order), key=lambda pm: (order[pm[1]], pm[0]))
        bodies = {"/api/fit": {"points": U.circle_stroke()}}
        for path, method in calls:
            url = fill(path)
            if url.endswith("/render"):
                url += "?size=32x32"
            body = bodies.get(path, {} if method in ("post", "put", "patch") else None)
            token = (named["edit_token"] if "{name}" in path else commented["edit_token"]
                     if "{comment}" in path else s.owner_token if "/webhooks" in path
                     else scratch["edit_token"])
            st, hdrs, data = s.request(method.upper(), url, body=body, token=token, timeout=60)
            self.assertNotIn(st, (404, 405), "%s %s (from OpenAPI %s) answered %d: %r" % (
                method.upper(), url, path, st, data[:200]))
            self.assertLess(st, 500, "%s %s answered %d: %r" % (method.upper(), url, st,
                                                               data[:200]))


if __name__ == "__main__":
    U.main()
