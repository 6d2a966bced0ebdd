"""The closed loop compiled: what :func:`~contourfollow.sim.simulator.simulate_batch` runs when it can.

The Python loop in ``simulator.py`` is the reference. This module runs the same steps in numba
(:mod:`._loopjit`) when the world is a plain :class:`~contourfollow.sim.grid.OccupancyGrid` or a non-empty
:class:`~contourfollow.sim.world.SegmentWorld` and every robot's controller is a
:class:`~contourfollow.controller.follower.ContourFollower` (joined in a :class:`~contourfollow.controller.follower.FollowerBatch`). It works
in chunks of steps; the kernel draws each robot's noise from its own Generators step by step (numba's
``standard_normal`` is numpy's: the same numbers, the same streams), and after a chunk the switch events and kept
laser end-points are taken from the recorded modes, reason codes and end-points, and progress is reported.
Anything else the loop should do per step (for instance faults injected into the scans) must make
:func:`supports` say no.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from contourfollow.sim.lidar import LidarParams
from contourfollow.sim.robot import OdometryModel, RobotParams

# the simulator's per-step float records, in the order the kernel writes them
REC_NAMES = ("v_cmd_mps", "omega_cmd_radps", "v_applied_mps", "omega_applied_radps", "d_wall_est_m",
             "theta_err_rad", "d_err_m", "theta_wall_rad", "true_distance_m", "clearance_m")
_MIN_CHUNK = 64
_CHUNK_ROBOT_STEPS = 32_768  # robot-steps per chunk, at most (bounds the kept ranges and reason codes of a chunk)


def _kernels() -> Any:
    try:
        import numba  # noqa: F401

        from contourfollow.controller import jitcache

        jitcache.refresh()
        from contourfollow.sim import _loopjit
    except ImportError:
        return None
    return _loopjit


def supports(env: Any, batch: Any) -> bool:
    """True when :func:`run` can step this world and these controllers."""
    from contourfollow.controller.follower import FollowerBatch
    from contourfollow.sim.grid import OccupancyGrid
    from contourfollow.sim.world import SegmentWorld

    if type(batch) is not FollowerBatch or _kernels() is None:
        return False
    return type(env) is OccupancyGrid or (type(env) is SegmentWorld and env.n_segments > 0)


def _world(env: Any) -> tuple[Any, ...]:
    """The kernel's world arguments: kind, grid arrays, segment arrays (dummies for the other kind)."""
    from contourfollow.sim.world import SegmentWorld

    k = _kernels()
    no_i = np.zeros((1, 1), np.int32)
    if isinstance(env, SegmentWorld):
        ix = env.index
        return (k.SEGMENTS, np.zeros((1, 1)), no_i, no_i, np.zeros(4), np.ascontiguousarray(env.segments),
                ix.start, ix.items, np.array([ix.x0_m, ix.y0_m, ix.cell_m]), np.array([ix.nx, ix.ny], np.int64))
    gf = np.array([env.origin_xy[0], env.origin_xy[1], env.origin_yaw_rad, env.resolution_m])
    return (k.GRID, env._safe, env._feat_r, env._feat_c, gf, np.zeros((1, 4)), np.zeros(2, np.int64),
            np.zeros(1, np.int64), np.zeros(3), np.zeros(2, np.int64))


