"""The closed loop's driver: the arrays of a run, the compiled loop in chunks, or a Python controller per step.

:func:`run` lays the run out in arrays (:mod:`._kloop` documents them) and steps it one of two ways:

* every controller a compiled follower (:class:`~contourfollow.controller.follower.FollowerBatch`): the whole
  loop in numba, a chunk of steps at a time (:func:`._kloop.run_steps`);
* otherwise, step by step: the compiled :func:`._kloop.sense_rows`, each controller's ``step(scan, odom_pose,
  t_s)`` in Python, the compiled :func:`._kloop.act_rows`. The sensing, faults, actuation and records are the same
  functions in both. A Python controller whose ``finished`` attribute is true after a step (a navigator at its
  goal) ends its robot's run there: that step is the last recorded.

After each chunk (or step) the switch events and the kept laser end-points are collected and progress is
reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.sim.lidar import LidarParams, to_scan
from contourfollow.sim.robot import OdometryModel, RobotParams
from contourfollow.types import Pose2D

# the simulator's per-step float records, in the order the kernel writes them
REC_NAMES = (
    "v_cmd_mps",
    "omega_cmd_radps",
    "v_applied_mps",
    "omega_applied_radps",
    "d_wall_est_m",
    "theta_err_rad",
    "d_err_m",
    "theta_wall_rad",
    "true_distance_m",
    "clearance_m",
)
_MIN_CHUNK = 256
_CHUNK_ROBOT_STEPS = 32_768  # robot-steps per chunk, at most (bounds the kept end-points and reason codes of a chunk)


def kernels() -> Any:
    """The compiled loop (its numba cache made consistent with the sources first; plain Python without numba)."""
    from contourfollow.sim import _kloop

    return _kloop


def world_arrays(env: Any) -> tuple[Any, ...]:
    """The compiled functions' world tuple of an occupancy grid or a segment world (see :mod:`._kstep`)."""
    from contourfollow.sim import _kstep as K
    from contourfollow.sim.grid import OccupancyGrid
    from contourfollow.sim.world import SegmentWorld

    no_i = np.zeros((1, 1), np.int32)
    if isinstance(env, SegmentWorld):
        ix = env.index
        return (
            K.SEGMENTS if env.n_segments else K.EMPTY,
            np.zeros((1, 1)),
            no_i,
            no_i,
            np.zeros(4),
            np.ascontiguousarray(env.segments, dtype=float).reshape(-1, 4),
            ix.start,
            ix.items,
            np.array([ix.x0_m, ix.y0_m, ix.cell_m]),
            np.array([ix.nx, ix.ny], np.int64),
        )
    if isinstance(env, OccupancyGrid):
        gf = np.array([env.origin_xy[0], env.origin_xy[1], env.origin_yaw_rad, env.resolution_m])
        return (
            K.GRID,
            env._safe,
            env._feat_r,
            env._feat_c,
            gf,
            np.zeros((1, 4)),
            np.zeros(2, np.int64),
            np.zeros(1, np.int64),
            np.zeros(3),
            np.zeros(2, np.int64),
        )
    raise InputError(f"env of simulate must be a SegmentWorld or an OccupancyGrid; got {type(env).__name__}")


