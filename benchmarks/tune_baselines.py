"""Grid search of the baselines' gains on the straight-wall and box scenarios (docs/baselines.md).

``python benchmarks/tune_baselines.py [--controllers NAMES] [--jobs N] [--top K] [--out docs/baselines-tuning.md]``

Objective of a run (lower is better): the settled distance-error p95 in metres (1.0 when the run never settles, and
capped at 1.0), plus 1.0 when it collided, plus 0.5 when it failed the scenario's progress check (laps on the box,
the reach point on the straight wall). A candidate's score is the mean over the two scenarios and the seeds.

The first round scores every candidate of the grid with seed 0; the second scores the best ``--top`` of them again
with the fresh seeds 1, 2 and 3, and the best second-round score wins (ties: the earlier candidate in the grid). The
scenarios run at their own (the paper's) speeds. The result tables are written to ``--out`` (Markdown); the winners
are then copied by hand into the parameter defaults (``TwoBeamPIDParams``, ``StateMachineParams``,
``wall_law.TUNED_WALL``).
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from contourfollow.cli.output import atomic_path
from contourfollow.evaluation.baselines import make_controller
from contourfollow.evaluation.compare.runs import progress_failures
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import run

SCENARIOS = ("straight-wall", "box")


def _grid(**axes: list[Any]) -> list[dict[str, Any]]:
    keys = list(axes)
    return [dict(zip(keys, values)) for values in itertools.product(*(axes[k] for k in keys))]


# The first search (kp <= 4, L >= 0.2, theta >= 30 for the PID; kp <= 4, ka <= 2 for the state machine; k1 <= 20,
# k >= 2 for the wall law) had its winners on the grid's edges: these grids extend past them (docs/baselines.md).
GRIDS: dict[str, list[dict[str, Any]]] = {
    "pid-two-beam": _grid(
        kp_radps_per_m=[2.0, 4.0, 8.0, 16.0],
        kd_rad_per_m=[0.0, 0.5],
        ki_radps2_per_m=[0.0, 0.2, 0.5, 1.0],
        lookahead_m=[0.1, 0.2, 0.4],
        theta_deg=[15.0, 30.0, 50.0],
    ),
    "state-machine": [
        {**c, "found_margin_m": min(0.15, c["lost_margin_m"])}
        for c in _grid(
            kp_radps_per_m=[2.0, 4.0, 8.0, 16.0],
            ka_radps_per_rad=[1.0, 2.0, 4.0, 8.0],
            front_margin_m=[0.05, 0.15],
            lost_margin_m=[0.1, 0.15, 0.3],
        )
    ],
    "wall-law-only": _grid(
        K_theta_radps=[0.35, 0.5, 0.7], k_theta_per_rad=[1.0, 2.0, 4.0], k1_per_m2=[1.0 / 0.09, 20.0, 40.0]
    ),
}


def score_run(controller: str, changes: dict[str, Any], scenario: str, seed: int) -> dict[str, float]:
    """One run's objective and its parts."""
    sc = load(scenario)
    out = run(sc, seed, controller=make_controller(controller, sc.controller, **changes))
    p95 = out.metrics.distance_error_m.p95
    p95 = 1.0 if not math.isfinite(p95) else min(p95, 1.0)
    failed = bool(progress_failures(out)) or out.metrics.collided
    return {
        "p95_m": p95,
        "collided": float(out.metrics.collided),
        "failed": float(failed),
        "objective": p95 + 1.0 * out.metrics.collided + 0.5 * failed,
    }


def _score_candidate(args: tuple[str, dict[str, Any], tuple[int, ...]]) -> dict[str, float]:
    """Mean objective and parts over the scenarios and seeds, with each scenario's mean settled p95."""
    controller, changes, seeds = args
    runs = {s: [score_run(controller, changes, s, seed) for seed in seeds] for s in SCENARIOS}
    flat = [r for rs in runs.values() for r in rs]
    out = {k: sum(r[k] for r in flat) / len(flat) for k in ("objective", "collided", "failed")}
    for s, rs in runs.items():
        out[f"p95 {s}"] = sum(r["p95_m"] for r in rs) / len(rs)
    return out


