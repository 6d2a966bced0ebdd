"""Median time of one ContourFollower.step() on a 181-beam scan of a straight wall.

A script, not a test: ``python benchmarks/bench_step.py [--repeats N] [--warmup N]``. Prints the median and p90 in
microseconds. The scan changes slightly on every call (the robot drives along the wall) so that nothing is cached
and the watchdog does not see a frozen scanner.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from contourfollow.follower import ContourFollower
from contourfollow.params import preset
from contourfollow.types import Pose2D, Scan

DEG = math.pi / 180.0


def straight_wall_scans(count: int, d_m: float = 0.5) -> tuple[list[Scan], list[Pose2D]]:
    """Scans of the wall y = 0 from a robot driving along it at a slowly varying distance (right wall)."""
    angles = -math.pi / 2 + DEG * np.arange(181)
    scans, poses = [], []
    for k in range(count):
        y = d_m + 0.02 * math.sin(0.05 * k)
        th = 0.03 * math.cos(0.05 * k)
        phi = th + angles
        with np.errstate(divide="ignore"):
            r = np.where(np.sin(phi) < 0, -y / np.sin(phi), np.inf)
        r[r > 8.0] = np.inf
        scans.append(Scan(r, -math.pi / 2, DEG, 0.02, 8.0, 0.1 * (k + 1)))
        poses.append(Pose2D(0.02 * k, y, th))
    return scans, poses


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20000)
    ap.add_argument("--warmup", type=int, default=500)
    args = ap.parse_args()
    n = args.warmup + args.repeats
    scans, poses = straight_wall_scans(n)
    f = ContourFollower(preset("default").with_overrides(v_mps=0.2, d_des_m=0.5, side="right"))
    times = np.empty(args.repeats, dtype=np.int64)
    for k in range(n):
        t0 = time.perf_counter_ns()
        _, status = f.step(scans[k], poses[k], 0.1 * (k + 1))
        dt = time.perf_counter_ns() - t0
        if k >= args.warmup:
            times[k - args.warmup] = dt
    assert status.mode.name == "WALL_FOLLOWING", status.switch_reason  # benchmark the path that matters
    us = times / 1000.0
    print(f"ContourFollower.step, 181 beams, straight wall, {args.repeats} calls after {args.warmup} warm-up:")
    print(f"  median {np.median(us):.1f} us   p90 {np.percentile(us, 90):.1f} us   min {us.min():.1f} us")


if __name__ == "__main__":
    main()
