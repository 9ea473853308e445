"""End-to-end tests of the glint command line (fit, eval, check, example).

Run by ctest: python3 test_cli.py --glint PATH/TO/glint --source REPO_ROOT
Each test runs the real binary on files in a temporary folder and checks its output and exit code.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

GLINT = None
SOURCE = None


def run(*args, check=None):
    proc = subprocess.run([GLINT, *args], capture_output=True, text=True, timeout=120)
    if check is not None:
        assert proc.returncode == check, (args, proc.returncode, proc.stdout, proc.stderr)
    return proc


def finite_everywhere(value):
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, list):
        return all(finite_everywhere(v) for v in value)
    if isinstance(value, dict):
        return all(finite_everywhere(v) for v in value.values())
    return True


class CliCase(unittest.TestCase):
    """A temporary folder and paths to the examples."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, name, content):
        path = os.path.join(self.tmp.name, name)
        with open(path, "w") as f:
            f.write(content if isinstance(content, str) else json.dumps(content))
        return path

    def example(self, name):
        return os.path.join(SOURCE, "examples", name + ".json")


class Cli(CliCase):
    """fit, eval, check, example: ctest label core (also run under the sanitizers)."""

    # ---- fit ---------------------------------------------------------------------------------

    def test_fit_circle(self):
        pts = [[0.2 * math.cos(2 * math.pi * i / 300), 0.2 * math.sin(2 * math.pi * i / 300)]
               for i in range(300)]
        out = json.loads(run("fit", "--points", self.write("s.json", pts), "--controls", "16",
                             check=0).stdout)
        self.assertEqual(len(out["curve"]["points"]), 16)
        self.assertEqual(len(out["curve"]["angles"]), 16)
        for p in out["curve"]["points"]:
            self.assertAlmostEqual(p["radius"], 0.2, places=3)
        report = out["report"]
        for key in ("rms", "max", "star_shaped", "iterations", "solve_ms"):
            self.assertIn(key, report)
        self.assertLess(report["rms"], 1e-3)
        self.assertAlmostEqual(report["star_shaped"], 1.0, places=6)

    def test_fit_partial_arc_keeps_the_rest(self):
        doc = json.loads(run("example", "default", check=0).stdout)
        doc_path = self.write("doc.json", doc)
        target = [[0.5 * math.cos(0.3 + 0.01 * i), 0.5 * math.sin(0.3 + 0.01 * i)]
                  for i in range(60)]
        out = json.loads(run("fit", "--points", self.write("t.json", target), "--arc", "0.3,0.9",
                             "--doc", doc_path, "--config", "0", check=0).stdout)
        angles = out["curve"]["angles"]
        for a, p in zip(angles, out["curve"]["points"]):
            if 0.3 <= a <= 0.9:
                self.assertGreater(p["radius"], 0.45)
            else:
                self.assertAlmostEqual(p["radius"], 0.35, places=12)

    def test_fit_bad_input_names_the_field(self):
        cases = [
            ("[[0, 0], [1, 1]]", "/points", 1),
            ("[[0.1, 0.2], [0.3, \"x\"], [0.1, 0.1]]", "/1/1", 1),
            ("[[0.1, 0.2], [0.3], [0.1, 0.1]]", "/1", 1),
            ("{\"a\": 1}", "array", 1),
            ("[[0.1, 0.2], [0.3, 0.1],", "invalid JSON", 1),
            ("[[1e999, 0], [0, 1], [1, 1]]", "", 1),
        ]
        for text, needle, code in cases:
            proc = run("fit", "--points", self.write("bad.json", text))
            self.assertNotEqual(proc.returncode, 0, text)
            self.assertEqual(proc.stdout, "", text)
            self.assertIn(needle, proc.stderr, text)
            self.assertNotIn("nan", proc.stderr.lower().replace("finite", ""), text)
        proc = run("fit", "--points", os.path.join(self.tmp.name, "missing.json"))
        self.assertEqual(proc.returncode, 2)
        self.assertIn("cannot open", proc.stderr)
        proc = run("fit", "--points", self.write("ok.json", "[[0,0.1],[0.1,0],[0,-0.1]]"),
                   "--controls", "two")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("--controls", proc.stderr)
        proc = run("fit", "--points", self.write("ok2.json", "[[0,0.1],[0.1,0],[0,-0.1]]"),
                   "--arc", "0.1,nan", "--doc", "x", "--config", "0")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("--arc", proc.stderr)

    # ---- eval ----------------------------------------------------------------------------------

    def test_eval_figure7_yellow_between_normal_and_bitangent(self):
        out = json.loads(run("eval", self.example("fig7-trefoil"), "--normal", "0,0,1",
                             "--tangent", "1,0,0", "--light", "0,1,1", "--view", "0,-1,1",
                             check=0).stdout)
        for key in ("highlight", "shaded", "weights", "plane"):
            self.assertIn(key, out)
        for key in ("x", "y", "r", "theta"):
            self.assertIn(key, out["plane"])
        r, g, b = out["highlight"]
        self.assertGreater(r, 3 * b)
        self.assertGreater(g, 3 * b)
        self.assertAlmostEqual(sum(out["weights"]), 1.0, places=12)
        self.assertAlmostEqual(out["plane"]["r"], 0.0, places=9)  # view on the mirror direction
        self.assertTrue(all(s >= h for s, h in zip(out["shaded"], out["highlight"])))

    def test_eval_hard_cases_are_finite(self):
        for light, view in (("1,0,0", "0,0,1"), ("0.3,0,-1", "0,0,1"), ("0.2,0.1,1", "1,0,1e-12"),
                            ("0,0,1", "0,0,1")):
            out = json.loads(run("eval", self.example("fig10-colours"), "--normal", "0,0,1",
                                 "--tangent", "0,0,1", "--light", light, "--view", view,
                                 check=0).stdout)
            self.assertTrue(finite_everywhere(out), out)

    def test_eval_bad_arguments(self):
        doc = self.example("default")
        for args, needle in (
            (["--normal", "0,0", "--tangent", "1,0,0", "--light", "0,0,1", "--view", "0,0,1"],
             "--normal"),
            (["--normal", "0,0,1", "--tangent", "1,0,0", "--light", "0,inf,1", "--view", "0,0,1"],
             "--light"),
            (["--normal", "0,0,0", "--tangent", "1,0,0", "--light", "0,0,1", "--view", "0,0,1"],
             "--normal"),
            (["--normal", "0,0,1", "--tangent", "1,0,0", "--light", "0,0,1"], "--view"),
        ):
            proc = run("eval", doc, *args)
            self.assertEqual(proc.returncode, 2, args)
            self.assertIn(needle, proc.stderr)

    def eval_weights(self, doc, light, tangent="1,0,0"):
        out = json.loads(run("eval", doc, "--normal", "0,0,1", "--tangent", tangent,
                             "--light", light, "--view", "0,-1,1", check=0).stdout)
        return out["weights"]

    def test_eval_directions_of_any_length(self):
        # Issue 11: one rule for directions (finite, not zero), whatever their length.
        doc = self.example("fig7-trefoil")
        for light, unit in (("1e300,0,1e300", "1,0,1"), ("5e-324,0,5e-324", "1,0,1"),
                            ("0,1e-200,1e-200", "0,1,1"), ("1.7e308,0,1.7e308", "1,0,1")):
            got, want = self.eval_weights(doc, light), self.eval_weights(doc, unit)
            for g, w in zip(got, want):
                self.assertAlmostEqual(g, w, places=12, msg=light)
        for tangent in ("1e-200,0,0", "1e300,0,0", "5e-324,0,0"):
            self.assertEqual(self.eval_weights(doc, "0,1,1", tangent),
                             self.eval_weights(doc, "0,1,1"), tangent)
        proc = run("eval", doc, "--normal", "0,0,1", "--tangent", "1,0,0", "--light", "0,0,0",
                   "--view", "0,0,1")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("--light", proc.stderr)
        self.assertIn("zero vector", proc.stderr)

    def test_huge_key_direction_keeps_the_document_valid(self):
        # Issue 11: [1e300, 0, 1e300] was accepted and stored as [0, 0, 0]; check then refused it.
        for key in ([1e300, 0, 1e300], [5e-324, 0, 5e-324], [1.7e308, 0, 1.7e308]):
            ops = self.write("ops.json", [{"kind": "set-key-direction", "config": 1, "key": key}])
            proc = run("apply", self.example("fig7-trefoil"), ops, check=0)
            doc = json.loads(proc.stdout)
            stored = doc["highlight"]["configs"][1]["key"]
            self.assertAlmostEqual(stored[0], math.sqrt(0.5), places=15, msg=key)
            self.assertEqual(stored[1], 0.0)
            self.assertAlmostEqual(stored[2], math.sqrt(0.5), places=15, msg=key)
            proc = run("check", self.write("after.json", doc))
            self.assertEqual(proc.returncode, 0, proc.stderr)
            # The key weighs 1 at its own direction, at any length.
            weights = self.eval_weights(self.write("after.json", doc),
                                        ",".join(repr(k) for k in key))
            self.assertAlmostEqual(weights[1], 1.0, places=12)
        proc = run("apply", self.example("fig7-trefoil"),
                   self.write("zero.json", [{"kind": "set-key-direction", "config": 1,
                                             "key": [0, 0, 0]}]))
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn("zero vector", proc.stderr)

    def test_render_features_prints_the_feature_set(self):
        proc = run("render", self.example("fig7-trefoil"), "--features", check=0)
        lines = proc.stdout.split("\n")
        self.assertTrue(lines[0].startswith("model/canonical/exact/c3/"), lines[0])
        self.assertIn("#define GLINT_CONFIGS 3", proc.stdout)
        # The program it compiles: counts and the Cartesian mask are uniforms, not in its key.
        self.assertEqual(lines[1], "program model/canonical/exact/polar/ct1/it1/d1/l1/u1")
        self.assertIn("#define GLINT_BLEND_CANONICAL 1", proc.stdout)
        self.assertIn("prepass/", proc.stdout)
        proc = run("render", self.example("fig7-trefoil"), "--features", "--view", "plane",
                   check=0)
        self.assertTrue(proc.stdout.startswith("plane/canonical/"), proc.stdout)

    # ---- check ---------------------------------------------------------------------------------

    def test_check_examples(self):
        files = sorted(os.path.join(SOURCE, "examples", f)
                       for f in os.listdir(os.path.join(SOURCE, "examples")) if f.endswith(".json"))
        self.assertEqual(len(files), 5)
        proc = run("check", *files, check=0)
        self.assertEqual(proc.stdout.count(": ok:"), 5)

    def test_check_reports_every_problem_with_its_pointer(self):
        doc = json.loads(run("example", "fig7-trefoil", check=0).stdout)["document"]
        doc["highlight"]["configs"][2]["points"][5]["radius"] = -1
        doc["highlight"]["configs"][0]["points"][1]["tangentLeft"] = "steep"
        doc["scene"]["lights"][0]["color"] = [1, 1]
        doc["scene"]["surprise"] = True
        proc = run("check", self.write("bad.json", doc))
        self.assertEqual(proc.returncode, 1)
        for pointer in ("/highlight/configs/0/points/1/tangentLeft", "/scene/lights/0/color",
                        "/scene/surprise"):
            self.assertIn(pointer, proc.stderr)
        # Once the types are right, the semantic problem is reported too.
        doc["highlight"]["configs"][0]["points"][1]["tangentLeft"] = 0
        doc["scene"]["lights"][0]["color"] = [1, 1, 1]
        del doc["scene"]["surprise"]
        proc = run("check", self.write("bad2.json", doc))
        self.assertEqual(proc.returncode, 1)
        self.assertIn("/highlight/configs/2/points/5/radius", proc.stderr)

    def test_check_recipe_op_problems_point_into_the_ops(self):
        recipe = json.loads(run("example", "fig9-smiley", check=0).stdout)
        recipe["ops"][1]["radius"] = 5
        proc = run("check", self.write("r.json", recipe))
        self.assertEqual(proc.returncode, 1)
        self.assertIn("/ops/1/radius", proc.stderr)

    def test_check_unreadable_and_garbage(self):
        proc = run("check", self.write("g.json", "\x00\x01garbage"))
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn("invalid JSON", proc.stderr)
        proc = run("check", self.write("e.json", ""))
        self.assertNotEqual(proc.returncode, 0)

    # ---- examples --------------------------------------------------------------------------------

    def test_committed_examples_match_their_generator(self):
        ids = run("example", "--list", check=0).stdout.split()
        self.assertEqual(sorted(ids), sorted(["default", "fig7-trefoil", "fig8-dispersion",
                                              "fig9-smiley", "fig10-colours"]))
        for name in ids:
            generated = json.loads(run("example", name, check=0).stdout)
            with open(self.example(name)) as f:
                committed = json.load(f)
            self.assertEqual(generated, committed,
                             f"examples/{name}.json is stale: regenerate with "
                             f"`glint example {name} > examples/{name}.json`")

    def test_unknown_command_and_help(self):
        self.assertEqual(run("frobnicate").returncode, 2)
        self.assertEqual(run("--help").returncode, 0)


