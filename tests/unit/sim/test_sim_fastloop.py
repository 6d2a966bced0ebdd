"""The compiled closed loop (sim/fastloop.py) records exactly what the Python loop records with the same
controllers: grid and segment worlds, collisions (stopping or not), noiseless lidar, no rate limits, kept scan
points, threads, robots that stop at different steps."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from contourfollow.controller.follower import ContourFollower as FastContourFollower
from contourfollow.controller.params import preset
from contourfollow.sim import LidarParams, OdometryModel, RobotParams, RunResult, fastloop, simulate_batch
from contourfollow.sim.autostart import auto_start
from contourfollow.sim.grid import load_map, shipped_map
from contourfollow.sim.world import Circle, Segment, build_world, rectangle
from contourfollow.types import Pose2D



def _python_loop(monkeypatch: pytest.MonkeyPatch, **kw: object) -> list[RunResult]:
    with monkeypatch.context() as m:
        m.setattr(fastloop, "supports", lambda env, batch: False)
        return simulate_batch(**kw)  # type: ignore[arg-type]


def _assert_identical(a: RunResult, b: RunResult) -> None:
    for f in dataclasses.fields(RunResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(y, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        elif isinstance(y, float) and np.isnan(y):
            assert np.isnan(x), f.name
        else:
            assert x == y, f.name


def _compare(monkeypatch: pytest.MonkeyPatch, env: object, starts: list[Pose2D], params: object,
             **kw: object) -> list[RunResult]:
    runs = []
    for use_compiled in (True, False):
        args = dict(env=env, controllers=[FastContourFollower(params) for _ in starts], starts=starts, **kw)
        assert fastloop.supports(env, FastContourFollower.array_batch(args["controllers"]))
        runs.append(simulate_batch(**args) if use_compiled else _python_loop(monkeypatch, **args))
    for a, b in zip(*runs):
        _assert_identical(a, b)
    return runs[0]


def test_compiled_loop_on_willow_equals_the_python_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    env = load_map(shipped_map("willow"))
    p = preset("default").with_overrides(v_mps=0.3, d_des_m=0.4, side="right")
    rng = np.random.default_rng(4)
    starts = [auto_start(env, rng, 0.4, "right", 0.25) for _ in range(3)]
    runs = _compare(monkeypatch, env, starts, p, duration_s=40.0, seed=7, parallel=True)
    assert sum(len(r.switch_reason) for r in runs) >= 3  # the runs switched behaviours
    assert all(r.scan_points_xy.shape[0] > 1000 for r in runs)


@pytest.mark.parametrize("stop_on_collision", [True, False])
def test_compiled_loop_with_collisions_equals_the_python_loop(monkeypatch: pytest.MonkeyPatch,
                                                               stop_on_collision: bool) -> None:
    env = build_world([rectangle((2.0, 1.5), (4.0, 3.0)), Circle((2.0, 1.5), 0.3),
                       Segment((3.0, 0.5), (3.4, 0.9))])
    fast_p = preset("default").with_overrides(v_mps=0.5, d_des_m=0.35, side="left")
    starts = [Pose2D(1.0, 1.5, 0.0), Pose2D(0.5, 0.5, 0.7), Pose2D(3.2, 2.5, -1.0), Pose2D(1.6, 1.5, 0.0)]
    runs = _compare(monkeypatch, env, starts, fast_p, duration_s=25.0, seed=3, stop_on_collision=stop_on_collision,
                    robot=RobotParams(accel_max_mps2=None, alpha_max_radps2=None, radius_m=0.3),
                    lidar=LidarParams(sigma_m=0.0, n_beams=90, angle_increment_rad=2 * np.pi / 180),
                    odometry=OdometryModel(0.05, 0.1, 1.02, 0.97), scan_points_every=3)
    assert any(r.collided for r in runs)  # the robot started in contact, at least
    assert len({r.n_steps for r in runs}) > 1 or not stop_on_collision
