"""``contourfollow compare``: every controller on every scenario at several speeds; a table and COMPARISON.md.

::

    contourfollow compare [--controllers NAMES] [--scenarios NAMES] [--seeds N] [--speeds LIST] [--duration S]
                          [--out DIR] [--report FILE.md] [--figures DIR] [--jobs N] [--no-plot]

Writes ``DIR/results.jsonl`` (one line per run, appended as the runs finish, so an interrupted comparison keeps what
it did), the report (default ``DIR/COMPARISON.md``) and one figure per scenario (default ``docs/figures/`` beside
the report). Runs go to ``--jobs`` worker processes, one task per (scenario, speed, seed).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from contourfollow.cli import output as cli_output
from contourfollow.errors import InputError
from contourfollow.evaluation.baselines import controller_names, spec

if TYPE_CHECKING:
    from contourfollow.evaluation.compare import runs

DEFAULT_OUT = Path("contourfollow-out/compare")
DEFAULT_SEEDS = 5  # the committed COMPARISON.md: about 15-20 min on the shared 2-core machine
DEFAULT_SPEEDS = "paper,0.5,1.0"  # "paper": each scenario's own speed


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--controllers", metavar="NAMES", help=f"comma-separated (default all: {', '.join(controller_names())})"
    )
    p.add_argument(
        "--scenarios",
        metavar="NAMES",
        help="comma-separated scenario names, shipped maps (willow, aces) or YAML paths "
        "(default: every registered scenario and the shipped maps)",
    )
    p.add_argument(
        "--seeds",
        type=int,
        default=DEFAULT_SEEDS,
        metavar="N",
        help=f"seeds 0..N-1 per scenario and speed (default {DEFAULT_SEEDS})",
    )
    p.add_argument(
        "--speeds",
        default=DEFAULT_SPEEDS,
        metavar="LIST",
        help="comma-separated: 'paper' (each scenario's own speed) or m/s (default paper,0.5,1.0)",
    )
    p.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="simulated seconds at the scenario's own speed (default the scenario's; scaled by v0/v)",
    )
    p.add_argument("--out", metavar="DIR", help=f"folder of results.jsonl (default {DEFAULT_OUT})")
    p.add_argument("--report", metavar="FILE", help="the Markdown report (default DIR/COMPARISON.md)")
    p.add_argument("--figures", metavar="DIR", help="folder of the figures (default docs/figures beside the report)")
    p.add_argument(
        "--jobs",
        type=int,
        default=min(2, os.cpu_count() or 1),
        metavar="N",
        help="worker processes (default 2, or 1 on one core)",
    )
    p.add_argument("--no-plot", action="store_true", help="no figures")


def _names(text: str | None, default: list[str]) -> list[str]:
    if text is None:
        return default
    items = list(dict.fromkeys(t.strip() for t in text.split(",") if t.strip()))
    if not items:
        raise InputError(f"expected a comma-separated list; got {text!r}")
    return items


def _command(
    args: argparse.Namespace, refs: list[runs.ScenarioRef], controllers: list[str], speeds: list[str], report_path: Path
) -> str:
    """The complete command that reproduces the report (every choice that changes a number spelled out)."""
    parts = [
        "contourfollow",
        "compare",
        "--controllers",
        ",".join(controllers),
        "--scenarios",
        ",".join(r.token for r in refs),
        "--seeds",
        str(args.seeds),
        "--speeds",
        ",".join(speeds),
    ]
    if args.duration is not None:
        parts += ["--duration", f"{args.duration:g}"]
    parts += ["--report", str(report_path)]
    if args.figures:
        parts += ["--figures", args.figures]
    if args.no_plot:
        parts.append("--no-plot")
    return shlex.join(parts)


def _run_all(tasks: list[runs.Task], jobs: int, sink: IO[str], progress: cli_output.Progress) -> list[dict[str, Any]]:
    """Run the tasks (in ``jobs`` processes when > 1); every record is written to ``sink`` as it comes."""
    from contourfollow.evaluation.compare import runs

    costs = {id(t): t.cost() for t in tasks}
    total, done = sum(costs.values()), 0.0
    records: list[dict[str, Any]] = []

    def keep(task: runs.Task, recs: list[dict[str, Any]]) -> None:
        nonlocal done
        recs = [_clean(r) for r in recs]
        for r in recs:
            sink.write(json.dumps(r, default=_json_default, allow_nan=False) + "\n")
        sink.flush()
        records.extend(recs)
        done += costs[id(task)]
        progress(done / total)

    if jobs <= 1:
        for t in tasks:
            keep(t, runs.run_task(t))
        return records
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_ignore_sigint)
    try:
        pending: dict[Future[list[dict[str, Any]]], runs.Task] = {pool.submit(runs.run_task, t): t for t in tasks}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                keep(pending.pop(f), f.result())
    except BaseException:  # Ctrl-C (or a failed run): stop the runs in progress too, not only the queued ones
        workers = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in workers:
            proc.terminate()
        raise
    pool.shutdown()
    return records


def _ignore_sigint() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle: it stops the workers


def _json_default(value: Any) -> Any:
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")


def _clean(rec: dict[str, Any]) -> dict[str, Any]:
    """NaN -> None, so that the JSON lines are strict JSON."""
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else _clean(v) if isinstance(v, dict) else v)
        for k, v in rec.items()
    }


def handler(args: argparse.Namespace) -> int:
    """``contourfollow compare``."""
    from contourfollow.evaluation.compare import report, runs, table

    controllers = _names(args.controllers, controller_names())
    for c in controllers:
        spec(c)
    refs = (
        [runs.resolve_scenario(t) for t in _names(args.scenarios, [])] if args.scenarios else runs.default_scenarios()
    )
    names = [r.name for r in refs]
    if len(set(names)) != len(names):
        raise InputError(f"two scenarios have the same name in --scenarios: {', '.join(names)}")
    speeds = list(dict.fromkeys(runs.parse_speed(s) for s in _names(args.speeds, [])))
    if args.seeds < 1:
        raise InputError(f"--seeds must be >= 1; got {args.seeds}")
    if args.jobs < 1:
        raise InputError(f"--jobs must be >= 1; got {args.jobs}")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise InputError(f"--duration must be > 0; got {args.duration}")
    plot = not args.no_plot
    if plot:
        from contourfollow.evaluation.plotting import require_matplotlib

        require_matplotlib()
    out_dir = Path(args.out) if args.out else DEFAULT_OUT
    report_path = Path(args.report) if args.report else out_dir / "COMPARISON.md"
    figures_dir = Path(args.figures) if args.figures else report_path.parent / "docs" / "figures"
    for folder in (out_dir, report_path.parent):
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot create directory {folder}: {exc.strerror or exc}") from None

    tasks = [
        runs.Task(r, sp, seed, tuple(controllers), args.duration, keep_path=seed == 0)
        for r in refs
        for sp in speeds
        for seed in range(args.seeds)
    ]
    tasks.sort(key=lambda t: -t.cost())  # long tasks first: the processes finish together
    t0 = time.monotonic()
    date = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    with (
        open(out_dir / "results.jsonl", "w") as sink,
        cli_output.Progress(f"compare: {len(tasks)} tasks x {len(controllers)} controllers") as progress,
    ):
        records = _run_all(tasks, args.jobs, sink, progress)

    info = report.RunInfo(
        command=_command(args, refs, controllers, speeds, report_path),
        date_utc=date,
        wall_time_s=time.monotonic() - t0,
        jobs=args.jobs,
        seeds=args.seeds,
        scenarios=tuple(refs),
        speeds=tuple(speeds),
        controllers=tuple(controllers),
    )
    figures = report.write_figures(records, info, figures_dir) if plot else []
    with cli_output.atomic_path(report_path) as tmp:
        tmp.write_text(report.markdown(records, info, report_path, figures) + "\n")
    rows = table.aggregate(records, names, speeds, controllers)
    cli_output.print_columns("contourfollow compare", table.HEADERS, [table.cells(r) for r in rows])
    sys.stdout.write(f"report: {report_path}\nresults: {out_dir / 'results.jsonl'}\n")
    for f in figures:
        sys.stdout.write(f"figure: {f}\n")
    return 0
