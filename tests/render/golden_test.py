"""Golden images of the paper's scenes, compared with OpenImageIO's idiff.

  python3 golden_test.py --glint build/cli/glint --out DIR            # compare (ctest)
  python3 golden_test.py --glint build/cli/glint --approve            # rewrite the goldens

Cases are in golden/cases.txt. On failure the actual image and idiff's difference image
(scaled x20) are left in --out for a person to look at. Goldens change only through --approve
(the `approve-goldens` build target), never by hand.

Thresholds (idiff -fail 0.02 -failpercent 0.5 -warn 0.004): the images are 8-bit sRGB. The
GPU-against-reference test bounds the renderer's linear error by 2e-3 (7e-4 measured); where
the sRGB curve is steepest (its linear segment near black, slope 12.92) that becomes 0.026 of
the encoded range at most and 0.009 as measured, plus half a code (0.002) of rounding. A GPU
driver other than llvmpipe rounds differently within that, so 0.02 fails real changes (a moved
highlight changes values by far more) and passes driver noise. Up to 0.5% of the pixels may
exceed it: where float rounding puts a pixel on the other side of the highlight's outline,
that pixel changes wholesale.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
GOLDEN = os.path.join(HERE, "golden")
ROOT = os.path.dirname(os.path.dirname(HERE))
ARGS = None


def cases():
    with open(os.path.join(GOLDEN, "cases.txt")) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                name, example, light, view = line.split()
                yield name, example, light, view


def render(name, example, light, view, path):
    cmd = [ARGS.glint, "render", os.path.join(ROOT, "examples", example + ".json"),
           "--size", "160x160", "-o", path]
    cmd += ["--light", light] if view == "model" else ["--view", "plane", "--local-light", light]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, (cmd, proc.stdout, proc.stderr)


class Goldens(unittest.TestCase):
    def test_every_case_matches_its_golden(self):
        os.makedirs(ARGS.out, exist_ok=True)
        failures = []
        for name, example, light, view in cases():
            golden = os.path.join(GOLDEN, name + ".png")
            self.assertTrue(os.path.exists(golden), f"{golden} is missing: run approve-goldens")
            actual = os.path.join(ARGS.out, name + ".actual.png")
            diff = os.path.join(ARGS.out, name + ".diff.png")
            render(name, example, light, view, actual)
            proc = subprocess.run(["idiff", "-fail", "0.02", "-failpercent", "0.5", "-warn",
                                   "0.004", "-abs", "-scale", "20", "-o", diff, golden, actual],
                                  capture_output=True, text=True, timeout=60)
            if proc.returncode >= 2:
                failures.append(f"{name}: idiff exit {proc.returncode}\n{proc.stdout}"
                                f"  actual: {actual}\n  diff: {diff}")
            else:
                os.remove(actual)
                if os.path.exists(diff):
                    os.remove(diff)
        self.assertEqual(failures, [], "\n".join(failures))

    def test_a_changed_picture_fails(self):
        # The comparison can fail: a golden against a different scene must not pass.
        first, second = list(cases())[0], list(cases())[1]
        with tempfile.TemporaryDirectory() as tmp:
            other = os.path.join(tmp, "other.png")
            render(*second, other)
            proc = subprocess.run(["idiff", "-fail", "0.02", "-failpercent", "0.5",
                                   os.path.join(GOLDEN, first[0] + ".png"), other],
                                  capture_output=True, text=True, timeout=60)
            self.assertGreaterEqual(proc.returncode, 2, proc.stdout)


def approve():
    os.makedirs(GOLDEN, exist_ok=True)
    for name, example, light, view in cases():
        path = os.path.join(GOLDEN, name + ".png")
        render(name, example, light, view, path)
        print("approved", os.path.relpath(path, ROOT))


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--glint", required=True)
    parser.add_argument("--out", default=os.path.join(tempfile.gettempdir(), "glint-goldens"))
    parser.add_argument("--approve", action="store_true")
    ARGS, rest = parser.parse_known_args()
    ARGS.glint = os.path.abspath(ARGS.glint)
    if ARGS.approve:
        approve()
        sys.exit(0)
    if shutil.which("idiff") is None:
        print("idiff not found: install openimageio-tools (scripts/install-deps.sh does)")
        sys.exit(1)
    unittest.main(argv=[sys.argv[0], "-v", *rest])
