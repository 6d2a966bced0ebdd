"""The comparison table: run records aggregated per (scenario, speed, controller) over the seeds, and its columns.

Aggregation over seeds: the settled mean, the mean speed and the time per lap are the means of the runs'; the
settled p95 and max and the whole-run p95 are the worst run's (the largest); times in mode, saturation and
smoothness are means; peak |omega| is the largest. A run *completes* when it did not collide and passed the
scenario's progress check.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Row:
    """One line of the table: a controller on a scenario at a speed, over its seeds."""

    scenario: str
    speed: str
    controller: str
    v_mps: float
    runs: int
    collided_runs: int
    collisions: int
    collisions_robot_moving: int  # of ``collisions``: the robot drove into the obstacle
    collisions_robot_stopped: int  # of ``collisions``: a moving obstacle ran into the robot
    completed_runs: int
    settled_mean_m: float
    settled_p95_m: float
    settled_max_m: float
    track_p95_m: float
    mode_fraction: dict[str, float]
    peak_omega_radps: float
    omega_max_radps: float
    saturated_fraction: float
    domega_dt_radps2: float
    mean_speed_mps: float
    time_per_lap_s: float
    failures: tuple[str, ...]  # why runs did not complete: "seed 2: collided", "seed 0: laps 1.20 < 2.0"

    @property
    def works(self) -> bool:
        """Every seed completed (no collision, progress check passed)."""
        return self.completed_runs == self.runs


def _finite(values: Sequence[float]) -> np.ndarray:
    a = np.array([np.nan if v is None else v for v in values], dtype=float)
    return a[np.isfinite(a)]


def _mean(values: Sequence[float]) -> float:
    a = _finite(values)
    return float(a.mean()) if a.size else math.nan


def _worst(values: Sequence[float]) -> float:
    a = _finite(values)
    return float(a.max()) if a.size else math.nan


def _moving(rec: dict[str, Any]) -> int:
    """The run's collisions with the robot moving (a record written before the split counts every one)."""
    return int(rec.get("collisions_robot_moving", rec["collisions"]))


def completed(rec: dict[str, Any]) -> bool:
    return not rec["collided"] and not rec["progress_failures"]


def aggregate(
    records: Sequence[dict[str, Any]], scenarios: Sequence[str], speeds: Sequence[str], controllers: Sequence[str]
) -> list[Row]:
    """Rows in the order scenario, speed, controller (combinations without records are left out)."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["scenario"], r["speed"], r["controller"]), []).append(r)
    rows = []
    for sc in scenarios:
        for sp in speeds:
            for ct in controllers:
                rs = sorted(groups.get((sc, sp, ct), []), key=lambda r: r["seed"])
                if not rs:
                    continue
                modes = {k: _mean([r["mode_fraction"].get(k, 0.0) for r in rs]) for k in rs[0]["mode_fraction"]}
                fails = []
                for r in rs:
                    if r["collided"]:
                        fails.append(f"seed {r['seed']}: collided")
                    else:
                        fails += [f"seed {r['seed']}: {f}" for f in r["progress_failures"]]
                rows.append(
                    Row(
                        scenario=sc,
                        speed=sp,
                        controller=ct,
                        v_mps=float(rs[0]["v_mps"]),
                        runs=len(rs),
                        collided_runs=sum(bool(r["collided"]) for r in rs),
                        collisions=sum(r["collisions"] for r in rs),
                        collisions_robot_moving=sum(_moving(r) for r in rs),
                        collisions_robot_stopped=sum(r["collisions"] - _moving(r) for r in rs),
                        completed_runs=sum(completed(r) for r in rs),
                        settled_mean_m=_mean([r["settled_mean_m"] for r in rs]),
                        settled_p95_m=_worst([r["settled_p95_m"] for r in rs]),
                        settled_max_m=_worst([r["settled_max_m"] for r in rs]),
                        track_p95_m=_worst([r["track_p95_m"] for r in rs]),
                        mode_fraction=modes,
                        peak_omega_radps=_worst([r["max_abs_omega_radps"] for r in rs]),
                        omega_max_radps=float(rs[0]["omega_max_radps"]),
                        saturated_fraction=_mean([r["saturated_fraction"] for r in rs]),
                        domega_dt_radps2=_mean([r["mean_abs_domega_dt_radps2"] for r in rs]),
                        mean_speed_mps=_mean([r.get("mean_speed_mps", math.nan) for r in rs]),
                        time_per_lap_s=_mean([r.get("time_per_lap_s", math.nan) for r in rs]),
                        failures=tuple(fails),
                    )
                )
    return rows


def _mm(v: float) -> str:
    return f"{1e3 * v:.1f}" if math.isfinite(v) else "–"


def _modes(f: dict[str, float]) -> str:
    text = "/".join(f"{100 * f.get(k, 0.0):.0f}" for k in ("wall_following", "reorientation", "circle"))
    stop = f.get("stopped", 0.0)
    return text + (f" (+{100 * stop:.0f} stop)" if stop > 0.0005 else "")


#: (header, cell) of every column after scenario / speed / controller
COLUMNS: tuple[tuple[str, Any], ...] = (
    ("collided", lambda r: f"{r.collided_runs}/{r.runs}"),
    ("collisions moving/stopped", lambda r: f"{r.collisions_robot_moving}/{r.collisions_robot_stopped}"),
    ("completed", lambda r: f"{r.completed_runs}/{r.runs}"),
    ("settled mean (mm)", lambda r: _mm(r.settled_mean_m)),
    ("settled p95 (mm)", lambda r: _mm(r.settled_p95_m)),
    ("settled max (mm)", lambda r: _mm(r.settled_max_m)),
    ("whole-run p95 (mm)", lambda r: _mm(r.track_p95_m)),
    ("mean v (m/s)", lambda r: f"{r.mean_speed_mps:.3f}" if math.isfinite(r.mean_speed_mps) else "–"),
    ("lap (s)", lambda r: f"{r.time_per_lap_s:.0f}" if math.isfinite(r.time_per_lap_s) else "–"),
    ("WF/RO/C (%)", lambda r: _modes(r.mode_fraction)),
    ("peak |ω| / limit (rad/s)", lambda r: f"{r.peak_omega_radps:.2f} / {r.omega_max_radps:.2f}"),
    ("saturated (%)", lambda r: f"{100 * r.saturated_fraction:.1f}"),
    ("mean |dω/dt| (rad/s²)", lambda r: f"{r.domega_dt_radps2:.2f}"),
)
HEADERS: tuple[str, ...] = ("scenario", "speed (m/s)", "controller") + tuple(h for h, _ in COLUMNS)


def cells(row: Row) -> list[str]:
    """The row's cells, in the order of :data:`HEADERS`."""
    return [row.scenario, f"{row.v_mps:g}", row.controller] + [fmt(row) for _, fmt in COLUMNS]


