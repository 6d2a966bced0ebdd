"""Running a navigation task: a scenario's world, a start, a goal (given or drawn from the seed), the
:class:`~contourfollow.navigation.navigator.Navigator` in the simulator, and its results against the truth."""

from __future__ import annotations

import dataclasses
import io
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.navigation.navigator import Behaviour, Navigator, behaviour_shares
from contourfollow.navigation.params import NavigatorParams
from contourfollow.scenarios import Scenario, runner
from contourfollow.sim.faults import FaultSet
from contourfollow.sim.result import RunResult
from contourfollow.sim.simulator import simulate
from contourfollow.types import Pose2D

#: ``--goal auto``: the goal is at least this much path from the start
AUTO_GOAL_MIN_PATH_M = 10.0
#: ``--goal auto``: goals keep this much more than the follower's distance from every obstacle
AUTO_GOAL_MARGIN_M = 0.1
#: the time budget of a navigation run without ``duration_s``: this many times the time of the true shortest path
#: (the straight line when there is none), plus BUDGET_EXTRA_S
BUDGET_FACTOR = 10.0
BUDGET_EXTRA_S = 120.0


@dataclass(frozen=True)
class NavOutput:
    """What one navigation run produced: the run's setup, the goal, the record and the metrics (a dict, written
    to metrics.json)."""

    scenario: Scenario
    setup: runner.RunSetup
    nav_params: NavigatorParams
    goal_xy_m: tuple[float, float]
    result: RunResult
    behaviours: np.ndarray
    events: tuple[Any, ...]
    metrics: dict[str, Any]

    @property
    def start(self) -> Pose2D:
        """The true start pose."""
        return self.setup.start

    def to_csv(self, path: str | Path) -> None:
        """The run's trace (:meth:`RunResult.to_csv`) with the navigator's ``behaviour`` per row
        (:class:`~contourfollow.navigation.navigator.Behaviour` values)."""
        buf = io.StringIO()
        self.result.to_csv(buf)
        lines = buf.getvalue().splitlines()
        rows = [lines[0] + ",behaviour"]
        rows += [f"{line},{int(b)}" for line, b in zip(lines[1:], self.behaviours, strict=True)]
        Path(path).write_text("\n".join(rows) + "\n")


def parse_goal(text: str, what: str = "--goal") -> tuple[float, float] | None:
    """``"auto"`` -> None; ``"X,Y"`` -> two finite floats (m); InputError otherwise."""
    if text.strip().lower() == "auto":
        return None
    parts = text.split(",")
    try:
        x, y = (float(p) for p in parts)
    except ValueError:
        raise InputError(f"{what} must be X,Y in metres or 'auto'; got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"{what} must be two finite numbers; got {text!r}")
    return x, y


def check_goal(env: Any, goal_xy: tuple[float, float], radius_m: float) -> None:
    """InputError when the goal is off the map or inside (or within ``radius_m`` of) an obstacle."""
    x, y = goal_xy
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"goal must be finite; got ({x}, {y})")
    xmin, ymin, xmax, ymax = env.bounds()
    if not (xmin <= x <= xmax and ymin <= y <= ymax):
        raise InputError(
            f"goal ({x:g}, {y:g}) is off the map (x in [{xmin:.2f}, {xmax:.2f}], y in [{ymin:.2f}, {ymax:.2f}])"
        )
    if not bool(np.asarray(env.is_free(np.array([[x, y]]), float(radius_m)))[0]):
        raise InputError(f"goal ({x:g}, {y:g}) is inside an obstacle or closer than {radius_m:g} m to one")


