"""Closed-loop speed on the Willow map (scan + controller + robot) and the cost of one controller step.

All runs use the settings of a bare map YAML (:data:`contourfollow.scenarios.MAP_DEFAULTS`: 0.3 m/s, 0.4 m) with
the default robot, 181-beam lidar and odometry noise, from automatic starts. Every controller of
:func:`controllers` is measured through its public API. The "none" rows replace the controller by one that turns
on the spot (no collisions, full scans every step): what the loop costs without a controller, the
ceiling a faster controller can reach.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams, preset
from contourfollow.evaluation.bench.timing import numba_threads
from contourfollow.scenarios import MAP_DEFAULTS
from contourfollow.sim.autostart import auto_starts
from contourfollow.sim.grid import OccupancyGrid, load_map, shipped_map
from contourfollow.sim.simulator import simulate_batch
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status

DT_S = 0.1


def willow() -> OccupancyGrid:
    """The shipped Willow map."""
    return load_map(shipped_map("willow"))


def map_params() -> FollowerParams:
    """Controller parameters of a bare map run."""
    return preset("default").with_overrides(v_mps=MAP_DEFAULTS["v_mps"], d_des_m=MAP_DEFAULTS["d_des_m"])


class TurnOnTheSpot:
    """A stand-in controller that costs nothing: it turns on the spot at 0.5 rad/s."""

    params = None

    def reset(self) -> None:
        pass

    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        return Command(0.0, 0.5), Status(Mode.WALL_FOLLOWING, Side.RIGHT, None, None, "", 0.0, False)


class _Recorder:
    """Passes a controller's steps through and keeps its inputs, to replay them later."""

    def __init__(self, inner: ContourFollower) -> None:
        self.inner, self.params = inner, inner.params
        self.inputs: list[tuple[Scan, Pose2D, float]] = []

    def reset(self) -> None:
        self.inner.reset()
        self.inputs = []

    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        self.inputs.append((scan, odom_pose, t_s))
        return self.inner.step(scan, odom_pose, t_s)


NONE = "none (turn on the spot)"  # a Python controller: stepped between the compiled sense and act phases


def controllers() -> dict[str, Callable[[FollowerParams], Any]]:
    """Name -> factory of every contour follower the package offers."""
    return {"ContourFollower": ContourFollower}


def fastest() -> str:
    """The name of the controller expected to be fastest."""
    return "ContourFollower"


def starts(grid: OccupancyGrid, n: int, seed: int = 0) -> list[Pose2D]:
    """``n`` automatic starts on the map (wall on the right at d_des)."""
    return auto_starts(grid, np.random.default_rng(seed), n, MAP_DEFAULTS["d_des_m"], "right")


def batch_rate(
    grid: OccupancyGrid, poses: list[Pose2D], robot_steps: int, *, controller: str, threads: int, repeats: int
) -> dict[str, Any]:
    """Median robot-steps per wall second (and simulated seconds per wall second, and CPU microseconds of this
    process, all threads, per robot-step) of ``simulate_batch`` running about ``robot_steps`` in all (at least 2
    steps); ``controller`` is a name of :func:`controllers` or :data:`NONE`.
    """
    duration_s = max(2, round(robot_steps / len(poses))) * DT_S
    params = map_params()
    make = (lambda p: TurnOnTheSpot()) if controller == NONE else controllers()[controller]
    with numba_threads(threads):  # warm-up: compile whatever this path compiles, outside the timing
        warm = poses[:2]
        simulate_batch(
            grid, [make(params) for _ in warm], warm, duration_s=2 * DT_S, dt_s=DT_S, seed=0, parallel=threads > 1
        )
    rates, sims, cpu_us, stepped, path = [], [], [], 0, 0.0
    used = 1
    for _ in range(repeats):
        ctrls = [make(params) for _ in poses]
        with numba_threads(threads) as used:  # noqa: F811 (1 stands when there is no repeat)
            t0, c0 = time.perf_counter(), time.process_time()
            results = simulate_batch(grid, ctrls, poses, duration_s=duration_s, dt_s=DT_S, seed=0, parallel=threads > 1)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        stepped = sum(r.n_steps for r in results)
        path = statistics.mean(float(np.sum(np.hypot(*np.diff(r.pose_true[:, :2], axis=0).T))) for r in results)
        rates.append(stepped / wall)
        sims.append(stepped * DT_S / len(poses) / wall)
        cpu_us.append(cpu / stepped * 1e6)
    return {
        "robots": len(poses),
        "controller": controller,
        "threads": used,
        "sim_s": duration_s,
        "robot_steps": stepped,
        "robot_steps_per_s": statistics.median(rates),
        "sim_s_per_wall_s": statistics.median(sims),
        "cpu_us_per_robot_step": statistics.median(cpu_us),
        "repeats": repeats,
        "mean_path_length_m": path,
    }


def step_times_us(
    inputs: list[tuple[Scan, Pose2D, float]],
    params: FollowerParams,
    make: Callable[[FollowerParams], Any] = ContourFollower,
) -> np.ndarray:
    """Microseconds of each ``step`` replaying recorded inputs with a fresh controller from ``make``."""
    ctrl = make(params)
    ctrl.reset()
    out = np.empty(len(inputs))
    for i, (scan, odom, t) in enumerate(inputs):
        t0 = time.perf_counter_ns()
        ctrl.step(scan, odom, t)
        out[i] = (time.perf_counter_ns() - t0) / 1000.0
    return out


def straight_wall_inputs(count: int, d_m: float = 0.5) -> list[tuple[Scan, Pose2D, float]]:
    """Scans of the wall y = 0 from a robot driving along it at a slowly varying distance (wall on the right)."""
    beams = -math.pi / 2 + np.deg2rad(np.arange(181))
    out = []
    for k in range(count):
        y, th = d_m + 0.02 * math.sin(0.05 * k), 0.03 * math.cos(0.05 * k)
        s = np.sin(th + beams)
        with np.errstate(divide="ignore"):
            r = np.where(s < 0, -y / s, np.inf)
        r[r > 8.0] = np.inf
        out.append(
            (Scan(r, -math.pi / 2, math.pi / 180, 0.02, 8.0, 0.1 * (k + 1)), Pose2D(0.02 * k, y, th), 0.1 * (k + 1))
        )
    return out


def controller_step(grid: OccupancyGrid, pose: Pose2D, willow_steps: int, wall_steps: int) -> list[dict[str, Any]]:
    """Median and p90 of one step() of each controller on replayed Willow scans (recorded from a run of the
    reference controller: every mode) and on a straight wall."""
    params = map_params()
    rec = _Recorder(ContourFollower(params))
    simulate_batch(grid, [rec], [pose], duration_s=willow_steps * DT_S, dt_s=DT_S, seed=0)
    rows = []
    for ctrl_name, make in controllers().items():
        for name, inputs, p in (
            ("willow run (replayed scans)", rec.inputs, params),
            (
                "straight wall",
                straight_wall_inputs(wall_steps),
                preset("default").with_overrides(v_mps=0.2, d_des_m=0.5, side="right"),
            ),
        ):
            us = step_times_us(inputs, p, make)[min(50, len(inputs) // 10) :]  # drop the warm-up
            rows.append(
                {
                    "controller": ctrl_name,
                    "inputs": name,
                    "calls": int(us.size),
                    "median_us": float(np.median(us)),
                    "p90_us": float(np.percentile(us, 90)),
                    "min_us": float(us.min()),
                }
            )
    return rows
