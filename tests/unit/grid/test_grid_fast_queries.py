"""The compiled grid clearance and side distance equal their numpy references exactly (same squares, same
formulas), on the shipped Willow map and on random rotated grids, for any search radius."""

from __future__ import annotations

import numpy as np
import pytest

from contourfollow.sim import gridcast
from contourfollow.sim.grid import OccupancyGrid, load_map, shipped_map


def _grids() -> list[OccupancyGrid]:
    rng = np.random.default_rng(1)
    return [
        load_map(shipped_map("willow")),
        OccupancyGrid(rng.random((60, 80)) < 0.08, 0.05, (0.5, -1.0), 0.3),
        OccupancyGrid(np.zeros((5, 7), bool), 0.2),
    ]


@pytest.mark.parametrize("which", [0, 1, 2])
def test_compiled_clearance_and_side_distance_equal_the_references(which: int) -> None:
    env = _grids()[which]
    rng = np.random.default_rng(which)
    lo, hi = np.array(env.bounds()[:2]), np.array(env.bounds()[2:])
    n = 600
    pts = rng.uniform(lo - 1.0, hi + 1.0, (n, 2))
    theta = rng.choice([0.0, np.pi / 2, -np.pi, *rng.uniform(-4.0, 4.0, 5)], n)
    sign = rng.choice([-1.0, 1.0], n)
    u, v = env._to_cells(pts)
    got = gridcast.clearance_fast(env._safe, env._feat_r, env._feat_c, u, v)
    assert np.array_equal(got, gridcast.clearance_cells(env._safe, env._feat_r, env._feat_c, u, v))
    for max_cells in (8.0 / env.resolution_m, 3.7, 0.0):
        got = gridcast.side_distance_fast(env._safe, u, v, theta, sign, max_cells)
        ref = [gridcast.side_distance_cells(env._safe, u[i], v[i], theta[i], sign[i], max_cells) for i in range(n)]
        assert np.array_equal(got, np.array(ref)), max_cells
        assert 0.0 < np.isfinite(got).mean() or max_cells == 0.0
