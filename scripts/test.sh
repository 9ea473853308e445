#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test: the full suite in a RelWithDebInfo build,
# then the core tests again under AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/install-deps.sh" --test

echo "== npm packages of the browser tests (tests/web: playwright-core, locked)"
npm ci --prefix "$root/tests/web" --no-audit --no-fund --loglevel=error

echo "== build (RelWithDebInfo)"
"$root/scripts/build.sh" "$root/build"
echo "== ctest (all labels)"
ctest --test-dir "$root/build" --output-on-failure -j 2

echo "== build (ASan + UBSan, core tests)"
# Only what the core label runs: its two suites and the glint program (cli_test).
GLINT_TARGETS="core_tests protocol_tests glint" "$root/scripts/build.sh" "$root/build-asan" -DGLINT_SANITIZE=ON -DGLINT_BUILD_BENCH=OFF
echo "== ctest -L core under sanitizers"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$root/build-asan" --output-on-failure -j 2 -L core