def _score_all(
    pool: ProcessPoolExecutor, controller: str, candidates: list[dict[str, Any]], seeds: tuple[int, ...]
) -> list[dict[str, float]]:
    jobs = [(controller, c, seeds) for c in candidates]
    out = []
    for i, res in enumerate(pool.map(_score_candidate, jobs, chunksize=1)):
        out.append(res)
        if sys.stderr.isatty():
            sys.stderr.write(f"\r{controller} seeds {seeds}: {i + 1}/{len(jobs)}")
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    return out


def _table(candidates: list[dict[str, Any]], scores: list[dict[str, float]], order: list[int]) -> list[str]:
    keys = list(candidates[0])
    p95 = [f"p95 {s}" for s in SCENARIOS]
    lines = [
        "| rank | "
        + " | ".join(keys)
        + " | objective | "
        + " | ".join(f"settled {k} (mm)" for k in p95)
        + " | collided | failed |",
        "|" + "---|" * (len(keys) + 4 + len(p95)),
    ]
    for rank, i in enumerate(order, 1):
        s = scores[i]
        vals = " | ".join(f"{candidates[i][k]:g}" for k in keys)
        errs = " | ".join(f"{1e3 * s[k]:.1f}" for k in p95)
        lines.append(f"| {rank} | {vals} | {s['objective']:.4f} | {errs} | {s['collided']:.2f} | {s['failed']:.2f} |")
    return lines


def _values(cands: list[dict[str, Any]], key: str) -> str:
    return "{" + ", ".join(f"{v:g}" for v in sorted({c[key] for c in cands})) + "}"


def tune(pool: ProcessPoolExecutor, controller: str, top: int) -> tuple[dict[str, Any], list[str]]:
    """Both rounds for one controller: the winner and the Markdown section that documents it."""
    cands = GRIDS[controller]
    t0 = time.perf_counter()
    s1 = _score_all(pool, controller, cands, (0,))
    order1 = sorted(range(len(cands)), key=lambda i: (s1[i]["objective"], i))
    best = order1[:top]
    s2 = _score_all(pool, controller, [cands[i] for i in best], (1, 2, 3))
    order2 = sorted(range(len(best)), key=lambda j: (s2[j]["objective"], j))
    winner = cands[best[order2[0]]]
    minutes = (time.perf_counter() - t0) / 60.0
    lines = [
        f"## {controller}",
        "",
        f"Grid: {len(cands)} candidates ({'; '.join(f'{k} in {_values(cands, k)}' for k in cands[0])}); "
        f"{minutes:.1f} min.",
        "",
        f"First round (seed 0), best {min(10, len(cands))}:",
        "",
    ]
    lines += _table(cands, s1, order1[:10])
    lines += ["", f"Second round (seeds 1, 2, 3), the best {len(best)} of the first round:", ""]
    lines += _table([cands[i] for i in best], s2, order2)
    edges = [
        k
        for k in winner
        if len({c[k] for c in cands}) > 1 and winner[k] in (min(c[k] for c in cands), max(c[k] for c in cands))
    ]
    lines += [
        "",
        "Chosen: "
        + ", ".join(f"`{k} = {v:g}`" for k, v in winner.items())
        + ". On the grid's edge: "
        + (", ".join(edges) if edges else "none")
        + ".",
        "",
    ]
    return winner, lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", default=",".join(GRIDS), help="comma-separated baselines to tune")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1), help="worker processes")
    ap.add_argument("--top", type=int, default=5, help="candidates re-scored in the second round")
    ap.add_argument("--out", default="docs/baselines-tuning.md", help="Markdown file with the result tables")
    args = ap.parse_args()
    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    unknown = [n for n in names if n not in GRIDS]
    if unknown:
        sys.stderr.write(f"tune_baselines: error: no grid for {unknown}; known: {', '.join(GRIDS)}\n")
        return 2
    t0 = time.perf_counter()
    cmd = "python benchmarks/tune_baselines.py " + " ".join(sys.argv[1:])
    sections: list[str] = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for name in names:
            winner, lines = tune(pool, name, args.top)
            print(f"{name}: {winner}")
            sections += lines
    head = [
        "# Baseline tuning: result tables",
        "",
        "Generated by `" + cmd.strip() + "` (see the script's docstring and docs/baselines.md for the objective).",
        f"Date {datetime.now(UTC):%Y-%m-%d %H:%M} UTC; {platform.platform()}, {os.cpu_count()} CPUs, "
        f"Python {platform.python_version()}; {args.jobs} processes, {(time.perf_counter() - t0) / 60:.1f} min.",
        "",
    ]
    path = Path(args.out)
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(head + sections))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
