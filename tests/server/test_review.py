"""Review renders over REST (issue 15): GET /api/docs/{id}/turntable, .../contact-sheet, .../compare,
and render jobs (POST /api/jobs, GET /api/jobs/{id}, GET /api/jobs/{id}/result).

The pixels are checked against stills in the render tests (tests/render/turntable_test.cpp: each
turntable frame and each contact-sheet cell is the still of its view); here the routes: an
animated WebP of the asked size and frame count (read from the file's own RIFF chunks), a sheet
of the asked grid (its PNG header), the view capability, the cache by document version and
parameters, and bad input refused with the field named.
"""
import asyncio
import json
import os
import struct
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import glint_server_util as U  # noqa: E402

DOC = "fig7-trefoil"


def webp_animation(data):
    """(canvas width, canvas height, loop count, [(frame w, h, duration ms)]) of an animated
    WebP, from its RIFF chunks (VP8X, ANIM, ANMF): the container's layout, not its pixels."""
    assert data[:4] == b"RIFF" and data[8:12] == b"WEBP", data[:16]
    assert struct.unpack("<I", data[4:8])[0] + 8 == len(data), "RIFF size"
    pos, canvas, loop, frames = 12, None, None, []
    while pos + 8 <= len(data):
        tag, size = data[pos:pos + 4], struct.unpack("<I", data[pos + 4:pos + 8])[0]
        body = data[pos + 8:pos + 8 + size]
        u24 = lambda b: b[0] | b[1] << 8 | b[2] << 16  # noqa: E731
        if tag == b"VP8X":
            assert body[0] & 0x02, "VP8X without the animation flag"
            canvas = (u24(body[4:7]) + 1, u24(body[7:10]) + 1)
        elif tag == b"ANIM":
            loop = struct.unpack("<H", body[4:6])[0]
        elif tag == b"ANMF":
            frames.append((u24(body[6:9]) + 1, u24(body[9:12]) + 1, u24(body[12:15])))
        pos += 8 + size + (size & 1)
    return canvas[0], canvas[1], loop, frames


class TurntableCase(U.SharedServerCase):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.view = cls.docs[DOC]["view_token"]
        cls.edit = cls.docs[DOC]["edit_token"]

    def turntable(self, query, token=None):
        return self.server.request("GET", "/api/docs/%s/turntable?%s" % (DOC, query),
                                   token=token or self.view, timeout=120)

    def test_a_turntable_is_an_animated_webp_of_the_asked_frames_and_size(self):
        for query, frames, size in (("frames=12&size=96x64", 12, (96, 64)),
                                    ("orbit=light&frames=5&size=64x64&frame_ms=100", 5, (64, 64))):
            status, headers, data = self.turntable(query)
            self.assertEqual(status, 200, data[:300])
            self.assertEqual(headers["content-type"], "image/webp")
            self.assertEqual(headers["x-glint-frames"], str(frames))
            width, height, loop, anmf = webp_animation(data)
            self.assertEqual((width, height), size)
            self.assertEqual(loop, 0)  # forever
            self.assertEqual(len(anmf), frames)
            duration = 100 if "frame_ms=100" in query else 40
            self.assertEqual([d for _, _, d in anmf], [duration] * frames)
            for w, h, _ in anmf:
                self.assertLessEqual(w, width)
                self.assertLessEqual(h, height)

    def test_the_default_is_36_frames_of_512(self):
        status, headers, data = self.turntable("")
        self.assertEqual(status, 200)
        width, height, _, anmf = webp_animation(data)
        self.assertEqual((width, height, len(anmf)), (512, 512, 36))

    def test_kept_by_version_and_parameters(self):
        query = "frames=4&size=48x48"
        first = self.turntable(query)
        second = self.turntable(query)
        self.assertEqual(second[0], 200)
        self.assertEqual(second[1]["x-glint-cache"], "hit")
        self.assertEqual(second[2], first[2])
        self.assertEqual(self.turntable("frames=4&size=48x48&quality=50")[1]["x-glint-cache"],
                         "miss")
        # An op makes a new version: drawn again, from the new document.
        doc = self.server.document(DOC)
        key = doc["document"]["highlight"]["configs"][0]["key"]
        self.server.json("POST", "/api/docs/%s/ops" % DOC, token=self.edit, expect=200,
                         body={"op": {"kind": "set-key-direction", "config": 0,
                                      "key": [key[0] + 0.01, key[1], key[2]]}})
        third = self.turntable(query)
        self.assertEqual(third[0], 200)
        self.assertEqual(third[1]["x-glint-cache"], "miss")
        self.assertEqual(int(third[1]["x-glint-version"]), doc["version"] + 1)

    def test_needs_a_token(self):
        status, _, _ = self.server.request("GET", "/api/docs/%s/turntable?frames=2" % DOC)
        self.assertEqual(status, 401)
        status, _, _ = self.server.request("GET", "/api/docs/%s/turntable?frames=2" % DOC,
                                           token="not-a-token")
        self.assertEqual(status, 401)

    def test_bad_input_names_the_field(self):
        for query, pointer in (("orbit=spin", "/orbit"), ("frames=1", "/frames"),
                               ("frames=121", "/frames"), ("frames=x", "/frames"),
                               ("size=8x8", "/size"), ("size=2048x16", "/size"),
                               ("size=512", "/size"), ("frames=120&size=1024x1024", "/frames"),
                               ("frame_ms=5", "/frame_ms"), ("quality=101", "/quality"),
                               ("quality=-1", "/quality"), ("sise=64x64", "/sise")):
            status, _, data = self.turntable(query)
            self.assertEqual(status, 400, query)
            body = json.loads(data)
            self.assertEqual(body["error"]["pointer"], pointer, "%s: %s" % (query, U.short(body)))


