"""Robot model: exact unicycle integration, actuator limits, seeded odometry drift."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.sim.robot import (
    PERFECT_ODOMETRY,
    OdometryModel,
    RobotParams,
    advance_odometry,
    integrate_unicycle,
    limit_command,
)


def _euler(pose: np.ndarray, v: float, w: float, dt: float, n: int) -> np.ndarray:
    x, y, th = pose
    h = dt / n
    for _ in range(n):  # midpoint rule: second order, so 1e5 sub-steps are far below 1e-6 m
        thm = th + 0.5 * w * h
        x += v * h * math.cos(thm)
        y += v * h * math.sin(thm)
        th += w * h
    return np.array([x, y, math.atan2(math.sin(th), math.cos(th))])


@pytest.mark.parametrize("v, w", [(1.0, 0.0), (0.5, 1.3), (1.2, -5.2), (0.3, 1e-9), (-0.4, 0.7), (0.0, 2.0)])
def test_exact_integration_matches_fine_integration(v: float, w: float) -> None:
    p0 = np.array([0.3, -1.2, 2.9])
    exact = integrate_unicycle(p0[None], np.array([v]), np.array([w]), 0.5)[0]
    fine = _euler(p0, v, w, 0.5, 20000)
    assert np.abs(exact[:2] - fine[:2]).max() < 1e-6
    assert abs(math.remainder(exact[2] - fine[2], 2 * math.pi)) < 1e-9


def test_integration_is_exact_on_a_full_circle() -> None:
    p = integrate_unicycle(np.array([[1.0, 2.0, 0.5]]), np.array([0.7]), np.array([2 * math.pi]), 1.0)
    np.testing.assert_allclose(p[0], [1.0, 2.0, 0.5], atol=1e-12)


def test_limits_saturate_magnitude_and_rate() -> None:
    rp = RobotParams()
    v, w = limit_command(
        np.array([5.0, -5.0, 0.1]),
        np.array([10.0, -10.0, 0.0]),
        np.array([1.2, -1.2, 0.0]),
        np.array([5.2, -5.2, 0.0]),
        0.1,
        rp,
    )
    np.testing.assert_allclose(v, [1.2, -1.2, 0.05])  # last: rate limited 0.5 m/s^2 * 0.1 s
    np.testing.assert_allclose(w, [5.2, -5.2, 0.0])
    v, w = limit_command(np.array([1.0]), np.array([3.0]), np.array([0.0]), np.array([0.0]), 0.1, rp)
    assert v[0] == pytest.approx(0.05) and w[0] == pytest.approx(0.2)


def test_rate_limits_hold_over_a_random_command_sequence() -> None:
    rng = np.random.default_rng(0)
    rp = RobotParams()
    v = np.zeros(1)
    w = np.zeros(1)
    for _ in range(500):
        nv, nw = limit_command(rng.uniform(-3, 3, 1), rng.uniform(-9, 9, 1), v, w, 0.1, rp)
        assert abs(nv[0]) <= 1.2 and abs(nw[0]) <= 5.2
        assert abs(nv[0] - v[0]) <= 0.05 + 1e-12 and abs(nw[0] - w[0]) <= 0.2 + 1e-12
        v, w = nv, nw


def test_no_rate_limit_and_bad_requests() -> None:
    rp = RobotParams(accel_max_mps2=None, alpha_max_radps2=None)
    v, w = limit_command(np.array([1.0, np.nan]), np.array([-3.0, np.inf]), np.zeros(2), np.zeros(2), 0.1, rp)
    assert v.tolist() == [1.0, 0.0] and w.tolist() == [-3.0, 0.0]


def test_params_validate() -> None:
    with pytest.raises(InputError, match=r"v_max_mps of RobotParams must be > 0; got -1"):
        RobotParams(v_max_mps=-1)
    with pytest.raises(InputError, match="accel_max_mps2 of RobotParams must be > 0 or None"):
        RobotParams(accel_max_mps2=0.0)
    with pytest.raises(InputError, match="v_noise_frac of OdometryModel"):
        OdometryModel(v_noise_frac=-0.1)


def _drive(seed: int, model: OdometryModel = OdometryModel(), n: int = 200) -> np.ndarray:
    rng = np.random.default_rng(seed)
    p = np.zeros((1, 3))
    for _ in range(n):
        p = advance_odometry(p, np.array([0.5]), np.array([0.3]), 0.1, model, rng)
    return p[0]


def test_odometry_drift_is_seeded() -> None:
    truth = _drive(0, PERFECT_ODOMETRY)
    a, b, c = _drive(1), _drive(1), _drive(2)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-4
    assert 1e-4 < np.hypot(*(a - truth)[:2]) < 1.0  # drifts, but plausibly
    exact = integrate_unicycle(np.zeros((1, 3)), np.array([0.5]), np.array([0.3]), 20.0)[0]
    np.testing.assert_allclose(truth, exact, atol=1e-9)


def test_odometry_scale_error_is_systematic() -> None:
    p = _drive(0, OdometryModel(0.0, 0.0, v_scale=1.1, omega_scale=1.0), n=10)
    exact = integrate_unicycle(np.zeros((1, 3)), np.array([0.55]), np.array([0.3]), 1.0)[0]
    np.testing.assert_allclose(p, exact, atol=1e-12)


def test_per_robot_streams_match_single_generator_draws() -> None:
    g = [np.random.default_rng(s) for s in (4, 5)]
    p = advance_odometry(np.zeros((2, 3)), np.array([1.0, 1.0]), np.array([0.5, 0.5]), 0.1, OdometryModel(), g)
    q = advance_odometry(
        np.zeros((1, 3)), np.array([1.0]), np.array([0.5]), 0.1, OdometryModel(), [np.random.default_rng(5)]
    )
    np.testing.assert_array_equal(p[1], q[0])


def test_unicycle_step_is_the_exact_circle_arc() -> None:
    rng = np.random.default_rng(3)
    pose = rng.uniform(-5, 5, (200, 3))
    pose[:, 2] = rng.uniform(-np.pi, np.pi, 200)
    v, w = rng.uniform(-1.5, 1.5, 200), rng.uniform(-6, 6, 200)
    w[:3] = [0.0, 1e-12, -1e-300]  # straight and nearly straight arcs
    dt = 0.1
    got = integrate_unicycle(pose, v, w, dt)
    x, y, th = pose.T
    turn = np.abs(w) > 1e-6
    r = np.where(turn, v / np.where(turn, w, 1.0), 0.0)
    want_x = np.where(turn, x + r * (np.sin(th + w * dt) - np.sin(th)), x + v * dt * np.cos(th))
    want_y = np.where(turn, y - r * (np.cos(th + w * dt) - np.cos(th)), y + v * dt * np.sin(th))
    np.testing.assert_allclose(got[:, 0], want_x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], want_y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.cos(got[:, 2] - (th + w * dt)), 1.0, rtol=0, atol=1e-12)
    assert np.all((got[:, 2] > -np.pi) & (got[:, 2] <= np.pi))
    one = integrate_unicycle(pose[:1], 0.4, 0.2, 0.5)  # scalars broadcast over the poses
    assert one.shape == (1, 3) and np.array_equal(one[0], integrate_unicycle(pose[:1], [0.4], [0.2], 0.5)[0])


@pytest.mark.parametrize("robot", [RobotParams(), RobotParams(accel_max_mps2=None, alpha_max_radps2=None)])
def test_limiter_keeps_its_bounds_and_grants_what_it_can(robot: RobotParams) -> None:
    rng = np.random.default_rng(3)
    v, w = rng.uniform(-1.5, 1.5, 200), rng.uniform(-6, 6, 200)
    v[3:6] = [np.nan, np.inf, -np.inf]  # bad requests become 0
    prev = rng.uniform(-1, 1, (2, 200))
    dt = 0.1
    got_v, got_w = limit_command(v, w, prev[0], prev[1], dt, robot)
    assert got_v.shape == got_w.shape == (200,)
    req_v, req_w = np.nan_to_num(v, nan=0.0, posinf=0.0, neginf=0.0), w
    for got, req, p, top, rate in (
        (got_v, req_v, prev[0], robot.v_max_mps, robot.accel_max_mps2),
        (got_w, req_w, prev[1], robot.omega_max_radps, robot.alpha_max_radps2),
    ):
        assert np.all(np.abs(got) <= top)
        lo, hi = -top, top
        if rate is not None:
            assert np.all(np.abs(got - p) <= rate * dt + 1e-12)
            lo, hi = np.maximum(lo, p - rate * dt), np.minimum(hi, p + rate * dt)
        np.testing.assert_array_equal(got, np.clip(req, lo, hi))  # the nearest allowed value to the request
    v2, _ = limit_command(0.9, -3.0, np.zeros((2, 1)), 0.0, dt, robot)  # broadcast shapes
    assert v2.shape == (2, 1)
