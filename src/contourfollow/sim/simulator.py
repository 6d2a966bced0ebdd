"""The closed loop: true pose -> noisy scan -> controller -> actuator limits -> exact motion; odometry alongside.

The controller sees only the scan (taken at the true pose, with noise) and the odometry pose, never the truth. One
step at ``t_i = i dt``:

1. scan at the true pose (one batched cast for all robots), clearance and contact check;
2. ``controller.step(scan, odom_pose, t_i) -> (Command, Status)``;
3. the command is saturated in magnitude and rate (:func:`~contourfollow.sim.robot.limit_command`);
4. the true pose is integrated exactly over ``dt``; the odometry integrates the applied command with noise.

``faults`` (a :class:`~contourfollow.sim.faults.FaultSet`) changes the scans, the world, the actuators and the
odometry at small hooks of :class:`~contourfollow.sim.fault_runtime.FaultRuntime`; without faults nothing changes.

A robot whose disc touches geometry (clearance < radius) has collided; by default its run ends there.

Randomness: ``seed`` makes a :class:`numpy.random.SeedSequence`; robot ``j`` of a batch uses child ``j`` (split into
a lidar and an odometry stream), so robot 0 of :func:`simulate_batch` reproduces :func:`simulate` with the same seed.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from contourfollow.errors import InputError
from contourfollow.sim import fastloop
from contourfollow.sim.environment import Environment
from contourfollow.sim.fault_runtime import FaultRuntime
from contourfollow.sim.faults import FaultSet
from contourfollow.sim.lidar import LidarParams, endpoints_world, to_scan
from contourfollow.sim.result import RunResult
from contourfollow.sim.robot import OdometryModel, RobotParams, advance_odometry, integrate_unicycle, limit_command
from contourfollow.types import Command, Pose2D, Status

__all__ = ["Controller", "RunResult", "simulate", "simulate_batch"]

_BISECT_ITERS = 30
_MAX_STEPS = 10_000_000  # steps per robot: the recorded arrays must fit in memory


class Controller(Protocol):
    """Anything with ``reset()`` and ``step(scan, odom_pose, t_s) -> (Command, Status)``.

    A controller class may also offer ``array_batch(controllers)`` returning an object with ``step_arrays`` (and
    ``reason``), as :class:`~contourfollow.controller.follower.ContourFollower` does: the loop then steps all robots in one call
    from the scan and odometry arrays, with the same results.
    """

    def reset(self) -> None: ...

    def step(self, scan: Any, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]: ...


def simulate(
    env: Environment,
    controller: Controller,
    start: Pose2D,
    *,
    duration_s: float,
    dt_s: float = 0.1,
    robot: RobotParams | None = None,
    lidar: LidarParams | None = None,
    odometry: OdometryModel | None = None,
    seed: int,
    stop_on_collision: bool = True,
    progress: Callable[[float], None] | None = None,
    name: str = "run",
    metadata: Mapping[str, Any] | None = None,
    scan_points_every: int = 5,
    faults: FaultSet | None = None,
) -> RunResult:
    """Run one robot in closed loop and record every step.

    Parameters
    ----------
    env : Environment
        World geometry (segment world or grid map).
    controller : Controller
        Reset at the start; stepped once per ``dt_s``.
    start : Pose2D
        True (and odometry) pose at t = 0.
    duration_s, dt_s : float
        Run length and control period; ``ceil(duration_s / dt_s)`` steps are recorded.
    robot, lidar, odometry : parameters (defaults: Pioneer 3-DX, SICK LMS, 2 % / 5 % odometry noise)
    seed : int
        Seed of all noise.
    stop_on_collision : bool
        End the run at the first contact (default); otherwise keep going and count contacts.
    progress : callable, optional
        Called with the completed fraction (0..1) about a hundred times.
    name, metadata :
        Stored in ``RunResult.metadata`` with ``seed``, ``d_des_m`` and ``v_mps`` (read from ``controller.params``
        when present, else None).
    scan_points_every : int
        Keep the laser end-points of every n-th scan (0: none).
    faults : FaultSet, optional
        Sensor and robot faults (:mod:`contourfollow.sim.faults`), seeded from ``seed``.

    Returns
    -------
    RunResult

    Examples
    --------
    >>> from contourfollow.sim.world import Segment, build_world
    >>> from contourfollow.types import Mode, Side
    >>> class Straight:
    ...     def reset(self): pass
    ...     def step(self, scan, odom, t):
    ...         return Command(0.5, 0.0), Status(Mode.WALL_FOLLOWING, Side.RIGHT, None, None, "", 0.0, False)
    >>> w = build_world([Segment((2.02, -5.0), (2.02, 5.0))])
    >>> r = simulate(w, Straight(), Pose2D(0, 0, 0), duration_s=10, seed=0, robot=RobotParams(accel_max_mps2=None))
    >>> r.collided, round(r.collision_t_s, 3)  # the disc (r = 0.25 m) touches x = 2.02 when x = 1.77
    (True, 3.54)
    """
    return simulate_batch(env, [controller], [start], duration_s=duration_s, dt_s=dt_s, robot=robot, lidar=lidar,
                          odometry=odometry, seed=seed, stop_on_collision=stop_on_collision, progress=progress,
                          name=name, metadata=metadata, scan_points_every=scan_points_every, faults=faults)[0]


def _bisect_contact(env: Environment, pose: np.ndarray, v: np.ndarray, w: np.ndarray, dt_s: float,
                    radius_m: float) -> np.ndarray:
    """Earliest time in (0, dt] at which each robot (free at ``pose``) first has clearance < radius."""
    lo = np.zeros(pose.shape[0])
    hi = np.full(pose.shape[0], dt_s)
    for _ in range(_BISECT_ITERS):
        mid = 0.5 * (lo + hi)
        p = np.vstack([integrate_unicycle(pose[j:j + 1], v[j:j + 1], w[j:j + 1], float(mid[j]))
                       for j in range(pose.shape[0])])
        hit = env.clearance(p[:, :2]) < radius_m
        hi = np.where(hit, mid, hi)
        lo = np.where(hit, lo, mid)
    return hi


def simulate_batch(
    env: Environment,
    controllers: Sequence[Controller],
    starts: Sequence[Pose2D] | np.ndarray,
    *,
    duration_s: float,
    dt_s: float = 0.1,
    robot: RobotParams | None = None,
    lidar: LidarParams | None = None,
    odometry: OdometryModel | None = None,
    seed: int,
    stop_on_collision: bool = True,
    progress: Callable[[float], None] | None = None,
    name: str = "run",
    metadata: Mapping[str, Any] | None = None,
    scan_points_every: int = 5,
    parallel: bool = False,
    faults: FaultSet | None = None,
) -> list[RunResult]:
    """Run N robots together (one batched ray cast per step), each with its own controller and noise streams.

    Parameters are those of :func:`simulate`, with ``controllers`` and ``starts`` (``Pose2D`` list or ``(N, 3)``
    array) of the same length N; ``parallel`` passes numba threading to the cast of a
    :class:`~contourfollow.sim.world.SegmentWorld` and to controllers stepped from arrays. The robots do not see
    each other. Returns one :class:`RunResult` per robot; robot ``j`` uses seed child ``j``.
    """
    robot = RobotParams() if robot is None else robot
    lidar = LidarParams() if lidar is None else lidar
    odometry = OdometryModel() if odometry is None else odometry
    for what, value, cls in (("robot", robot, RobotParams), ("lidar", lidar, LidarParams),
                             ("odometry", odometry, OdometryModel)):
        if not isinstance(value, cls):
            raise InputError(f"{what} of simulate must be a {cls.__name__}; got {type(value).__name__}")
    if not isinstance(env, Environment):
        raise InputError(f"env of simulate must be an Environment (cast, clearance, side_distance, bounds, is_free); "
                         f"got {type(env).__name__}")
    for c in controllers:
        if not (callable(getattr(c, "step", None)) and callable(getattr(c, "reset", None))):
            raise InputError(f"controllers of simulate need step() and reset(); got {type(c).__name__}")
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"duration_s of simulate must be > 0; got {duration_s!r}")
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0):
        raise InputError(f"dt_s of simulate must be > 0; got {dt_s!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed of simulate must be an int >= 0; got {seed!r}")
    if isinstance(scan_points_every, bool) or not isinstance(scan_points_every, int) or scan_points_every < 0:
        raise InputError(f"scan_points_every of simulate must be an int >= 0; got {scan_points_every!r}")
    if isinstance(starts, np.ndarray):
        pose = np.array(starts, dtype=float).reshape(-1, 3)
    else:
        if any(not isinstance(s, Pose2D) for s in starts):
            raise InputError(f"start of simulate must be a Pose2D; got {[type(s).__name__ for s in starts]}")
        pose = np.array([s.as_array() for s in starts], dtype=float).reshape(-1, 3)
    n_rob = pose.shape[0]
    if len(controllers) != n_rob or n_rob == 0:
        raise InputError(f"simulate_batch needs as many controllers as starts (>= 1); got {len(controllers)} and {n_rob}")
    if not np.all(np.isfinite(pose)):
        raise InputError("start of simulate must be a finite pose; got non-finite values")
    n_steps = max(1, math.ceil(duration_s / dt_s - 1e-9))
    if n_steps > _MAX_STEPS:
        raise InputError(f"duration_s / dt_s of simulate must give at most {_MAX_STEPS} steps; got {n_steps:.3g}")
    if faults is not None and not isinstance(faults, FaultSet):
        raise InputError(f"faults of simulate must be a FaultSet; got {type(faults).__name__}")
    fault = FaultRuntime(faults, env, pose, seed=int(seed), dt_s=dt_s, robot=robot, lidar=lidar, odometry=odometry)
    robot, lidar, odometry = fault.robot, fault.lidar, fault.odometry

    children = np.random.SeedSequence(int(seed)).spawn(n_rob)
    streams = [c.spawn(2) for c in children]
    rng_lidar = [np.random.default_rng(s[0]) for s in streams]
    rng_odom = [np.random.default_rng(s[1]) for s in streams]
    scan_env = fault.sensor_env
    if parallel and "parallel" in inspect.signature(scan_env.cast).parameters:
        scan_env = _Threaded(scan_env)

    shape = (n_rob, n_steps)
    rec: dict[str, np.ndarray] = {k: np.full(shape, np.nan) for k in (
        "v_cmd_mps", "omega_cmd_radps", "v_applied_mps", "omega_applied_radps", "d_wall_est_m", "theta_err_rad",
        "d_err_m", "theta_wall_rad", "true_distance_m", "clearance_m")}
    pose_true = np.full((n_rob, n_steps, 3), np.nan)
    pose_odom = np.full((n_rob, n_steps, 3), np.nan)
    mode = np.zeros(shape, np.int8)
    side = np.zeros(shape, np.int8)
    saturated = np.zeros(shape, bool)
    n_rec = np.zeros(n_rob, np.int64)
    events: list[list[tuple[float, int, int, str]]] = [[] for _ in range(n_rob)]
    points: list[list[np.ndarray]] = [[] for _ in range(n_rob)]
    prev_mode = np.full(n_rob, -1, np.int64)
    in_contact = np.zeros(n_rob, bool)
    collisions = np.zeros(n_rob, np.int64)
    collision_t = np.full(n_rob, np.nan)
    active = np.ones(n_rob, bool)
    odom = pose.copy()
    v_prev = np.zeros(n_rob)
    w_prev = np.zeros(n_rob)
    last_pose = pose.copy()  # pose at the previous step, for contact-time bisection
    for c in controllers:
        c.reset()
    # the array paths (and the compiled loop) step fault-free runs; faults go through each controller's step()
    batch = _array_batch(controllers) if not fault.faults else None
    report_every = max(1, n_steps // 100)

    first_step = 0  # the compiled loop (fastloop.py) runs the steps below when it can; this loop is its reference
    if batch is not None and fastloop.supports(env, batch):
        first_step = fastloop.run(
            env, batch, lidar=lidar, robot=robot, odometry=odometry, dt_s=dt_s, n_steps=n_steps,
            stop_on_collision=stop_on_collision, scan_points_every=scan_points_every, rng_lidar=rng_lidar,
            rng_odom=rng_odom, parallel=parallel, progress=progress, loop=dict(
                rec=rec, pose=pose, odom=odom, last_pose=last_pose, v_prev=v_prev, w_prev=w_prev,
                in_contact=in_contact, active=active, collisions=collisions, collision_t=collision_t,
                pose_true=pose_true, pose_odom=pose_odom, mode=mode, side=side, saturated=saturated, n_rec=n_rec,
                events=events, points=points, prev_mode=prev_mode))
    for i in range(first_step, n_steps):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        t = i * dt_s
        p = pose[idx]
        world = fault.world(env, t)
        clear = world.clearance(p[:, :2])
        contact = clear < robot.radius_m
        onset = contact & ~in_contact[idx]
        if np.any(onset):
            jj = idx[onset]
            collisions[jj] += 1
            first = jj[np.isnan(collision_t[jj])]
            if first.size:
                if i == 0:
                    collision_t[first] = 0.0
                else:
                    tau = _bisect_contact(world, last_pose[first], v_prev[first], w_prev[first], dt_s, robot.radius_m)
                    collision_t[first] = (i - 1) * dt_s + tau
        in_contact[idx] = contact

        ranges, stamps = fault.scans(scan_env, idx, p, t, [rng_lidar[j] for j in idx])
        if batch is not None:
            v_req, w_req, sgn, md, sat, est = _step_arrays(batch, idx, ranges, odom[idx], t, lidar, parallel,
                                                           events, prev_mode)
        else:
            v_req = np.empty(idx.size)
            w_req = np.empty(idx.size)
            est = np.full((idx.size, 4), np.nan)
            sgn = np.empty(idx.size)
            md = np.empty(idx.size, np.int64)
            sat = np.zeros(idx.size, bool)
            for q, j in enumerate(idx):
                cmd, st = controllers[j].step(to_scan(ranges[q], lidar, float(stamps[q])), Pose2D(*odom[j]), t)
                v_req[q] = cmd.v_mps
                w_req[q] = cmd.omega_radps
                sgn[q] = st.side.sign
                md[q] = int(st.mode)
                sat[q] = bool(st.saturated)
                e = st.estimate
                if e is not None:
                    est[q] = (e.d_wall_m, e.theta_err_rad, e.d_err_m, e.theta_wall_rad)
                if md[q] != prev_mode[j]:
                    if prev_mode[j] >= 0:
                        events[j].append((t, int(prev_mode[j]), int(md[q]), str(st.switch_reason)))
                    prev_mode[j] = md[q]
        v_app, w_app = limit_command(v_req, w_req, v_prev[idx], w_prev[idx], dt_s, robot)
        v_app, w_app = fault.actuate(v_app, w_app, v_prev[idx], w_prev[idx])

        pose_true[idx, i] = p
        pose_odom[idx, i] = odom[idx]
        rec["v_cmd_mps"][idx, i] = v_req
        rec["omega_cmd_radps"][idx, i] = w_req
        rec["v_applied_mps"][idx, i] = v_app
        rec["omega_applied_radps"][idx, i] = w_app
        for k, name_k in enumerate(("d_wall_est_m", "theta_err_rad", "d_err_m", "theta_wall_rad")):
            rec[name_k][idx, i] = est[:, k]
        rec["true_distance_m"][idx, i] = world.side_distance(p, sgn, lidar.range_max_m)
        rec["clearance_m"][idx, i] = clear
        mode[idx, i] = md
        side[idx, i] = sgn
        saturated[idx, i] = sat
        n_rec[idx] = i + 1
        if scan_points_every and i % scan_points_every == 0:
            _keep_points(points, idx, ranges, p, lidar)

        moving = ~contact if stop_on_collision else np.ones(idx.size, bool)
        if stop_on_collision:
            active[idx[contact]] = False
        mv = idx[moving]
        last_pose[mv] = pose[mv]
        v_true, w_true = fault.motion(mv, pose[mv], v_app[moving], w_app[moving], t)
        pose[mv] = integrate_unicycle(pose[mv], v_true, w_true, dt_s)
        odom[mv] = advance_odometry(odom[mv], v_app[moving], w_app[moving], dt_s, odometry, [rng_odom[j] for j in mv])
        v_prev[mv] = v_app[moving]
        w_prev[mv] = w_app[moving]
        if progress is not None and (i + 1) % report_every == 0:
            progress((i + 1) / n_steps)
    if progress is not None:
        progress(1.0)

    results = []
    for j in range(n_rob):
        m = int(n_rec[j])
        ev = events[j]
        meta: dict[str, Any] = {"name": name, "seed": int(seed), "robot_index": j,
                                "d_des_m": _param(controllers[j], "d_des_m"), "v_mps": _param(controllers[j], "v_mps")}
        meta.update(dict(metadata or {}))
        pts = np.concatenate(points[j]).astype(np.float32, copy=False) if points[j] else np.zeros((0, 2), np.float32)
        results.append(RunResult(
            t_s=np.arange(m) * dt_s, pose_true=pose_true[j, :m].copy(), pose_odom=pose_odom[j, :m].copy(),
            **{k: a[j, :m].copy() for k, a in rec.items()},
            mode=mode[j, :m].copy(), side_sign=side[j, :m].copy(), saturated=saturated[j, :m].copy(),
            switch_t_s=np.array([e[0] for e in ev], float), switch_from=np.array([e[1] for e in ev], np.int8),
            switch_to=np.array([e[2] for e in ev], np.int8), switch_reason=tuple(e[3] for e in ev),
            collided=bool(collisions[j] > 0), collisions=int(collisions[j]), collision_t_s=float(collision_t[j]),
            scan_points_xy=pts, dt_s=float(dt_s), radius_m=float(robot.radius_m), metadata=meta))
    return results


def _array_batch(controllers: Sequence[Controller]) -> Any:
    """The controllers joined for stepping from arrays, when their class offers it (``array_batch``), else None."""
    join = getattr(type(controllers[0]), "array_batch", None)
    return join(controllers) if join is not None else None


def _step_arrays(batch: Any, idx: np.ndarray, ranges: np.ndarray, odom: np.ndarray, t: float, lidar: LidarParams,
                 parallel: bool, events: list[list[tuple[float, int, int, str]]], prev_mode: np.ndarray
                 ) -> tuple[np.ndarray, ...]:
    """One step of robots ``idx`` through ``batch.step_arrays``: what the per-robot loop records, and the events."""
    out = batch.step_arrays(ranges, odom, t, angle_min_rad=lidar.angle_min_rad,
                            angle_increment_rad=lidar.angle_increment_rad, range_min_m=lidar.range_min_m,
                            range_max_m=lidar.range_max_m, stamp_s=t, robots=idx, parallel=parallel)
    md = out.mode.astype(np.int64)
    for q in np.flatnonzero(md != prev_mode[idx]):
        j = idx[q]
        if prev_mode[j] >= 0:
            events[j].append((t, int(prev_mode[j]), int(md[q]),
                              batch.reason(int(j), int(out.reason_code[q]), int(out.reason_arg[q]))))
        prev_mode[j] = md[q]
    est = np.column_stack((out.d_wall_m, out.theta_err_rad, out.d_err_m, out.theta_wall_rad))
    return out.v_mps.copy(), out.omega_radps.copy(), out.side_sign.astype(float), md, out.saturated.copy(), est


def _param(controller: Any, key: str) -> float | None:
    value = getattr(getattr(controller, "params", None), key, None)
    try:
        return None if value is None else float(value)
    except (TypeError, ValueError):
        return None


class _Threaded:
    """An environment whose ``cast`` runs with ``parallel=True`` (for environments that take that flag)."""

    def __init__(self, env: Environment) -> None:
        self._env = env

    def cast(self, origins_xy: np.ndarray, angles_rad: np.ndarray, range_max_m: float) -> np.ndarray:
        return self._env.cast(origins_xy, angles_rad, range_max_m, parallel=True)  # type: ignore[call-arg]

    def __getattr__(self, name: str) -> Any:
        return getattr(self._env, name)


def _keep_points(points: list[list[np.ndarray]], idx: np.ndarray, ranges: np.ndarray, p: np.ndarray,
                 lidar: LidarParams) -> None:
    pts = endpoints_world(ranges, p, lidar)
    for j, part in zip(idx, np.split(pts, np.cumsum(np.isfinite(ranges).sum(axis=1))[:-1])):
        points[j].append(part)