class CliRender(CliCase):
    """glint render: ctest label render. It needs EGL and Mesa, whose driver leaks a few bytes
    when it is unloaded, so it stays out of the core label that CI repeats under LeakSanitizer."""

    def test_render_writes_stills(self):
        for ext, magic in ((".png", b"\x89PNG"), (".webp", b"RIFF"), (".exr", b"\x76\x2f\x31\x01"),
                           (".jpg", b"\xff\xd8")):
            out = os.path.join(self.tmp.name, "still" + ext)
            run("render", self.example("fig9-smiley"), "--size", "64x48", "--light", "0.3,0.4,1",
                "-o", out, check=0)
            with open(out, "rb") as f:
                self.assertEqual(f.read(len(magic)), magic, ext)
        out = os.path.join(self.tmp.name, "plane.png")
        run("render", self.example("fig7-trefoil"), "--view", "plane", "--local-light", "0,1,1",
            "--size", "32x32", "-o", out, check=0)
        self.assertIn("GL_RENDERER", run("render", "--info", check=0).stdout)

    def test_render_bad_arguments(self):
        doc = self.example("default")
        for args, needle in ((["-o", os.path.join(self.tmp.name, "x.gif")], "-o"),
                             (["-o", os.path.join(self.tmp.name, "x.png"), "--size", "0x5"],
                              "--size"),
                             (["-o", os.path.join(self.tmp.name, "x.png"), "--view", "top"],
                              "--view"),
                             (["-o", os.path.join(self.tmp.name, "x.png"), "--light", "0,0,0"],
                              "--light"),
                             (["-o", os.path.join(self.tmp.name, "x.png"), "--obj",
                               os.path.join(self.tmp.name, "none.obj")], "--obj")):
            proc = run("render", doc, *args)
            self.assertEqual(proc.returncode, 2, args)
            self.assertIn(needle, proc.stderr)

    def test_render_camera_takes_a_field_of_view_and_a_target(self):
        # --camera yaw,pitch,distance[,fovY[,x,y,z]], as REST's camera=: a panned view from the
        # command line is the same picture as the document's own camera with that target.
        with open(self.example("fig7-trefoil")) as f:
            recipe = json.load(f)
        camera = {"yaw": 25.0, "pitch": 12.0, "distance": 2.8, "fovY": 35.0,
                  "target": [0.4, -0.25, 0.1]}
        recipe["document"]["scene"]["camera"] = camera
        stored = self.write("panned.json", recipe)
        out = {name: os.path.join(self.tmp.name, name + ".png") for name in ("flag", "doc", "orbit")}
        run("render", self.example("fig7-trefoil"), "--size", "96x64", "--camera",
            "25,12,2.8,35,0.4,-0.25,0.1", "-o", out["flag"], check=0)
        run("render", stored, "--size", "96x64", "-o", out["doc"], check=0)
        run("render", self.example("fig7-trefoil"), "--size", "96x64", "--camera", "25,12,2.8,35",
            "-o", out["orbit"], check=0)
        pixels = {}
        for name, path in out.items():
            with open(path, "rb") as f:
                pixels[name] = f.read()
        self.assertEqual(pixels["flag"], pixels["doc"],
                         "--camera with a target renders another picture than the document's camera")
        self.assertNotEqual(pixels["flag"], pixels["orbit"], "--camera's target changed nothing")
        for value, needle in (("0,0,3,40,1", "3, 4 or 7"), ("0,0,3,40,20,0,0", "target"),
                              ("0,0,3,200", "fovY"), ("0,0,x", "not a number")):
            proc = run("render", self.example("default"), "-o",
                       os.path.join(self.tmp.name, "bad.png"), "--camera", value)
            self.assertEqual(proc.returncode, 2, value)
            self.assertIn("--camera", proc.stderr, value)
            self.assertIn(needle, proc.stderr, value)

if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--glint", required=True)
    parser.add_argument("--source", required=True)
    args, rest = parser.parse_known_args()
    GLINT, SOURCE = os.path.abspath(args.glint), os.path.abspath(args.source)
    unittest.main(argv=[sys.argv[0], "-v", *rest])  # rest: "Cli" or "CliRender" picks a class