def run(
    env: Any,
    sensor_env: Any,
    controllers: Sequence[Any],
    pose: np.ndarray,
    *,
    fault: Any,
    lidar: LidarParams,
    robot: RobotParams,
    odometry: OdometryModel,
    dt_s: float,
    n_steps: int,
    stop_on_collision: bool,
    scan_points_every: int,
    rng_lidar: list[np.random.Generator],
    rng_odom: list[np.random.Generator],
    parallel: bool,
    progress: Callable[[float], None] | None,
) -> dict[str, Any]:
    """Run the loop; returns the records (``rec``, ``pose_true``, ``pose_odom``, ``mode``, ``side``, ``saturated``),
    ``n_rec``, ``collisions`` (split into ``collisions_robot_moving`` and ``collisions_robot_stopped``),
    ``collision_t``, the switch ``events`` and the kept ``points`` of each robot."""
    from numba.typed import List

    from contourfollow.sim import _kctrl

    k = kernels()
    n_rob, n_beams = pose.shape[0], lidar.n_beams
    nan = math.nan
    lid = np.array(
        [
            lidar.angle_min_rad,
            lidar.angle_increment_rad,
            lidar.range_min_m,
            lidar.range_max_m,
            lidar.sigma_m,
            lidar.mount.x_m,
            lidar.mount.y_m,
            lidar.mount.theta_rad,
        ]
    )
    rob = np.array(
        [
            robot.v_max_mps,
            robot.omega_max_radps,
            nan if robot.accel_max_mps2 is None else robot.accel_max_mps2,
            nan if robot.alpha_max_radps2 is None else robot.alpha_max_radps2,
            robot.radius_m,
        ]
    )
    odo = np.array([odometry.v_noise_frac, odometry.omega_noise_frac, odometry.v_scale, odometry.omega_scale])
    beams = lidar.beam_angles_rad()
    beam_cs = np.vstack((np.cos(beams), np.sin(beams)))  # the beams' unit vectors, as geometry.fan_directions
    cfg = (float(dt_s), lid, beams, beam_cs, rob, odo, fault.fault_params(), bool(stop_on_collision))
    wd, ws = world_arrays(env), world_arrays(sensor_env)
    shape = (n_rob, n_steps)
    rec = (
        tuple(np.full(shape, nan) for _ in REC_NAMES),
        np.full((n_rob, n_steps, 3), nan),
        np.full((n_rob, n_steps, 3), nan),
        np.zeros(shape, np.int8),
        np.zeros(shape, np.int8),
        np.zeros(shape, bool),
    )
    st = (
        pose.copy(),
        pose.copy(),
        pose.copy(),
        np.zeros(n_rob),
        np.zeros(n_rob),
        np.zeros(n_rob, bool),
        np.ones(n_rob, bool),
        np.zeros(n_rob, np.int64),
        np.full(n_rob, nan),
        np.zeros(n_rob, np.int64),
        np.zeros(n_rob),
        np.zeros(n_rob),
        np.zeros((n_rob, 2), np.int64),  # contact onsets: the robot moved into it, something ran into the robot
    )
    h = fault.history_rows()
    fst = (
        fault.episode_starts(),
        np.zeros((n_rob, n_beams)),
        np.zeros(n_rob),
        np.zeros(n_rob, bool),
        pose.copy(),
        np.zeros((n_rob, h)),
        np.zeros((n_rob, h, 3)),
        np.zeros((n_rob, h, 2)),
        np.zeros((n_rob, 2), np.int64),
    )
    rng = (List(rng_lidar), List(rng_odom), List(fault.rng))  # the Generators themselves: the kernels advance them
    scr = tuple(np.zeros((n_rob, n_beams)) for _ in range(6))
    cmd = np.zeros((n_rob, _kctrl.N_CMD))
    out: dict[str, Any] = dict(
        rec=rec,
        n_rec=st[9],
        collisions=st[7],
        collision_t=st[8],
        collisions_robot_moving=st[12][:, 0],
        collisions_robot_stopped=st[12][:, 1],
        events=[[] for _ in range(n_rob)],
        points=[[] for _ in range(n_rob)],
    )
    prev_mode = np.full(n_rob, -1, np.int64)
    for c in controllers:
        c.reset()
    batch = _kctrl.compiled_batch(controllers)
    every = scan_points_every
    if batch is not None:
        bank = _kctrl.bank(batch, n_beams)
        kernel = k.run_steps_parallel if parallel else k.run_steps
        # long enough to amortise the Python work per chunk, short enough to keep its records small
        chunk = max(1, min(max(_MIN_CHUNK, n_steps // 100), _CHUNK_ROBOT_STEPS // n_rob))
        buf = np.empty(n_rob * (-(-chunk // every) if every else 0) * n_beams * 2, np.float32)
        i = 0
        while i < n_steps and st[6].any():
            i1 = min(n_steps, i + chunk)
            kept_steps = [s for s in range(i, i1) if every and s % every == 0]
            codes = np.zeros((2, n_rob, i1 - i), np.int64)
            kept = buf[: n_rob * len(kept_steps) * n_beams * 2].reshape(n_rob, len(kept_steps), n_beams, 2)
            nxt = kernel(i, i1, every, wd, ws, cfg, st, rng, fst, rec, scr, bank, cmd, codes, kept)
            _events(batch, out, rec[3], prev_mode, codes, i, nxt, dt_s)
            _keep(out, kept, kept_steps)
            if progress is not None and nxt == i1:
                progress(i1 / n_steps)
            i = i1 if nxt == i1 else n_steps
        return out
    report_every = max(1, n_steps // 100)
    kept = np.empty((n_rob, 1, n_beams, 2), np.float32)
    for i in range(n_steps):
        idx = np.flatnonzero(st[6])
        if idx.size == 0:
            break
        t = i * dt_s
        k.sense_rows(idx, i, wd, ws, cfg, st, rng, fst, rec, scr)
        for j in idx.tolist():
            command, status = controllers[j].step(
                to_scan(scr[0][j].copy(), lidar, float(st[10][j])), Pose2D(*st[1][j]), t
            )
            _kctrl.command_row(cmd[j], command, status)
            m = int(status.mode)
            if m != prev_mode[j]:
                if prev_mode[j] >= 0:
                    out["events"][j].append((t, int(prev_mode[j]), m, str(status.switch_reason)))
                prev_mode[j] = m
        keep = bool(every) and i % every == 0
        k.act_rows(idx, i, 0 if keep else -1, wd, cfg, st, rng, fst, rec, scr, cmd, kept)
        if keep:
            _keep(out, kept, [i])
        for j in idx.tolist():  # a controller that says its task is over ends its robot's run after this step
            if getattr(controllers[j], "finished", False):
                st[6][j] = False
        if progress is not None and (i + 1) % report_every == 0:
            progress((i + 1) / n_steps)
    return out


def _events(
    batch: Any,
    out: dict[str, Any],
    mode: np.ndarray,
    prev_mode: np.ndarray,
    codes: np.ndarray,
    i0: int,
    i1: int,
    dt_s: float,
) -> None:
    """Switch events of steps ``i0 .. i1 - 1`` from the recorded modes and reason codes."""
    if i1 <= i0:
        return
    n_rec = out["n_rec"]
    md = mode[:, i0:i1].astype(np.int64)
    recorded = (i0 + np.arange(i1 - i0))[None, :] < n_rec[:, None]
    before = np.concatenate((prev_mode[:, None], md[:, :-1]), axis=1)
    jj, qq = np.nonzero(recorded & (md != before) & (before >= 0))
    for j, q, a, b, code, arg in zip(
        jj.tolist(),
        qq.tolist(),
        before[jj, qq].tolist(),
        md[jj, qq].tolist(),
        codes[0, jj, qq].tolist(),
        codes[1, jj, qq].tolist(),
        strict=True,
    ):
        out["events"][j].append(((i0 + q) * dt_s, a, b, batch.reason(j, code, arg)))
    last = np.minimum(n_rec, i1) - 1 - i0  # each robot's mode at its last recorded step of the chunk
    seen = last >= 0
    prev_mode[seen] = md[seen, last[seen]]


def _keep(out: dict[str, Any], kept: np.ndarray, steps: list[int]) -> None:
    """Append the kept laser end-points of steps ``steps`` (slots 0, 1, ... of ``kept``, robot-major: ``kept[j,
    slot, beam] = (x, y)``; slots of steps a robot did not record are ignored) to each robot's list."""
    if not steps:
        return
    recorded = np.array(steps)[None, :] < out["n_rec"][:, None]  # (robot, slot)
    hit = ~np.isnan(kept[..., 0]) & recorded[:, :, None]
    points = np.compress(hit.ravel(), kept.reshape(-1, 2), axis=0)  # robot by robot, in slot and beam order
    bounds = np.concatenate(([0], np.cumsum(hit.reshape(hit.shape[0], -1).sum(axis=1))))
    for j in np.flatnonzero(recorded.any(axis=1)).tolist():
        out["points"][j].append(points[bounds[j] : bounds[j + 1]])
