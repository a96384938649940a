#!/usr/bin/env python3
"""Skill-model training windows/s with 1 process and with N processes (c10d over Gloo, loopback).

Runs `fist train skills` on the same generated PointMaze data as one process with batch B, then as N
processes with batch B / N each (the same global batch) with BatchNorm over the global batch (the
default: the same model as one process) and over each process's rows (FIST_DIST_BATCHNORM=local),
and reads each run's rate from its log.jsonl (global windows per second, the last line).

usage: python3 benchmarks/data_parallel_bench.py [--processes N] [--steps S] [--batch B] [--threads T]
       (FIST_EXECUTABLE names the executable; default build/fist)
"""
import argparse
import json
import os
import pathlib
import socket
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIST = os.environ.get("FIST_EXECUTABLE", str(ROOT / "build" / "fist"))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rate(out_dir):
    last = json.loads((out_dir / "log.jsonl").read_text().splitlines()[-1])
    return last["windows_per_second"], last["elapsed"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--batch", type=int, default=1024, help="global batch (each process takes batch / N)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads per process")
    parser.add_argument("--json", default="", help="write the figures as JSON to this file")
    args = parser.parse_args()
    n = args.processes
    if args.batch % n:
        sys.exit("--batch must split evenly over --processes")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        data = tmp / "data.h5"
        subprocess.run([FIST, "maze", "data", "--out", data, "--layout", "large", "--transitions", "200000",
                        "--quiet"], check=True)
        common = ["train", "skills", "--data", str(data), "--steps", str(args.steps), "--threads",
                  str(args.threads), "--quiet", "--log-every", str(args.steps)]
        subprocess.run([FIST, *common, "--batch", str(args.batch), "--out", str(tmp / "one")], check=True)
        for batch_norm in ("global", "local"):
            port = free_port()
            procs = []
            for rank in range(n):
                env = dict(os.environ, RANK=str(rank), LOCAL_RANK=str(rank), WORLD_SIZE=str(n),
                           MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), FIST_DIST_BATCHNORM=batch_norm)
                procs.append(subprocess.Popen([FIST, *common, "--batch", str(args.batch // n), "--out",
                                               str(tmp / batch_norm)], env=env))
            if any(p.wait() for p in procs):
                sys.exit("a data-parallel rank failed")
        one, synced, local = rate(tmp / "one"), rate(tmp / "global"), rate(tmp / "local")
        config = json.loads((tmp / "one" / "config.json").read_text())["model"]
    result = {"processes": n, "steps": args.steps, "global_batch": args.batch, "threads": args.threads,
              "one_process_windows_per_second": one[0],
              "global_batchnorm_windows_per_second": synced[0], "global_batchnorm_speedup": synced[0] / one[0],
              "local_batchnorm_windows_per_second": local[0], "local_batchnorm_speedup": local[0] / one[0],
              "model": config}
    print(f"1 process, batch {args.batch}: {one[0]:,.0f} windows/s ({one[1]:.1f} s)")
    for name, figures in (("global", synced), ("local", local)):
        print(f"{n} processes, batch {args.batch // n} each, BatchNorm {name}: {figures[0]:,.0f} windows/s "
              f"({figures[1]:.1f} s), {figures[0] / one[0]:.2f}x")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
