"""``contourfollow bench``: its arguments, the progress bar and the tables (the measuring is
:mod:`contourfollow.evaluation.bench`)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import IO, Any

from contourfollow.cli import output as cli_output
from contourfollow.evaluation.bench import markdown, run, tables
from contourfollow.io.files import atomic_path


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``contourfollow bench``."""
    p.add_argument("--json", metavar="FILE", help="also write the numbers as JSON (updated after every stage)")
    p.add_argument("--report", metavar="FILE.md", help="also write the tables as a Markdown report")
    p.add_argument("--quick", action="store_true", help="small sizes, a few seconds (checks that it all runs)")


def print_tables(report: dict[str, Any], stream: IO[str] | None = None) -> None:
    """The report's tables on ``stream`` (stdout): rich when installed, else plain columns."""
    stream = sys.stdout if stream is None else stream
    m = report["machine"]
    head = (
        f"{m['cpu']}, {m['cpu_count']} cores, load {m['load_average_1_5_15']}, Python {m['python']}, "
        f"numba threads {m['numba_threads_available']}, {m['date']}"
    )
    try:
        from rich.console import Console
        from rich.markup import escape
        from rich.table import Table
    except ImportError:
        stream.write(head + "\n")
        for title, header, rows in tables(report):
            stream.write(f"\n{title}\n  " + " | ".join(header) + "\n")
            for r in rows:
                stream.write("  " + " | ".join(r) + "\n")
        return
    console = Console(file=stream, width=None if getattr(stream, "isatty", lambda: False)() else 120, highlight=False)
    console.print(head)
    for title, header, rows in tables(report):
        t = Table(title=title, title_justify="left")
        for i, h in enumerate(header):
            t.add_column(h, justify="right" if i and h not in ("caster", "controller", "note") else "left")
        for r in rows:
            t.add_row(*(escape(c) for c in r))  # "[irsim]" in an install hint is text, not markup
        console.print(t)


def _write(path: Path, report: dict[str, Any]) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(report, indent=2, default=str) + "\n")


def cmd_bench(args: argparse.Namespace) -> int:
    """``contourfollow bench``."""
    from contourfollow.errors import InputError

    path = Path(args.json) if args.json else None
    report_path = Path(args.report) if args.report else None
    for option, p in (("--json", path), ("--report", report_path)):
        if p is not None and not p.parent.is_dir():
            raise InputError(f"{option}: folder {p.parent} does not exist")
    stages = ("ray casting", "one robot", "batch", "controller step", "scaling", "IR-SIM")
    command = (
        "contourfollow bench"
        + (f" --json {args.json}" if args.json else "")
        + (f" --report {args.report}" if args.report else "")
        + (" --quick" if args.quick else "")
    )
    with cli_output.Progress("bench", delay_s=0.0) as progress:

        def stage(name: str, report: dict[str, Any]) -> None:
            report["command"] = command
            progress((stages.index(name) + 1) / len(stages))
            if path is not None:
                _write(path, report)

        report = run(bool(args.quick), stage=stage)
    report["command"] = command
    if path is not None:
        _write(path, report)
    print_tables(report)
    if report_path is not None:
        with atomic_path(report_path) as tmp:
            tmp.write_text(markdown(report))
    for written in (path, report_path):
        if written is not None:
            sys.stdout.write(f"wrote {written}\n")
    return 0
