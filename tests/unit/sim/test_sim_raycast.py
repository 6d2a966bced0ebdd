"""Ray casting: hand-computed geometry, and the fast (numba grid) kernels against the numpy reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.sim import raycast as rc
from contourfollow.sim.world import Circle, Segment, SegmentWorld, build_world


def _random_world(rng: np.random.Generator, m: int, size: float = 20.0) -> SegmentWorld:
    a = rng.uniform(0, size, (m, 2))
    ang = rng.uniform(0, 2 * np.pi, m)
    length = rng.uniform(0.1, 4.0, m)
    b = a + length[:, None] * np.column_stack((np.cos(ang), np.sin(ang)))
    return SegmentWorld(np.column_stack((a, b)))


def _same(a: np.ndarray, b: np.ndarray) -> float:
    assert np.array_equal(np.isinf(a), np.isinf(b))
    fin = np.isfinite(a)
    return float(np.abs(a[fin] - b[fin]).max()) if fin.any() else 0.0


def test_wall_at_known_distance() -> None:
    w = build_world([Segment((3.0, -10.0), (3.0, 10.0))])
    ang = np.deg2rad(np.array([[0.0, 30.0, 60.0, -45.0, 90.0, 180.0]]))
    r = w.cast(np.zeros((1, 2)), ang, 8.0)[0]
    np.testing.assert_allclose(r[:4], 3.0 / np.cos(ang[0, :4]), atol=1e-12)
    assert np.isinf(r[4:]).all()  # parallel and away from the wall
    # 60 deg hits at 6 m; with range_max 5 it is a miss
    assert np.isinf(w.cast(np.zeros((1, 2)), ang, 5.0)[0, 2])


def test_circle_hits_at_chord_distance() -> None:
    w = build_world([Circle((5.0, 0.0), 1.0)], chord_tol_m=1e-6)
    ang = np.array([[0.0, math.asin(0.5 / 5.0), math.pi / 2]])
    r = w.cast(np.zeros((1, 2)), ang, 8.0)[0]
    assert r[0] == pytest.approx(4.0, abs=2e-6)
    # offset ray: distance to the near intersection of a ray and a circle
    a = ang[0, 1]
    b = 5.0 * math.cos(a)
    expected = b - math.sqrt(b * b - (25.0 - 1.0))
    assert r[1] == pytest.approx(expected, abs=2e-5)
    assert math.isinf(r[2])


def test_origin_outside_grid_and_rays_missing_everything() -> None:
    w = build_world([Segment((0.0, 0.0), (1.0, 0.0))])
    o = np.array([[0.5, 5.0], [0.5, -5.0], [0.25, -30.0], [-30.0, 0.0]])
    ang = np.array([[-math.pi / 2, math.pi / 2], [math.pi / 2, 0.0], [math.pi / 2, -math.pi / 2], [0.0, math.pi]])
    r = w.cast(o, ang, 40.0)
    assert r[0, 0] == pytest.approx(5.0)
    assert math.isinf(r[0, 1])
    assert r[1, 0] == pytest.approx(5.0)
    assert math.isinf(r[1, 1])
    assert r[2, 0] == pytest.approx(30.0)  # origin far outside the grid
    assert math.isinf(r[2, 1])
    # a ray collinear with a segment does not hit it (zero-measure case, documented in cast_reference)
    assert np.isinf(r[3]).all()
    assert np.array_equal(np.isinf(rc.cast_reference(w.segments, o, ang, 40.0)), np.isinf(r))


def test_fast_matches_reference_on_random_worlds() -> None:
    rng = np.random.default_rng(7)
    for m in (1, 20, 200):
        w = _random_world(rng, m)
        o = rng.uniform(-3, 23, (40, 2))
        ang = rng.uniform(-np.pi, np.pi, (40, 181))
        fast = w.cast(o, ang, 8.0)
        ref = rc.cast_reference(w.segments, o, ang, 8.0)
        assert _same(fast, ref) <= 1e-9
        assert np.isfinite(fast).sum() > 0
        par = w.cast(o, ang, 8.0, parallel=True)
        assert _same(par, ref) <= 1e-9


def test_fast_matches_reference_on_axis_aligned_grid_lines() -> None:
    # Segments along grid-cell boundaries and rays through grid corners are the hard cases for grid traversal.
    segs = [[x, 0.0, x, 10.0] for x in range(0, 11, 2)] + [[0.0, y, 10.0, y] for y in range(0, 11, 2)]
    w = SegmentWorld(np.array(segs, float), cell_m=1.0)
    o = np.array([[1.0, 1.0], [0.5, 0.5], [3.0, 3.0], [5.0, 1.0]])
    ang = np.tile(np.deg2rad(np.arange(0, 360, 5.0)), (4, 1))
    assert _same(w.cast(o, ang, 20.0), rc.cast_reference(w.segments, o, ang, 20.0)) <= 1e-9


def test_clearance_and_side_distance_fast_match_reference() -> None:
    rng = np.random.default_rng(3)
    w = _random_world(rng, 150)
    p = rng.uniform(-10, 30, (400, 2))
    assert _same(w.clearance(p), rc.clearance_reference(w.segments, p)) <= 1e-12
    pose = np.column_stack((p, rng.uniform(-np.pi, np.pi, 400)))
    sign = rng.choice([-1.0, 1.0], 400)
    for max_m in (0.5, 3.0, 100.0):
        assert (
            _same(w.side_distance(pose, sign, max_m), rc.side_distance_reference(w.segments, pose, sign, max_m))
            <= 1e-12
        )


def test_grid_index_registers_diagonal_segment_only_in_crossed_cells() -> None:
    idx = rc.build_grid_index(np.array([[0.0, 0.0, 10.0, 10.0], [0.0, 10.0, 0.1, 10.0]]), cell_m=1.0)
    owners = np.bincount(idx.items, minlength=2)
    assert owners[0] < 40  # about 3 cells per diagonal step, far fewer than the 100+ of its bounding box
    assert owners[0] >= 10
