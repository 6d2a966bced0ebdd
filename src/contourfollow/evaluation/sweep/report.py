"""What a sweep found: the summary table, per-fault statistics, the level where each fault starts to break a run,
and the Markdown report (ROBUSTNESS.md is written by ``contourfollow sweep ... --report``, never by hand).

A run *breaks* when it fails its scenario's acceptance: a collision the robot drove into, an accuracy failure (a
settled distance-error p95 above the scenario's ``settled_p95_max_m`` or no settled sample at all, too small a
share of settled steps, a wall-following p95 with transients above ``all_p95_max_m``), or a progress failure
(laps, reach / return, path length, idle time). Collisions are counted twice over: the runs that collided, and
their contacts split into those the robot drove into (``collisions_robot_moving``) and those where the moving
obstacle ran into a robot standing, turning on the spot or moving away (``collisions_robot_stopped``).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from contourfollow.sim.faults import FAULTS

Row = dict[str, Any]


@dataclass(frozen=True)
class Group:
    """Statistics of the runs of one (fault, level) or (scenario, fault, level)."""

    runs: int
    collided: int
    collisions_robot_moving: int  # contacts, summed over the runs
    collisions_robot_stopped: int
    broke: int
    accuracy_fail: int
    progress_fail: int
    p95_median_mm: float
    p95_max_mm: float

    @property
    def collision_rate(self) -> float:
        return self.collided / self.runs if self.runs else math.nan

    @property
    def broke_rate(self) -> float:
        return self.broke / self.runs if self.runs else math.nan

    @property
    def completion_rate(self) -> float:
        return 1.0 - self.progress_fail / self.runs if self.runs else math.nan


def _moving(row: Row) -> int:
    """The run's contacts with the robot moving (a row recorded before the split counts every contact)."""
    value = row.get("collisions_robot_moving")
    return int((row.get("collisions") or 0) if value is None else value)


def _stopped(row: Row) -> int:
    return int(row.get("collisions_robot_stopped") or 0)


def group(rows: Sequence[Row]) -> Group:
    p95 = np.array(
        [np.nan if r.get("distance_error_m__p95") is None else r["distance_error_m__p95"] for r in rows], float
    )
    ok = np.isfinite(p95)
    return Group(
        runs=len(rows),
        collided=sum(1 for r in rows if r.get("collided")),
        collisions_robot_moving=sum(_moving(r) for r in rows),
        collisions_robot_stopped=sum(_stopped(r) for r in rows),
        broke=sum(1 for r in rows if r.get("broke")),
        accuracy_fail=sum(1 for r in rows if "accuracy" in (r.get("broke_by") or "")),
        progress_fail=sum(1 for r in rows if "progress" in (r.get("broke_by") or "")),
        p95_median_mm=float(np.median(p95[ok]) * 1e3) if ok.any() else math.nan,
        p95_max_mm=float(np.max(p95[ok]) * 1e3) if ok.any() else math.nan,
    )


def by(rows: Sequence[Row], *fields: str) -> dict[tuple[Any, ...], list[Row]]:
    out: dict[tuple[Any, ...], list[Row]] = defaultdict(list)
    for r in rows:
        out[tuple(r[f] for f in fields)].append(r)
    return dict(out)


