"""Grid ray casting: known distances on a hand-made map, the exact DDA against dense sampling, fast vs exact."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gridmaps import shared_map

from contourfollow.sim import gridcast
from contourfollow.sim.grid import OccupancyGrid, load_map, shipped_map


def wall_grid() -> OccupancyGrid:
    """2 m x 2 m at 0.1 m; a wall at x in [1.5, 1.6] for y in [1.0, 2.0]; the map edge is an obstacle."""
    occ = np.zeros((20, 20), dtype=bool)
    occ[10:, 15] = True
    return OccupancyGrid(occ, 0.1)


def test_known_distances_on_hand_map() -> None:
    grid = wall_grid()
    o = np.array([[0.55, 1.05]])
    angles = np.array([[0.0, math.pi, math.pi / 2, -math.pi / 2, math.pi / 4]])
    r = grid.cast(o, angles, 5.0)
    # wall face at x = 1.5; left edge x = 0; top edge y = 2; bottom edge y = 0; 45 deg: the top edge at y = 2.
    assert r[0] == pytest.approx([0.95, 0.55, 0.95, 1.05, 0.95 * math.sqrt(2)])
    assert np.array_equal(grid.cast(o, angles, 5.0, exact=True), r)
    assert np.isinf(grid.cast(o, np.array([[0.0]]), 0.9)[0, 0])  # beyond range_max
    assert grid.cast(o, np.array([[0.0]]), 0.951)[0, 0] == pytest.approx(0.95)
    inside_and_off = grid.cast(np.array([[1.55, 1.5], [-0.3, 1.0]]), np.zeros((2, 3)), 5.0)
    assert np.all(inside_and_off == 0.0)
    # Under the wall (y < 1) the ray passes to the right edge at x = 2.
    assert grid.cast(np.array([[0.55, 0.5]]), np.array([[0.0]]), 5.0)[0, 0] == pytest.approx(1.45)


def _dense_march(grid: OccupancyGrid, o: np.ndarray, a: float, rmax: float, step: float = 1e-4) -> float:
    """Independent check: sample the ray finely and report the first sample inside an obstacle."""
    t = np.arange(0.0, rmax, step)
    p = o[None, :] + t[:, None] * np.array([math.cos(a), math.sin(a)])[None, :]
    h, w = grid.shape
    j = np.floor(p[:, 0] / grid.resolution_m).astype(int)
    i = np.floor(p[:, 1] / grid.resolution_m).astype(int)
    off = (i < 0) | (i >= h) | (j < 0) | (j >= w)
    blocked = off | grid.occupied[np.clip(i, 0, h - 1), np.clip(j, 0, w - 1)]
    k = np.flatnonzero(blocked)
    return float(t[k[0]]) if k.size else math.inf


def test_exact_walk_matches_dense_sampling_on_random_map() -> None:
    rng = np.random.default_rng(7)
    occ = rng.random((40, 50)) < 0.08
    grid = OccupancyGrid(occ, 0.1)
    free = np.argwhere(~occ)
    pick = free[rng.choice(len(free), 30, replace=False)]
    origins = (pick[:, ::-1] + rng.uniform(0.05, 0.95, (30, 2))) * 0.1
    angles = rng.uniform(-math.pi, math.pi, (30, 12))
    exact = grid.cast(origins, angles, 3.0, exact=True)
    dense = np.array([[_dense_march(grid, origins[i], angles[i, j], 3.0) for j in range(12)] for i in range(30)])
    both = np.isfinite(exact) & np.isfinite(dense)
    assert np.mean(np.isfinite(exact) != np.isfinite(dense)) < 0.01  # only hits within a sample step of 3 m
    assert np.max(np.abs(exact[both] - dense[both])) <= 1.5e-4  # the sampling step


@pytest.mark.parametrize("density", [0.02, 0.15, 0.4])
def test_fast_equals_exact_on_random_maps(density: float) -> None:
    rng = np.random.default_rng(int(density * 100))
    occ = rng.random((60, 70)) < density
    grid = OccupancyGrid(occ, 0.05, origin_xy=(-1.0, 2.0))
    origins = rng.uniform((-1.2, 1.8), (2.7, 5.2), (200, 2))  # some off the map
    angles = rng.uniform(-math.pi, math.pi, (200, 31))
    angles[:, :4] = [0.0, math.pi / 2, math.pi, -math.pi / 2]  # axis-aligned rays
    exact = grid.cast(origins, angles, 2.5, exact=True)
    fast = grid.cast(origins, angles, 2.5)
    assert np.array_equal(np.isinf(exact), np.isinf(fast))
    finite = np.isfinite(exact)
    assert np.max(np.abs(exact[finite] - fast[finite]), initial=0.0) < 1e-9
    assert np.array_equal(grid.cast(origins, angles, 2.5, parallel=True), fast)


@pytest.mark.parametrize(("folder", "name"), [("willow", "willow-2010-02-18-0.10.yaml"), ("aces", "aces.yaml")])
def test_fast_equals_exact_on_real_maps(folder: str, name: str) -> None:
    grid = load_map(shared_map(folder, name))
    rng = np.random.default_rng(3)
    centres = grid.cell_centres().reshape(-1, 2)
    free = centres[grid.clearance(centres) > 0.3]
    origins = free[rng.choice(len(free), 200, replace=False)] + rng.uniform(-0.02, 0.02, (200, 2))
    angles = rng.uniform(-math.pi, math.pi, (200, 1)) + np.deg2rad(np.arange(-90, 91))[None, :]
    exact = grid.cast(origins, angles, 8.0, exact=True)
    fast = grid.cast(origins, angles, 8.0)
    assert np.array_equal(np.isinf(exact), np.isinf(fast))
    finite = np.isfinite(exact)
    diff = np.abs(exact[finite] - fast[finite])
    assert np.median(diff) < grid.resolution_m and diff.max() < 1e-9  # identical up to rounding
    assert 0.5 < np.median(exact[finite]) < 8.0


def test_cast_fan_is_the_cast_along_each_heading_plus_the_beams() -> None:
    grid = load_map(shipped_map("willow"))
    rng = np.random.default_rng(5)
    centres = grid.cell_centres().reshape(-1, 2)
    free = centres[grid.clearance(centres) > 0.3]
    origins = free[rng.choice(len(free), 2000, replace=False)]
    headings, beams = rng.uniform(-math.pi, math.pi, 2000), np.deg2rad(np.arange(-90, 91))
    by_angle = grid.cast(origins, headings[:, None] + beams[None, :], 8.0)
    fan = grid.cast_fan(origins, headings, beams, 8.0)
    assert fan.shape == (2000, 181) and np.array_equal(np.isinf(by_angle), np.isinf(fan))
    finite = np.isfinite(fan)
    diff = np.abs(by_angle[finite] - fan[finite])
    # the rotated unit vectors are within an ulp or two of cos/sin of the sum: the same rays, save one that grazes
    # a cell corner now and then and enters the next cell instead
    assert np.mean(diff < 1e-9) > 0.9999 and diff.max() < 1.5 * grid.resolution_m
    assert 1.0 < np.median(fan[finite]) < 8.0


@pytest.mark.parametrize("increment_deg", [0.25, 1.0, 7.0, 45.0])
def test_scans_of_consecutive_beams_equal_the_exact_walk(increment_deg: float) -> None:
    # The fast caster marches packets of neighbouring beams together before each goes on alone: fine and coarse
    # layouts (45 deg: a packet of 8 points every way), origins close to walls and in the open.
    rng = np.random.default_rng(int(increment_deg * 4))
    occ = rng.random((80, 90)) < 0.01
    occ[30:50, 40] = occ[20, 10:70] = True
    grid = OccupancyGrid(occ, 0.1)
    centres = grid.cell_centres().reshape(-1, 2)
    clear = grid.clearance(centres)
    origins = np.vstack((centres[(clear > 0.0) & (clear < 0.3)][:100], centres[clear > 1.0][:100]))
    origins += rng.uniform(-0.04, 0.04, origins.shape)
    n_beams = min(361, int(round(360 / increment_deg)))
    angles = rng.uniform(-math.pi, math.pi, (origins.shape[0], 1)) + np.deg2rad(increment_deg * np.arange(n_beams))
    exact = grid.cast(origins, angles, 6.0, exact=True)
    fast = grid.cast(origins, angles, 6.0)
    assert np.array_equal(np.isinf(exact), np.isinf(fast))
    finite = np.isfinite(exact)
    assert np.max(np.abs(exact[finite] - fast[finite])) < 1e-9
    assert 0.2 < finite.mean() < 1.0


def test_rays_along_cell_edges_terminate_and_equal_the_exact_walk() -> None:
    # Regression: from (17.45, 55.7) on Willow, an origin on a cell edge, the ray at -pi (sin = -1.2e-16) once
    # looped for ever: a jump landed by rounding in the row above the edge and the DDA stepped back to t = 0.
    grid = load_map(shipped_map("willow"))
    rng = np.random.default_rng(8)
    edge = np.round(rng.uniform((6.0, 28.0), (50.0, 58.0), (300, 2)), 1)  # multiples of the 0.1 m cell
    origins = np.vstack(([[17.45, 55.7]], edge[grid.clearance(edge) > 0.3]))
    axes = np.array([-math.pi, math.pi, -math.pi / 2, math.pi / 2, 0.0, 3 * math.pi / 2, 1e-17, -1e-17])
    angles = np.broadcast_to(axes, (origins.shape[0], axes.size))
    exact = grid.cast(origins, angles, 8.0, exact=True)
    fast = grid.cast(origins, angles, 8.0)
    assert np.array_equal(np.isinf(exact), np.isinf(fast))
    finite = np.isfinite(exact)
    assert np.max(np.abs(exact[finite] - fast[finite])) < 1e-9
    assert finite.mean() > 0.5


def test_feature_transform_matches_reference() -> None:
    rng = np.random.default_rng(11)
    for density in (0.001, 0.05, 0.5):
        occ = rng.random((37, 53)) < density
        occ[0, 0] = True
        d2, fr, fc = gridcast.feature_transform(occ)
        d2_ref, _, _ = gridcast.feature_transform_reference(occ)
        assert np.array_equal(d2, d2_ref)
        rows, cols = np.indices(occ.shape)
        assert np.all(occ[fr, fc]) and np.array_equal((rows - fr) ** 2 + (cols - fc) ** 2, d2)


def test_distance_transform_in_metres() -> None:
    grid = wall_grid()
    # Cell (10, 10) centre (1.05, 1.05): nearest occupied centre is the wall cell (10, 15) at 0.5 m.
    assert grid.distance_m[10, 10] == pytest.approx(0.5)
    # Cell (0, 0): the outside of the map counts, one cell away.
    assert grid.distance_m[0, 0] == pytest.approx(0.1)
    assert grid.distance_m[15, 15] == 0.0