def png_size(data):
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR", data[:16]
    return struct.unpack(">II", data[16:24])


class ContactSheetCase(U.SharedServerCase):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.view = cls.docs[DOC]["view_token"]

    def sheet(self, query, token=None):
        return self.server.request("GET", "/api/docs/%s/contact-sheet?%s" % (DOC, query),
                                   token=token or self.view, timeout=120)

    def test_a_grid_of_lights_by_views_with_label_strips(self):
        status, headers, data = self.sheet("lights=2&views=3&size=96x64")
        self.assertEqual(status, 200, data[:300])
        self.assertEqual(headers["content-type"], "image/png")
        self.assertEqual(png_size(data), (3 * 96, 2 * (64 + 22)))
        status, headers, data = self.sheet("")
        self.assertEqual(png_size(data), (5 * 256, 5 * (256 + 22)))
        status, headers, data = self.sheet("lights=1&views=2&size=64x64&format=webp")
        self.assertEqual((status, headers["content-type"]), (200, "image/webp"))
        self.assertEqual(data[8:12], b"WEBP")
        self.assertEqual(self.sheet("lights=1&views=2&size=64x64&format=webp")[1]["x-glint-cache"],
                         "hit")

    def test_bad_input_names_the_field(self):
        for query, pointer in (("lights=0", "/lights"), ("views=9", "/views"),
                               ("size=32x32", "/size"), ("size=1024x64", "/size"),
                               ("format=exr", "/format"), ("cells=4", "/cells")):
            status, _, data = self.sheet(query)
            self.assertEqual(status, 400, query)
            self.assertEqual(json.loads(data)["error"]["pointer"], pointer, query)
        self.assertEqual(self.server.request(
            "GET", "/api/docs/%s/contact-sheet" % DOC)[0], 401)


