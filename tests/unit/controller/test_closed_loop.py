"""Closed loop on an ideal straight wall, without the simulator.

The wall is the line y = 0; scans are closed-form (helpers_wall.scan_of_lines, 181 beams x 1 deg), the robot is an
exact unicycle integrated with 10 substeps per 0.1 s control period, odometry is perfect.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers_wall import make_scan, scan_of_lines, unicycle

from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams, preset
from contourfollow.types import Mode, Pose2D

DEG = math.pi / 180.0
ANG181 = -math.pi / 2 + DEG * np.arange(181)
WALL = [(0.0, 1.0, 0.0)]  # y = 0
D_DES = 0.5
DT = 0.1
DURATION_S = 60.0
SETTLE_TOL_M = 0.005
# V is computed from the estimate on each step; it only rises by round-off-sized amounts (measured: <= 1e-6 per
# step in these runs, from the Euler discretisation of a continuous-time argument), never by a real amount.
V_TOL = 1e-5


def _params(side: str, small_guard: bool) -> FollowerParams:
    p = preset("default").with_overrides(v_mps=0.2, d_des_m=D_DES, side=side)
    if small_guard:
        # a robot that can start 0.2 m from the wall is smaller than the default footprint (0.25 m)
        p = p.with_overrides(
            guard=dataclasses.replace(p.guard, d_lat_m=0.15, d_front_min_m=0.15),
            protect=dataclasses.replace(p.protect, footprint_radius_m=0.1),
        )
    return p


def _run(params: FollowerParams, start: Pose2D) -> dict[str, np.ndarray]:
    f = ContourFollower(params)
    pose = start
    n = int(round(DURATION_S / DT))
    t_arr, err, omega, lyap, modes = (np.empty(n + 1) for _ in range(5))
    for k in range(n + 1):
        t = k * DT
        r = scan_of_lines(pose, WALL, ANG181)
        cmd, st = f.step(make_scan(r, -math.pi / 2, DEG, stamp_s=t), pose, t)
        t_arr[k], err[k], omega[k], lyap[k], modes[k] = (
            t,
            abs(abs(pose.y_m) - D_DES),
            cmd.omega_radps,
            st.lyapunov,
            int(st.mode),
        )
        assert cmd.v_mps >= 0.0 and math.isfinite(cmd.omega_radps)
        for _ in range(10):
            pose = unicycle(pose, cmd.v_mps, cmd.omega_radps, DT / 10)
    return {"t": t_arr, "err": err, "omega": omega, "V": lyap, "mode": modes}


# (id, side, start pose, needs the small-robot guard zone)
CASES = [
    ("right-too-far", "right", Pose2D(0.0, 0.8, 0.0), False),
    # 0.3 m too close puts the robot centre 0.2 m from the wall: inside the default guard zone (d_lat 0.28 m,
    # sized for a 0.25 m-radius robot, which would already touch the wall there). Model a small robot instead.
    ("right-too-close", "right", Pose2D(0.0, 0.2, 0.0), True),
    ("right-45-away", "right", Pose2D(0.0, 0.5, math.pi / 4), False),
    ("right-45-towards", "right", Pose2D(0.0, 0.5, -math.pi / 4), False),
    ("left-too-far", "left", Pose2D(0.0, -0.8, 0.0), False),
    ("left-too-close", "left", Pose2D(0.0, -0.2, 0.0), True),
    ("left-45-towards", "left", Pose2D(0.0, -0.5, math.pi / 4), False),
    ("left-45-away", "left", Pose2D(0.0, -0.5, -math.pi / 4), False),
]


@pytest.mark.parametrize(("side", "start", "small_guard"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_converges_bounded_and_lyapunov_non_increasing(side: str, start: Pose2D, small_guard: bool) -> None:
    params = _params(side, small_guard)
    run = _run(params, start)
    err, t = run["err"], run["t"]

    # the distance error falls below 5 mm within 60 s and stays there
    outside = np.flatnonzero(err >= SETTLE_TOL_M)
    assert outside.size == 0 or outside[-1] < err.size - 1, f"never settled: final error {err[-1]:.4f} m"
    settle_t = t[outside[-1] + 1] if outside.size else 0.0
    assert settle_t < DURATION_S - 5.0, f"settled only at {settle_t:.1f} s"
    assert err[-50:].max() < SETTLE_TOL_M
    # and the robot ends up following, not re-orienting or circling
    assert (run["mode"][-100:] == int(Mode.WALL_FOLLOWING)).all()

    # |omega| never exceeds omega_max
    assert np.abs(run["omega"]).max() <= params.limits.omega_max_radps

    # V does not increase (beyond round-off, see V_TOL)
    V = run["V"]
    assert np.isfinite(V).all()
    rises = np.diff(V)
    assert rises.max() <= V_TOL, f"V rose by {rises.max():.3g} at t = {t[1 + int(np.argmax(rises))]:.1f} s"
    assert V[-1] < 1e-3 * V[0]


def test_too_far_start_really_starts_away() -> None:
    """Guard against a vacuous loop: the first steps do see the 0.3 m error and turn towards the wall."""
    params = _params("right", False)
    f = ContourFollower(params)
    pose = Pose2D(0.0, 0.8, 0.0)
    cmd, st = f.step(make_scan(scan_of_lines(pose, WALL, ANG181), -math.pi / 2, DEG), pose, 0.0)
    assert st.estimate is not None
    assert st.estimate.d_err_m == pytest.approx(-0.3, abs=1e-9)
    assert cmd.omega_radps < 0.0  # right wall, too far: turn right (clockwise)


@pytest.mark.parametrize(("side", "start"), [("right", Pose2D(0.0, 0.27, 0.0)), ("left", Pose2D(0.0, -0.27, 0.0))])
def test_parallel_inside_the_lateral_guard_zone_does_not_deadlock(side: str, start: Pose2D) -> None:
    """Parallel to the wall, 0.27 m from it (2 cm clearance for the 0.25 m robot the default zone is sized for).

    The wall is inside the zone's lateral band (d_lat 0.28 m); its nearest point in the zone is almost straight
    beside the robot (bearing ~ -+90 deg), so theta_d = theta_impact +- 90 deg is the current heading. Re-orienting
    (v = 0) to the heading it already has cannot clear the zone: the robot must not stay there for ever.
    """
    params = _params(side, small_guard=False)
    run = _run(params, start)
    moving = np.abs(run["omega"]) > 1e-6
    assert moving.any(), "stuck: zero command for 60 s"
    assert run["mode"][-1] == int(Mode.WALL_FOLLOWING), Mode(int(run["mode"][-1])).name
