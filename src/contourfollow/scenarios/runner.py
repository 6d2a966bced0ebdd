"""Running a scenario: build its world, pick its start, simulate, measure, and check its acceptance thresholds."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from contourfollow.controller.centre import follower_for
from contourfollow.controller.params import FollowerParams, from_dict, preset
from contourfollow.errors import InputError
from contourfollow.evaluation import metrics as metrics_mod
from contourfollow.scenarios import Scenario, build_dataclass
from contourfollow.sim.environment import Environment
from contourfollow.sim.faults import FaultSet
from contourfollow.sim.lidar import LidarParams
from contourfollow.sim.result import RunResult
from contourfollow.sim.robot import OdometryModel, RobotParams
from contourfollow.sim.simulator import Controller, simulate
from contourfollow.types import Pose2D


@dataclass(frozen=True)
class RunOutput:
    """What one scenario run produced."""

    scenario: Scenario
    params: FollowerParams
    env: Environment
    start: Pose2D
    result: RunResult
    metrics: metrics_mod.Metrics


def _expand(obstacle: dict[str, Any]) -> dict[str, Any]:
    """Scenario-level shapes that expand into world shapes: ``wave`` (a sinusoidal wall) and ``ellipse``."""
    if obstacle.get("type") == "ellipse":
        known_e = {"type", "center", "semi_axes", "points", "glass"}
        for key in obstacle:
            if key not in known_e:
                raise InputError(f"unknown key {key!r} in an ellipse obstacle; known: {', '.join(sorted(known_e))}")
        cx, cy = (float(v) for v in obstacle["center"])
        a, b = (float(v) for v in obstacle["semi_axes"])
        t = np.linspace(0.0, 2 * math.pi, int(obstacle.get("points", 720)), endpoint=False)
        pts = np.column_stack((cx + a * np.cos(t), cy + b * np.sin(t))).tolist()
        return {"type": "polygon", "points": pts, **({"glass": obstacle["glass"]} if "glass" in obstacle else {})}
    if obstacle.get("type") != "wave":
        return obstacle
    known = {"type", "start", "length", "amplitude", "wavelength", "step", "glass"}
    for key in obstacle:
        if key not in known:
            raise InputError(f"unknown key {key!r} in a wave obstacle; known: {', '.join(sorted(known))}")
    x0, y0 = (float(v) for v in obstacle["start"])
    length, amp, lam = float(obstacle["length"]), float(obstacle["amplitude"]), float(obstacle["wavelength"])
    step = float(obstacle.get("step", 0.05))
    x = np.arange(0.0, length + 1e-9, step)
    pts = np.column_stack((x0 + x, y0 + amp * np.sin(2 * math.pi * x / lam)))
    return {"type": "polyline", "points": pts.tolist(), **({"glass": obstacle["glass"]} if "glass" in obstacle else {})}


def build_env(scenario: Scenario) -> Environment:
    """The scenario's world: a segment world from its YAML, or its occupancy-grid map."""
    if scenario.unavailable is not None:
        raise InputError(f"scenario {scenario.name} cannot run: {scenario.unavailable}")
    if scenario.map_path is not None:
        from contourfollow.sim.grid import load_map

        return load_map(scenario.map_path)
    from contourfollow.sim.world import world_from_dict

    world = dict(scenario.world or {})
    world["obstacles"] = [_expand(o) for o in world.get("obstacles", [])]
    return world_from_dict(world, scenario.source)


def controller_params(
    scenario: Scenario,
    *,
    preset_name: str | None = None,
    speed_mps: float | None = None,
    distance_m: float | None = None,
    side: str | None = None,
    params: Mapping[str, Any] | None = None,
) -> FollowerParams:
    """The scenario's controller parameters with command-line overrides (a preset keeps the scenario's d and v).

    ``params`` is a nested mapping of parameter overrides (as in a parameter YAML file, e.g.
    ``{"turn": {"k_theta_per_rad": 6.0}}``), applied after the preset and before speed, distance and side.
    """
    p = scenario.controller
    if preset_name is not None:
        p = dataclasses.replace(preset(preset_name), d_des_m=p.d_des_m, v_mps=p.v_mps, side=p.side)
    if params:
        p = from_dict(dict(params), base=p, source=f"{scenario.source}: parameter overrides")
    changes: dict[str, Any] = {}
    if speed_mps is not None:
        changes["v_mps"] = speed_mps
        if speed_mps > p.limits.v_max_mps:
            changes["limits"] = dataclasses.replace(p.limits, v_max_mps=speed_mps)
    if distance_m is not None:
        changes["d_des_m"] = distance_m
    if side is not None:
        changes["side"] = side
    return dataclasses.replace(p, **changes) if changes else p


