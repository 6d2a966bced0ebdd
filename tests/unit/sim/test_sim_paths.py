"""A controller that is a plain Python object runs through the same compiled sensing, faults and actuation as the
compiled follower: wrapping the follower in a Python object changes nothing in the records (grid and segment
worlds, collisions stopping the run or not, faults, kept scan points, robots that stop at different steps)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from contourfollow.controller.follower import ContourFollower as FastContourFollower
from contourfollow.controller.params import preset
from contourfollow.sim import LidarParams, OdometryModel, RobotParams, RunResult, simulate_batch
from contourfollow.sim.autostart import auto_start
from contourfollow.sim.faults import FaultSet
from contourfollow.sim.grid import load_map, shipped_map
from contourfollow.sim.world import Circle, Segment, build_world, rectangle
from contourfollow.types import Pose2D


class Wrapped:
    """A Python controller: the compiled follower behind a plain object (not joinable into a compiled batch)."""

    def __init__(self, params: Any) -> None:
        self.inner = FastContourFollower(params)
        self.params = params

    def reset(self) -> None:
        self.inner.reset()

    def step(self, scan: Any, odom_pose: Pose2D, t_s: float) -> Any:
        return self.inner.step(scan, odom_pose, t_s)


def _assert_identical(a: RunResult, b: RunResult) -> None:
    for f in dataclasses.fields(RunResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(y, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        elif isinstance(y, float) and np.isnan(y):
            assert np.isnan(x), f.name
        else:
            assert x == y, f.name


def _compare(env: object, starts: list[Pose2D], params: object, **kw: object) -> list[RunResult]:
    fast = simulate_batch(env, [FastContourFollower(params) for _ in starts], starts, **kw)  # type: ignore[arg-type]
    slow = simulate_batch(env, [Wrapped(params) for _ in starts], starts, **kw)  # type: ignore[arg-type]
    for a, b in zip(fast, slow, strict=True):
        _assert_identical(a, b)
    return fast


def test_python_controller_on_willow_records_what_the_compiled_follower_records() -> None:
    env = load_map(shipped_map("willow"))
    p = preset("default").with_overrides(v_mps=0.3, d_des_m=0.4, side="right")
    rng = np.random.default_rng(4)
    starts = [auto_start(env, rng, 0.4, "right", 0.25) for _ in range(3)]
    runs = _compare(
        env,
        starts,
        p,
        duration_s=40.0,
        seed=7,
        parallel=True,
        faults=FaultSet.parse({"dropout": 0.05, "latency": 0.2, "slip": 0.1, "lag": 0.3}),
    )
    assert sum(len(r.switch_reason) for r in runs) >= 3  # the runs switched behaviours
    assert all(r.scan_points_xy.shape[0] > 1000 for r in runs)


@pytest.mark.parametrize("stop_on_collision", [True, False])
def test_python_controller_with_collisions_and_faults(stop_on_collision: bool) -> None:
    env = build_world([rectangle((2.0, 1.5), (4.0, 3.0)), Circle((2.0, 1.5), 0.3), Segment((3.0, 0.5), (3.4, 0.9))])
    fast_p = preset("default").with_overrides(v_mps=0.5, d_des_m=0.35, side="left")
    starts = [Pose2D(1.0, 1.5, 0.0), Pose2D(0.5, 0.5, 0.7), Pose2D(3.2, 2.5, -1.0), Pose2D(1.6, 1.5, 0.0)]
    faults = FaultSet.parse(
        {"glass": 0.3, "mixed_pixels": 0.5, "spikes": 0.02, "frozen": 1.0, "blackout": 1.0, "moving_obstacle": 0.3}
    )
    runs = _compare(
        env,
        starts,
        fast_p,
        duration_s=25.0,
        seed=3,
        stop_on_collision=stop_on_collision,
        robot=RobotParams(accel_max_mps2=None, alpha_max_radps2=None, radius_m=0.3),
        lidar=LidarParams(sigma_m=0.0, n_beams=90, angle_increment_rad=2 * np.pi / 180),
        odometry=OdometryModel(0.05, 0.1, 1.02, 0.97),
        scan_points_every=3,
        faults=faults,
    )
    assert any(r.collided for r in runs)  # the robot started in contact, at least
    assert len({r.n_steps for r in runs}) > 1 or not stop_on_collision