def _pct(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{100.0 * x:.0f} %"


def _mm(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.0f}"


def _fault_name(fault: str) -> str:
    return fault or "(none)"


def summary_table(rows: Sequence[Row]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the end-of-sweep table: one line per (fault, level)."""
    header = [
        "fault",
        "level",
        "default",
        "runs",
        "collisions",
        "moving/stopped",
        "broke",
        "completion",
        "p95 median mm",
        "p95 max mm",
    ]
    lines = []
    for (fault, level, dflt), rs in sorted(by(rows, "fault", "fault_level", "is_default").items()):
        g = group(rs)
        lines.append(
            [
                _fault_name(fault),
                f"{level:g}" if fault else "-",
                "yes" if dflt else "",
                str(g.runs),
                _pct(g.collision_rate),
                f"{g.collisions_robot_moving}/{g.collisions_robot_stopped}",
                _pct(g.broke_rate),
                _pct(g.completion_rate),
                _mm(g.p95_median_mm),
                _mm(g.p95_max_mm),
            ]
        )
    return header, lines


def print_summary(title: str, rows: Sequence[Row]) -> None:
    """The summary table on stdout (rich when installed)."""
    import sys

    header, lines = summary_table(rows)
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:
        sys.stdout.write(title + "\n" + "\n".join("  ".join(x) for x in [header, *lines]) + "\n")
        return
    table = Table(title=title, title_justify="left")
    for h in header:
        table.add_column(h, justify="right" if h not in ("fault", "default") else "left")
    for line in lines:
        table.add_row(*line)
    width = None if sys.stdout.isatty() else 140
    Console(file=sys.stdout, width=width, highlight=False).print(table)


def fault_broke(rows: Sequence[Row]) -> list[Row]:
    """Broken runs with a fault whose (scenario, variant, seed) did not break without faults (the fault broke it)."""
    base = {(r["scenario"], r["variant"], r["seed"]) for r in rows if not r["fault"] and r["broke"]}
    return [r for r in rows if r["fault"] and r["broke"] and (r["scenario"], r["variant"], r["seed"]) not in base]


def break_levels(rows: Sequence[Row]) -> dict[str, dict[str, tuple[float | None, float]]]:
    """fault -> scenario -> (lowest level at which the fault broke a run, or None; highest level tested)."""
    out: dict[str, dict[str, tuple[float | None, float]]] = defaultdict(dict)
    caused = {r["key"] for r in fault_broke(rows)}
    for (fault, scen), rs in by([r for r in rows if r["fault"]], "fault", "scenario").items():
        levels = sorted({r["fault_level"] for r in rs})
        broken = [lv for lv in levels if any(r["key"] in caused for r in rs if r["fault_level"] == lv)]
        out[fault][scen] = (broken[0] if broken else None, levels[-1])
    return dict(out)


def plot_sweep(rows: Sequence[Row], out_dir: Any) -> list[Any]:
    """One PNG per metric (collision rate, broken-run rate, completion, settled p95 median) against each fault level."""
    from contourfollow.evaluation.plotting import plot_metric_vs_level

    metrics = {
        "collision_rate": ("collision rate", lambda g: g.collision_rate),
        "broke_rate": ("share of runs that broke", lambda g: g.broke_rate),
        "completion_rate": ("completion rate", lambda g: g.completion_rate),
        "p95_median_mm": ("settled error p95, median over runs (mm)", lambda g: g.p95_median_mm),
    }
    faults = sorted({r["fault"] for r in rows if r["fault"]})
    scenarios = sorted({r["scenario"] for r in rows})
    written = []
    for key, (label, fn) in metrics.items():
        series: dict[str, dict[str, tuple[list[float], list[float]]]] = {}
        for fault in faults:
            per = {}
            for scen in [*scenarios, "all"]:
                rs = [r for r in rows if r["fault"] == fault and (scen == "all" or r["scenario"] == scen)]
                levels = sorted({r["fault_level"] for r in rs})
                per[scen] = (levels, [fn(group([r for r in rs if r["fault_level"] == lv])) for lv in levels])
            series[f"{fault} ({FAULTS[fault].LEVEL})"] = per
        base = [r for r in rows if not r["fault"]]
        baseline = fn(group(base)) if base else math.nan
        written.append(plot_metric_vs_level(series, label, baseline, out_dir / f"sweep-{key}.png"))
    return written


def _cells(g: Group) -> str:
    return (
        f"| {g.runs} | {g.collided} | {g.collisions_robot_moving}/{g.collisions_robot_stopped} | {g.broke} | "
        f"{g.accuracy_fail} | {g.progress_fail} | {_mm(g.p95_median_mm)} | {_mm(g.p95_max_mm)} |"
    )


#: the columns of :func:`_cells`
_HEAD = (
    "| runs | collisions | moving/stopped | broke | accuracy fails | progress fails | p95 median mm | p95 max mm |",
    "|---|---|---|---|---|---|---|---|",
)


def markdown(
    rows: Sequence[Row],
    *,
    title: str,
    command: str,
    notes: Sequence[str],
    plots: Sequence[str],
    variants: Sequence[str] = (),
) -> str:
    """The report: definitions, the controller variants (``variants``: their order in the campaign, the first the
    baseline), acceptance at the default levels, break levels, ladders, plots."""
    faults = sorted({r["fault"] for r in rows if r["fault"]})
    scenarios = sorted({r["scenario"] for r in rows})
    seeds = sorted({r["seed"] for r in rows})
    wall = sum(float(r.get("wall_s") or 0.0) for r in rows)
    lines = [
        f"# {title}",
        "",
        f"Generated by `{command}` from {len(rows)} runs ({len(scenarios)} scenarios, seeds "
        f"{seeds[0] if seeds else '-'}..{seeds[-1] if seeds else '-'}, {wall / 3600:.2f} CPU hours). "
        "Do not edit by hand: run the command again.",
        "",
    ]
    lines += [f"- {n}" for n in notes]
    lines += [
        "",
        "A run **breaks** when it fails its scenario's acceptance: a collision the robot drove into, an accuracy "
        "failure (a settled distance-error p95 above the scenario's `settled_p95_max_m` or no settled sample, a "
        "share of settled steps below `min_settled_fraction`, a wall-following p95 with transients above "
        "`all_p95_max_m`), or a progress failure (laps, reach/return, path length, idle time). **collisions** "
        "counts the runs that collided; **moving/stopped** their contacts the robot drove into / those where the "
        "moving obstacle ran into a robot standing, turning on the spot or moving away. Rates are over scenarios "
        "x seeds.",
        "",
    ]
    durations = by(rows, "scenario")
    order = list(dict.fromkeys([*variants, *sorted({r["variant"] for r in rows})]))
    first = order[0] if order else ""
    lines += [
        f"| scenario | simulated s per run | baseline (no fault{', ' + first if len(order) > 1 else ''}) "
        "runs broken | broken baseline runs (seed: what) |",
        "|---|---|---|---|",
    ]
    for scen in scenarios:
        base = [r for r in durations[(scen,)] if not r["fault"] and r["variant"] == first]
        g = group(base)
        dur = max(float(r["duration_s"]) for r in durations[(scen,)])  # runs that collided stopped early
        which = ", ".join(f"{r['seed']}: {r['broke_by']}" for r in sorted(base, key=lambda r: r["seed"]) if r["broke"])
        lines.append(f"| {scen} | {dur:g} | {g.broke}/{g.runs} | {which or '-'} |")
    if len(order) > 1:
        lines += _variant_sections(rows, scenarios, order)
    if faults:
        lines += _fault_sections(rows, faults, scenarios)
    if plots:
        lines += ["", "## Plots", ""] + [f"![{p}]({p})" for p in plots]
    return "\n".join(lines) + "\n"


def _variant_sections(rows: Sequence[Row], scenarios: Sequence[str], order: Sequence[str]) -> list[str]:
    """One line per controller variant (in ``order``, without faults), and its broken runs per scenario."""
    base = [r for r in rows if not r["fault"]]
    order = [v for v in order if any(r["variant"] == v for r in base)]
    groups = by(base, "variant")
    lines = [
        "",
        "## Variants (no faults)",
        "",
        "| variant " + _HEAD[0],
        "|---" + _HEAD[1],
    ]
    lines += [f"| {v} " + _cells(group(groups[(v,)])) for v in order]
    cells = by(base, "variant", "scenario")
    for title, cell in (
        ("Broken runs of each variant by scenario (broken / runs):", lambda rs: f"{group(rs).broke}/{len(rs)}"),
        (
            "Mean speed (m/s, median over the seeds) and the largest settled error p95 (mm) of each variant by "
            "scenario:",
            _speed_cell,
        ),
    ):
        lines += ["", title, "", *_scenario_head("variant", scenarios)]
        for v in order:
            row = [cell(cells[(v, sc)]) if (v, sc) in cells else "-" for sc in scenarios]
            lines.append(f"| {v} | " + " | ".join(row) + " |")
    return lines


def _scenario_head(first: str, scenarios: Sequence[str]) -> list[str]:
    """The header and separator rows of a table with a column ``first`` and one column per scenario."""
    return ["| " + first + " | " + " | ".join(scenarios) + " |", "|---" * (len(scenarios) + 1) + "|"]


def _speed_cell(rows: Sequence[Row]) -> str:
    """``mean speed / worst settled p95``: the median of the runs' mean speeds, the largest settled p95."""
    speed = [float(r["mean_speed_mps"]) for r in rows if r.get("mean_speed_mps") is not None]
    p95 = [float(r["distance_error_m__p95"]) for r in rows if r.get("distance_error_m__p95") is not None]
    v = f"{float(np.median(speed)):.2f}" if speed else "n/a"
    e = f"{1000 * max(p95):.0f}" if p95 else "n/a"
    return f"{v} / {e}"


def _fault_sections(rows: Sequence[Row], faults: Sequence[str], scenarios: Sequence[str]) -> list[str]:
    """Acceptance at the default fault levels, where each fault starts to break, the ladders."""
    lines: list[str] = []
    dflt = [r for r in rows if r["fault"] and r["is_default"]]
    hits = [r for r in dflt if r.get("collided")]
    lines += ["", "## Acceptance: collisions at the default fault levels", ""]
    if dflt:
        g = group(dflt)
        lines.append(
            f"**{len(hits)} collisions in {len(dflt)} runs at the default levels"
            f"{' (target: zero)' if hits else ' (target zero: met)'}; contacts: {g.collisions_robot_moving} with "
            f"the robot moving, {g.collisions_robot_stopped} with the robot stopped.**"
        )
    for (scen, label), rs in sorted(by(hits, "scenario", "faults").items()):
        seeds_hit = ", ".join(str(r["seed"]) for r in sorted(rs, key=lambda r: r["seed"]))
        what = sorted({r["collided_with"] for r in rs if r.get("collided_with")})
        lines.append(
            f"- {scen}, {label}: {len(rs)} of {len(by(dflt, 'scenario', 'faults')[(scen, label)])} seeds "
            f"({seeds_hit}){'; hit: ' + ', '.join(what) if what else ''}"
        )
    head = _HEAD
    lines += ["", "| fault | default level " + head[0], "|---|---" + head[1]]
    for (fault, level), rs in sorted(by(dflt, "fault", "fault_level").items()):
        lines.append(f"| {fault} | {level:g} " + _cells(group(rs)))
    lv = break_levels(rows)
    lines += [
        "",
        "## Where each fault starts to break",
        "",
        "The lowest tested level at which the fault broke a run (a run of a scenario and seed that does "
        "not break without faults); `holds to X` when no tested level up to X did.",
        "",
        *_scenario_head("fault", scenarios),
    ]
    for fault in faults:
        cells = []
        for scen in scenarios:
            first, top = lv.get(fault, {}).get(scen, (None, math.nan))
            cells.append(f"holds to {top:g}" if first is None else f"**{first:g}**")
        lines.append(f"| {fault} | " + " | ".join(cells) + " |")
    holds = [f for f in faults if all(lv[f][s][0] is None for s in lv[f])]
    at_default = sorted({r["fault"] for r in fault_broke(dflt + [r for r in rows if not r["fault"]])})
    lines += [
        "",
        f"- Holds at every tested level on every scenario: {', '.join(holds) or 'none'}.",
        f"- Breaks some run already at the default level: {', '.join(at_default) or 'none'}.",
        "",
        "## Ladders",
        "",
        "| fault | level " + head[0] + " broken runs (scenario: seeds) |",
        "|---|---" + head[1] + "---|",
    ]
    for (fault, level), rs in sorted(by([r for r in rows if r["fault"]], "fault", "fault_level").items()):
        g = group(rs)
        bad = by([r for r in rs if r["broke"]], "scenario")
        which = "; ".join(
            f"{s}: {','.join(str(r['seed']) for r in sorted(b, key=lambda r: r['seed']))}"
            for (s,), b in sorted(bad.items())
        )
        lines.append(f"| {fault} | {level:g} " + _cells(g) + f" {which or '-'} |")
    return lines
