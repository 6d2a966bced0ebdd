"""COMPARISON.md: the command that made it, the machine, the summary, where each controller stops working, the
tables per speed and one figure per scenario overlaying every controller's path."""

from __future__ import annotations

import os
import platform
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from contourfollow.evaluation.baselines import spec
from contourfollow.evaluation.compare import runs, table


@dataclass(frozen=True)
class RunInfo:
    """How the comparison was made (printed at the top of the report)."""

    command: str
    date_utc: str
    wall_time_s: float
    jobs: int
    seeds: int
    scenarios: tuple[runs.ScenarioRef, ...]
    speeds: tuple[str, ...]
    controllers: tuple[str, ...]


def machine() -> str:
    """One line: OS, CPU model and count, Python, numpy and numba versions."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numpy

    try:
        import numba

        nb = f", numba {numba.__version__}"
    except ImportError:
        nb = ""
    return (
        f"{platform.system()} {platform.release()}, {cpu or 'unknown CPU'} x {os.cpu_count()}, "
        f"Python {platform.python_version()}, numpy {numpy.__version__}{nb}"
    )


def code_version() -> str:
    """The git commit of the package's source (marked when the package itself has uncommitted changes), or
    'unknown' outside a git checkout."""
    package = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(
            ["git", "-C", str(package), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(package), "status", "--porcelain", "--untracked-files=no", "--", "."],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + (" with uncommitted changes" if dirty else "")


def figure_name(scenario: str) -> str:
    return f"compare-{scenario}.png"


def write_figures(records: Sequence[dict[str, Any]], info: RunInfo, folder: Path) -> list[Path]:
    """One PNG per scenario: a panel per speed, seed 0's path of every controller."""
    from contourfollow.evaluation import plotting
    from contourfollow.io.files import atomic_path
    from contourfollow.scenarios import load
    from contourfollow.scenarios.runner import build_env

    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for ref in info.scenarios:
        env = build_env(load(ref.source))
        panels = []
        for sp in info.speeds:
            here = {
                r["controller"]: r for r in records if r["scenario"] == ref.name and r["speed"] == sp and "path_xy" in r
            }
            if here:
                v = next(iter(here.values()))["v_mps"]
                own = " (its own speed)" if sp == runs.PAPER else ""
                panels.append(
                    (
                        f"{ref.name} at {v:g} m/s{own}, seed 0",
                        {c: (here[c]["path_xy"], here[c]["collided"]) for c in info.controllers if c in here},
                    )
                )
        if not panels:
            continue
        path = folder / figure_name(ref.name)
        with atomic_path(path) as tmp:
            plotting.plot_path_overlay(env, panels, tmp)
        written.append(path)
    return written


SCALING = (
    "At a speed v the factor is k = v / v0, v0 being the scenario's own speed (the paper's: 0.2 m/s on the "
    "straight wall, the smooth wall and the near-circle, 0.15 m/s on the contour scenarios; 0.3 m/s on a bare map). "
    "The controller's omega_max and the simulated robot's omega_max, linear and angular acceleration limits are "
    "multiplied by k (v_max raised to v); d_des, every controller's gains and the 0.1 s control period are kept; "
    "the duration is divided by k, so that every run covers the same path length and the scenario's progress check "
    "(laps, reach and return points, path fraction, idle time / k) means the same at every speed."
)

COLUMN_NOTES = (
    "- **collided**: runs with a collision (a run ends at its first contact); **collisions moving/stopped**: the "
    "contacts the robot drove into / those where a moving obstacle ran into a robot standing, turning on the spot or "
    "moving away (metrics.json `collisions_robot_moving`, `collisions_robot_stopped`); **completed**: runs without a "
    "collision that passed the scenario's progress check (`Acceptance` in the scenario YAML, checked by "
    "`runner.check_acceptance` without its error, settled-share and collision thresholds).",
    "- **settled mean/p95/max**: |true distance to the followed contour − d_des| over the samples each controller "
    "reports as settled wall following (metrics.json `distance_error_m`): the mean of the seeds' means, the worst "
    "seed's p95 and max. The PID and the wall-law-only baseline have no other mode, so their settled samples include "
    "corners; the state machine's exclude its turns and arcs, the paper's controller its re-orientations and circles.",
    f"- **whole-run p95**: the same error over every step from the first one within {runs.TRACK_BAND_M * 1e3:.0f} mm, "
    f"whatever the mode, capped at {runs.TRACK_CAP_M:g} m (a robot that left the wall shows as 1000): one statistic "
    "for every controller; worst seed.",
    "- **WF/RO/C**: share of the time in wall following / re-orientation (turns on the spot) / circle (arcs, and the "
    "search straight ahead when no wall is in sight), as each controller reports its mode; mean over seeds.",
    "- **peak |ω| / limit**: the largest commanded turn rate and the controller's omega_max; **saturated**: share of "
    "steps whose turn-rate demand exceeded omega_max; **mean |dω/dt|**: mean absolute change of the commanded turn "
    "rate per second (metrics.json `mean_abs_domega_dt_radps2`; it grows with k² when the speed is scaled).",
)


def markdown(records: Sequence[dict[str, Any]], info: RunInfo, report_path: Path, figures: Sequence[Path]) -> str:
    """The whole report."""
    rows = table.aggregate(records, [s.name for s in info.scenarios], info.speeds, info.controllers)
    lines = [
        "# Comparison of contour-following controllers",
        "",
        "Generated by this command (run it again to regenerate this file and its figures):",
        "",
        "```",
        info.command,
        "```",
        "",
        f"Date {info.date_utc}; code {code_version()}; {machine()}; {info.jobs} processes; "
        f"wall time {info.wall_time_s / 60:.1f} min.",
        "",
        "## What was run",
        "",
    ]
    for name in info.controllers:
        lines.append(f"- `{name}`: {spec(name).description}.")
    lines += [
        "",
        "Baseline gains: the grid search of docs/baselines.md (straight wall and box, the paper's speeds). "
        "The paper's controller runs with the scenario's preset.",
        "",
        f"Scenarios: {', '.join(s.name for s in info.scenarios)}. Seeds 0..{info.seeds - 1}: each seed gives "
        "every controller the same start, scan noise and odometry noise.",
        "",
        f"Speeds: {', '.join(table.speed_label(s) for s in info.speeds)}. {SCALING}",
        "",
        "## Summary",
        "",
        "Per controller and speed: scenarios on which every seed completed, the median over scenarios of the "
        "settled p95, and the runs that collided.",
        "",
        "| controller | " + " | ".join(table.speed_label(s) for s in info.speeds) + " |",
        "|" + "---|" * (len(info.speeds) + 1),
    ]
    lines += ["| " + " | ".join(line) + " |" for line in table.summary(rows, info.speeds, info.controllers)]
    lines += ["", "## Where each controller stops working", ""]
    lines += table.where_it_stops(rows, info.speeds, info.controllers)
    lines += ["", "## Columns", "", *COLUMN_NOTES, ""]
    for sp in info.speeds:
        lines += [f"## Results at {table.speed_label(sp)}", ""]
        lines += table.markdown([r for r in rows if r.speed == sp])
        lines.append("")
    if figures:
        lines += ["## Paths", "", "Seed 0 of every controller, one panel per speed.", ""]
        for f in figures:
            rel = os.path.relpath(f, report_path.parent)
            lines += [f"![{f.stem}]({Path(rel).as_posix()})", ""]
    return "\n".join(lines)