class CompareCase(U.SharedServerCase):
    def test_two_versions_side_by_side_with_their_difference(self):
        created = self.server.new_doc("fig7-trefoil", name="compare me")
        doc_id, edit, view = created["id"], created["edit_token"], created["view_token"]
        v1 = self.server.document(doc_id, token=view)["version"]
        self.server.json("POST", "/api/docs/%s/ops" % doc_id, token=edit, expect=200,
                         body={"op": {"kind": "brush-stroke", "config": 0, "layer": "intensity",
                                      "points": [[0.1, 0.5], [0.4, 0.5]], "radius": 0.2,
                                      "value": 0.0}})
        v2 = v1 + 1

        def compare(query):
            return self.server.request("GET", "/api/docs/%s/compare?%s" % (doc_id, query),
                                       token=view, timeout=120)
        status, headers, data = compare("a=%d&b=%d&size=96x96" % (v1, v2))
        self.assertEqual(status, 200, data[:300])
        self.assertEqual(png_size(data), (3 * 96, 96))
        self.assertEqual(headers["x-glint-versions"], "%d,%d" % (v1, v2))
        self.assertGreater(float(headers["x-glint-diff-max"]), 0.01)
        self.assertGreater(int(headers["x-glint-diff-changed"]), 0)
        self.assertLess(float(headers["x-glint-diff-mean"]), float(headers["x-glint-diff-max"]))
        # A version against itself: nothing differs. b defaults to the current version.
        status, headers, _ = compare("a=%d&size=64x64&layout=heat" % v2)
        self.assertEqual(status, 200)
        self.assertEqual(headers["x-glint-versions"], "%d,%d" % (v2, v2))
        self.assertEqual(float(headers["x-glint-diff-max"]), 0)
        self.assertEqual(int(headers["x-glint-diff-changed"]), 0)
        status, headers, data = compare("a=%d&size=64x48&layout=wipe&wipe=0.3&format=jpeg" % v1)
        self.assertEqual((status, headers["content-type"]), (200, "image/jpeg"))
        # `x` could be a version's name (named versions): none has it, so 404; a value no name
        # can be (a space at its end) is 400.
        for query, code, pointer in (("a=999", 404, "/a"), ("b=x", 404, "/b"),
                                     ("b=x%20", 400, "/b"), ("layout=grid", 400, "/layout"),
                                     ("wipe=2", 400, "/wipe"), ("format=exr", 400, "/format"),
                                     ("size=8x8", 400, "/size"), ("versions=1", 400, "/versions")):
            status, _, data = compare(query)
            self.assertEqual(status, code, query)
            self.assertEqual(json.loads(data)["error"]["pointer"], pointer, query)


    def test_a_version_against_another_document_the_caller_may_view(self):
        """b_doc takes b from another document, whose own token (b_token) proves the caller may
        view it; every way of asking for a document one cannot view is refused."""
        first = self.server.new_doc("fig7-trefoil", name="look A")
        second = self.server.new_doc("fig7-trefoil", name="look B")
        other = self.server.new_doc("fig7-trefoil", name="not shared")
        a_id, a_view = first["id"], first["view_token"]
        b_id, b_edit, b_view = second["id"], second["edit_token"], second["view_token"]

        def compare(query, token=a_view):
            return self.server.request("GET", "/api/docs/%s/compare?%s" % (a_id, query),
                                       token=token, timeout=120)
        size = "size=64x64&layout=heat"
        # Two documents made from one example: the same picture.
        status, headers, data = compare("b_doc=%s&b_token=%s&%s" % (b_id, b_view, size))
        self.assertEqual(status, 200, data[:300])
        self.assertEqual(headers["x-glint-versions"], "%d,%d" % (
            self.server.document(a_id, token=a_view)["version"],
            self.server.document(b_id, token=b_view)["version"]))
        self.assertEqual(float(headers["x-glint-diff-max"]), 0)
        # Paint the other one: they differ now, and b (a number or a name) is b_doc's version.
        self.server.json("POST", "/api/docs/%s/ops" % b_id, token=b_edit, expect=200,
                         body={"op": {"kind": "brush-stroke", "config": 0, "layer": "intensity",
                                      "points": [[0.1, 0.5], [0.4, 0.5]], "radius": 0.2,
                                      "value": 0.0}})
        b_now = self.server.document(b_id, token=b_view)["version"]
        status, headers, data = compare("b_doc=%s&b_token=%s&%s" % (b_id, b_view, size))
        self.assertEqual(status, 200, data[:300])
        self.assertTrue(headers["x-glint-versions"].endswith(",%d" % b_now))
        self.assertGreater(float(headers["x-glint-diff-max"]), 0.01)
        status, headers, _ = compare("b=%d&b_doc=%s&b_token=%s&%s" % (b_now - 1, b_id, b_view,
                                                                        size))
        self.assertEqual((status, float(headers["x-glint-diff-max"])), (200, 0))
        # The owner's token opens every document: no b_token needed.
        status, headers, _ = compare("b_doc=%s&%s" % (b_id, size), token=self.server.owner_token)
        self.assertEqual(status, 200)
        self.assertGreater(float(headers["x-glint-diff-max"]), 0.01)
        # Refusals, each naming its parameter.
        for query, code, pointer in (
                ("b_doc=no-such-doc&b_token=%s" % b_view, 404, "/b_doc"),
                ("b_doc=%s" % b_id, 401, "/b_token"),                    # a's token opens a only
                ("b_doc=%s&b_token=%s" % (other["id"], b_view), 401, "/b_token"),
                ("b_doc=%s&b_token=%s" % (b_id, a_view), 401, "/b_token"),
                ("b_doc=%s&b_token=" % b_id, 401, "/b_token"),
                ("b_doc=%s&b_token=guess" % b_id, 401, "/b_token"),
                ("b_token=%s" % b_view, 400, "/b_token"),                # without b_doc
                ("b_doc=not%%20an%%20id&b_token=%s" % b_view, 400, "/b_doc"),
                ("b_doc=&b_token=%s" % b_view, 400, "/b_doc"),
                ("b_doc=%s&b_token=%s" % ("x" * 129, b_view), 400, "/b_doc"),
                ("b=999&b_doc=%s&b_token=%s" % (b_id, b_view), 404, "/b"),
                ("b=nope&b_doc=%s&b_token=%s" % (b_id, b_view), 404, "/b")):
            status, _, data = compare(query + "&size=32x32")
            self.assertEqual(status, code, query)
            self.assertEqual(json.loads(data)["error"]["pointer"], pointer, query)
        # Nor does a token of b open a itself.
        self.assertEqual(compare("b_doc=%s&b_token=%s" % (b_id, b_view), token=b_view)[0], 401)

