"""Clearance, side distance, is_free and bounds of an occupancy grid on hand cases and against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.sim import gridcast
from contourfollow.sim.environment import Environment
from contourfollow.sim.grid import OccupancyGrid


def wall_grid() -> OccupancyGrid:
    """2 m x 2 m at 0.1 m; a wall at x in [1.5, 1.6] for y in [1.0, 2.0]; the map edge is an obstacle."""
    occ = np.zeros((20, 20), dtype=bool)
    occ[10:, 15] = True
    return OccupancyGrid(occ, 0.1)


def test_grid_is_an_environment() -> None:
    assert isinstance(wall_grid(), Environment)


def test_clearance_hand_cases() -> None:
    grid = wall_grid()
    pts = np.array(
        [
            [1.0, 1.5],  # 0.5 to the wall face x = 1.5
            [1.2, 0.7],  # the wall's lower corner (1.5, 1.0): hypot(0.3, 0.3); the bottom edge 0.7
            [1.55, 1.5],  # inside the wall
            [-0.1, 1.0],  # off the map
            [0.3, 0.9],
        ]
    )  # the left edge of the map
    assert grid.clearance(pts) == pytest.approx([0.5, math.hypot(0.3, 0.3), 0.0, 0.0, 0.3])
    assert grid.is_free(pts, 0.3).tolist() == [True, True, False, False, True]
    assert grid.bounds() == pytest.approx((0.0, 0.0, 2.0, 2.0))


def test_clearance_matches_brute_force() -> None:
    rng = np.random.default_rng(5)
    occ = rng.random((30, 40)) < 0.05
    grid = OccupancyGrid(occ, 0.1, origin_xy=(1.0, -2.0))
    pts = rng.uniform((1.0, -2.0), (5.0, 1.0), (400, 2))
    padded = np.ones((32, 42), dtype=bool)
    padded[1:-1, 1:-1] = occ
    rows, cols = np.nonzero(padded)
    u = (pts[:, 0] - 1.0) / 0.1 + 1.0
    v = (pts[:, 1] + 2.0) / 0.1 + 1.0
    brute = gridcast.square_distance_cells(u[:, None], v[:, None], cols[None, :], rows[None, :]).min(axis=1) * 0.1
    got = grid.clearance(pts)
    err = got - brute
    assert np.all(err >= -1e-12)  # never below the true clearance (the candidates are real occupied cells)
    assert np.mean(np.abs(err) < 1e-12) > 0.98 and np.max(err) < 0.05 * 0.1  # exact but for rare diagonal cases


def test_side_distance_hand_cases() -> None:
    grid = wall_grid()
    poses = np.array(
        [
            [1.0, 0.7, 0.0],  # heading +x: right is y <= 0.7 -> bottom edge 0.7
            [1.0, 0.7, 0.0],  # left: the wall corner (1.5, 1.0)
            [1.0, 1.2, math.pi / 2],  # heading +y: right is x >= 1 -> wall face 0.5
            [1.0, 1.2, math.pi / 2],  # left: the top edge y = 2 (0.8), nearer than the left edge (1.0)
            [1.2, 1.4, 0.0],
        ]
    )  # heading +x at the wall: the wall ahead is cut by the line
    signs = np.array([1, -1, 1, -1, 1])
    got = grid.side_distance(poses, signs, 3.0)
    assert got == pytest.approx([0.7, math.hypot(0.5, 0.3), 0.5, 0.8, 0.3])
    assert np.isinf(grid.side_distance(poses[:1], np.array([1]), 0.5)[0])
    assert grid.side_distance(poses[:1], 1, 0.71)[0] == pytest.approx(0.7)


def test_side_distance_matches_brute_force() -> None:
    rng = np.random.default_rng(9)
    occ = rng.random((30, 30)) < 0.03
    grid = OccupancyGrid(occ, 0.1)
    padded = np.ones((32, 32), dtype=bool)
    padded[1:-1, 1:-1] = occ
    rows, cols = np.nonzero(padded)
    # Brute force: sample every occupied square densely and keep the samples on the requested side.
    s = np.arange(21) / 20.0
    sx, sy = np.meshgrid(s, s)
    px = (cols[:, None] + sx.ravel()[None, :]).ravel()
    py = (rows[:, None] + sy.ravel()[None, :]).ravel()
    for _ in range(40):
        x, y, th = rng.uniform(0.2, 2.8), rng.uniform(0.2, 2.8), rng.uniform(-math.pi, math.pi)
        sign = rng.choice([-1, 1])
        u, v = x / 0.1 + 1.0, y / 0.1 + 1.0
        y_robot = -(px - u) * math.sin(th) + (py - v) * math.cos(th)
        keep = (y_robot <= 1e-9) if sign > 0 else (y_robot >= -1e-9)
        brute = np.hypot(px[keep] - u, py[keep] - v).min() * 0.1
        got = grid.side_distance(np.array([[x, y, th]]), np.array([sign]), 5.0)[0]
        assert got <= brute + 1e-9 and got == pytest.approx(brute, abs=0.1 / 20 * 1.5)


@pytest.mark.parametrize("density", [0.01, 0.1, 0.4])
def test_compiled_queries_equal_the_numpy_references(density: float) -> None:
    rng = np.random.default_rng(int(density * 1000))
    occ = rng.random((50, 60)) < density
    grid = OccupancyGrid(occ, 0.1, origin_xy=(-2.0, 1.0))
    pts = rng.uniform((-2.3, 0.7), (4.3, 6.3), (500, 2))  # some off the map
    th = rng.uniform(-math.pi, math.pi, 500)
    th[:4] = [0.0, math.pi / 2, math.pi, -math.pi / 2]  # dividing lines along the cell edges
    sign = rng.choice([-1.0, 1.0], 500)
    u, v = grid._to_cells(pts)
    ref_clear = gridcast.clearance_cells(grid._safe, grid._feat_r, grid._feat_c, u, v)
    fast_clear = gridcast.clearance_fast(grid._safe, grid._feat_r, grid._feat_c, u, v)
    assert np.array_equal(fast_clear, ref_clear)
    for max_cells in (40.0, 3.0):
        ref = np.array(
            [gridcast.side_distance_cells(grid._safe, u[i], v[i], th[i], sign[i], max_cells) for i in range(500)]
        )
        fast = gridcast.side_distance_fast(grid._safe, u, v, th, sign, max_cells)
        assert np.array_equal(fast, ref)  # the same formulas: identical, inf included
        assert 0.0 < np.isfinite(ref).mean() <= 1.0
    assert density > 0.2 or np.isinf(fast).any()  # sparse maps exercise the search-radius limit (max_cells 3)
