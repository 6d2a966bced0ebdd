"""The same wall seen through different scanner layouts gives the same estimate; no return is NaN, never a number."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers_wall import scan_of_lines

from contourfollow.controller import perception
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import preset
from contourfollow.types import Pose2D, Scan, Side, WallEstimate

DEG = math.pi / 180.0
D_TOL_M = 1e-3
ANGLE_TOL_RAD = 0.2 * DEG
NO_MOUNT = Pose2D(0.0, 0.0, 0.0)
MOUNT = Pose2D(0.12, -0.03, 0.0)

# (id, angle_min, increment, beams, mount)
LAYOUTS = [
    ("181x1deg", -math.pi / 2, DEG, 181, NO_MOUNT),
    ("360-720x0.5deg-from-0", 0.0, 0.5 * DEG, 720, NO_MOUNT),  # beam 0 straight ahead
    ("360-720x0.5deg-from-minus-pi", -math.pi, 0.5 * DEG, 720, NO_MOUNT),  # beam 0 behind
    ("270deg-0.25deg", -135 * DEG, 0.25 * DEG, 1081, NO_MOUNT),
    ("0.33deg-off-grid", -100.1 * DEG, 0.33 * DEG, 610, NO_MOUNT),  # no beam on a whole degree
    ("clockwise-181x1deg", math.pi / 2, -DEG, 181, NO_MOUNT),
    # A 180 deg scanner mounted 0.12 m ahead of the centre (the Pioneer's SICK sits like this) cannot see the
    # point straight beside the robot centre (alpha = 0 / 180): its -90 deg beam lands 0.12 m ahead of it.
    # The controller must still estimate the wall (e.g. from the line through the visible wall beams).
    ("181x1deg-mounted-off-centre", -math.pi / 2, DEG, 181, MOUNT),
    ("360-mounted-off-centre", 0.0, 0.5 * DEG, 720, MOUNT),
    ("270deg-mounted-off-centre", -135 * DEG, 0.25 * DEG, 1081, MOUNT),
]

# a wall y = 0 on the right (robot at y > 0) or on the left (y < 0), robot tilted by 7 deg towards +x+y
POSES = {"right": Pose2D(1.3, 0.47, 7 * DEG), "left": Pose2D(1.3, -0.53, -7 * DEG)}


def _estimate(side: str, angle_min: float, inc: float, n: int, mount: Pose2D) -> WallEstimate:
    params = preset("default").with_overrides(v_mps=0.2, d_des_m=0.5, side=side, laser_mount=mount)
    pose = POSES[side]
    ranges = scan_of_lines(pose, [(0.0, 1.0, 0.0)], angle_min + inc * np.arange(n), mount=mount)
    _, st = ContourFollower(params).step(Scan(ranges, angle_min, inc, 0.02, 8.0, 0.0), pose, 0.0)
    assert st.estimate is not None, f"no wall estimate ({st.mode.name}: {st.switch_reason})"
    return st.estimate


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize(("angle_min", "inc", "n", "mount"), [c[1:] for c in LAYOUTS], ids=[c[0] for c in LAYOUTS])
def test_same_wall_same_estimate(side: str, angle_min: float, inc: float, n: int, mount: Pose2D) -> None:
    ref = _estimate(side, -math.pi / 2, DEG, 181, NO_MOUNT)
    # the reference itself is right: true distance |y| and wall direction 0
    assert ref.d_wall_m == pytest.approx(abs(POSES[side].y_m), abs=1e-9)
    assert ref.theta_wall_rad == pytest.approx(0.0, abs=1e-9)
    est = _estimate(side, angle_min, inc, n, mount)
    assert abs(est.d_wall_m - ref.d_wall_m) < D_TOL_M
    assert abs(est.theta_wall_rad - ref.theta_wall_rad) < ANGLE_TOL_RAD
    assert abs(est.d_err_m - ref.d_err_m) < D_TOL_M
    assert abs(est.theta_err_rad - ref.theta_err_rad) < ANGLE_TOL_RAD


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan, 0.0, 0.01, 9.0, -1.0])
def test_no_return_is_nan_never_a_number(bad: float) -> None:
    """A beam with no return (inf, NaN, below range_min, above range_max, negative) gives NaN at its angle."""
    pose = POSES["right"]
    r = scan_of_lines(pose, [(0.0, 1.0, 0.0)], -math.pi / 2 + DEG * np.arange(181))
    r[0:4] = bad  # alphas 0..3 (and every neighbour chord that would need them)
    scan = Scan(r, -math.pi / 2, DEG, 0.02, 8.0, 0.0)
    pts = perception.points_of(scan, NO_MOUNT)
    assert np.isfinite(pts.xy_m).all()
    out = perception.sample_ranges_of(pts, np.array([0.0, 1.0, 2.0, 3.0, 5.0, 10.0]) * DEG)
    assert np.isnan(out[:4]).all(), out
    assert np.isfinite(out[4:]).all()
    np.testing.assert_allclose(out[4:], r[[5, 10]], rtol=1e-12)


def test_all_no_return_scan_gives_all_nan() -> None:
    for fill in (np.inf, np.nan, -np.inf):
        scan = Scan(np.full(181, fill), -math.pi / 2, DEG, 0.02, 8.0)
        out = perception.sample_ranges_of(perception.points_of(scan, NO_MOUNT), np.arange(181) * DEG)
        assert np.isnan(out).all()


def test_chord_between_off_grid_beams_is_exact_on_a_line() -> None:
    """Beams at 0.33 deg never hit the paper angles; the chord between neighbours recovers the range exactly."""
    pose = Pose2D(0.0, 0.5, 0.0)
    inc, amin = 0.33 * DEG, -100.1 * DEG
    r = scan_of_lines(pose, [(0.0, 1.0, 0.0)], amin + inc * np.arange(610))
    pts = perception.points_of(Scan(r, amin, inc, 0.02, 8.0), NO_MOUNT)
    alphas = perception.side_alphas_rad(Side.RIGHT, 15)
    np.testing.assert_allclose(perception.sample_ranges_of(pts, alphas), 0.5 / np.cos(alphas), rtol=1e-12)


def test_a_chord_bridges_two_missing_beams_and_no_more() -> None:
    """Missing beams are missing information: the chord between two returns spans up to two beams without a
    return (exact on a straight wall); across three it is no return."""
    pose = Pose2D(0.0, 0.5, 0.0)
    inc, amin = 0.5 * DEG, -100.25 * DEG  # beams at ... -90.25, -89.75 ...: alpha 0 needs a chord
    r = scan_of_lines(pose, [(0.0, 1.0, 0.0)], amin + inc * np.arange(400))
    i = int(round((-89.75 * DEG - amin) / inc))
    ranges = {}
    for missing in (1, 2, 3):
        cut = r.copy()
        cut[i : i + missing] = np.nan
        points = perception.points_of(Scan(cut, amin, inc, 0.02, 8.0), NO_MOUNT)
        ranges[missing] = float(perception.sample_ranges_of(points, np.array([0.0]))[0])
    assert ranges[1] == pytest.approx(0.5, abs=1e-12) and ranges[2] == pytest.approx(0.5, abs=1e-12)
    assert np.isnan(ranges[3])
