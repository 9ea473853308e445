#!/usr/bin/env bash
# Installs what Glint needs on Debian 12, and nothing when it is all there (idempotent).
# Runs as root (or through sudo). Used by run.sh, test.sh and docker/Dockerfile alike.
# Usage: scripts/install-deps.sh [--test]   (--test adds what only the tests need)
set -euo pipefail

packages=(
  # toolchain
  cmake ninja-build g++ pkg-config python3 clang-format
  # core: model and fitting
  libglm-dev libceres-dev nlohmann-json3-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # renderer and server (headless EGL, images, frames, REST, WebSocket, storage);
  # openimageio-tools: idiff for golden images, and OpenImageIO's CMake config names its tools
  libegl-dev libgles-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
  libopenimageio-dev openimageio-tools libwebp-dev zlib1g-dev libtinyobjloader-dev libcpp-httplib-dev libboost-dev libsqlite3-dev libssl-dev libzstd-dev
  # the labels of contact sheets (renderer/contact_sheet.h): DejaVu Sans, drawn by OpenImageIO
  fonts-dejavu-core
  # the PostgreSQL store of a cluster (libpq)
  libpq-dev
)
if [ "${1:-}" = "--test" ]; then
  packages+=(
    # server tests and benchmark: third-party clients (Debian's Python sees python3-websockets)
    python3-websockets curl
    # every REST answer of the server tests is validated against /api/openapi.json's schemas
    python3-jsonschema
    # docker/compose.yaml and docker/k8s/ are parsed by the docker and cluster tests
    python3-yaml
    # the cluster tests: a throwaway PostgreSQL server (run as an unprivileged user) behind the
    # store suite and three nodes (tests/cluster)
    postgresql-15
    # docker/nginx.conf is syntax-checked and exercised by tests/docker with a real nginx
    nginx-light
    # the studio's tests drive Debian's Chromium with playwright-core (npm, tests/web)
    chromium
    # the sanitizer stage is a clang build with the libFuzzer targets (docs/fuzzing.md)
    clang libclang-rt-14-dev
  )
  # Node.js and npm from Debian unless a Node.js with npm is there already (NodeSource's nodejs
  # package carries npm and conflicts with Debian's npm package).
  command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
  -o DPkg::Lock::Timeout=600 "${missing[@]}"
