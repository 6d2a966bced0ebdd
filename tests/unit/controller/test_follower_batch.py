"""The simulator steps ContourFollower from arrays (``array_batch``) and records the same RunResult as when it steps
the same controller one Scan object at a time through ``step()`` (a wrapper that has no array API)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers_controller import Recorder, replay_differences

from contourfollow.controller.follower import ContourFollower
from contourfollow.scenarios import build_dataclass, load
from contourfollow.scenarios.runner import build_env, controller_params, pick_start
from contourfollow.sim import (
    LidarParams,
    OdometryModel,
    RobotParams,
    RunResult,
    simulate,
    simulate_batch,
    simulate_scan,
)
from contourfollow.types import Pose2D

ANGLES = {"theta_wall_rad", "theta_err_rad"}


def assert_same_run(a: RunResult, b: RunResult, tol: float = 1e-9) -> None:
    """Every recorded array equal (discrete ones exactly, numbers within tol; angles modulo 2 pi)."""
    for f in dataclasses.fields(RunResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "metadata":
            continue
        if isinstance(y, np.ndarray) and y.dtype.kind == "f":
            assert x.shape == y.shape, f.name
            assert np.array_equal(np.isnan(x), np.isnan(y)), f.name
            d = np.abs(np.nan_to_num(x - y))
            if f.name in ANGLES:
                d = np.minimum(d, 2 * math.pi - d)
            assert d.max(initial=0.0) <= tol, (f.name, d.max())
        elif isinstance(y, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        elif isinstance(y, float) and math.isnan(y):
            assert math.isnan(x), f.name
        else:
            assert x == y, f.name


def _setup(name: str, seed: int):
    sc = load(name)
    params = controller_params(sc)
    env = build_env(sc)
    robot = build_dataclass(RobotParams, sc.robot, "robot")
    lidar = build_dataclass(LidarParams, sc.lidar, "lidar")
    odom = build_dataclass(OdometryModel, sc.odometry, "odometry")
    start = pick_start(sc, env, params, robot, seed, None)
    return params, env, dict(robot=robot, lidar=lidar, odometry=odom, dt_s=params.dt_s), start


@pytest.mark.parametrize(("name", "duration_s"), [("straight-wall", 30.0), ("box", 45.0)])
def test_same_seed_same_run_result_from_arrays_or_from_scans(name: str, duration_s: float) -> None:
    params, env, kw, start = _setup(name, 3)
    ref = simulate(env, Recorder(ContourFollower(params)), start, duration_s=duration_s, seed=3, **kw)
    fast = simulate(env, ContourFollower(params), start, duration_s=duration_s, seed=3, **kw)
    assert_same_run(fast, ref)
    if name == "box":  # the run went round corners: switches happened and were recorded alike
        assert len(ref.switch_reason) >= 4


def test_batch_from_arrays_equals_the_batch_stepped_scan_by_scan_threads_or_not() -> None:
    params, env, kw, start = _setup("box", 0)
    starts = [
        start,
        dataclasses.replace(start, x_m=start.x_m + 0.3),
        dataclasses.replace(start, theta_rad=start.theta_rad + 0.4),
    ]
    ref = simulate_batch(
        env, [Recorder(ContourFollower(params)) for _ in starts], starts, duration_s=30.0, seed=5, **kw
    )
    for parallel in (False, True):
        fast = simulate_batch(
            env, [ContourFollower(params) for _ in starts], starts, duration_s=30.0, seed=5, parallel=parallel, **kw
        )
        for a, b in zip(fast, ref, strict=True):
            assert_same_run(a, b)


def test_controllers_that_cannot_be_joined_are_stepped_one_by_one() -> None:
    params, env, kw, start = _setup("straight-wall", 1)
    mixed = [ContourFollower(params), Recorder(ContourFollower(params))]
    assert ContourFollower.array_batch(mixed) is None
    shared = ContourFollower(params)
    assert ContourFollower.array_batch([shared, shared]) is None
    ref = simulate_batch(
        env, [Recorder(ContourFollower(params)) for _ in range(2)], [start, start], duration_s=10.0, seed=2, **kw
    )
    out = simulate_batch(env, mixed, [start, start], duration_s=10.0, seed=2, **kw)
    for a, b in zip(out, ref, strict=True):
        assert_same_run(a, b)


def test_a_joined_controller_keeps_its_state_for_step() -> None:
    """After a batch run each controller continues from where the batch left it, through its own step()."""
    params, env, kw, start = _setup("straight-wall", 1)
    a, b = ContourFollower(params), Recorder(ContourFollower(params))
    simulate(env, a, start, duration_s=5.0, seed=4, **kw)
    simulate(env, b, start, duration_s=5.0, seed=4, **kw)
    assert a.side == b.inner.side is not None
    scan = simulate_scan(env, start, kw["lidar"], None if kw["lidar"].sigma_m == 0 else np.random.default_rng(0))
    ca, sa = a.step(scan, Pose2D(start.x_m, start.y_m, start.theta_rad), 5.0)
    cb, sb = b.step(scan, Pose2D(start.x_m, start.y_m, start.theta_rad), 5.0)
    assert ca.omega_radps == pytest.approx(cb.omega_radps, abs=1e-9) and sa.mode == sb.mode


def test_step_arrays_rejects_bad_shapes_and_robot_indices() -> None:
    from contourfollow.controller.params import preset
    from contourfollow.errors import InputError

    batch = ContourFollower.array_batch([ContourFollower(preset("default")) for _ in range(2)])
    layout = dict(angle_min_rad=-1.5, angle_increment_rad=0.1, range_min_m=0.02, range_max_m=8.0)
    for ranges, odom, robots in (
        (np.ones((2, 31)), np.zeros((3, 3)), None),
        (np.ones(31), np.zeros((2, 3)), None),
        (np.ones((1, 31)), np.zeros((1, 3)), [2]),
        (np.ones((1, 31)), np.zeros((1, 3)), [-1]),
    ):
        with pytest.raises(InputError):
            batch.step_arrays(ranges, odom, 0.0, robots=robots, **layout)
    out = batch.step_arrays(np.ones((1, 31)), np.zeros((1, 3)), 0.0, robots=[1], **layout)
    assert out.mode.shape == (1,) and np.isfinite(out.v_mps).all()


def test_warm_up_leaves_a_controller_that_has_seen_nothing() -> None:
    params, env, kw, start = _setup("box", 0)
    warm = ContourFollower(params)
    warm.warm_up()
    assert warm.side is None and math.isnan(warm.turn_response)
    rec = Recorder(ContourFollower(params))
    simulate(env, rec, start, duration_s=20.0, seed=1, **kw)
    assert len(rec.log) == 200
    assert replay_differences(warm, rec.log) == []  # stepped without a reset: as a fresh controller
