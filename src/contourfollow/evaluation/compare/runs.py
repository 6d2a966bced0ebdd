"""The runs of a comparison: scenarios at a speed with the robot limits scaled, one task per (scenario, speed, seed)
running every controller on the same world, start and noise, and the record each run leaves.

Speed scaling. A scenario is written for its own speed v0 (the paper's: 0.15 or 0.2 m/s; 0.3 m/s on a bare map).
At a speed v the factor is k = v / v0 and

* the controller's ``limits.omega_max_radps`` and the simulated robot's ``omega_max_radps``, ``accel_max_mps2`` and
  ``alpha_max_radps2`` are multiplied by k, the ``v_max`` limits raised to v when below it, and the controller's
  ``limits.accel_max_mps2`` is the robot's (the contour follower's speed governor);
* d_des, the controller gains and the control period are kept (each controller keeps the gains it has at v0);
* the duration (and an acceptance ``max_idle_s``) is divided by k, so that the path is as long as at v0 and the
  progress checks (laps, reach and return points, path fraction) mean the same.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.evaluation.baselines import make_controller
from contourfollow.io.inputs import did_you_mean
from contourfollow.scenarios import Scenario, build_dataclass, builtin_names, load, runner
from contourfollow.sim.grid import SHIPPED_MAPS, shipped_map
from contourfollow.sim.robot import RobotParams

PAPER = "paper"  # the speed label of "each scenario's own speed"
#: |true distance - d_des| is capped here in the whole-run statistic (a robot that left the wall counts once, large)
TRACK_CAP_M = 1.0
#: the whole-run statistic starts when the true error first comes within this band
TRACK_BAND_M = 0.02
_PATH_POINTS = 1500


@dataclass(frozen=True)
class ScenarioRef:
    """A scenario as named on the command line: its display name, what :func:`scenarios.load` takes and the token
    that names it again on a command line."""

    name: str
    source: str
    token: str


def default_scenarios() -> list[ScenarioRef]:
    """Every available registered scenario (``contourfollow list``) but those that hold a corridor's centre (the
    baselines follow one wall), then each shipped map no scenario runs on."""
    available = [
        n
        for n in builtin_names()
        if load(n).unavailable is None  # sri-kwing needs the unshipped data folder
        and load(n).controller.side != "centre"
    ]
    refs = [ScenarioRef(n, n, n) for n in available]
    used = {load(n).map_path for n in available}
    for m in SHIPPED_MAPS:
        path = shipped_map(m)
        if path.resolve() not in {p.resolve() for p in used if p is not None}:
            refs.append(ScenarioRef(m, str(path), m))
    return refs


def resolve_scenario(token: str) -> ScenarioRef:
    """A registered scenario name, a shipped map name (``willow``, ``aces``) or a scenario / map YAML path."""
    token = token.strip()
    if token in builtin_names():
        return ScenarioRef(token, token, token)
    if token in SHIPPED_MAPS:
        return ScenarioRef(token, str(shipped_map(token)), token)
    path = Path(token)
    if token.endswith((".yaml", ".yml")) or path.exists():
        load(token)  # fails here, with its own message, when the file is bad
        return ScenarioRef(path.stem, token, token)
    known = builtin_names() + list(SHIPPED_MAPS)
    raise InputError(
        f"unknown scenario {token!r}{did_you_mean(token, known)}; known: {', '.join(known)}, "
        "or a scenario / map YAML path"
    )


def parse_speed(text: str) -> str:
    """``paper`` or a speed in m/s (> 0), as a canonical label."""
    t = text.strip().lower()
    if t == PAPER:
        return PAPER
    try:
        v = float(t)
    except ValueError:
        raise InputError(f"a speed must be 'paper' or a number in m/s; got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"a speed must be > 0 m/s; got {text!r}")
    return f"{v:g}"


def at_speed(scenario: Scenario, speed: str, duration_s: float | None = None) -> Scenario:
    """The scenario at ``speed`` (a :func:`parse_speed` label) with its limits and duration scaled (module doc).

    ``duration_s`` replaces the scenario's duration at its own speed before the scaling.
    """
    p = scenario.controller
    v = p.v_mps if speed == PAPER else float(speed)
    k = v / p.v_mps
    robot = build_dataclass(RobotParams, scenario.robot, f"{scenario.source}: robot")
    robot = dataclasses.replace(
        robot,
        v_max_mps=max(robot.v_max_mps, v),
        omega_max_radps=k * robot.omega_max_radps,
        accel_max_mps2=None if robot.accel_max_mps2 is None else k * robot.accel_max_mps2,
        alpha_max_radps2=None if robot.alpha_max_radps2 is None else k * robot.alpha_max_radps2,
    )
    limits = dataclasses.replace(
        p.limits,
        v_max_mps=max(p.limits.v_max_mps, v),
        omega_max_radps=k * p.limits.omega_max_radps,
        accel_max_mps2=robot.accel_max_mps2,
    )
    acc = scenario.acceptance
    if acc.max_idle_s is not None:
        acc = dataclasses.replace(acc, max_idle_s=acc.max_idle_s / k)
    duration = (scenario.duration_s if duration_s is None else duration_s) / k
    return dataclasses.replace(
        scenario,
        controller=dataclasses.replace(p, v_mps=v, limits=limits),
        robot=dataclasses.asdict(robot),
        duration_s=duration,
        acceptance=acc,
    )


def progress_failures(out: runner.RunOutput) -> list[str]:
    """The scenario's progress checks this run failed (laps, reach, return, path fraction, idle): the acceptance of
    :func:`runner.check_acceptance` without its error, settled-share and collision thresholds."""
    return [msg for what, msg in runner.acceptance_failures(out) if what in runner.PROGRESS_CRITERIA]


def track_p95_m(out: runner.RunOutput) -> float:
    """p95 of |true distance - d_des| (capped at TRACK_CAP_M) over every step from the first one within
    TRACK_BAND_M, whatever the mode: the same statistic for every controller (NaN if never within the band)."""
    err = np.abs(out.result.true_distance_m - out.params.d_des_m)
    err = np.where(np.isfinite(err), np.minimum(err, TRACK_CAP_M), TRACK_CAP_M)
    inside = np.flatnonzero(err <= TRACK_BAND_M)
    return float(np.percentile(err[inside[0] :], 95)) if inside.size else math.nan


def record(out: runner.RunOutput, controller: str, scenario: str, speed: str, keep_path: bool) -> dict[str, Any]:
    """What the comparison keeps of one run (JSON-ready: NaN written as None by the caller's encoder)."""
    m, r = out.metrics, out.result
    n = max(1, r.n_steps)
    rec: dict[str, Any] = {
        "controller": controller,
        "scenario": scenario,
        "speed": speed,
        "v_mps": out.params.v_mps,
        "seed": m.seed,
        "duration_s": m.duration_s,
        "collided": m.collided,
        "collisions": m.collisions,
        "collisions_robot_moving": m.collisions_robot_moving,
        "collisions_robot_stopped": m.collisions_robot_stopped,
        "settled_mean_m": m.distance_error_m.mean,
        "settled_p95_m": m.distance_error_m.p95,
        "settled_max_m": m.distance_error_m.max,
        "settled_n": m.distance_error_m.n,
        "track_p95_m": track_p95_m(out),
        "progress_failures": progress_failures(out),
        "mode_fraction": {k: v / max(m.duration_s, 1e-12) for k, v in m.time_in_mode_s.items()},
        "max_abs_omega_radps": m.max_abs_omega_radps,
        "omega_max_radps": out.params.limits.omega_max_radps,
        "saturated_fraction": m.saturated_steps / n,
        "mean_abs_domega_dt_radps2": m.mean_abs_domega_dt_radps2,
        "path_length_m": m.path_length_m,
        "mean_speed_mps": m.mean_speed_mps,
        "top_speed_share": m.top_speed_share,
        "time_per_lap_s": m.time_per_lap_s,
    }
    if keep_path:
        xy = r.pose_true[:, :2]
        step = max(1, math.ceil(xy.shape[0] / _PATH_POINTS))
        rec["path_xy"] = np.round(xy[::step], 3).tolist()
    return rec


@dataclass(frozen=True)
class Task:
    """Every controller on one scenario at one speed with one seed (one world build, the same start and noise)."""

    scenario: ScenarioRef
    speed: str
    seed: int
    controllers: tuple[str, ...]
    duration_s: float | None = None
    keep_path: bool = False

    def cost(self) -> float:
        """Simulated seconds (a rough work estimate for the progress bar)."""
        sc = at_speed(load(self.scenario.source), self.speed, self.duration_s)
        return sc.duration_s * len(self.controllers)


def run_task(task: Task) -> list[dict[str, Any]]:
    """Run the task's controllers one after the other; one record each."""
    scenario = at_speed(load(task.scenario.source), task.speed, task.duration_s)
    env = runner.build_env(scenario)
    out_records = []
    for name in task.controllers:
        ctrl = make_controller(name, scenario.controller)
        out = runner.run(scenario, task.seed, controller=ctrl, env=env)
        out_records.append(record(out, name, task.scenario.name, task.speed, task.keep_path))
    return out_records
