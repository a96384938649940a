#!/usr/bin/env bash
# The main job: builds fist (installing what it needs) and runs the PointMaze data pipeline of the
# paper for the Left task: 4M transitions of offline data on the Left-blocked maze, 10 demos to the
# Left target on the unblocked maze, and a picture of both. Outputs go to runs/pointmaze/left/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh"
fist="$root/build/fist"
out=${FIST_OUT:-$root/runs/pointmaze/left}
mkdir -p "$out"
"$fist" maze data --layout left-blocked --transitions "${FIST_TRANSITIONS:-4000000}" --seed 0 --out "$out/data.h5"
"$fist" maze demos --region left --count 10 --seed 0 --out "$out/demos.h5"
"$fist" dataset info "$out/data.h5"
"$fist" maze plot --layout large --shade left-blocked --data "$out/data.h5" --demos "$out/demos.h5" --region left \
  --title "Left-blocked offline data and 10 Left demos" --out "$out/data_and_demos.png"
