"""Webhooks for pipelines (issue 15): the server's owner registers a URL on a document for the
events it wants; each such event is POSTed there as JSON with a signature the receiver checks with
the hook's secret alone.

- POST /api/docs/{id}/webhooks {"url", "events"} (owner token): 201 with the hook and its secret
  (shown once); GET .../webhooks lists the hooks without secrets, with their delivery counts;
  DELETE .../webhooks/{hook}: 204. Kept across a restart, gone with the document.
- A receiver on loopback gets `version-named` when a version is named, with
  X-Glint-Signature: t=<unix seconds>,v1=<hex HMAC-SHA256(secret, "<t>." + body)>, the event and a
  delivery id; an answer of 500 is retried under the same delivery id.
- Bad input for every route: a clear error naming the field, nothing stored; no token, a
  document's edit token or view token: 401.
"""
import hashlib
import hmac
import http.server
import json
import os
import sys
import threading
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402


class Receiver:
    """An HTTP server on loopback that keeps every POST it gets and answers from a script (200
    once the script runs out)."""

    def __init__(self):
        self.requests = []
        self.answers = []
        self.lock = threading.Lock()
        receiver = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_POST(self):  # noqa: N802 (the library's name)
                length = int(self.headers.get("Content-Length", "0"))
                body = self.rfile.read(length)
                with receiver.lock:
                    receiver.requests.append(
                        {"path": self.path, "headers": {k.lower(): v for k, v in self.headers.items()},
                         "body": body, "time": time.time()})
                    status = receiver.answers.pop(0) if receiver.answers else 200
                self.send_response(status)
                self.send_header("Content-Length", "0")
                self.end_headers()

            def log_message(self, *args):
                pass

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    @property
    def url(self):
        return "http://127.0.0.1:%d/glint/events" % self.httpd.server_address[1]

    def wait_for(self, count, timeout=20):
        deadline = time.time() + timeout
        while time.time() < deadline:
            with self.lock:
                if len(self.requests) >= count:
                    return list(self.requests)
            time.sleep(0.05)
        with self.lock:
            raise AssertionError("the receiver got %d requests, not %d" % (len(self.requests), count))

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def verify(secret, request, now=None, tolerance_s=300):
    """What a receiver does: the signature is HMAC-SHA256 of "<t>." + body, and t is recent."""
    fields = dict(part.split("=", 1) for part in request["headers"]["x-glint-signature"].split(","))
    t = int(fields["t"])
    expected = hmac.new(secret.encode(), b"%d." % t + request["body"], hashlib.sha256).hexdigest()
    recent = abs((now or time.time()) - t) <= tolerance_s
    return hmac.compare_digest(expected, fields["v1"]) and recent


