"""Navigation campaigns: scenarios x seeds x variants of ``navigate`` (``task: navigate`` in a campaign file, run by
``contourfollow sweep``), one JSON line per run in ``results.jsonl`` and a Markdown report.

A campaign file::

    name: navigation
    task: navigate
    scenarios: [willow, aces, sri-kwing]
    seeds: 40
    goal: auto                      # or [x, y]
    variants:
      tangent: {strategy: tangent}
      bug2-state-machine: {strategy: bug2, follower: state-machine}
      tangent-faults: {strategy: tangent, faults: [noise=0.01, odom_scale=0.02]}

Variant keys: ``strategy``, ``side``, ``follower`` (``contour-follower``, the default, or a registered baseline),
``faults`` (``NAME=LEVEL`` strings), ``speed_mps``, ``distance_m``, ``preset``.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.io.inputs import check_keys

_KEYS = ("name", "task", "description", "scenarios", "seeds", "goal", "speed_mps", "variants")
_VARIANT_KEYS = ("strategy", "side", "follower", "faults", "speed_mps", "distance_m", "preset")


@dataclass(frozen=True)
class NavCampaign:
    """A parsed navigation campaign."""

    name: str
    description: str
    scenarios: tuple[str, ...]
    seeds: int
    goal: tuple[float, float] | None
    speed_mps: float | None
    variants: dict[str, dict[str, Any]] = field(default_factory=dict)


def is_navigation(data: Any) -> bool:
    """Whether a campaign file's content is a navigation campaign (``task: navigate``)."""
    return isinstance(data, dict) and data.get("task") == "navigate"


def parse(data: dict[str, Any], source: str) -> NavCampaign:
    """Validate a navigation campaign's mapping (InputError naming the key otherwise)."""
    check_keys(data, _KEYS, source)
    scen = data.get("scenarios")
    if not isinstance(scen, list) or not scen or not all(isinstance(s, str) for s in scen):
        raise InputError(f"{source}: scenarios must be a non-empty list of names or files")
    seeds = data.get("seeds", 10)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise InputError(f"{source}: seeds must be an int >= 1; got {seeds!r}")
    goal_raw = data.get("goal", "auto")
    goal = None
    if goal_raw != "auto":
        if not (isinstance(goal_raw, list) and len(goal_raw) == 2):
            raise InputError(f"{source}: goal must be 'auto' or [x, y]; got {goal_raw!r}")
        goal = (float(goal_raw[0]), float(goal_raw[1]))
    variants = data.get("variants") or {"default": {}}
    if not isinstance(variants, dict):
        raise InputError(f"{source}: variants must be a mapping of name -> settings")
    for vname, ov in variants.items():
        if not isinstance(ov, dict):
            raise InputError(f"{source}: variants.{vname} must be a mapping")
        check_keys(ov, _VARIANT_KEYS, f"{source}: variants.{vname}")
    speed = data.get("speed_mps")
    return NavCampaign(
        str(data.get("name", Path(source).stem)),
        str(data.get("description", "")),
        tuple(scen),
        seeds,
        goal,
        None if speed is None else float(speed),
        {str(k): dict(v) for k, v in variants.items()},
    )


def _follower_factory(name: str) -> Callable[[Any, str], Any] | None:
    if name in ("contour-follower", ""):
        return None
    from contourfollow.evaluation.baselines import make_controller

    return lambda params, side: make_controller(name, params)


def run_one(task: tuple[str, int, str, dict[str, Any], tuple[float, float] | None, float | None]) -> dict[str, Any]:
    """One navigation run of a campaign: its metrics with the variant's name (the events left out)."""
    from contourfollow.scenarios import load
    from contourfollow.scenarios.navigate import navigate
    from contourfollow.sim.faults import FaultSet

    scenario_name, seed, vname, ov, goal, speed = task
    t0 = time.perf_counter()
    follower = str(ov.get("follower", "contour-follower"))
    out = navigate(
        load(scenario_name),
        seed,
        goal=goal,
        strategy=ov.get("strategy"),
        side=ov.get("side"),
        speed_mps=ov.get("speed_mps", speed),
        distance_m=ov.get("distance_m"),
        preset_name=ov.get("preset"),
        faults=FaultSet.from_cli(ov.get("faults")) if ov.get("faults") else None,
        follower_factory=_follower_factory(follower),
    )
    m = dict(out.metrics)
    m["explanation"] = explain(m)
    m.pop("events", None)
    m.update(variant=vname, follower=follower, wall_s=round(time.perf_counter() - t0, 2))
    return m