def run(
    scenario: Scenario,
    seed: int,
    *,
    duration_s: float | None = None,
    start: Pose2D | None = None,
    preset_name: str | None = None,
    speed_mps: float | None = None,
    distance_m: float | None = None,
    side: str | None = None,
    params: Mapping[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
    controller: Controller | None = None,
    env: Environment | None = None,
    faults: FaultSet | None = None,
) -> RunOutput:
    """Run ``scenario`` once with ``seed``; arguments override the scenario's own settings.

    ``controller`` replaces the contour follower (for baselines); it must have ``reset`` and ``step``. The default
    is :func:`~contourfollow.controller.centre.follower_for` of the parameters (a ContourFollower, or the
    CentreFollower for side ``centre``), with
    ``limits.accel_max_mps2`` set to the simulated robot's ``accel_max_mps2``.
    ``faults`` are added to the scenario's own (a kind in both takes the argument's settings); they are listed
    under ``faults`` in the metrics.
    """
    setup = prepare(
        scenario,
        seed,
        duration_s=duration_s,
        start=start,
        preset_name=preset_name,
        speed_mps=speed_mps,
        distance_m=distance_m,
        side=side,
        params=params,
        env=env,
        faults=faults,
    )
    fparams, env, robot, lidar, odom, pose, duration = (
        setup.params,
        setup.env,
        setup.robot,
        setup.lidar,
        setup.odometry,
        setup.start,
        setup.duration_s,
    )
    ctrl = controller if controller is not None else follower_for(fparams)
    fs = scenario.faults.merged(faults or FaultSet())
    result = simulate(
        env,
        ctrl,
        pose,
        duration_s=duration,
        dt_s=fparams.dt_s,
        robot=robot,
        lidar=lidar,
        odometry=odom,
        seed=seed,
        progress=progress,
        name=scenario.name,
        metadata={"d_des_m": fparams.d_des_m, "v_mps": fparams.v_mps, "source": scenario.source},
        faults=fs,
    )
    centre = fparams.side == "centre" and controller is None
    m = metrics_mod.compute(
        result,
        scenario=scenario.name,
        seed=seed,
        d_des_m=fparams.d_des_m,
        lap_centre_xy=scenario.lap_centre,
        error_m=metrics_mod.centre_offset_m(result, env) if centre else None,
    )
    if centre:
        m = dataclasses.replace(m, side="centre")
    if fs:
        m = dataclasses.replace(m, extra={**m.extra, "faults": fs.to_dict()})
    return RunOutput(scenario, fparams, env, pose, result, m)


@dataclass(frozen=True)
class RunSetup:
    """What a run is built from: the controller's parameters (told the robot's deceleration and footprint), the
    world, the robot, laser and odometry models, the start pose and the duration."""

    params: FollowerParams
    env: Environment
    robot: RobotParams
    lidar: LidarParams
    odometry: OdometryModel
    start: Pose2D
    duration_s: float


def prepare(
    scenario: Scenario,
    seed: int,
    *,
    duration_s: float | None = None,
    start: Pose2D | None = None,
    preset_name: str | None = None,
    speed_mps: float | None = None,
    distance_m: float | None = None,
    side: str | None = None,
    params: Mapping[str, Any] | None = None,
    env: Environment | None = None,
    faults: FaultSet | None = None,
) -> RunSetup:
    """The :class:`RunSetup` of :func:`run` (same arguments, same checks), without running it."""
    for what, value in (("duration_s", duration_s), ("speed_mps", speed_mps), ("distance_m", distance_m)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise InputError(f"{what} of run must be a number; got {value!r}")
    if faults is not None and not isinstance(faults, FaultSet):
        raise InputError(f"faults of run must be a FaultSet (FaultSet.parse({{...}})); got {type(faults).__name__}")
    fparams = controller_params(
        scenario, preset_name=preset_name, speed_mps=speed_mps, distance_m=distance_m, side=side, params=params
    )
    env = build_env(scenario) if env is None else env
    robot = build_dataclass(RobotParams, scenario.robot, f"{scenario.source}: robot")
    lidar = build_dataclass(LidarParams, scenario.lidar, f"{scenario.source}: lidar")
    odom = build_dataclass(OdometryModel, scenario.odometry, f"{scenario.source}: odometry")
    if fparams.v_mps > robot.v_max_mps:
        raise InputError(f"speed {fparams.v_mps} m/s exceeds the robot's v_max_mps {robot.v_max_mps}")
    # the controller is told the simulated robot's deceleration (its speed governor: RobotLimits) and footprint
    fparams = dataclasses.replace(
        fparams,
        limits=dataclasses.replace(fparams.limits, accel_max_mps2=robot.accel_max_mps2),
        protect=dataclasses.replace(fparams.protect, footprint_radius_m=robot.radius_m),
    )
    pose = pick_start(scenario, env, fparams, robot, seed, start)
    duration = scenario.duration_s if duration_s is None else duration_s
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be > 0; got {duration}")
    return RunSetup(fparams, env, robot, lidar, odom, pose, float(duration))


def pick_start(
    scenario: Scenario, env: Environment, params: FollowerParams, robot: RobotParams, seed: int, start: Pose2D | None
) -> Pose2D:
    """An explicit start (checked for clearance), the scenario's, or an automatic one from the seed."""
    from contourfollow.sim.autostart import auto_start, check_start

    chosen = start if start is not None else scenario.start
    if chosen is not None:
        check_start(env, chosen, robot.radius_m)
        return chosen
    side = params.side if params.side in ("right", "left") else "right"
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5717]))
    return auto_start(env, rng, params.d_des_m, side, robot.radius_m)


