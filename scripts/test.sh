#!/usr/bin/env bash
# Builds fist (installing what it needs) and runs the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${FIST_BUILD_DIR:-$root/build}
bash "$root/scripts/build.sh"
cd "$build_dir"
ctest --output-on-failure -j "${FIST_JOBS:-$(nproc)}"
