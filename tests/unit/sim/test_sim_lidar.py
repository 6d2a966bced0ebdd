"""Lidar model: geometry, REP-117 coding, noise statistics, mount offset."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.sim.lidar import LidarParams, endpoints_world, simulate_scan, simulate_scans
from contourfollow.sim.world import Segment, build_world
from contourfollow.types import Pose2D

WALL = build_world([Segment((2.0, -50.0), (2.0, 50.0))])


def test_defaults_are_the_papers_sick() -> None:
    p = LidarParams()
    a = p.beam_angles_rad()
    assert p.n_beams == 181 and a[0] == pytest.approx(-math.pi / 2) and a[-1] == pytest.approx(math.pi / 2)
    assert (p.range_min_m, p.range_max_m, p.sigma_m) == (0.02, 8.0, 0.01)


def test_noiseless_scan_of_a_wall() -> None:
    s = simulate_scan(WALL, Pose2D(0.0, 0.0, 0.0), LidarParams(sigma_m=0.0), None, stamp_s=1.5)
    a = s.angles_rad()
    expected = np.where(np.abs(2.0 / np.cos(a)) <= 8.0, 2.0 / np.cos(a), np.inf)
    expected[np.cos(a) <= 0] = np.inf
    np.testing.assert_allclose(s.ranges_m, expected, atol=1e-9)
    assert s.stamp_s == 1.5 and np.isposinf(s.ranges_m[0])  # beam along the wall: no return


def test_mount_offset_and_heading() -> None:
    lp = LidarParams(sigma_m=0.0, mount=Pose2D(0.5, 0.0, math.pi / 2))
    s = simulate_scan(WALL, Pose2D(0.0, 1.0, -math.pi / 2), lp, None)  # laser at (0, 0.5) looking +x
    assert s.ranges_m[90] == pytest.approx(2.0)


def test_noise_statistics_and_rep117() -> None:
    rng = np.random.default_rng(0)
    lp = LidarParams(sigma_m=0.05, range_min_m=0.02)
    poses = np.tile([0.0, 0.0, 0.0], (400, 1))
    r = simulate_scans(WALL, poses, lp, rng)
    err = r[:, 90] - 2.0
    assert abs(err.mean()) < 0.01 and err.std() == pytest.approx(0.05, rel=0.1)
    assert not np.any(r < 0) or np.all(r[r < 0] == -np.inf)
    # a wall closer than range_min reads -inf (too close), never a negative number
    near = build_world([Segment((0.01, -1.0), (0.01, 1.0))])
    rr = simulate_scans(near, poses[:50], lp, rng)
    assert np.all(rr[:, 90] == -np.inf)
    # beyond range_max: +inf
    far = build_world([Segment((8.5, -1.0), (8.5, 1.0))])
    assert np.all(np.isposinf(simulate_scans(far, poses[:5], lp, rng)[:, 90]))


def test_same_seed_same_scan() -> None:
    lp = LidarParams()
    a = simulate_scan(WALL, Pose2D(0, 0, 0.2), lp, np.random.default_rng(3)).ranges_m
    b = simulate_scan(WALL, Pose2D(0, 0, 0.2), lp, np.random.default_rng(3)).ranges_m
    np.testing.assert_array_equal(a, b)


def test_endpoints_lie_on_the_wall() -> None:
    lp = LidarParams(sigma_m=0.0)
    poses = np.array([[0.0, 0.0, 0.3], [1.0, 1.0, -0.2]])
    r = simulate_scans(WALL, poses, lp, None)
    pts = endpoints_world(r, poses, lp)
    assert pts.shape[0] == np.isfinite(r).sum() > 100
    np.testing.assert_allclose(pts[:, 0], 2.0, atol=1e-9)


def test_params_validate() -> None:
    with pytest.raises(InputError, match="range_max_m of LidarParams must be > range_min_m"):
        LidarParams(range_min_m=1.0, range_max_m=0.5)
    with pytest.raises(InputError, match="n_beams of LidarParams"):
        LidarParams(n_beams=0)
    with pytest.raises(InputError, match="rng of simulate_scans"):
        simulate_scans(WALL, np.zeros((1, 3)), LidarParams(), None)


def test_noise_and_rep117_coding_follow_the_rules() -> None:
    w = build_world([Segment((0.5, -5.0), (0.5, 5.0)), Segment((-3.0, -5.0), (-3.0, 5.0))])
    poses = np.array([[0.0, 0.0, 0.0], [0.49, 0.0, 1.0], [0.3, 1.0, 3.0]])
    params = LidarParams(range_min_m=0.05, range_max_m=3.0, sigma_m=0.03)
    got = simulate_scans(w, poses, params, [np.random.default_rng(s) for s in range(3)])
    # the true ranges (cast a little beyond range_max, no noise, no coding) and each robot's own k draws
    reach = params.range_max_m + 4 * params.sigma_m
    true = w.cast(poses[:, :2], poses[:, 2:3] + params.beam_angles_rad()[None, :], reach)
    z = np.stack([np.random.default_rng(s).standard_normal(params.n_beams) for s in range(3)])
    noisy = true + params.sigma_m * z
    close = (true < params.range_min_m) | (noisy < params.range_min_m)
    assert np.all(np.isneginf(got[close]))
    far = ~close & (noisy > params.range_max_m)
    assert np.all(np.isposinf(got[far]))
    rest = ~close & ~far
    np.testing.assert_array_equal(got[rest], noisy[rest])
    assert np.all((got[rest] >= params.range_min_m) & (got[rest] <= params.range_max_m))
    assert close.any() and far.any() and rest.any()
    quiet = simulate_scans(w, poses, dataclasses.replace(params, sigma_m=0.0), None)
    assert np.array_equal(np.isposinf(quiet), true > params.range_max_m)
