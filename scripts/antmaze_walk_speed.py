#!/usr/bin/env python3
"""Walking speed of AntMaze rollouts, from `fist evaluate antmaze ... --trajectories T.h5`.

Prints, for the successful and the failed episodes, the mean speed over 10-step windows, the
share of windows that stall (under 0.15 m/s) and the windows' 75th-percentile speed; then the
mean speed of the moving windows by how far the walk lies off the torso's nearest axis (0-45
degrees, folded), since the ant's legs sit on its diagonals. Needs numpy and h5py
(Debian: python3-numpy python3-h5py).

usage: scripts/antmaze_walk_speed.py T.h5
"""
import sys

import h5py
import numpy as np

WINDOW = 10      # steps of 0.1 s
STALLED = 0.15   # m/s


def episodes(path):
    with h5py.File(path, "r") as f:
        obs = f["observations"][:]
        ends = np.flatnonzero((f["terminals"][:] > 0) | (f["timeouts"][:] > 0))
        success = f["terminals"][:][ends] > 0
    start = 0
    for end, ok in zip(ends, success):
        yield obs[start:end + 1], bool(ok)
        start = end + 1


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    per_episode = {True: [], False: []}
    speeds, offsets = [], []
    for x, ok in episodes(sys.argv[1]):
        if len(x) <= WINDOW:
            continue
        step = x[WINDOW::WINDOW, :2] - x[:-WINDOW:WINDOW, :2]
        v = np.linalg.norm(step, axis=1) / (WINDOW * 0.1)
        per_episode[ok].append((v.mean(), (v < STALLED).mean(), np.percentile(v, 75), len(x)))
        w, qx, qy, qz = (x[:-WINDOW:WINDOW, k] for k in range(3, 7))
        yaw = np.arctan2(2 * (w * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        off = np.degrees((np.arctan2(step[:, 1], step[:, 0]) - yaw) % (np.pi / 2))
        speeds.append(v)
        offsets.append(np.minimum(off, 90 - off))
    for ok, name in ((True, "successful"), (False, "failed")):
        rows = np.array(per_episode[ok])
        if len(rows) == 0:
            print(f"{name}: none")
            continue
        print(f"{name}: {len(rows)} episodes, mean {rows[:, 0].mean():.3f} m/s, stalled windows "
              f"{rows[:, 1].mean():.3f}, 75th percentile {rows[:, 2].mean():.3f} m/s, {rows[:, 3].mean():.0f} steps")
    v, off = np.concatenate(speeds), np.concatenate(offsets)
    moving = v >= STALLED
    for lo in range(0, 45, 15):
        k = moving & (off >= lo) & (off < lo + 15)
        print(f"walk {lo:2d}-{lo + 15:2d} degrees off a torso axis: {k.sum():6d} windows, {v[k].mean():.3f} m/s")


if __name__ == "__main__":
    main()