#: the acceptance criteria (:class:`~contourfollow.scenarios.Acceptance` fields) that judge progress
PROGRESS_CRITERIA = ("min_laps", "reach", "return_to", "min_path_fraction", "max_idle_s")
#: the criteria that need the scenario's whole duration (not judged on a run cut short: :func:`progress_judged`)
WHOLE_RUN_CRITERIA = (*PROGRESS_CRITERIA, "min_settled_fraction", "all_p95_max_m")
#: the acceptance failures that say the run was not accurate, by how their message starts ("settled distance
#: error p95 ...", "settled share ...", "wall-following distance error p95 ...")
_ACCURACY_PREFIXES = ("settled", "wall-following")


def failure_kinds(fails: Sequence[str]) -> list[str]:
    """What acceptance failures say broke, in order: ``collision``, ``accuracy`` (settled p95, settled share,
    wall-following p95) or ``progress``."""
    kinds = []
    for f in fails:
        kind = (
            "collision"
            if f.startswith("collisions")
            else "accuracy"
            if f.startswith(_ACCURACY_PREFIXES)
            else "progress"
        )
        if kind not in kinds:
            kinds.append(kind)
    return kinds


def progress_judged(out: RunOutput, duration_s: float | None) -> bool:
    """Whether a run asked for ``duration_s`` can be judged on progress and on the whole-run criteria: not when
    that cuts it short of the scenario's own duration (laps, reach and return, path length and idle time need the
    whole run, and the settled share and the wall-following p95 of a shortened run are mostly its first
    transient)."""
    return duration_s is None or duration_s >= out.scenario.duration_s - 1e-9


def judged_failures(out: RunOutput, duration_s: float | None, fails: Sequence[str] | None = None) -> list[str]:
    """``fails`` (default: :func:`check_acceptance`), without those of :data:`WHOLE_RUN_CRITERIA` unless
    :func:`progress_judged`."""
    pairs = acceptance_failures(out)
    fails = [message for _, message in pairs] if fails is None else list(fails)
    if not progress_judged(out, duration_s):
        whole = {message for what, message in pairs if what in WHOLE_RUN_CRITERIA}
        fails = [f for f in fails if f not in whole]
    return fails


def check_acceptance(out: RunOutput) -> list[str]:
    """The scenario's acceptance thresholds this run failed (empty when it passed), one message each."""
    return [message for _, message in acceptance_failures(out)]