def explain(m: dict[str, Any]) -> str:
    """One line saying how a run ended (for the report's list of failures)."""
    events = m.get("events", [])
    last = events[-1]["reason"] if events else ""
    if m["outcome"] == "reached":
        return "reached"
    if m["outcome"] == "unreachable":
        return f"declared unreachable: {last}"
    if m["outcome"] == "collision":
        return f"collided after {m['time_s']:.0f} s"
    away = m["final_goal_error_m"]["true"]
    contours = "1 contour" if m["hits"] == 1 else f"{m['hits']} contours"
    return f"timeout after {m['time_s']:.0f} s, {contours} met, {away:.1f} m from the goal"


def tasks(c: NavCampaign, seeds: int | None = None) -> list[tuple[Any, ...]]:
    """Every run of ``c`` (``seeds`` cuts the seed count), variant-major."""
    n = c.seeds if seeds is None else min(seeds, c.seeds)
    return [(s, k, v, ov, c.goal, c.speed_mps) for v, ov in c.variants.items() for s in c.scenarios for k in range(n)]


def run_campaign(
    c: NavCampaign,
    out_dir: Path,
    *,
    seeds: int | None = None,
    workers: int = 1,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the campaign into ``out_dir/results.jsonl`` (kept runs are skipped with ``resume``); all its rows."""
    from contourfollow.io.files import atomic_path

    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "results.jsonl"
    rows: dict[tuple[str, int, str], dict[str, Any]] = {}
    if path.exists():
        if not resume:
            raise InputError(f"{out_dir} already holds results of a campaign; pass --resume or choose another --out")
        for line in path.read_text().splitlines():
            r = json.loads(line)
            rows[(r["scenario_arg"], r["seed"], r["variant"])] = r
    todo = [t for t in tasks(c, seeds) if (t[0], t[1], t[2]) not in rows]
    total, done = len(todo), 0

    def keep(task: tuple[Any, ...], row: dict[str, Any]) -> None:
        nonlocal done
        row["scenario_arg"] = task[0]
        rows[(task[0], task[1], task[2])] = row
        done += 1
        if progress is not None:
            progress(done, total)
        with atomic_path(path) as tmp:
            tmp.write_text("".join(json.dumps(r, allow_nan=False) + "\n" for r in rows.values()))

    if workers <= 1:
        for t in todo:
            keep(t, run_one(t))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for t, row in zip(todo, pool.map(run_one, todo), strict=True):
                keep(t, row)
    wanted = {(t[0], t[1], t[2]) for t in tasks(c, seeds)}
    return [r for k, r in rows.items() if k in wanted]


def summarise(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (variant, scenario): runs, reached, unreachable, timeouts, collisions, the median path over
    the shortest path (reached runs), the median time and true goal error."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["variant"], r["scenario"]), []).append(r)
    table = []
    for (variant, scenario), rs in groups.items():
        reached = [r for r in rs if r["reached"]]
        ratio = [r["path_over_shortest"] for r in reached if r.get("path_over_shortest")]
        table.append(
            {
                "variant": variant,
                "scenario": scenario,
                "runs": len(rs),
                "reached": len(reached),
                "unreachable": sum(r["unreachable_declared"] for r in rs),
                "timeout": sum(r["outcome"] == "timeout" for r in rs),
                "collided": sum(r["collisions_robot_moving"] > 0 for r in rs),
                "median_path_over_shortest": float(np.median(ratio)) if ratio else math.nan,
                "median_time_s": float(np.median([r["time_s"] for r in reached])) if reached else math.nan,
                "median_true_goal_error_m": (
                    float(np.median([r["final_goal_error_m"]["true"] for r in reached])) if reached else math.nan
                ),
            }
        )
    return table


def _pct(a: int, b: int) -> str:
    return f"{100.0 * a / b:.1f} %" if b else "-"


def _num(x: float, fmt: str = ".2f") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def report(c: NavCampaign, rows: list[dict[str, Any]], command: str) -> str:
    """The Markdown report of a navigation campaign: per variant and map, success, collisions, failures explained,
    the median path over the shortest path; the faults variant against the clean one and the state-machine
    baseline against the paper's controller where the campaign has them (variants named ``X``, ``X-faults`` and
    ``bug2``, ``bug2-state-machine``)."""
    table = summarise(rows)
    n_seeds = max((r["seed"] for r in rows), default=-1) + 1
    lines = [
        f"# Campaign {c.name}: {c.description.strip()}",
        "",
        f"Made by `{command}` ({len(rows)} runs: {len(c.scenarios)} maps x {n_seeds} seeds x "
        f"{len(c.variants)} variants; goals drawn from each seed, at least 10 m of path from the start).",
        "",
        "Success is the robot's own verdict (within the goal tolerance on its odometry); the true goal error is "
        "beside it. `path / shortest` is the true path over the true shortest path of the robot's disc on the map "
        "(reached runs), which the robot never sees.",
        "",
        "| variant | map | runs | reached | unreachable declared | timeout | collisions | median path / shortest |"
        " median time (s) | median true goal error (m) |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for t in table:
        lines.append(
            f"| {t['variant']} | {t['scenario']} | {t['runs']} | {t['reached']} ({_pct(t['reached'], t['runs'])}) | "
            f"{t['unreachable']} | {t['timeout']} | {t['collided']} | {_num(t['median_path_over_shortest'])} | "
            f"{_num(t['median_time_s'], '.0f')} | {_num(t['median_true_goal_error_m'])} |"
        )
    totals: dict[str, dict[str, int]] = {}
    for r in rows:
        tt = totals.setdefault(r["variant"], {"runs": 0, "reached": 0, "collided": 0})
        tt["runs"] += 1
        tt["reached"] += int(r["reached"])
        tt["collided"] += int(r["collisions_robot_moving"] > 0)
    lines += ["", "## Acceptance", ""]
    for v, tt in totals.items():
        ok = tt["reached"] >= 0.97 * tt["runs"] and tt["collided"] == 0
        lines.append(
            f"- {v}: {tt['reached']} of {tt['runs']} reached ({_pct(tt['reached'], tt['runs'])}, target >= 97 %), "
            f"{tt['collided']} runs with a collision (target 0): **{'met' if ok else 'not met'}**"
        )
    for v in totals:
        if v.endswith("-faults") and v[: -len("-faults")] in totals:
            base, f = totals[v[: -len("-faults")]], totals[v]
            drop = 100.0 * (base["reached"] / base["runs"] - f["reached"] / f["runs"])
            lines.append(
                f"- {v} against {v[: -len('-faults')]}: success {abs(drop):.1f} points "
                f"{'worse' if drop > 0 else 'better'} (target: at most 3 worse): "
                f"**{'met' if drop <= 3.0 else 'not met'}**"
            )
    if "bug2" in totals and "bug2-state-machine" in totals:
        a, b = totals["bug2"], totals["bug2-state-machine"]
        med = {
            v: [r["path_over_shortest"] for r in rows if r["variant"] == v and r.get("path_over_shortest")]
            for v in ("bug2", "bug2-state-machine")
        }
        ma = float(np.median(med["bug2"])) if med["bug2"] else math.nan
        mb = float(np.median(med["bug2-state-machine"])) if med["bug2-state-machine"] else math.nan
        ok = a["reached"] >= b["reached"] and a["collided"] < max(1, b["collided"]) and not ma > mb
        lines.append(
            f"- Bug2 with the paper's controller against Bug2 with the state-machine follower, same pairs: reached "
            f"{a['reached']} vs {b['reached']}, runs with collisions {a['collided']} vs {b['collided']}, median "
            f"path / shortest {_num(ma)} vs {_num(mb)}: **{'met' if ok else 'not met'}**"
        )
    lines += [
        "",
        "## Every run that did not reach its goal",
        "",
        "| variant | map | seed | outcome | explanation |",
        "|---|---|---:|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (r["variant"], r["scenario"], r["seed"])):
        if not r["reached"]:
            lines.append(f"| {r['variant']} | {r['scenario']} | {r['seed']} | {r['outcome']} | {r['explanation']} |")
    lines += [
        "",
        "Replay one with `contourfollow navigate MAP --goal auto --seed N --strategy S` (and the variant's "
        "`--fault` options): the goal and start come from the seed.",
        "",
    ]
    return "\n".join(lines)