class WebhooksCase(U.SharedServerCase):
    def setUp(self):
        self.receiver = Receiver()
        made = self.server.new_doc("default")
        self.doc, self.edit, self.view = made["id"], made["edit_token"], made["view_token"]
        self.owner = self.server.owner_token

    def tearDown(self):
        self.receiver.close()
        super().tearDown()

    def hooks_path(self, doc=None):
        return "/api/docs/%s/webhooks" % (doc or self.doc)

    def register(self, body, expect=201, token=None):
        return self.server.json("POST", self.hooks_path(), body, token=token or self.owner,
                                expect=expect)[1]

    def listed(self):
        return self.server.json("GET", self.hooks_path(), token=self.owner, expect=200)[1]["webhooks"]

    def name_version(self, name):
        self.server.json("POST", "/api/docs/%s/named-versions" % self.doc, {"name": name},
                         token=self.edit, expect=201)

    def test_a_named_version_reaches_the_hook_signed(self):
        hook = self.register({"url": self.receiver.url, "events": ["version-named"]})
        self.assertEqual(hook["url"], self.receiver.url)
        self.assertEqual(hook["events"], ["version-named"])
        self.assertTrue(hook["secret"].startswith("whsec_"), hook)
        self.name_version("approved for shot 12")
        got = self.receiver.wait_for(1)[0]
        self.assertEqual(got["path"], "/glint/events")
        self.assertEqual(got["headers"]["content-type"], "application/json")
        self.assertEqual(got["headers"]["x-glint-event"], "version-named")
        self.assertTrue(verify(hook["secret"], got), got["headers"])
        # A body changed on the way, or another secret, does not verify.
        self.assertFalse(verify(hook["secret"], dict(got, body=got["body"] + b" ")))
        self.assertFalse(verify("whsec_other", got))
        body = json.loads(got["body"])
        self.assertEqual(body["event"], "version-named")
        self.assertEqual(body["document"], self.doc)
        self.assertEqual(body["webhook"], hook["id"])
        self.assertEqual(body["delivery"], got["headers"]["x-glint-delivery"])
        self.assertEqual(body["data"]["name"], "approved for shot 12")
        self.assertEqual(body["data"]["version"], 0)
        self.assertTrue(body["data"]["author"].startswith("t-"), body)
        # Listed without its secret, with what its deliveries came to.
        deadline = time.time() + 10
        while self.listed()[0]["deliveries"]["delivered"] < 1 and time.time() < deadline:
            time.sleep(0.05)
        [listed] = self.listed()
        self.assertNotIn("secret", listed)
        self.assertEqual(listed["deliveries"]["delivered"], 1)
        self.assertEqual(listed["deliveries"]["last_status"], 200)

    def test_a_resolved_comment_reaches_the_hook_and_a_reopening_does_not(self):
        hook = self.register({"url": self.receiver.url, "events": ["comment-resolved"]})
        pin = {"light": [0.2, 0.3, 0.93], "camera": {"yaw": 20, "pitch": 10, "distance": 3}}
        _, made = self.server.json("POST", "/api/docs/%s/comments" % self.doc,
                                   {"text": "the rim is too hot", "pin": pin}, token=self.view,
                                   expect=201)
        resolve = "/api/docs/%s/comments/%d/resolve" % (self.doc, made["id"])
        self.server.json("POST", resolve, {"author": "Cy"}, token=self.view, expect=200)
        got = self.receiver.wait_for(1)[0]
        self.assertTrue(verify(hook["secret"], got))
        body = json.loads(got["body"])
        self.assertEqual(body["event"], "comment-resolved")
        self.assertEqual(body["data"]["comment"], made["id"])
        self.assertEqual(body["data"]["author_name"], "Cy")
        self.server.json("POST", resolve, {"resolved": False}, token=self.view, expect=200)
        time.sleep(1.0)
        self.assertEqual(len(self.receiver.requests), 1)

    def test_a_failed_delivery_is_retried_under_the_same_id(self):
        hook = self.register({"url": self.receiver.url, "events": ["version-named"]})
        self.receiver.answers = [500]
        self.name_version("retried")
        first, second = self.receiver.wait_for(2)[:2]
        self.assertEqual(first["headers"]["x-glint-delivery"], second["headers"]["x-glint-delivery"])
        self.assertEqual((first["headers"]["x-glint-attempt"], second["headers"]["x-glint-attempt"]),
                         ("1", "2"))
        self.assertGreaterEqual(second["time"] - first["time"], 0.9)  # the first retry waits 1 s
        self.assertTrue(verify(hook["secret"], second))

    def test_only_the_events_asked_for_and_only_while_registered(self):
        hook = self.register({"url": self.receiver.url, "events": ["comment-resolved"]})
        self.name_version("not asked for")
        time.sleep(1.0)
        self.assertEqual(self.receiver.requests, [])
        self.server.json("DELETE", "%s/%d" % (self.hooks_path(), hook["id"]), token=self.owner,
                         expect=204)
        self.server.json("DELETE", "%s/%d" % (self.hooks_path(), hook["id"]), token=self.owner,
                         expect=404)
        self.assertEqual(self.listed(), [])
        other = self.register({"url": self.receiver.url, "events": ["version-named"]})
        self.server.json("DELETE", "%s/%d" % (self.hooks_path(), other["id"]), token=self.owner,
                         expect=204)
        self.name_version("after the delete")
        time.sleep(1.0)
        self.assertEqual(self.receiver.requests, [])

    def test_only_the_owner_may_register_list_or_delete(self):
        body = {"url": self.receiver.url, "events": ["version-named"]}
        for token in (None, self.edit, self.view, "not-a-token"):
            status, _, data = self.server.request("POST", self.hooks_path(), body, token=token)
            self.assertEqual(status, 401, data)
            self.assertEqual(json.loads(data)["error"]["code"], "unauthorized")
            self.assertEqual(self.server.request("GET", self.hooks_path(), token=token)[0], 401)
        hook = self.register(body)
        self.assertEqual(self.server.request(
            "DELETE", "%s/%d" % (self.hooks_path(), hook["id"]), token=self.edit)[0], 401)
        self.assertEqual(len(self.listed()), 1)
        # Another document's hook is not this document's.
        other = self.server.new_doc("default")["id"]
        self.server.json("DELETE", "%s/%d" % (self.hooks_path(other), hook["id"]), token=self.owner,
                         expect=404)
        self.server.json("GET", self.hooks_path("no-such-document"), token=self.owner, expect=404)

    def test_bad_input_names_the_field_and_stores_nothing(self):
        url = self.receiver.url
        for body, pointer in (
                ({"events": ["version-named"]}, "/url"),
                ({"url": url}, "/events"),
                ({"url": "ftp://127.0.0.1/x", "events": ["version-named"]}, "/url"),
                ({"url": "http://user:secret@127.0.0.1/", "events": ["version-named"]}, "/url"),
                ({"url": "127.0.0.1:9/hook", "events": ["version-named"]}, "/url"),
                ({"url": 7, "events": ["version-named"]}, "/url"),
                ({"url": url + "/" + "a" * 3000, "events": ["version-named"]}, "/url"),
                ({"url": url, "events": []}, "/events"),
                ({"url": url, "events": "version-named"}, "/events"),
                ({"url": url, "events": ["version-nammed"]}, "/events/0"),
                ({"url": url, "events": ["version-named", 3]}, "/events/1"),
                ({"url": url, "events": ["version-named", "version-named"]}, "/events/1"),
                ({"url": url, "events": ["version-named"], "secret": "mine"}, "/secret")):
            got = self.register(body, expect=400)
            pointers = [got["error"]["pointer"]] + [p["pointer"] for p in got.get("problems", [])]
            self.assertIn(pointer, pointers, (body, got))
        status, _, data = self.server.request("POST", self.hooks_path(), "{not json",
                                              token=self.owner,
                                              headers={"Content-Type": "application/json"})
        self.assertEqual(status, 400, data)
        self.assertEqual(self.listed(), [])
        self.server.json("DELETE", self.hooks_path() + "/12abc", token=self.owner, expect=404)

    def test_a_document_holds_at_most_ten(self):
        for i in range(10):
            self.register({"url": "%s/%d" % (self.receiver.url, i), "events": ["version-named"]})
        got = self.register({"url": self.receiver.url, "events": ["version-named"]}, expect=413)
        self.assertEqual(got["error"]["code"], "too-large")
        self.assertEqual(len(self.listed()), 10)


