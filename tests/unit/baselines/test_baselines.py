"""The baselines and the controller registry: each follows a straight wall on either side (numbers), runs are
deterministic per seed, the two-beam geometry is right on both sides, parameters are validated."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers_wall import scan_of_lines

from contourfollow.controller.params import FollowerParams
from contourfollow.errors import InputError
from contourfollow.evaluation.baselines import _common, controller_names, make_controller, spec
from contourfollow.evaluation.baselines.pid import TwoBeamPID, TwoBeamPIDParams
from contourfollow.evaluation.baselines.state_machine import State, StateMachineFollower, StateMachineParams
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import run
from contourfollow.types import Mode, Pose2D, Scan, Side

ANGLES = -math.pi / 2 + np.radians(np.arange(181))
#: settled p95 every controller must reach in 90 s on the straight wall. Measured on seeds 0-3, both sides: the
#: paper's controller 4.6-6.7 mm, the baselines 1.4-6.7 mm (tuned defaults).
STRAIGHT_P95_M = 0.025


def _straight_wall(side: str):
    """The straight-wall scenario (wall y = 0) with the robot 0.3 m too far, 10 deg towards the wall."""
    sc = load("straight-wall")
    if side == "left":
        sc = dataclasses.replace(
            sc, start=Pose2D(0.0, -0.8, math.radians(10.0)), controller=dataclasses.replace(sc.controller, side="left")
        )
    return sc


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("name", controller_names())
def test_every_controller_follows_a_straight_wall(name: str, side: str) -> None:
    sc = _straight_wall(side)
    out = run(sc, 1, duration_s=90.0, controller=make_controller(name, sc.controller))
    m, r = out.metrics, out.result
    assert not m.collided
    assert m.side == side
    assert m.time_in_mode_s["wall_following"] >= 0.8 * m.duration_s
    assert m.distance_error_m.n >= 500  # settled for at least 50 of the 90 s
    assert m.distance_error_m.p95 < STRAIGHT_P95_M, m.distance_error_m
    # it got to d_des from 0.3 m too far and stays there: the last 10 s within 30 mm
    assert np.abs(r.true_distance_m[-100:] - sc.controller.d_des_m).max() < 0.03
    assert r.pose_true[-1, 0] > 0.8 * sc.controller.v_mps * 90.0  # and it went along the wall


@pytest.mark.parametrize("name", controller_names())
def test_same_seed_same_run(name: str) -> None:
    sc = load("box")
    a, b = (run(sc, 5, duration_s=25.0, controller=make_controller(name, sc.controller)).result for _ in range(2))
    np.testing.assert_array_equal(a.pose_true, b.pose_true)
    np.testing.assert_array_equal(a.omega_cmd_radps, b.omega_cmd_radps)
    np.testing.assert_array_equal(a.mode, b.mode)


@pytest.mark.parametrize("name", controller_names())
def test_reset_starts_a_new_run(name: str) -> None:
    ctrl = make_controller(name, FollowerParams(side="auto"))
    left = Scan(scan_of_lines(Pose2D(0, 0, 0), [(0.0, 1.0, 0.45)], ANGLES), -math.pi / 2, math.pi / 180, 0.02, 8.0)
    right = Scan(scan_of_lines(Pose2D(0, 0, 0), [(0.0, 1.0, -0.45)], ANGLES), -math.pi / 2, math.pi / 180, 0.02, 8.0)
    first = [ctrl.step(left, Pose2D(0.0, 0.0, 0.0), 0.1 * i) for i in range(5)]
    assert all(s.side is Side.LEFT for _, s in first)
    ctrl.reset()
    _, status = ctrl.step(right, Pose2D(0.0, 0.0, 0.0), 0.0)
    assert status.side is Side.RIGHT  # the side is chosen again after reset


@pytest.mark.parametrize("side", [Side.RIGHT, Side.LEFT])
@pytest.mark.parametrize("phi_deg", [-20.0, 0.0, 15.0])
def test_two_beam_estimate_matches_the_geometry(side: Side, phi_deg: float) -> None:
    """Robot 0.6 m from a wall, heading phi away from it: D = 0.6, theta~ = theta_wall - theta = -side_sign phi."""
    phi = math.radians(phi_deg)
    wall_y = -0.6 if side is Side.RIGHT else 0.6
    pose = Pose2D(0.0, 0.0, side.sign * phi)  # away from a right wall is a left turn
    scan = Scan(scan_of_lines(pose, [(0.0, 1.0, wall_y)], ANGLES), -math.pi / 2, math.pi / 180, 0.02, 8.0)
    pid = TwoBeamPID(TwoBeamPIDParams(d_des_m=0.5, side=side.value))
    cmd, status = pid.step(scan, pose, 0.0)
    est = status.estimate
    assert est.d_wall_m == pytest.approx(0.6, abs=1e-9)
    assert est.theta_err_rad == pytest.approx(-side.sign * phi, abs=1e-9)
    assert est.d_err_m == pytest.approx(-0.1, abs=1e-9)
    # too far and not turned towards it: the PID turns towards the wall
    if phi_deg >= 0.0:
        assert side.sign * cmd.omega_radps < 0.0


def test_pid_steps_the_speed_down_with_the_turn_demand() -> None:
    p = TwoBeamPIDParams(d_des_m=0.5, side="right", kp_radps_per_m=2.0, kd_rad_per_m=0.0, lookahead_m=0.2)
    speeds = []
    for d in (0.52, 0.8, 1.2):  # small, medium and large demands: |u| = 2 |e| vs 10/24 and 20/24 of 1 rad/s
        scan = Scan(scan_of_lines(Pose2D(0, 0, 0), [(0.0, 1.0, -d)], ANGLES), -math.pi / 2, math.pi / 180, 0.02, 8.0)
        speeds.append(TwoBeamPID(p).step(scan, Pose2D(0, 0, 0), 0.0)[0].v_mps)
    assert speeds == pytest.approx([p.v_mps, p.v_mps / 1.5, p.v_mps * 0.5 / 1.5])


def test_state_machine_rotates_in_an_inner_corner_and_arcs_round_an_open_one() -> None:
    p = StateMachineParams(d_des_m=0.5, side="right")
    sm = StateMachineFollower(p)
    along = scan_of_lines(Pose2D(0, 0, 0), [(0.0, 1.0, -0.5)], ANGLES)
    scan = Scan(along, -math.pi / 2, math.pi / 180, 0.02, 8.0)
    _, s = sm.step(scan, Pose2D(0, 0, 0), 0.0)
    assert sm.state is State.FOLLOW and s.mode is Mode.WALL_FOLLOWING
    front = p.d_des_m + p.front_margin_m - 0.02  # a wall ahead, just inside the blocking distance
    blocked = scan_of_lines(Pose2D(0, 0, 0), [(0.0, 1.0, -0.5), (1.0, 0.0, front)], ANGLES)
    cmd, s = sm.step(Scan(blocked, -math.pi / 2, math.pi / 180, 0.02, 8.0), Pose2D(0, 0, 0), 0.1)
    assert sm.state is State.CORNER and s.mode is Mode.REORIENTATION
    assert cmd.v_mps == 0.0 and cmd.omega_radps > 0.0  # on the spot, away from the right wall
    sm.reset()
    sm.step(scan, Pose2D(0, 0, 0), 0.0)
    open_end = np.where(np.arange(181) < 60, np.inf, along)  # nothing on the right any more
    cmd, s = sm.step(Scan(open_end, -math.pi / 2, math.pi / 180, 0.02, 8.0), Pose2D(0, 0, 0), 0.1)
    assert sm.state is State.ARC and s.mode is Mode.CIRCLE
    assert cmd.omega_radps == pytest.approx(-p.v_mps / p.d_des_m)  # the arc of radius R = d_des, to the right


def test_commands_are_clipped_to_the_limits_and_flagged() -> None:
    cmd, saturated = _common.clip(_common.Command(5.0, -7.0), FollowerParams().limits)
    assert (cmd.v_mps, cmd.omega_radps, saturated) == (0.5, -1.0, True)
    cmd, saturated = _common.clip(_common.Command(math.nan, math.inf), FollowerParams().limits)
    assert (cmd.v_mps, cmd.omega_radps, saturated) == (0.0, 0.0, True)


@pytest.mark.parametrize(
    ("cls", "field", "value", "allowed"),
    [
        (TwoBeamPIDParams, "kp_radps_per_m", -1.0, "> 0"),
        (TwoBeamPIDParams, "theta_deg", 95.0, "in (0, 90)"),
        (TwoBeamPIDParams, "speed_factors", (1.0, 0.5), "three numbers in (0, 1]"),
        (StateMachineParams, "found_margin_m", 0.5, "<= lost_margin_m"),
        (StateMachineParams, "side", "up", "'right', 'left' or 'auto'"),
        (StateMachineParams, "v_mps", 0.9, "<= limits.v_max_mps (0.5)"),
    ],
)
def test_parameters_are_validated(cls: type, field: str, value: object, allowed: str) -> None:
    with pytest.raises(InputError) as err:
        cls(**{field: value})
    assert str(err.value) == f"{field} of {cls.__name__} must be {allowed}; got {value!r}"


def test_registry_errors_suggest() -> None:
    with pytest.raises(InputError, match="did you mean 'pid-two-beam'"):
        spec("pid-two-bean")
    with pytest.raises(InputError, match="did you mean 'kp_radps_per_m'"):
        make_controller("pid-two-beam", FollowerParams(), kp_radps_per_mm=1.0)
    with pytest.raises(InputError, match="takes its parameters from the scenario"):
        make_controller("contour-follower", FollowerParams(), k1_per_m2=1.0)


def test_baselines_take_the_scenario_settings() -> None:
    base = FollowerParams(d_des_m=0.38, v_mps=0.15, side="left", dt_s=0.05)
    for name in controller_names():
        p = make_controller(name, base).params
        assert (p.d_des_m, p.v_mps, p.side, p.dt_s, p.limits) == (0.38, 0.15, "left", 0.05, base.limits)