class JobsCase(U.SharedServerCase):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.view = cls.docs[DOC]["view_token"]
        cls.other = cls.docs["default"]["view_token"]

    def submit(self, get, token=None, expect=202):
        return self.server.json("POST", "/api/jobs", body={"get": get},
                                token=token or self.view, expect=expect)[1]

    def wait(self, job_id, token=None):
        for _ in range(600):
            _, job = self.server.json("GET", "/api/jobs/%s" % job_id, token=token or self.view,
                                      expect=200)
            if job["status"] in ("done", "failed"):
                return job
            time.sleep(0.05)
        self.fail("job %s did not finish" % job_id)

    def test_a_turntable_as_a_job_is_the_turntable_the_get_answers(self):
        get = "/api/docs/%s/turntable?frames=6&size=64x48&quality=61" % DOC
        job = self.submit(get)
        self.assertIn(job["status"], ("queued", "running"))
        self.assertEqual(job["get"], get)
        done = self.wait(job["id"])
        self.assertEqual((done["status"], done["http_status"]), ("done", 200))
        self.assertEqual(done["result"], "/api/jobs/%s/result" % job["id"])
        status, headers, data = self.server.request("GET", done["result"], token=self.view)
        self.assertEqual(status, 200)
        self.assertEqual(headers["content-type"], "image/webp")
        self.assertEqual(headers["x-glint-frames"], "6")
        width, height, _, anmf = webp_animation(data)
        self.assertEqual((width, height, len(anmf)), (64, 48, 6))
        # The same GET now comes from the cache the job filled, byte for byte.
        status, headers, direct = self.server.request("GET", get, token=self.view)
        self.assertEqual((status, headers["x-glint-cache"]), (200, "hit"))
        self.assertEqual(direct, data)

    def test_a_jobs_end_reaches_the_websocket_clients_of_its_token_only(self):
        edit = self.docs[DOC]["edit_token"]

        async def run():
            viewer = await U.WsClient.join(self.server, DOC, self.view, "pipeline")
            editor = await U.WsClient.join(self.server, DOC, edit, "artist")
            try:
                done = self.submit("/api/docs/%s/render?size=32x32" % DOC)
                failed = self.submit("/api/docs/%s/compare?a=99999&size=32x32" % DOC)
                def finished():
                    return [m for m in viewer.messages if m["type"] == "job-finished"]
                await viewer.wait_until(lambda: len(finished()) >= 2, 60, "two job-finished")
                await asyncio.sleep(0.5)  # the editor's copy, were one sent, would be here too
                return done, failed, finished(), editor
            finally:
                await viewer.close()
                await editor.close()

        done, failed, heard, editor = U.run_async(run())
        got = {m["id"]: (m["status"], m["http_status"]) for m in heard}
        self.assertEqual(got, {done["id"]: ("done", 200), failed["id"]: ("failed", 404)})
        self.assertEqual([m for m in editor.messages if m["type"] == "job-finished"], [])
        # What the event said is what polling says.
        self.assertEqual(self.wait(done["id"])["status"], "done")

    def test_a_failing_get_is_a_failed_job_with_its_error(self):
        # A version that does not exist: the compare GET's own 404, kept as the job's answer.
        job = self.submit("/api/docs/%s/compare?a=99999&size=32x32" % DOC)
        done = self.wait(job["id"])
        self.assertEqual((done["status"], done["http_status"]), ("failed", 404))
        self.assertEqual(done["error"]["pointer"], "/a")
        status, _, data = self.server.request("GET", "/api/jobs/%s/result" % job["id"],
                                              token=self.view)
        self.assertEqual(status, 404)
        self.assertEqual(json.loads(data)["error"]["pointer"], "/a")

    def test_a_result_is_not_ready_while_the_job_waits(self):
        # Jobs run one at a time: the second waits behind a 36-frame 512x512 turntable.
        first = self.submit("/api/docs/%s/turntable?quality=33" % DOC)
        second = self.submit("/api/docs/%s/render?size=32x32" % DOC)
        status, headers, data = self.server.request("GET", "/api/jobs/%s/result" % second["id"],
                                                    token=self.view)
        self.assertEqual(status, 409, data[:200])
        self.assertEqual(json.loads(data)["error"]["code"], "not-ready")
        self.assertEqual(headers["retry-after"], "1")
        self.assertEqual(self.wait(first["id"])["status"], "done")
        self.assertEqual(self.wait(second["id"])["status"], "done")
        status, headers, data = self.server.request("GET", "/api/jobs/%s/result" % second["id"],
                                                    token=self.view)
        self.assertEqual((status, headers["content-type"]), (200, "image/png"))

    def test_only_the_submitting_token_reads_a_job(self):
        job = self.submit("/api/docs/%s/render?size=32x32" % DOC)
        self.wait(job["id"])
        for token in (self.other, None):
            status, _, _ = self.server.request("GET", "/api/jobs/%s" % job["id"], token=token)
            self.assertEqual(status, 404)
            status, _, _ = self.server.request("GET", "/api/jobs/%s/result" % job["id"],
                                               token=token)
            self.assertEqual(status, 404)

    def test_bad_jobs_are_refused_at_once(self):
        for body, code, pointer in (({}, 400, "/get"), ({"get": 5}, 400, "/get"),
                                    ({"get": "/api/docs/%s/ops" % DOC}, 400, "/get"),
                                    ({"get": "/api/config"}, 400, "/get"),
                                    ({"get": "/api/docs/%s/turntable?sise=1" % DOC}, 400, "/sise"),
                                    ({"get": "/api/docs/nope/render"}, 404, ""),
                                    ({"get": "/api/docs/%s/render" % DOC, "then": 1}, 400,
                                     "/then")):
            status, got = self.server.json("POST", "/api/jobs", body=body, token=self.view)
            self.assertEqual(status, code, (body, got))
            if pointer:
                self.assertEqual(got["error"]["pointer"], pointer, body)
        status, _ = self.server.json("POST", "/api/jobs",
                                     body={"get": "/api/docs/%s/render" % DOC}, token="wrong")
        self.assertEqual(status, 401)
        status, _ = self.server.json("GET", "/api/jobs/%s" % ("x" * 32), token=self.view)
        self.assertEqual(status, 404)
        # The GET's own values are checked when it runs: a failed job with the GET's error.
        job = self.submit("/api/docs/%s/turntable?frames=1" % DOC)
        done = self.wait(job["id"])
        self.assertEqual((done["status"], done["http_status"]), ("failed", 400))
        self.assertEqual(done["error"]["pointer"], "/frames")


if __name__ == "__main__":
    U.main()