class WebhooksRestartCase(U.ServerCase):
    """Hooks are kept across a restart and go with their document."""

    def test_hooks_survive_a_restart_and_go_with_the_document(self):
        receiver = Receiver()
        s = self.start_server()
        try:
            made = s.new_doc("default")
            doc, edit = made["id"], made["edit_token"]
            _, hook = s.json("POST", "/api/docs/%s/webhooks" % doc,
                             {"url": receiver.url, "events": ["version-named"]},
                             token=s.owner_token, expect=201)
            self.assertEqual(s.stop(), 0, s.log_tail())
            s.start()
            _, listed = s.json("GET", "/api/docs/%s/webhooks" % doc, token=s.owner_token,
                               expect=200)
            self.assertEqual([h["id"] for h in listed["webhooks"]], [hook["id"]])
            s.json("POST", "/api/docs/%s/named-versions" % doc, {"name": "after a restart"},
                   token=edit, expect=201)
            self.assertTrue(verify(hook["secret"], receiver.wait_for(1)[0]))
            s.json("DELETE", "/api/docs/%s" % doc, token=edit, expect=204)
            s.json("GET", "/api/docs/%s/webhooks" % doc, token=s.owner_token, expect=404)
            self.assertServerAlive(s)
        finally:
            s.cleanup()
            receiver.close()


if __name__ == "__main__":
    U.main()
