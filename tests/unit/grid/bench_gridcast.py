"""Scans per second of the grid ray casters on the Willow map (not a test; run it by hand).

.venv/bin/python tests/unit/grid/bench_gridcast.py [n_scans] [range_max_m]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from contourfollow.sim.grid import load_map, shipped_map


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 4000
    range_max_m = float(sys.argv[2]) if len(sys.argv) > 2 else 8.0
    grid = load_map(shipped_map("willow"))
    rng = np.random.default_rng(0)
    centres = grid.cell_centres().reshape(-1, 2)
    free = centres[grid.clearance(centres) > 0.3]
    origins = free[rng.integers(0, len(free), n)] + rng.uniform(-0.05, 0.05, (n, 2))
    angles = rng.uniform(-np.pi, np.pi, (n, 1)) + np.deg2rad(np.arange(-90, 91))[None, :]
    grid.cast(origins[:2], angles[:2], range_max_m)
    grid.cast(origins[:2], angles[:2], range_max_m, parallel=True)
    for label, kwargs in (("fast (numba, 1 thread)", {}), ("fast (numba, parallel)", {"parallel": True})):
        best = min(_timed(lambda: grid.cast(origins, angles, range_max_m, **kwargs)) for _ in range(7))
        print(f"{label:26s} {n / best:10.0f} scans/s  ({n} scans x 181 beams, range_max {range_max_m} m)")
    m = min(n, 500)
    best = min(_timed(lambda: grid.cast(origins[:m], angles[:m], range_max_m, exact=True)) for _ in range(3))
    print(f"{'exact (numpy DDA)':26s} {m / best:10.0f} scans/s  ({m} scans)")


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
