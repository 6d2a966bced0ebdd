"""The closed loop: true pose -> noisy scan -> controller -> actuator limits -> exact motion; odometry alongside.

The controller sees only the scan (taken at the true pose, with noise) and the odometry pose, never the truth. One
step at ``t_i = i dt``:

1. scan at the true pose (one batched cast for all robots), clearance and contact check;
2. ``controller.step(scan, odom_pose, t_i) -> (Command, Status)``;
3. the command is saturated in magnitude and rate (:func:`~contourfollow.sim.robot.limit_command`);
4. the true pose is integrated exactly over ``dt``; the odometry integrates the applied command with noise.

``faults`` (a :class:`~contourfollow.sim.faults.FaultSet`) changes the scans, the world, the actuators and the
odometry (:mod:`contourfollow.sim._kfaults`); without faults nothing changes. The loop is compiled
(:mod:`contourfollow.sim._kloop`, driven by :mod:`contourfollow.sim.loop`); a controller that is a plain Python
object is stepped between its compiled sensing and actuation phases.

A robot whose disc touches geometry (clearance < radius) has collided; by default its run ends there. Each contact
onset is the robot's own (``collisions_robot_moving``: its move over the step the contact began in went towards
the touched obstacle, faster than 1 mm/s) or not (``collisions_robot_stopped``: the moving disc ran into a robot
standing, turning on the spot or moving away).

Randomness: ``seed`` makes a :class:`numpy.random.SeedSequence`; robot ``j`` of a batch uses child ``j`` (split into
a lidar and an odometry stream), so robot 0 of :func:`simulate_batch` reproduces :func:`simulate` with the same seed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from contourfollow.errors import InputError
from contourfollow.sim import loop
from contourfollow.sim.environment import Environment
from contourfollow.sim.fault_runtime import FaultRuntime
from contourfollow.sim.faults import FaultSet
from contourfollow.sim.lidar import LidarParams
from contourfollow.sim.result import RunResult
from contourfollow.sim.robot import OdometryModel, RobotParams
from contourfollow.types import Command, Pose2D, Status  # noqa: F401 (Command, Status: the examples)

__all__ = ["Controller", "RunResult", "simulate", "simulate_batch"]

_MAX_STEPS = 10_000_000  # steps per robot: the recorded arrays must fit in memory


class Controller(Protocol):
    """Anything with ``reset()`` and ``step(scan, odom_pose, t_s) -> (Command, Status)``.

    Such a controller is stepped in Python between the loop's compiled sensing and actuation; when every
    controller is a :class:`~contourfollow.controller.follower.ContourFollower`, the whole loop runs compiled,
    with the same results.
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
    return simulate_batch(
        env,
        [controller],
        [start],
        duration_s=duration_s,
        dt_s=dt_s,
        robot=robot,
        lidar=lidar,
        odometry=odometry,
        seed=seed,
        stop_on_collision=stop_on_collision,
        progress=progress,
        name=name,
        metadata=metadata,
        scan_points_every=scan_points_every,
        faults=faults,
    )[0]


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
    array) of the same length N; ``parallel`` spreads the robots of a compiled loop over numba's threads. ``env``
    is a :class:`~contourfollow.sim.world.SegmentWorld` or an :class:`~contourfollow.sim.grid.OccupancyGrid`. The
    robots do not see each other. Returns one :class:`RunResult` per robot; robot ``j`` uses seed child ``j``.
    """
    robot = RobotParams() if robot is None else robot
    lidar = LidarParams() if lidar is None else lidar
    odometry = OdometryModel() if odometry is None else odometry
    for what, value, cls in (
        ("robot", robot, RobotParams),
        ("lidar", lidar, LidarParams),
        ("odometry", odometry, OdometryModel),
    ):
        if not isinstance(value, cls):
            raise InputError(f"{what} of simulate must be a {cls.__name__}; got {type(value).__name__}")
    if not isinstance(env, Environment):
        raise InputError(
            f"env of simulate must be an Environment (cast, clearance, side_distance, bounds, is_free); "
            f"got {type(env).__name__}"
        )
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
        raise InputError(
            f"simulate_batch needs as many controllers as starts (>= 1); got {len(controllers)} and {n_rob}"
        )
    if not np.all(np.isfinite(pose)):
        raise InputError("start of simulate must be a finite pose; got non-finite values")
    n_steps = max(1, math.ceil(duration_s / dt_s - 1e-9))
    if n_steps > _MAX_STEPS:
        raise InputError(f"duration_s / dt_s of simulate must give at most {_MAX_STEPS} steps; got {n_steps:.3g}")
    if faults is not None and not isinstance(faults, FaultSet):
        raise InputError(f"faults of simulate must be a FaultSet; got {type(faults).__name__}")
    fault = FaultRuntime(faults, env, pose, seed=int(seed), dt_s=dt_s, robot=robot, lidar=lidar, odometry=odometry)
    children = np.random.SeedSequence(int(seed)).spawn(n_rob)
    streams = [c.spawn(2) for c in children]
    out = loop.run(
        env,
        fault.sensor_env,
        controllers,
        pose,
        fault=fault,
        lidar=fault.lidar,
        robot=fault.robot,
        odometry=fault.odometry,
        dt_s=dt_s,
        n_steps=n_steps,
        stop_on_collision=stop_on_collision,
        scan_points_every=scan_points_every,
        rng_lidar=[np.random.default_rng(s[0]) for s in streams],
        rng_odom=[np.random.default_rng(s[1]) for s in streams],
        parallel=parallel,
        progress=progress,
    )
    if progress is not None:
        progress(1.0)
    floats, pose_true, pose_odom, mode, side, saturated = out["rec"]
    rec = dict(zip(loop.REC_NAMES, floats, strict=True))
    n_rec, collisions, collision_t = out["n_rec"], out["collisions"], out["collision_t"]
    moving, stopped = out["collisions_robot_moving"], out["collisions_robot_stopped"]
    results = []
    for j in range(n_rob):
        m = int(n_rec[j])
        ev = out["events"][j]
        meta: dict[str, Any] = {
            "name": name,
            "seed": int(seed),
            "robot_index": j,
            "d_des_m": _param(controllers[j], "d_des_m"),
            "v_mps": _param(controllers[j], "v_mps"),
        }
        meta.update(dict(metadata or {}))
        pts = out["points"][j]
        pts = np.concatenate(pts).astype(np.float32, copy=False) if pts else np.zeros((0, 2), np.float32)
        results.append(
            RunResult(
                t_s=np.arange(m) * dt_s,
                pose_true=pose_true[j, :m].copy(),
                pose_odom=pose_odom[j, :m].copy(),
                **{k: a[j, :m].copy() for k, a in rec.items()},
                mode=mode[j, :m].copy(),
                side_sign=side[j, :m].copy(),
                saturated=saturated[j, :m].copy(),
                switch_t_s=np.array([e[0] for e in ev], float),
                switch_from=np.array([e[1] for e in ev], np.int8),
                switch_to=np.array([e[2] for e in ev], np.int8),
                switch_reason=tuple(e[3] for e in ev),
                collided=bool(collisions[j] > 0),
                collisions=int(collisions[j]),
                collisions_robot_moving=int(moving[j]),
                collisions_robot_stopped=int(stopped[j]),
                collision_t_s=float(collision_t[j]),
                scan_points_xy=pts,
                dt_s=float(dt_s),
                radius_m=float(robot.radius_m),
                metadata=meta,
            )
        )
    return results


def _param(controller: Any, key: str) -> float | None:
    value = getattr(getattr(controller, "params", None), key, None)
    try:
        return None if value is None else float(value)
    except (TypeError, ValueError):
        return None
