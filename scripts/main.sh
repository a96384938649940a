#!/usr/bin/env bash
# The main job: builds fist (installing what it needs) and runs the quick PointMaze reproduction of
# the paper for the Left task (data, demos, pretraining, fine-tuning, evaluation). Outputs go to
# runs/pointmaze/quick/; a rerun skips the stages already done.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh"
cd "$root"
# Without arguments: the paper's FIST and FIST from anywhere; any arguments replace that choice.
if [ $# -eq 0 ]; then set -- --methods fist,fist-anywhere; fi
./build/fist reproduce pointmaze --region left --budget quick "$@"
