#!/usr/bin/env python3
"""Times fist.Policy.act() from Python at batch 1 beside the C++ control step of the same shapes.

Both sides run FIST on PointMaze-shaped networks (the authors' maze shapes, learned distance) over 10
generated Left demos, as `fist_bench control-step` does: the C++ figure is that benchmark's median,
run in the same invocation so both see the same machine. Weights do not change the time, so the
models are trained for one step only.

usage: PYTHONPATH=build/python python3 benchmarks/python_act_bench.py [--steps N] [--json FILE]
       (FIST_EXECUTABLE / FIST_BENCH name the executables; default build/fist and build/fist_bench)
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

import fist

ROOT = pathlib.Path(__file__).resolve().parents[1]


def median_and_p99(micros):
    micros = np.sort(np.asarray(micros))
    return float(micros[len(micros) // 2]), float(micros[len(micros) * 99 // 100])


def time_python(policy, steps, use_out):
    rng = np.random.default_rng(0)
    obs = np.zeros(4)
    out = np.empty(2)
    micros = np.empty(steps)
    clock = time.perf_counter_ns
    for t in range(steps):
        obs[0] = rng.uniform(0, 7)
        obs[1] = rng.uniform(0, 10)
        t0 = clock()
        if use_out:
            policy.act(obs, out=out)
        else:
            policy.act(obs)
        micros[t] = (clock() - t0) / 1000.0
    return median_and_p99(micros)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20000, help="timed steps on each side")
    parser.add_argument("--json", default="", help="write the figures as JSON to this file")
    args = parser.parse_args()
    bench = os.environ.get("FIST_BENCH", str(ROOT / "build" / "fist_bench"))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        fist.command("maze", "data", "--out", tmp / "data.h5", "--layout", "large", "--transitions", 5000, "--quiet")
        fist.command("maze", "demos", "--out", tmp / "demos.h5", "--region", "left", "--count", 10)
        fist.train_skills(data=tmp / "data.h5", out=tmp / "skills", steps=1, batch=64, quiet=True)
        fist.train_distance(data=tmp / "data.h5", out=tmp / "distance", steps=1, batch=64, quiet=True)
        policy = fist.Policy(tmp / "skills" / "model.pt", tmp / "demos.h5", distance_model=tmp / "distance" / "model.pt")
        time_python(policy, 2000, True)  # warm the caches
        py_out = time_python(policy, args.steps, True)
        py_new = time_python(policy, args.steps, False)
        cxx = subprocess.run([bench, "control-step", "--steps", str(args.steps), "--json", str(tmp / "cxx.json")],
                             capture_output=True, text=True)
        if cxx.returncode != 0:
            sys.exit(f"{bench} control-step failed:\n{cxx.stderr}")
        cxx_figures = json.loads((tmp / "cxx.json").read_text())
    cxx_median = cxx_figures["median_us"]
    result = {
        "demo_states": policy.demo_states, "cxx_demo_states": cxx_figures["demo_states"],
        "python_act_out_median_us": py_out[0], "python_act_out_p99_us": py_out[1],
        "python_act_median_us": py_new[0], "python_act_p99_us": py_new[1],
        "cxx_control_step_median_us": cxx_median,
        "ratio_act_out": py_out[0] / cxx_median, "ratio_act": py_new[0] / cxx_median,
    }
    print(f"Python act(obs, out=out): median {py_out[0]:.1f} us, p99 {py_out[1]:.1f} us "
          f"({result['ratio_act_out']:.2f}x the C++ step)")
    print(f"Python act(obs):          median {py_new[0]:.1f} us, p99 {py_new[1]:.1f} us "
          f"({result['ratio_act']:.2f}x)")
    print(f"C++ control step:         median {cxx_median:.1f} us ({cxx_figures['demo_states']} pooled demo states; Python {policy.demo_states})")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
