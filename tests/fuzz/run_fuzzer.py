#!/usr/bin/env python3
"""One fuzz test (ctest label fuzz): replays the committed regression inputs one by one, then
fuzzes for a few seconds from the seeds in a fresh working corpus.

Usage: run_fuzzer.py --fuzzer BIN --seeds DIR --regressions DIR --work DIR --seconds N
                     [-- libFuzzer flags...]
Fails (exit 1) when an input crashes, leaks, times out or fails a check of the target; the
input libFuzzer saved is then in WORK/artifacts/ (see docs/fuzzing.md for what to do with it).
"""
import argparse
import os
import shutil
import subprocess
import sys


def run(command):
    print("+ " + " ".join(command), flush=True)
    return subprocess.run(command).returncode


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--fuzzer", required=True)
    parser.add_argument("--seeds", required=True)
    parser.add_argument("--regressions", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--seconds", type=int, default=5)
    parser.add_argument("flags", nargs="*")
    args = parser.parse_args()

    corpus = os.path.join(args.work, "corpus")
    artifacts = os.path.join(args.work, "artifacts")
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(corpus)
    os.makedirs(artifacts)
    flags = args.flags + ["-artifact_prefix=" + artifacts + "/"]
    if not os.path.isdir(args.seeds):
        print("run_fuzzer: no seeds in %s (build the fuzz_seeds target)" % args.seeds)
        return 1

    # 1. Each regression input once, by name, so a failure says which one.
    regressions = []
    if os.path.isdir(args.regressions):
        regressions = sorted(os.path.join(args.regressions, f) for f in os.listdir(args.regressions)
                             if not f.startswith(".") and not f.endswith(".md"))
    if regressions and run([args.fuzzer] + flags + regressions) != 0:
        print("run_fuzzer: a regression input of %s fails again (above: which)" % args.regressions)
        return 1
    # 2. Fuzz: the seeds are read (and so replayed) first, then mutated for the time given.
    if run([args.fuzzer] + flags + ["-max_total_time=%d" % args.seconds, "-print_final_stats=1",
                                    corpus, args.seeds]) != 0:
        print("run_fuzzer: %s failed; the input is in %s" % (os.path.basename(args.fuzzer),
                                                               artifacts))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
