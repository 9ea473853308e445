#!/usr/bin/env bash
# Configures and builds Glint. Usage: scripts/build.sh [BUILD_DIR] [extra cmake args...]
# Two jobs: the project's machines have 2 cores and Ceres-heavy units need the memory.
# GLINT_TARGETS="a b" builds only those targets (and what they need) instead of everything.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dir="${1:-$root/build}"
shift || true
cmake -S "$root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
targets=()
for target in ${GLINT_TARGETS:-}; do targets+=(--target "$target"); done
cmake --build "$dir" -j "${GLINT_JOBS:-2}" "${targets[@]}"