def run(env: Any, batch: Any, *, lidar: LidarParams, robot: RobotParams, odometry: OdometryModel, dt_s: float,
        n_steps: int, stop_on_collision: bool, scan_points_every: int, rng_lidar: list[np.random.Generator],
        rng_odom: list[np.random.Generator], parallel: bool, progress: Callable[[float], None] | None,
        loop: dict[str, Any]) -> int:
    """Run the simulator's steps in numba, filling the simulator's arrays in ``loop`` (its local variables of
    the same names); returns the first step not run (``n_steps``, or earlier when every robot has stopped)."""
    k = _kernels()
    n_rob, n_beams = loop["pose"].shape[0], lidar.n_beams
    batch._bank.ensure_capacity(n_beams)
    bank = batch._bank
    lid = np.array([lidar.angle_min_rad, lidar.angle_increment_rad, lidar.range_min_m, lidar.range_max_m,
                    lidar.sigma_m, lidar.mount.x_m, lidar.mount.y_m, lidar.mount.theta_rad])
    nan = math.nan
    rob = np.array([robot.v_max_mps, robot.omega_max_radps,
                    nan if robot.accel_max_mps2 is None else robot.accel_max_mps2,
                    nan if robot.alpha_max_radps2 is None else robot.alpha_max_radps2, robot.radius_m])
    odo = np.array([odometry.v_noise_frac, odometry.omega_noise_frac, odometry.v_scale, odometry.omega_scale])
    world = _world(env)
    beams = lidar.beam_angles_rad()
    beam_cs = np.vstack((np.cos(beams), np.sin(beams)))  # the beams' unit vectors, as geometry.fan_directions
    rec = tuple(loop["rec"][name] for name in REC_NAMES)
    kernel = k.run_steps_parallel if parallel else k.run_steps
    from numba.typed import List

    gl, go = List(rng_lidar), List(rng_odom)  # the Generators themselves: the kernel advances their streams
    # long enough to amortise the Python work per chunk, short enough to keep its records small
    chunk = max(1, min(max(_MIN_CHUNK, n_steps // 100), _CHUNK_ROBOT_STEPS // n_rob))
    every = scan_points_every
    # one buffer for the kept end-points of every chunk (x, y as float32, what RunResult keeps; _keep copies
    # them out)
    buf = np.empty(n_rob * (-(-chunk // every) if every else 0) * n_beams * 2, np.float32)
    i = 0
    while i < n_steps:
        if not loop["active"].any():
            break
        i1 = min(n_steps, i + chunk)
        m = i1 - i
        kept_steps = [s for s in range(i, i1) if every and s % every == 0]
        codes = np.zeros((2, n_rob, m), np.int64)
        kept = buf[:n_rob * len(kept_steps) * n_beams * 2].reshape(n_rob, len(kept_steps), n_beams, 2)
        nxt = kernel(i, i1, dt_s, every, *world, lid, beams, beam_cs, gl, go, rob, odo,
                     stop_on_collision, bank.pf, bank.pi, bank.sf, bank.si, loop["pose"], loop["odom"],
                     loop["last_pose"], loop["v_prev"], loop["w_prev"], loop["in_contact"], loop["active"],
                     loop["collisions"], loop["collision_t"], rec, loop["pose_true"], loop["pose_odom"],
                     loop["mode"], loop["side"], loop["saturated"], loop["n_rec"], codes, kept)
        _events(batch, loop, codes, i, nxt, dt_s)
        _keep(loop, kept, kept_steps)
        if progress is not None and nxt == i1:
            progress(i1 / n_steps)
        if nxt < i1:
            return nxt
        i = i1
    return i


def _events(batch: Any, loop: dict[str, Any], codes: np.ndarray, i0: int, i1: int, dt_s: float) -> None:
    """Switch events of steps ``i0 .. i1 - 1`` from the recorded modes, as the Python loop appends them."""
    if i1 <= i0:
        return
    prev_mode, n_rec = loop["prev_mode"], loop["n_rec"]
    md = loop["mode"][:, i0:i1].astype(np.int64)
    recorded = (i0 + np.arange(i1 - i0))[None, :] < n_rec[:, None]
    before = np.concatenate((prev_mode[:, None], md[:, :-1]), axis=1)
    jj, qq = np.nonzero(recorded & (md != before) & (before >= 0))
    for j, q, a, b, code, arg in zip(jj.tolist(), qq.tolist(), before[jj, qq].tolist(), md[jj, qq].tolist(),
                                     codes[0, jj, qq].tolist(), codes[1, jj, qq].tolist()):
        loop["events"][j].append(((i0 + q) * dt_s, a, b, batch.reason(j, code, arg)))
    last = np.minimum(n_rec, i1) - 1 - i0  # each robot's mode at its last recorded step of the chunk
    seen = last >= 0
    prev_mode[seen] = md[seen, last[seen]]


def _keep(loop: dict[str, Any], kept: np.ndarray, steps: list[int]) -> None:
    """Append the kept laser end-points of steps ``steps`` (slots 0, 1, ... of ``kept``, robot-major: ``kept[j,
    slot, beam] = (x, y)``; slots of steps a robot did not record are ignored) to each robot's list, one array per
    robot in step order, as the simulator's ``_keep_points`` does (the lists are joined at the end)."""
    if not steps:
        return
    recorded = np.array(steps)[None, :] < loop["n_rec"][:, None]  # (robot, slot)
    hit = ~np.isnan(kept[..., 0]) & recorded[:, :, None]
    points = np.compress(hit.ravel(), kept.reshape(-1, 2), axis=0)  # robot by robot, in slot and beam order
    bounds = np.concatenate(([0], np.cumsum(hit.reshape(hit.shape[0], -1).sum(axis=1))))
    for j in np.flatnonzero(recorded.any(axis=1)).tolist():
        loop["points"][j].append(points[bounds[j]:bounds[j + 1]])
