"""Two source trees of contourfollow measured side by side, alternating, in one run (medians of the repeats).

    python benchmarks/side_by_side.py OLD_SRC NEW_SRC [--repeats 3] [--json FILE]

Each measurement runs in a fresh process with ``PYTHONPATH=<tree>/src`` (after one warm-up process per tree that
fills numba's cache), old and new in turn, so that both see the same machine load. It uses only what both trees
offer: the Willow grid's cast, ``simulate_batch`` with the compiled contour follower (one robot for 600 simulated
seconds; 1000 robots for 30), and scenario runs of the paper's eight scenarios without and with faults (the
robustness campaign's default levels). Figures: scans/s, simulated s per wall s, robot-steps/s, and wall s per
scenario run without faults, with each fault, and their ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

FAULTS = {
    "noise": 0.01,
    "dropout": 0.1,
    "spikes": 0.05,
    "mixed_pixels": 0.5,
    "frozen": 1.0,
    "blackout": 1.0,
    "latency": 0.1,
    "odom_scale": 0.05,
    "slip": 0.05,
    "lag": 0.2,
    "rate_limit": 0.5,
    "glass": 0.1,
    "moving_obstacle": 0.2,
}
PAPER = [
    "straight-wall",
    "smooth-wall",
    "near-circle",
    "box",
    "office",
    "door-trap",
    "corridor-obstacles",
    "blocked-corridor",
]

# the measurement, run in the tree under test (its own imports)
PROBE = r"""
import json, sys, time
import numpy as np
try:
    from contourfollow import ContourFollower
    from contourfollow.controller.params import preset
except ImportError:
    from contourfollow.fast import FastContourFollower as ContourFollower
    from contourfollow.params import preset
from contourfollow import scenarios
from contourfollow.scenarios.runner import run
from contourfollow.sim.faults import FaultSet
from contourfollow.sim.grid import load_map
from contourfollow.sim.lidar import LidarParams
from contourfollow.sim.simulator import simulate_batch
from contourfollow.sim.autostart import auto_starts

what, faults, paper = sys.argv[1], json.loads(sys.argv[2]), json.loads(sys.argv[3])
out = {}
willow = scenarios.load("willow")
grid = load_map(willow.map_path)
params = preset("default").with_overrides(d_des_m=0.4, v_mps=0.3)
poses = auto_starts(grid, np.random.default_rng(0), 1000, 0.4, "right")
if what == "cast":
    lid = LidarParams()
    rng = np.random.default_rng(1)
    origins = np.array([[p.x_m, p.y_m] for p in poses[:200]])
    angles = lid.angle_min_rad + lid.angle_increment_rad * np.arange(lid.n_beams)
    heads = rng.uniform(-np.pi, np.pi, origins.shape[0])
    fan = angles[None, :] + heads[:, None]
    for threads, parallel in ((1, False), (2, True)):
        grid.cast(origins, fan, lid.range_max_m, parallel=parallel)
        t0, n = time.perf_counter(), 0
        while time.perf_counter() - t0 < 1.0:
            grid.cast(origins, fan, lid.range_max_m, parallel=parallel)
            n += origins.shape[0]
        out[f"willow_scans_per_s_{threads}_threads"] = n / (time.perf_counter() - t0)
elif what == "one":
    simulate_batch(grid, [ContourFollower(params)], poses[:1], duration_s=10.0, seed=0)
    t0 = time.perf_counter()
    simulate_batch(grid, [ContourFollower(params)], poses[1:2], duration_s=600.0, seed=0)
    out["single_robot_sim_s_per_wall_s"] = 600.0 / (time.perf_counter() - t0)
elif what == "batch":
    simulate_batch(grid, [ContourFollower(params) for _ in range(4)], poses[:4], duration_s=2.0, seed=0)
    t0 = time.perf_counter()
    simulate_batch(grid, [ContourFollower(params) for _ in poses], poses, duration_s=30.0, seed=0, parallel=True)
    out["batch_1000_robot_steps_per_s"] = 1000 * 300 / (time.perf_counter() - t0)
else:  # scenario runs: "runs:<fault or none>"
    fault = what.split(":", 1)[1]
    fs = None if fault == "none" else FaultSet.parse({fault: faults[fault]}, "side by side")
    for name in paper:  # warm-up (compilation, world caches)
        run(scenarios.load(name), 99, duration_s=5.0, faults=fs)
    t0 = time.perf_counter()
    for seed in (0, 1):
        for name in paper:
            run(scenarios.load(name), seed, faults=fs)
    out["wall_s_per_run"] = (time.perf_counter() - t0) / (2 * len(paper))
print(json.dumps(out))
"""


def measure(tree: Path, what: str) -> dict[str, float]:
    """One measurement in a fresh process on ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree / "src")}
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, what, json.dumps(FAULTS), json.dumps(PAPER)],
        env=env,
        capture_output=True,
        text=True,
        timeout=3600,
    )
    if proc.returncode != 0:
        raise SystemExit(f"side_by_side: {what} failed on {tree}: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--faults", default=",".join(FAULTS), help="faults to time (comma-separated)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    trees = {"old": args.old.resolve(), "new": args.new.resolve()}
    whats = ["cast", "one", "batch", "runs:none", *(f"runs:{f}" for f in args.faults.split(",") if f)]
    for tree in trees.values():
        measure(tree, "runs:none")  # fills numba's cache of that tree
    results: dict[str, dict[str, list[float]]] = {k: {} for k in trees}
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    for _ in range(args.repeats):
        for what in whats:
            for label, tree in trees.items():
                for key, value in measure(tree, what).items():
                    results[label].setdefault(f"{what} {key}", []).append(value)
    med = {label: {k: statistics.median(v) for k, v in r.items()} for label, r in results.items()}
    print(f"side by side, {started}, {args.repeats} repeats alternating old/new; medians")
    print(f"{'measure':60s} {'old':>12s} {'new':>12s} {'new/old':>8s}")
    for key in med["new"]:
        o, n = med["old"].get(key, float("nan")), med["new"][key]
        print(f"{key:60s} {o:12.4g} {n:12.4g} {n / o:8.3f}")
    base = {label: m["runs:none wall_s_per_run"] for label, m in med.items()}
    print("\nwall s per run with a fault / without faults (same tree):")
    for key in med["new"]:
        if key.startswith("runs:") and not key.startswith("runs:none"):
            name = key.split()[0][5:]
            print(f"  {name:16s} old {med['old'][key] / base['old']:6.2f}   new {med['new'][key] / base['new']:6.2f}")
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "started": started,
                    "trees": {k: str(v) for k, v in trees.items()},
                    "samples": results,
                    "medians": med,
                },
                indent=2,
            )
            + "\n"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
