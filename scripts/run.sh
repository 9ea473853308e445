#!/usr/bin/env bash
# The main job: install what is missing, build, and run Glint on the example documents
# (validate them, evaluate one point, render every example as a still).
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
echo "== glint render: the examples as stills (headless OpenGL)"
"$glint" render --info
mkdir -p "$root/build/renders"
for doc in "$root"/examples/*.json; do
  name="$(basename "$doc" .json)"
  "$glint" render "$doc" --size 512x512 -o "$root/build/renders/$name.png"
done
"$glint" render "$root/examples/fig7-trefoil.json" --view plane --local-light 0,1,1 \
  --size 512x512 -o "$root/build/renders/fig7-trefoil-plane.png"
echo
echo "glint is built at $glint; stills are in build/renders/; try: $glint --help"
