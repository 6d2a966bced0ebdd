"""Ground-truth metrics of a run: RunResult -> Metrics (the ``metrics.json`` contract of DESIGN.md).

Distance error is |true distance to the followed contour - d_des|, where the true distance comes from the world
geometry (the nearest obstacle point on the followed side of the robot), never from the controller's estimate.

*Settled* (``distance_error_m``): a wall-following sample counts once the transient after the switch into wall
following is over: at least ``settle_min_s`` has passed since the switch, and the controller's own estimate of
|d~| has come within ``settle_band_m`` at least once since the switch (a rule a real robot could apply too). The
same statistics over all wall-following samples, transients included, are ``distance_error_all_m``, and the share
of all recorded steps that are settled samples is ``settled_fraction`` (low when the robot keeps leaving the wall:
a run that chatters between modes settles rarely, however well its few settled samples sit).

*Corridor centre* (``side = "centre"``): the error is the offset from the corridor's middle, half the difference
of the true distances to the right and the left wall, at the samples where both walls bound the robot (the sum of
the two distances within :data:`CENTRE_WIDTH_TOL_M` of its median over the run: not beside a door or a junction);
the settled rule is the same.

Speed: ``mean_speed_mps`` is the path length over the duration, ``top_speed_share`` the share of steps at which
the robot drove at least 95 % of the top speed (the controller's ``v_mps``), ``time_per_lap_s`` the duration over
the laps (scenarios with a lap centre, from half a lap on).

``collisions`` counts contact onsets; ``collisions_robot_moving`` those the robot drove into (its own move over
the step brought it towards what it touched) and ``collisions_robot_stopped`` those where an obstacle ran into a
robot standing, turning on the spot or moving away (see :class:`~contourfollow.sim.result.RunResult`).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from contourfollow.sim.result import RunResult
from contourfollow.types import Mode

#: ``top_speed_share``: the share of the steps at which the robot drove at least this share of the top speed
TOP_SPEED_SHARE = 0.95
#: ``time_per_lap_s`` (the run's duration over its laps) is given from this many laps on (NaN below)
MIN_LAPS_TIMED = 0.5
#: corridor centre: a sample is judged where the corridor's true width there is within this of its median
CENTRE_WIDTH_TOL_M = 0.02
#: corridor centre: the true side distances are looked for this far out
CENTRE_MAX_M = 5.0


@dataclass(frozen=True)
class SettleRule:
    """When a wall-following sample counts as settled (see the module docstring)."""

    settle_min_s: float = 2.0
    settle_band_m: float = 0.02


@dataclass(frozen=True)
class ErrorStats:
    """Summary statistics of an error signal in metres (NaN when there are no samples)."""

    mean: float
    rms: float
    p95: float
    max: float
    n: int

    @classmethod
    def of(cls, values: np.ndarray) -> ErrorStats:
        v = np.asarray(values, dtype=float)
        v = v[np.isfinite(v)]
        if v.size == 0:
            return cls(math.nan, math.nan, math.nan, math.nan, 0)
        return cls(
            float(v.mean()), float(np.sqrt(np.mean(v**2))), float(np.percentile(v, 95)), float(v.max()), int(v.size)
        )


@dataclass(frozen=True)
class Metrics:
    """The metrics of one run; :meth:`to_json` writes the DESIGN.md keys (and a few more)."""

    scenario: str
    seed: int
    duration_s: float
    side: str
    collided: bool
    collisions: int
    collisions_robot_moving: int
    collisions_robot_stopped: int
    min_clearance_m: float
    distance_error_m: ErrorStats
    distance_error_all_m: ErrorStats
    settled_fraction: float
    time_in_mode_s: dict[str, float]
    switches: int
    max_abs_omega_radps: float
    saturated_steps: int
    path_length_m: float
    mean_abs_domega_dt_radps2: float
    laps: float
    mean_speed_mps: float = math.nan
    top_speed_share: float = math.nan
    time_per_lap_s: float = math.nan
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        extra = d.pop("extra")
        for key in ("distance_error_m", "distance_error_all_m"):
            d[key] = {k: _clean(v) for k, v in d[key].items()}
        d.update(extra)
        return {k: _clean(v) for k, v in d.items()}

    def to_json(self, path: str | Path | None = None) -> str:
        """The metrics as JSON text (NaN/inf written as null); also written to ``path`` when given."""
        text = json.dumps(self.to_dict(), indent=2, sort_keys=False)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text


def _clean(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return _clean(v.item())
    return v


def settled_mask(result: RunResult, d_des_m: float, rule: SettleRule = SettleRule()) -> np.ndarray:
    """Boolean mask of the settled wall-following samples of ``result`` (module docstring)."""
    mode = result.mode
    wf = mode == int(Mode.WALL_FOLLOWING)
    out = np.zeros(mode.size, bool)
    start = None
    inside_band = False
    est = np.abs(result.d_err_m)
    for i in range(mode.size):
        if not wf[i]:
            start, inside_band = None, False
            continue
        if start is None:
            start = result.t_s[i]
        if est[i] <= rule.settle_band_m:
            inside_band = True
        out[i] = inside_band and (result.t_s[i] - start >= rule.settle_min_s)
    return out


def centre_offset_m(result: RunResult, env: Any) -> np.ndarray:
    """|offset from the corridor's middle| at each step (NaN where both walls do not bound the robot; module
    docstring), from ``env.side_distance`` at the true poses."""
    pose = result.pose_true[: result.n_steps]
    n = pose.shape[0]
    right = np.asarray(env.side_distance(pose, np.ones(n), CENTRE_MAX_M), dtype=float)
    left = np.asarray(env.side_distance(pose, -np.ones(n), CENTRE_MAX_M), dtype=float)
    width = right + left
    out = np.full(n, np.nan)
    ok = np.isfinite(width) & (right < CENTRE_MAX_M) & (left < CENTRE_MAX_M)
    if ok.any():
        ok &= np.abs(width - np.median(width[ok])) <= CENTRE_WIDTH_TOL_M
        out[ok] = 0.5 * np.abs(right[ok] - left[ok])
    return out


def winding_laps(xy: np.ndarray, centre_xy: tuple[float, float]) -> float:
    """Signed number of turns the path makes around ``centre_xy`` (positive counter-clockwise)."""
    if xy.shape[0] < 2:
        return 0.0
    ang = np.unwrap(np.arctan2(xy[:, 1] - centre_xy[1], xy[:, 0] - centre_xy[0]))
    return float((ang[-1] - ang[0]) / (2 * math.pi))


def compute(
    result: RunResult,
    *,
    scenario: str,
    seed: int,
    d_des_m: float,
    lap_centre_xy: tuple[float, float] | None = None,
    rule: SettleRule = SettleRule(),
    v_top_mps: float | None = None,
    error_m: np.ndarray | None = None,
) -> Metrics:
    """Metrics of one run.

    Parameters
    ----------
    result : RunResult
    scenario, seed : str, int
        Stored as they are.
    d_des_m : float
        Desired distance the error is measured against.
    lap_centre_xy : (float, float), optional
        Point the laps are counted around (box, office, near-circle); laps are NaN without it.
    v_top_mps : float, optional
        The top speed ``top_speed_share`` is measured against (default: the run's ``v_mps`` metadata, the
        controller's top speed).
    error_m : array, optional
        The error signal, one value per step, NaN where it is not judged (default |true distance - d_des|; the
        corridor centre passes :func:`centre_offset_m`).
    """
    wf = result.mode == int(Mode.WALL_FOLLOWING)
    err = np.abs(result.true_distance_m - d_des_m) if error_m is None else np.asarray(error_m, dtype=float)
    settled = settled_mask(result, d_des_m, rule)
    dt = result.dt_s
    names = {
        Mode.WALL_FOLLOWING: "wall_following",
        Mode.REORIENTATION: "reorientation",
        Mode.CIRCLE: "circle",
        Mode.STOPPED: "stopped",
    }
    time_in_mode = {names[m]: float(np.count_nonzero(result.mode == int(m)) * dt) for m in names}
    xy = result.pose_true[:, :2]
    path = float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if xy.shape[0] > 1 else 0.0
    omega = result.omega_cmd_radps
    domega = np.abs(np.diff(omega)) / dt if omega.size > 1 else np.zeros(0)
    side_vals = result.side_sign[result.side_sign != 0]
    side = "right" if (side_vals.size == 0 or side_vals[-1] > 0) else "left"
    laps = abs(winding_laps(xy, lap_centre_xy)) if lap_centre_xy is not None else math.nan
    duration = float(result.duration_s)
    top = result.metadata.get("v_mps") if v_top_mps is None else v_top_mps
    at_top = result.v_applied_mps >= TOP_SPEED_SHARE * top if top else np.zeros(0, bool)
    return Metrics(
        scenario=scenario,
        seed=int(seed),
        duration_s=float(result.duration_s),
        side=side,
        collided=bool(result.collided),
        collisions=int(result.collisions),
        collisions_robot_moving=int(result.collisions_robot_moving),
        collisions_robot_stopped=int(result.collisions_robot_stopped),
        min_clearance_m=float(np.nanmin(result.clearance_m - result.radius_m)) if result.n_steps else math.nan,
        distance_error_m=ErrorStats.of(err[settled]),
        distance_error_all_m=ErrorStats.of(err[wf]),
        settled_fraction=float(np.count_nonzero(settled) / settled.size) if settled.size else math.nan,
        time_in_mode_s=time_in_mode,
        switches=int(result.switch_t_s.size),
        max_abs_omega_radps=float(np.nanmax(np.abs(omega))) if omega.size else 0.0,
        saturated_steps=int(np.count_nonzero(result.saturated)),
        path_length_m=path,
        mean_abs_domega_dt_radps2=float(np.nanmean(domega)) if domega.size else 0.0,
        laps=laps,
        mean_speed_mps=path / duration if duration > 0 else math.nan,
        top_speed_share=float(np.count_nonzero(at_top) / at_top.size) if at_top.size else math.nan,
        time_per_lap_s=duration / laps if laps >= MIN_LAPS_TIMED else math.nan,
    )
