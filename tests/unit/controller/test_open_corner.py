"""Losses of the wall at open corners: the fused distance jumps, or the scan shows the contour nearer than the line.

Going past a recess 0.9 m wide and 0.25 m deep (the office scenario), the robot re-orients at the recess's far
side and then sees the wall beyond it at a grazing angle: d_000 moves smoothly and the loss statistic stays low,
but the line distance jumps by 0.15-0.2 m in one step. Treated as a wall estimate, that jump turned the robot away
and left it ~0.1 m too far from the wall for 10-20 s (the measured cause of the office p95 of 74-118 mm); treated
as a loss of the wall, the circle performer brings it back.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from contourfollow.controller import state as L
from contourfollow.controller import supervisor
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams
from contourfollow.sim.simulator import simulate
from contourfollow.sim.world import world_from_dict
from contourfollow.types import Mode, Pose2D, Scan

BOTH = [ContourFollower]  # (one controller; the parametrisation names it in the test ids)
RECESS = [[5.0, 5.0], [2.9, 5.0], [2.9, 5.25], [2.0, 5.25], [2.0, 5.0], [-2.0, 5.0]]


def _error_after_recess(seed: int) -> float:
    world = world_from_dict({"obstacles": [{"type": "polyline", "points": RECESS}]}, "recess")
    params = FollowerParams(d_des_m=0.38, v_mps=0.15, side="right")
    r = simulate(world, ContourFollower(params), Pose2D(4.0, 4.62, np.pi), duration_s=40.0, seed=seed)
    assert not r.collided
    after = (r.pose_true[:, 0] < 1.2) & (r.mode == int(Mode.WALL_FOLLOWING))
    assert after.sum() > 150  # it got past the recess and follows the wall beyond it
    return float(np.max(np.abs(r.true_distance_m[after] - 0.38)))


def test_wall_beyond_a_recess_is_rejoined_at_the_set_distance():
    worst = [_error_after_recess(seed) for seed in range(6)]
    # measured: mean 0.038 m with the jump rule, 0.090 m without it (wall law d_s 0.063 m); with d_s 0.105 m the
    # worst errors of the six seeds are 0.029, 0.053, 0.007, 0.083, 0.030, 0.012 m (mean 0.036)
    assert np.mean(worst) < 0.055, worst
    assert max(worst) < 0.09, worst  # every seed below the mean without the rule


def _wall_scan(d_m: float, near_m: float | None) -> Scan:
    """A wall parallel to the robot on its right at ``d_m``; with ``near_m``, beams 25-34 (55-65 deg to the right
    of straight ahead) end at ``near_m`` instead: something on the followed side nearer than the wall line."""
    a = -math.pi / 2 + np.radians(np.arange(181))
    ranges = np.full(181, np.inf)
    right = a < -0.2
    ranges[right] = d_m / np.sin(-a[right])
    ranges[ranges > 8.0] = np.inf
    if near_m is not None:
        ranges[25:35] = near_m
    return Scan(ranges, -math.pi / 2, math.radians(1.0), 0.02, 8.0)


@pytest.mark.parametrize("make", BOTH)
@pytest.mark.parametrize(
    ("near_m", "nearer_m", "lost"),
    [(0.55, 0.1, True), (0.585, 0.1, True), (0.62, 0.1, False), (0.585, 0.13, False), (0.55, 0.13, True)],
)
def test_a_point_nearer_than_the_wall_line_is_a_loss_of_the_wall(
    make, near_m: float, nearer_m: float, lost: bool
) -> None:
    # the line at 0.7 m runs on past an open corner, or something stands off the wall: more than loss.nearer_m
    # (0.1 m) nearer than the line, the wall is taken as lost and the circle goes round the nearer contour; with
    # nearer_m 0.13 (for coarse maps) a return 0.115 m nearer is a step of the wall's staircase, not a corner
    p = FollowerParams(d_des_m=0.4, v_mps=0.3, side="right")
    ctrl = make(dataclasses.replace(p, loss=dataclasses.replace(p.loss, nearer_m=nearer_m)))
    for k in range(5):
        _, status = ctrl.step(_wall_scan(0.7, None), Pose2D(0.03 * k, 0.0, 0.0), 0.1 * k)
        assert status.mode is Mode.WALL_FOLLOWING
        assert status.estimate.d_wall_m == pytest.approx(0.7, abs=1e-6)
    _, status = ctrl.step(_wall_scan(0.7, near_m), Pose2D(0.15, 0.0, 0.0), 0.5)
    assert status.mode is Mode.WALL_FOLLOWING  # one point, one scan: not yet evidence enough
    _, status = ctrl.step(_wall_scan(0.7, near_m), Pose2D(0.18, 0.0, 0.0), 0.6)
    assert (status.mode is Mode.CIRCLE) is lost, status.switch_reason
    if lost:
        assert status.switch_reason == "wall lost: performing the circle"


def test_the_wall_found_again_starts_the_filter_at_its_own_angle() -> None:
    # In the circle the filter's rate follows the circle's turn (up to 0.4 rad/s round 0.38 m at 0.15 m/s). The
    # wall found again is a new wall: its angles must not be bent by that rate's curvature (0.3-1.2 rad across
    # the beams at 0.4 rad/s, which started the filter 0.6 rad off and left the robot 0.1 m out for 10 s:
    # corridor-obstacles seed 6); here 0.1 rad/s, which the wall found again still accepts
    params = FollowerParams(d_des_m=0.4, v_mps=0.15, side="right")
    ctrl = ContourFollower(params)
    for k in range(5):
        ctrl.step(_wall_scan(0.4, None), Pose2D(0.015 * k, 0.0, 0.0), 0.1 * k)
    sf, si = ctrl._bank.sf[ctrl._row], ctrl._bank.si[ctrl._row]  # the controller's state row
    supervisor.set_state(sf, si, L.CIRCLE, -2.0, L.W_WALL_LOST, 0, 0.0, np.nan, 0.0, False)
    sf[L.S_KF_RATE] = -0.1
    _, status = ctrl.step(_wall_scan(0.4, None), Pose2D(0.075, 0.0, 0.0), 0.5)
    assert status.mode is Mode.WALL_FOLLOWING and status.switch_reason.startswith("wall found again")
    assert abs(status.estimate.theta_wall_rad) < 1e-9  # the wall runs along x (bent by the rate: 0.067 rad)
    assert status.estimate.theta_wall_rate_radps == 0.0


@pytest.mark.parametrize("make", BOTH)
def test_a_wall_drifting_out_past_one_and_a_half_d_des_is_lost(make) -> None:
    # Rounding an open corner that the 180 deg laser no longer sees (it is behind the robot), the perpendicular
    # beam slides onto the next face and the fused distance grows smoothly, 0.03 m a scan (below jump_m): on a
    # real map (nav2 depot) 0.41 -> 0.75 m in 2 s, the robot turning on a 1 m radius, 0.3 m out for 3-5 s. Past
    # drift_factor (1.5) d_des the wall is lost, and the circle goes round the corner at d_des.
    ctrl = make(FollowerParams(d_des_m=0.4, v_mps=0.3, side="right"))
    modes = []
    for k, d in enumerate(np.arange(0.40, 0.70, 0.03)):
        _, status = ctrl.step(_wall_scan(float(d), None), Pose2D(0.03 * k, 0.0, 0.0), 0.1 * k)
        modes.append((round(float(d), 2), status.mode))
    first_lost = next(d for d, m in modes if m is not Mode.WALL_FOLLOWING)
    assert first_lost == 0.61, modes  # the first scan beyond 0.6 m
    assert all(m is Mode.WALL_FOLLOWING for d, m in modes if d < 0.6), modes


@pytest.mark.parametrize("make", BOTH)
def test_a_wall_already_beyond_the_drift_limit_is_followed_in(make) -> None:
    # the rule is a crossing: a robot that starts 0.7 m from the wall (d_des 0.4) follows it in, as the wall law
    # does from anywhere within max_distance_factor d_des
    ctrl = make(FollowerParams(d_des_m=0.4, v_mps=0.3, side="right"))
    for k, d in enumerate(np.arange(0.70, 0.60, -0.01)):
        _, status = ctrl.step(_wall_scan(float(d), None), Pose2D(0.03 * k, 0.0, 0.0), 0.1 * k)
        assert status.mode is Mode.WALL_FOLLOWING, (d, status.switch_reason)
