#!/usr/bin/env bash
# The main job: install what is missing, build, and run the Glint server with its SQLite store
# (./glint-data) and the example documents (created on first start). It prints the studio's URL
# and runs until Ctrl+C. Extra arguments go to `glint serve` (e.g. --port 9000, --host 0.0.0.0).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" "$root/build"
glint="$root/build/cli/glint"
echo
echo "== glint check examples/*.json"
"$glint" check "$root"/examples/*.json
echo
echo "== glint serve (Ctrl+C stops it; data in $root/glint-data)"
exec "$glint" serve --data "$root/glint-data" "$@"
