#!/usr/bin/env bash
# The main job: install what is missing, build, and run Glint on the example documents.
# (From the server issue on, this starts `glint serve` with the examples loaded.)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" "$root/build"
glint="$root/build/cli/glint"
echo
echo "== glint check examples/*.json"
"$glint" check "$root"/examples/*.json
echo
echo "== glint eval examples/fig7-trefoil.json: light halfway between the normal and bitangent keys"
"$glint" eval "$root/examples/fig7-trefoil.json" --normal 0,0,1 --tangent 1,0,0 \
  --light 0,1,1 --view 0,-1,1
echo
echo "glint is built at $glint; try: $glint --help"