def acceptance_failures(out: RunOutput) -> list[tuple[str, str]]:
    """``(criterion, message)`` of each acceptance threshold this run failed: the criterion is the
    :class:`~contourfollow.scenarios.Acceptance` field (``collisions_max``, ``settled_p95_max_m``,
    ``min_settled_fraction``, ``all_p95_max_m``, ``min_laps``, ``reach``, ``return_to``, ``min_path_fraction``,
    ``max_idle_s``), the message says what was measured against what."""
    acc, m, r = out.scenario.acceptance, out.metrics, out.result
    fails: list[tuple[str, str]] = []
    if m.collisions_robot_moving > acc.collisions_max:
        fails.append(
            (
                "collisions_max",
                f"collisions with the robot moving {m.collisions_robot_moving} > {acc.collisions_max} "
                f"(and {m.collisions_robot_stopped} with the robot stopped, hit by a moving obstacle)",
            )
        )
    p95 = m.distance_error_m.p95
    limit = settled_p95_limit_m(out)
    if math.isnan(p95):  # every sample is in a transient or outside wall following
        fails.append(
            (
                "settled_p95_max_m",
                f"settled distance error p95 undefined: no settled sample (the robot never settled on a "
                f"wall; limit {limit:.4f} m)",
            )
        )
    elif not p95 <= limit:
        fails.append(("settled_p95_max_m", f"settled distance error p95 {p95:.4f} m > {limit:.4f} m"))
    share = m.settled_fraction
    if not share >= acc.min_settled_fraction:
        fails.append(
            (
                "min_settled_fraction",
                f"settled share {share:.4f} < {acc.min_settled_fraction:g} ({round(share * r.n_steps)} of "
                f"{r.n_steps} steps settled wall following; {m.switches} mode switches)",
            )
        )
    all_p95 = m.distance_error_all_m.p95
    if acc.all_p95_max_m is not None and not all_p95 <= acc.all_p95_max_m:
        what = "undefined: no wall-following sample" if math.isnan(all_p95) else f"{all_p95:.4f} m"
        fails.append(
            (
                "all_p95_max_m",
                f"wall-following distance error p95 (transients included) {what} > {acc.all_p95_max_m:.4f} m",
            )
        )
    if acc.min_laps is not None and not (m.laps >= acc.min_laps):
        fails.append(("min_laps", f"laps {m.laps:.2f} < {acc.min_laps}"))
    xy = r.pose_true[:, :2]
    reach_i = None
    if acc.reach is not None:
        hit = np.flatnonzero(np.hypot(xy[:, 0] - acc.reach[0], xy[:, 1] - acc.reach[1]) <= acc.reach[2])
        if hit.size == 0:
            fails.append(("reach", f"never reached ({acc.reach[0]}, {acc.reach[1]})"))
        else:
            reach_i = int(hit[0])
    if acc.return_to is not None:
        tail = xy[reach_i:] if reach_i is not None else xy[:0]
        if not np.any(np.hypot(tail[:, 0] - acc.return_to[0], tail[:, 1] - acc.return_to[1]) <= acc.return_to[2]):
            fails.append(
                ("return_to", f"never returned to ({acc.return_to[0]}, {acc.return_to[1]}) after the reach point")
            )
    if acc.min_path_fraction is not None:
        need = acc.min_path_fraction * out.params.v_mps * r.duration_s
        if m.path_length_m < need:
            fails.append(("min_path_fraction", f"path length {m.path_length_m:.1f} m < {need:.1f} m"))
    if acc.max_idle_s is not None:
        idle = longest_idle_s(r, acc.idle_distance_m)
        if idle > acc.max_idle_s:
            fails.append(
                ("max_idle_s", f"{idle:.0f} s without moving {acc.idle_distance_m:g} m (limit {acc.max_idle_s:g} s)")
            )
    return fails


def settled_p95_limit_m(out: RunOutput) -> float:
    """The run's settled-p95 threshold: ``settled_p95_max_m`` plus ``settled_p95_cells`` cells of its map."""
    acc = out.scenario.acceptance
    return acc.settled_p95_max_m + acc.settled_p95_cells * float(getattr(out.env, "resolution_m", 0.0))


def longest_idle_s(result: RunResult, distance_m: float) -> float:
    """Longest time window in which the robot stayed within ``distance_m`` of where the window started."""
    xy, t = result.pose_true[:, :2], result.t_s
    longest, i = 0.0, 0
    n = xy.shape[0]
    while i < n:
        d = np.hypot(xy[i:, 0] - xy[i, 0], xy[i:, 1] - xy[i, 1])
        away = np.flatnonzero(d >= distance_m)
        j = i + int(away[0]) if away.size else n - 1
        longest = max(longest, float(t[j] - t[i]))
        if not away.size:
            break
        i += max(1, int(away[0]) // 2)
    return longest
