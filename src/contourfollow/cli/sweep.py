"""``contourfollow sweep CAMPAIGN.yaml [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume] [--seeds N]
[--ladder-seeds M] [--max-duration S] [--report FILE.md] [--no-plot]``.

Runs every run of a campaign (:mod:`contourfollow.evaluation.sweep.campaign`) and records each in
``DIR/results.sqlite`` as
it finishes. Ctrl-C or a kill loses only the runs in flight; ``--resume`` runs what is missing. At the end: a
summary table, one plot per metric against each fault level (``DIR/sweep-*.png``) and, with ``--report``, the
Markdown report. ``--seeds``, ``--ladder-seeds`` and ``--max-duration`` make a smaller campaign (fewer seeds,
fewer seeds on the ladders, shorter runs); the report says what was run. A shortened run has its own key and is not
judged on progress (laps, reach, path length), which needs the scenario's whole duration.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from contourfollow.errors import InputError


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``contourfollow sweep``."""
    p.add_argument("campaign", metavar="CAMPAIGN.yaml", help="campaign file (see campaigns/robustness.yaml)")
    p.add_argument("--out", metavar="DIR", help="results directory (default contourfollow-out/sweep-<name>)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask distributed scheduler at ADDRESS")
    p.add_argument("--resume", action="store_true", help="keep the runs already recorded in DIR and run the rest")
    p.add_argument("--seeds", type=int, metavar="N", help="only the first N seeds of the campaign")
    p.add_argument(
        "--ladder-seeds",
        type=int,
        metavar="M",
        help="only the first M of those seeds for the ladder levels (defaults and baseline keep all)",
    )
    p.add_argument("--max-duration", type=float, metavar="S", help="cap every run at S simulated seconds")
    p.add_argument("--report", metavar="FILE.md", help="also write the Markdown report (e.g. ROBUSTNESS.md)")
    p.add_argument("--no-plot", action="store_true", help="do not write the plots")


def _command_line(args: argparse.Namespace) -> str:
    parts = ["contourfollow sweep", str(args.campaign)] + ([f"--out {args.out}"] if args.out else [])
    if args.seeds is not None:
        parts.append(f"--seeds {args.seeds}")
    if args.ladder_seeds is not None:
        parts.append(f"--ladder-seeds {args.ladder_seeds}")
    if args.max_duration is not None:
        parts.append(f"--max-duration {args.max_duration:g}")
    if args.report:
        parts.append(f"--report {args.report}")
    return " ".join(parts)


