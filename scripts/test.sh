#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test: the full suite in a RelWithDebInfo build,
# then the core tests again and the libFuzzer targets under AddressSanitizer +
# UndefinedBehaviorSanitizer (a clang build), then the server's unit tests under ThreadSanitizer
# (another clang build).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/install-deps.sh" --test

echo "== npm packages of the browser tests (tests/web: playwright-core, locked)"
npm ci --prefix "$root/tests/web" --no-audit --no-fund --loglevel=error

echo "== build (RelWithDebInfo)"
"$root/scripts/build.sh" "$root/build"
echo "== ctest (all labels)"
ctest --test-dir "$root/build" --output-on-failure -j 2

echo "== build (clang, ASan + UBSan + libFuzzer: core tests and fuzz targets)"
# Only what the core and fuzz labels run: the core label's two suites and the glint program
# (cli_test), and the libFuzzer targets of tests/fuzz (docs/fuzzing.md), which need clang. A
# build-asan folder configured by another compiler (GCC, before) is started afresh.
if [ -f "$root/build-asan/CMakeCache.txt" ] &&
  ! grep -q '^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++' "$root/build-asan/CMakeCache.txt"; then
  rm -rf "$root/build-asan"
fi
GLINT_TARGETS="core_tests protocol_tests glint fuzzers" "$root/scripts/build.sh" "$root/build-asan" \
  -DCMAKE_CXX_COMPILER=clang++ -DGLINT_FUZZ=ON -DGLINT_BUILD_BENCH=OFF
echo "== ctest -L 'core|fuzz' under sanitizers (each fuzz target: its regressions, then 5 s)"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$root/build-asan" --output-on-failure -j 2 -L 'core|fuzz'

echo "== build (clang, ThreadSanitizer: the server's unit tests)"
# The actor, the registry, the frame scheduler and a connection on Beast's test::stream, with the
# store under them. -O1 and line tables only: the build stays within minutes on two cores.
if [ -f "$root/build-tsan/CMakeCache.txt" ] &&
  ! grep -q '^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++' "$root/build-tsan/CMakeCache.txt"; then
  rm -rf "$root/build-tsan"
fi
GLINT_TARGETS="server_unit_tests store_tests" "$root/scripts/build.sh" "$root/build-tsan" \
  -DCMAKE_CXX_COMPILER=clang++ -DGLINT_TSAN=ON -DGLINT_BUILD_BENCH=OFF \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG"
echo "== server unit tests under ThreadSanitizer"
# Left out: the tests that draw with GL (llvmpipe's threads are not instrumented, and the
# scheduler's own tests run without GL) and the 4000 x 4000 import (minutes under TSan, in
# OpenImageIO's uninstrumented thread pool, whose own synchronisation TSan cannot see). Nothing
# is suppressed.
TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
  "$root/build-tsan/tests/server/server_unit_tests" \
  --gtest_filter='-FrameServiceTest.*'
echo "== the store suite on both engines under ThreadSanitizer (a throwaway PostgreSQL)"
pg_dir="$root/build-tsan/postgres"
/usr/bin/python3 "$root/tests/cluster/postgres_server.py" start --dir "$pg_dir" \
  --url-file "$pg_dir.url"
trap '/usr/bin/python3 "$root/tests/cluster/postgres_server.py" stop --dir "$pg_dir"' EXIT
TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" GLINT_TEST_POSTGRES_FILE="$pg_dir.url" \
  "$root/build-tsan/tests/server/store_tests" \
  --gtest_filter='-BlobStoreSuite.AnImportGrowsTheDatabaseByAtMostFourTimesTheLayersCompressedSize/*'