def auto_goal(env: Any, start: Pose2D, d_des_m: float, seed: int) -> tuple[float, float]:
    """A goal drawn from ``seed``: at least :data:`AUTO_GOAL_MIN_PATH_M` of path from ``start`` through the space
    a robot keeping ``d_des_m`` from walls reaches, ``d_des_m + AUTO_GOAL_MARGIN_M`` from every obstacle."""
    from contourfollow.sim.geodesic import draw_goal

    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x60A1]))
    res = float(getattr(env, "resolution_m", 0.05))
    return draw_goal(
        env,
        (start.x_m, start.y_m),
        rng,
        min_path_m=AUTO_GOAL_MIN_PATH_M,
        corridor_clearance_m=d_des_m - max(res, 0.02),
        goal_clearance_m=d_des_m + AUTO_GOAL_MARGIN_M,
    )


def navigate(
    scenario: Scenario,
    seed: int,
    *,
    goal: tuple[float, float] | None,
    strategy: str | None = None,
    side: str | None = None,
    nav_params: NavigatorParams | None = None,
    duration_s: float | None = None,
    start: Pose2D | None = None,
    preset_name: str | None = None,
    speed_mps: float | None = None,
    distance_m: float | None = None,
    params: Mapping[str, Any] | None = None,
    faults: FaultSet | None = None,
    progress: Callable[[float], None] | None = None,
    follower_factory: Callable[[Any, str], Any] | None = None,
    shortest_path: bool = True,
    wrap: Callable[[Any], Any] | None = None,
) -> NavOutput:
    """Drive to ``goal`` (world frame, None: drawn from the seed by :func:`auto_goal`) in ``scenario``.

    The odometry frame is the world frame at the start, so the goal is handed to the navigator as it is.
    ``follower_factory(follower_params, side)`` builds the wall follower of each side (default: the paper's
    controller); ``wrap(navigator)`` may wrap the navigator (a recorder) and must pass on its ``finished``;
    ``side`` forces the side of every contour; ``shortest_path`` computes the true shortest path for the
    metrics. Without ``duration_s`` the run may take :data:`BUDGET_FACTOR` times the time of the true shortest
    path, plus :data:`BUDGET_EXTRA_S` (the harness's time-out; the robot knows nothing of it).
    """
    nav = nav_params if nav_params is not None else NavigatorParams()
    if strategy is not None:
        nav = dataclasses.replace(nav, strategy=strategy)
    if side is not None:
        nav = dataclasses.replace(nav, side=side)
    setup = runner.prepare(
        scenario,
        seed,
        duration_s=1.0,
        start=start,
        preset_name=preset_name,
        speed_mps=speed_mps,
        distance_m=distance_m,
        side="right",
        params=params,
        faults=faults,
    )
    env, fp = setup.env, setup.params
    goal_xy = auto_goal(env, setup.start, fp.d_des_m, seed) if goal is None else goal
    check_goal(env, goal_xy, setup.robot.radius_m)
    shortest = math.nan
    if shortest_path or duration_s is None:
        from contourfollow.sim.geodesic import shortest_path_m

        shortest = shortest_path_m(env, (setup.start.x_m, setup.start.y_m), goal_xy, setup.robot.radius_m)
    if duration_s is None:
        length = (
            shortest
            if math.isfinite(shortest)
            else math.hypot(goal_xy[0] - setup.start.x_m, goal_xy[1] - setup.start.y_m)
        )
        duration_s = BUDGET_FACTOR * length / fp.v_mps + BUDGET_EXTRA_S
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"duration must be > 0; got {duration_s}")
    setup = dataclasses.replace(setup, duration_s=float(duration_s))
    followers = None
    if follower_factory is not None:
        followers = {s: follower_factory(dataclasses.replace(fp, side=s), s) for s in ("right", "left")}
    navigator = Navigator(goal_xy, fp, nav, followers=followers)
    fs = scenario.faults.merged(faults or FaultSet())
    result = simulate(
        env,
        navigator if wrap is None else wrap(navigator),
        setup.start,
        duration_s=setup.duration_s,
        dt_s=fp.dt_s,
        robot=setup.robot,
        lidar=setup.lidar,
        odometry=setup.odometry,
        seed=seed,
        progress=progress,
        name=scenario.name,
        metadata={"d_des_m": fp.d_des_m, "v_mps": fp.v_mps, "source": scenario.source},
        faults=fs,
    )
    behaviours = np.asarray(navigator.behaviours[: result.n_steps], dtype=np.int8)
    metrics = nav_metrics(
        result,
        behaviours,
        navigator,
        scenario=scenario.name,
        seed=seed,
        goal_xy=goal_xy,
        start=setup.start,
        shortest_path_m=shortest,
    )
    if fs:
        metrics["faults"] = fs.to_dict()
    return NavOutput(scenario, setup, nav, goal_xy, result, behaviours, tuple(navigator.events), metrics)


