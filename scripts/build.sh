#!/usr/bin/env bash
# Installs the Debian packages fist needs (if missing), then configures and builds it in build/.
# Usage: scripts/build.sh [extra cmake args]   (FIST_BUILD_DIR and FIST_JOBS override the defaults)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${FIST_BUILD_DIR:-$root/build}
jobs=${FIST_JOBS:-$(nproc)}
bash "$root/scripts/install-deps.sh"
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build_dir" -j "$jobs"
