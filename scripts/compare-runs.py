#!/usr/bin/env python3
"""Compares the results of two `fist reproduce` work directories value by value: every result.json
(without what says when, how long, where or which build: times, stages, model paths, code
versions, origins; a training stage's result.json compares its final metrics) and every
per-episode file (eval*.csv, starts*.csv, per_start*.csv, and eval*.json's episodes and start
states; an episode's final_observation where both sides recorded it). Prints the files and values
compared and every difference; exits 1 when any value differs or a file is on one side only.

    scripts/compare-runs.py runs/before runs/after
"""
import csv
import json
import sys
from pathlib import Path

IGNORED = {"seconds", "wall_seconds", "stages", "code", "code_version", "origin", "env_steps_per_second",
           "description", "model_path", "experiment"}


def flatten(value, prefix=""):
    if isinstance(value, dict):
        for k, v in value.items():
            if k not in IGNORED:
                yield from flatten(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from flatten(v, f"{prefix}[{i}]")
    else:
        yield prefix, value


def episodes_of(path):
    j = json.loads(path.read_text())
    return {"start_states": j["start_states"], "episodes": j["episodes"], "config": j["config"]}


def compare(a, b, name, differences):
    fa, fb = dict(flatten(a)), dict(flatten(b))
    # final_observation is recorded by newer builds only: compared where both have it.
    for side, other in ((fa, fb), (fb, fa)):
        for k in [k for k in side if "final_observation" in k and k not in other]:
            del side[k]
    for k in sorted(set(fa) | set(fb)):
        if fa.get(k, "(missing)") != fb.get(k, "(missing)"):
            differences.append(f"{name}: {k}: {fa.get(k, '(missing)')!r} != {fb.get(k, '(missing)')!r}")
    return len(fa)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    root_a, root_b = Path(sys.argv[1]), Path(sys.argv[2])
    patterns = ("**/result.json", "**/eval*.csv", "**/starts*.csv", "**/per_start*.csv", "**/eval*.json")
    files = sorted({p.relative_to(root_a) for pat in patterns for p in root_a.glob(pat)} |
                   {p.relative_to(root_b) for pat in patterns for p in root_b.glob(pat)})
    differences, values, compared = [], 0, 0
    for rel in files:
        a, b = root_a / rel, root_b / rel
        if not a.exists() or not b.exists():
            differences.append(f"{rel}: only in {root_a if a.exists() else root_b}")
            continue
        if rel.name == "result.json":
            values += compare(json.loads(a.read_text()), json.loads(b.read_text()), str(rel), differences)
        elif rel.suffix == ".json":
            values += compare(episodes_of(a), episodes_of(b), str(rel), differences)
        else:
            ra, rb = list(csv.reader(a.open())), list(csv.reader(b.open()))
            values += compare(ra, rb, str(rel), differences)
        compared += 1
    print(f"{compared} files, {values} values compared; {len(differences)} differences")
    for d in differences[:50]:
        print("  " + d)
    sys.exit(1 if differences else 0)


if __name__ == "__main__":
    main()