def markdown(rows: Sequence[Row]) -> list[str]:
    """The table as Markdown lines."""
    lines = ["| " + " | ".join(HEADERS) + " |", "|" + "---|" * len(HEADERS)]
    lines += ["| " + " | ".join(cells(r)) + " |" for r in rows]
    return lines


def speed_label(speed: str) -> str:
    return "the paper's speeds" if speed == "paper" else f"{speed} m/s"


def summary(rows: Sequence[Row], speeds: Sequence[str], controllers: Sequence[str]) -> list[list[str]]:
    """Per controller and speed: scenarios on which every seed completed, median settled p95, runs that collided."""
    out = []
    for ct in controllers:
        line = [ct]
        for sp in speeds:
            rs = [r for r in rows if r.controller == ct and r.speed == sp]
            if not rs:
                line.append("–")
                continue
            p95 = _finite([r.settled_p95_m for r in rs])
            med = f"{1e3 * float(np.median(p95)):.0f} mm" if p95.size else "–"
            coll = sum(r.collided_runs for r in rs)
            line.append(
                f"{sum(r.works for r in rs)}/{len(rs)} complete; p95 {med}; {coll}/{sum(r.runs for r in rs)} collided"
            )
        out.append(line)
    return out


def where_it_stops(rows: Sequence[Row], speeds: Sequence[str], controllers: Sequence[str]) -> list[str]:
    """Markdown bullets: for each controller, the scenarios and speeds where some seed did not complete, and why."""
    lines = []
    for ct in controllers:
        bad = [r for r in rows if r.controller == ct and not r.works]
        if not bad:
            lines.append(f"- **{ct}**: completes every scenario at every speed run, on every seed.")
            continue
        parts = []
        for sp in speeds:
            here = [r for r in bad if r.speed == sp]
            if here:
                what = "; ".join(f"{r.scenario} ({r.runs - r.completed_runs}/{r.runs}: {_why(r)})" for r in here)
                parts.append(f"at {speed_label(sp)}: {what}")
        lines.append(f"- **{ct}** does not complete " + " — ".join(parts) + ".")
    return lines


def _why(row: Row) -> str:
    reasons = []
    if row.collided_runs:
        reasons.append(f"collided {row.collided_runs}")
    progress = [f.split(": ", 1)[1] for f in row.failures if not f.endswith("collided")]
    if progress:
        reasons.append(progress[0] + (f", +{len(progress) - 1} more" if len(progress) > 1 else ""))
    return ", ".join(reasons)
