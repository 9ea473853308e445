#!/usr/bin/env python3
"""The repository stands alone: no tracked file points outside it.

The project was started from a brief whose design notes, dependency measurements and style
guide lived beside the repository. What the code relies on from them is in docs/ (the model in
docs/model.md, the measurements in docs/architecture.md); a comment or doc that still names one
of those files, or a path out of the checkout, sends the next engineer somewhere they cannot go.
"""
import argparse
import re
import subprocess
import sys
import unittest

OUTSIDE = re.compile(r"\.\./shared|\bDESIGN\.md\b|\bSTACK\.md\b|\bSTYLE\.md\b")
# Binary inputs (fuzz regressions, images) may hold any bytes.
SKIP = re.compile(r"^tests/fuzz/(regressions|corpus)/|\.(png|jpg|jpeg|webp|exr|obj|glb|ico)$")
# Tests that check for the same thing name the pattern themselves.
SELF = {"tests/repository/test_stands_alone.py", "tests/docker/test_k8s_manifests.py",
        "tests/docker/test_nginx_cluster.py"}


class StandsAlone(unittest.TestCase):
    def test_no_tracked_file_points_outside_the_repository(self):
        files = subprocess.run(["git", "-C", ARGS.source, "ls-files"], check=True,
                               capture_output=True, text=True).stdout.split("\n")
        found = []
        for rel in filter(None, files):
            if SKIP.search(rel) or rel in SELF:
                continue
            try:
                with open(f"{ARGS.source}/{rel}", encoding="utf-8") as f:
                    text = f.read()
            except (UnicodeDecodeError, FileNotFoundError, IsADirectoryError):
                continue
            for number, line in enumerate(text.split("\n"), 1):
                if OUTSIDE.search(line):
                    found.append(f"{rel}:{number}: {line.strip()[:120]}")
        self.assertEqual(found, [], "files that point outside the repository:\n" + "\n".join(found))


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--source", required=True)
    ARGS, rest = parser.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest)