def run(args: argparse.Namespace) -> int:
    """The handler of ``contourfollow sweep``."""
    from contourfollow.cli import output as cli_output
    from contourfollow.evaluation import navcampaign
    from contourfollow.evaluation.sweep import campaign as campaign_mod
    from contourfollow.evaluation.sweep import execute, report
    from contourfollow.evaluation.sweep.store import Store
    from contourfollow.io.inputs import read_yaml

    if Path(args.campaign).is_file() and navcampaign.is_navigation(read_yaml(Path(args.campaign))):
        return _run_navigation(args)
    camp = campaign_mod.load(args.campaign)
    specs = campaign_mod.expand(
        camp, seeds=args.seeds, ladder_seeds=args.ladder_seeds, max_duration_s=args.max_duration
    )
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    if workers < 1:
        raise InputError(f"--workers must be >= 1; got {workers}")
    if not args.no_plot:
        from contourfollow.evaluation.plotting import require_matplotlib

        require_matplotlib()
    out = Path(args.out) if args.out else Path("contourfollow-out") / f"sweep-{camp.name}"
    keys = [s.key for s in specs]
    with Store(out / "results.sqlite") as store:
        done = store.done_keys() & set(keys)
        if done and not args.resume:
            raise InputError(
                f"{out} already holds {len(done)} runs of this campaign; pass --resume to run the "
                f"rest, or choose another --out"
            )
        todo = [s for s in specs if s.key not in done]
        sys.stderr.write(
            f"sweep {camp.name}: {len(specs)} runs, {len(done)} already recorded, {len(todo)} to run "
            f"on {'the Dask cluster at ' + args.scheduler if args.scheduler else f'{workers} process(es)'}"
            "\n"
        )
        finished = [0]

        with cli_output.Progress(f"sweep {camp.name}", delay_s=0.0) as progress:

            def on_row(row: dict) -> None:
                store.add(row)
                finished[0] += 1
                progress(finished[0] / len(todo))

            execute.execute(todo, on_row, workers=workers, scheduler=args.scheduler)
        rows = store.rows(keys)
    report.print_summary(f"contourfollow sweep: {camp.name} ({len(rows)} runs)", rows)
    plots = [] if args.no_plot else report.plot_sweep(rows, out)
    for p in plots:
        sys.stdout.write(f"plot: {p}\n")
    if args.report:
        notes = [
            f"campaign: `{args.campaign}` ({camp.description})" if camp.description else f"campaign: `{args.campaign}`"
        ]
        if args.ladder_seeds is not None:
            notes.append(
                f"**reduced campaign**: `--ladder-seeds {args.ladder_seeds}`: the ladder levels ran with "
                f"the first {args.ladder_seeds} seed(s) only; the baseline and the default levels with all"
            )
        if args.seeds is not None and args.seeds < len(camp.seeds):
            notes.append(f"**reduced campaign**: `--seeds {args.seeds}` (the file asks for {len(camp.seeds)} seeds)")
        if len(specs) < (full := len(campaign_mod.expand(camp, max_duration_s=args.max_duration))):
            per = sum(float(r.get("wall_s") or 0.0) for r in rows) / max(1, len(rows))
            notes.append(
                f"the whole campaign is {full} runs, about {full * per / 3600:.1f} CPU hours at the "
                f"{per:.1f} s per run measured here; this report covers {len(rows)} of them"
            )
        if args.max_duration is not None:
            notes.append(
                f"**reduced campaign**: `--max-duration {args.max_duration:g}` caps every run at "
                f"{args.max_duration:g} simulated seconds (scenario durations are longer)"
            )
        path = Path(args.report)
        rel = [
            os.path.relpath(p, path.parent.resolve())
            if Path(p).is_absolute()
            else os.path.relpath(Path(p).resolve(), path.parent.resolve())
            for p in plots
        ]
        title = f"Campaign {camp.name}: {camp.description}" if camp.description else f"Campaign {camp.name}"
        text = report.markdown(
            rows, title=title, command=_command_line(args), notes=notes, plots=rel, variants=list(camp.variants)
        )
        with cli_output.atomic_path(path) as tmp:
            tmp.write_text(text)
        sys.stdout.write(f"report: {path}\n")
    return 0


def _run_navigation(args: argparse.Namespace) -> int:
    """A ``task: navigate`` campaign: scenarios x seeds x variants of ``navigate``; results.jsonl and the report."""
    from contourfollow.cli import output as cli_output
    from contourfollow.evaluation import navcampaign
    from contourfollow.io.inputs import read_yaml

    camp = navcampaign.parse(read_yaml(Path(args.campaign)), str(args.campaign))
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    if workers < 1:
        raise InputError(f"--workers must be >= 1; got {workers}")
    out = Path(args.out) if args.out else Path("contourfollow-out") / f"sweep-{camp.name}"
    n = len(navcampaign.tasks(camp, args.seeds))
    sys.stderr.write(f"sweep {camp.name}: {n} navigation runs on {workers} process(es)\n")
    with cli_output.Progress(f"sweep {camp.name}") as progress:
        rows = navcampaign.run_campaign(
            camp, out, seeds=args.seeds, workers=workers, resume=args.resume, progress=lambda k, t: progress(k / t)
        )
    written = [("results", out / "results.jsonl")]
    if args.report:
        words = ["contourfollow", "sweep", str(args.campaign)]
        if args.seeds:
            words += ["--seeds", str(args.seeds)]
        words += ["--report", str(args.report)]
        report_path = Path(args.report)
        with cli_output.atomic_path(report_path) as tmp:
            tmp.write_text(navcampaign.report(camp, rows, " ".join(words)))
        written.append(("report", report_path))
    table = navcampaign.summarise(rows)
    cli_output.print_table(
        f"contourfollow sweep: {camp.name}",
        [
            (f"{t['variant']} / {t['scenario']}", f"{t['reached']}/{t['runs']} reached, {t['collided']} collided")
            for t in table
        ]
        + [(k, str(v)) for k, v in written],
    )
    return 0
