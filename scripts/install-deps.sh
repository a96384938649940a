#!/usr/bin/env bash
# Installs every Debian package fist needs to build, test and run. Idempotent: a machine that
# already has them all is left alone (no network). Quiet on success, loud on failure.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libtorch-dev          # networks and training (libtorch, the C++ API of PyTorch)
  libopenblas0-openmp   # fast BLAS for libtorch on CPU (otherwise the reference BLAS, 5-7x slower)
  libmujoco-dev libqhull-dev  # physics; Debian's MuJoCo CMake config needs Qhull
  libhdf5-dev           # D4RL / Minari dataset files
  libcairo2-dev         # PNG pictures of mazes and trajectories
  libosmesa6-dev        # offscreen OpenGL in software, for MuJoCo's renderer without a display (Kitchen frames)
  nlohmann-json3-dev    # JSON configs and results
  libgtest-dev libbenchmark-dev
  libgloo-dev           # the headers of libtorch's Gloo process group (data-parallel training)
  python3-dev pybind11-dev python3-numpy  # the Python module
  python3-pytest python3-torch            # its tests (PyTorch reads our model files)
  python3-h5py          # the tests write Minari folders as Minari's own storage code does
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  SUDO=sudo
else
  SUDO=
fi
echo "install-deps: installing ${missing[*]}" >&2
log=$(mktemp)
if ! { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"; } >"$log" 2>&1; then
  cat "$log" >&2
  echo "install-deps: FAILED to install: ${missing[*]}" >&2
  exit 1
fi
rm -f "$log"