def nav_metrics(
    result: RunResult,
    behaviours: np.ndarray,
    navigator: Navigator,
    *,
    scenario: str,
    seed: int,
    goal_xy: tuple[float, float],
    start: Pose2D,
    shortest_path_m: float,
) -> dict[str, Any]:
    """The metrics.json of a navigation run (docs/navigation.md lists the keys)."""
    n = result.n_steps
    final_behaviour = Behaviour(int(behaviours[-1])) if behaviours.size else Behaviour.GO_TO_GOAL
    reached = final_behaviour is Behaviour.REACHED
    unreachable = final_behaviour is Behaviour.UNREACHABLE
    if result.collided:
        outcome = "collision"
    elif reached:
        outcome = "reached"
    elif unreachable:
        outcome = "unreachable"
    else:
        outcome = "timeout"
    xy_true = result.pose_true[:n, :2]
    path = float(np.sum(np.hypot(*np.diff(xy_true, axis=0).T))) if n > 1 else 0.0
    goal = np.asarray(goal_xy)
    err_odom = float(np.hypot(*(result.pose_odom[n - 1, :2] - goal))) if n else math.nan
    err_true = float(np.hypot(*(xy_true[-1] - goal))) if n else math.nan
    shares = behaviour_shares(behaviours)
    events = []
    for e in navigator.events:
        i = min(n - 1, int(round(e.t_s / result.dt_s)))
        events.append(
            {
                "t_s": round(e.t_s, 3),
                "kind": e.kind,
                "odom_xy_m": [round(e.x_m, 3), round(e.y_m, 3)],
                "true_xy_m": [round(float(xy_true[i, 0]), 3), round(float(xy_true[i, 1]), 3)],
                "side": e.side,
                "reason": e.reason,
            }
        )
    clear = result.clearance_m[:n]
    ratio = path / shortest_path_m if math.isfinite(shortest_path_m) and shortest_path_m > 0 and reached else None
    return {
        "scenario": scenario,
        "seed": int(seed),
        "strategy": navigator.nav.strategy,
        "start": [round(start.x_m, 4), round(start.y_m, 4), round(start.theta_rad, 4)],
        "goal_xy_m": [round(float(goal[0]), 4), round(float(goal[1]), 4)],
        "outcome": outcome,
        "reached": bool(reached),
        "unreachable_declared": bool(unreachable),
        "collided": bool(result.collided),
        "collisions": int(result.collisions),
        "collisions_robot_moving": int(result.collisions_robot_moving),
        "collisions_robot_stopped": int(result.collisions_robot_stopped),
        "min_clearance_m": float(np.nanmin(clear)) if clear.size and np.isfinite(clear).any() else None,
        "path_length_m": round(path, 4),
        "time_s": round(n * result.dt_s, 3),
        "final_goal_error_m": {"odom": round(err_odom, 4), "true": round(err_true, 4)},
        "shortest_path_m": round(shortest_path_m, 4) if math.isfinite(shortest_path_m) else None,
        "path_over_shortest": round(ratio, 4) if ratio is not None else None,
        "straight_line_m": round(float(np.hypot(goal[0] - start.x_m, goal[1] - start.y_m)), 4),
        "behaviour_shares": {k: round(v, 4) for k, v in shares.items()},
        "followed_m": round(navigator.followed_m, 3),
        "hits": sum(1 for e in navigator.events if e.kind == "hit"),
        "events": events,
    }
