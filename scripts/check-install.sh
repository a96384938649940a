#!/usr/bin/env bash
# Installs a built fist into a temporary prefix and uses it as an outside project would: builds the
# two stand-alone examples (examples/cpp/) against the prefix with find_package(fist), trains and
# exports a tiny policy with train_and_export (fist::fist), replays its episodes through the
# bundle with control_loop (fist::runtime), replays `fist evaluate`'s recorded episodes through the
# bundle the same way (every action equal to the bit, sampled z and mean z), and checks that
# control_loop links no libtorch, c10, MuJoCo or HDF5, and that the installed Python module runs.
# It also takes the checkout into a parent project with add_subdirectory and runs the control loop
# built there.
# Usage: scripts/check-install.sh [BUILD_DIR]   (ctest runs it as the test install_and_examples)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${1:-$root/build}
work=$(mktemp -d "${TMPDIR:-/tmp}/fist-install-XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
cmake --install "$build_dir" --prefix "$prefix" >/dev/null
for example in control_loop train_and_export; do
  cmake -S "$root/examples/cpp/$example" -B "$work/$example" -DCMAKE_PREFIX_PATH="$prefix" >"$work/$example.log" 2>&1 ||
    { cat "$work/$example.log"; exit 1; }
  cmake --build "$work/$example" -j "${FIST_JOBS:-$(nproc)}" >>"$work/$example.log" 2>&1 || { cat "$work/$example.log"; exit 1; }
done
"$work/train_and_export/train_and_export" "$work/out" 200
"$work/control_loop/control_loop" "$work/out/policy.safetensors" "$work/out/episodes.csv"
if ldd "$work/control_loop/control_loop" | grep -Ei 'torch|c10|mujoco|hdf5'; then
  echo "check-install: control_loop links the libraries above; fist::runtime must not" >&2
  exit 1
fi
# The checkout taken in with add_subdirectory instead (the runtime's targets only built).
mkdir -p "$work/parent"
cat > "$work/parent/CMakeLists.txt" <<CMAKE
cmake_minimum_required(VERSION 3.20)
project(parent LANGUAGES C CXX)
set(FIST_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(FIST_BUILD_BENCHMARKS OFF CACHE BOOL "" FORCE)
set(FIST_BUILD_PYTHON OFF CACHE BOOL "" FORCE)
add_subdirectory("$root" fist)
add_executable(control_loop "$root/examples/cpp/control_loop/control_loop.cpp")
target_link_libraries(control_loop PRIVATE fist::runtime)
CMAKE
{ cmake -S "$work/parent" -B "$work/parent/build" && cmake --build "$work/parent/build" --target control_loop -j "${FIST_JOBS:-$(nproc)}"; } \
  >"$work/parent.log" 2>&1 || { cat "$work/parent.log"; exit 1; }
echo "add_subdirectory of the checkout:"
"$work/parent/build/control_loop" "$work/out/policy.safetensors" "$work/out/episodes.csv"
"$prefix/bin/fist" --version | head -1
python=${PYTHON:-/usr/bin/python3}
site=$("$python" -c 'import sys; print(f"lib/python{sys.version_info[0]}.{sys.version_info[1]}/dist-packages")')
# The runtime against `fist evaluate`: the installed executable evaluates the policy and records its
# episodes (HDF5); the installed Python module writes them as control_loop's CSV, each episode with
# the seed the evaluation gave it; control_loop replays them through the bundle (sampled z, then the mean).
for z in sampled mean; do
  flags=(); [ "$z" = mean ] && flags=(--mean-z)
  "$prefix/bin/fist" export policy --policy "$work/out/policy.json" "${flags[@]}" --out "$work/out/$z.safetensors" >/dev/null
  "$prefix/bin/fist" evaluate pointmaze --policy "$work/out/policy.json" "${flags[@]}" --starts 2 --runs 2 --seed 3 \
    --max-steps 60 --quiet --out "$work/eval-$z" --trajectories "$work/eval-$z/episodes.h5" >/dev/null
  PYTHONPATH="$prefix/$site" "$python" - "$work/eval-$z/episodes.h5" "$work/eval-$z/episodes.csv" <<'PY'
import sys
import fist
d = fist.read_dataset(sys.argv[1])
runs = 2
with open(sys.argv[2], "w") as f:
    f.write("episode,seed,obs_0,obs_1,obs_2,obs_3,action_0,action_1\n")
    for obs, action, start, run in zip(d["observations"], d["actions"], d["infos/start"][:, 0], d["infos/run"][:, 0]):
        e = int(start) * runs + int(run)
        f.write(",".join([str(e), str(fist.derive_seed(3, e))] + [repr(float(v)) for v in (*obs, *action)]) + "\n")
PY
  echo "$z z: fist evaluate's episodes through the bundle:"
  "$work/control_loop/control_loop" "$work/out/$z.safetensors" "$work/eval-$z/episodes.csv"
done
PYTHONPATH="$prefix/$site" "$python" -c "
import fist, sys
p = fist.Policy.load(sys.argv[1])
print('installed Python module', fist.__version__, 'runs the bundle:', p.act([1.0, 1.0, 0.0, 0.0]))
" "$work/out/policy.safetensors"
echo "check-install: the installed fist builds and runs both examples"
