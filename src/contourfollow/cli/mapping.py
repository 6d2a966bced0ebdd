"""``contourfollow map-from-log LOG --out DIR``: a ROS map_server map (YAML + PGM) from a log with corrected poses.

The scans of a CARMEN log (or ROS bag) are laid down at their recorded poses (:mod:`contourfollow.io.mapping`); the
map is written as ``DIR/<name>.pgm`` and then ``DIR/<name>.yaml``, each atomically, so a YAML never names a missing
or half-written image. ``<name>`` is ``--name``, else the log's name without its data suffixes and a trailing
``-corrected`` (``intel-corrected.log.gz`` -> ``intel``). ``contourfollow run DIR/<name>.yaml`` then runs it.
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

from contourfollow.cli import output as cli_output
from contourfollow.cli.replay import log_name
from contourfollow.errors import InputError

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``contourfollow map-from-log``."""
    from contourfollow.io.mapping import MappingParams

    d = MappingParams()
    p.add_argument("log", metavar="LOG", help="CARMEN log (.log, .log.gz) or ROS bag whose poses are corrected (SLAM)")
    p.add_argument("--out", metavar="DIR", required=True, help="output directory for <name>.yaml and <name>.pgm")
    p.add_argument("--name", metavar="NAME", help="map file name (default: the log's name without '-corrected')")
    p.add_argument(
        "--resolution",
        type=float,
        default=d.resolution_m,
        metavar="M",
        help=f"cell side in m (default {d.resolution_m:g})",
    )
    p.add_argument(
        "--max-range",
        type=float,
        default=d.max_range_m,
        metavar="M",
        help=f"returns farther than this mark free space only, m (default {d.max_range_m:g})",
    )
    p.add_argument(
        "--no-return",
        type=float,
        default=d.no_return_m,
        metavar="M",
        help=f"free space a beam without return clears, m (default {d.no_return_m:g}; 0: none)",
    )
    p.add_argument("--laser", choices=("front", "rear"), default="front", help="laser of a CARMEN log (default front)")


def map_name(log: Path, name: str | None) -> str:
    """The map's file name: ``name``, else the log's name without data suffixes and a trailing ``-corrected``.

    Examples
    --------
    >>> map_name(Path("logs/intel-corrected.log.gz"), None)
    'intel'
    """
    if name is None:
        name = log_name(log)
        name = name[: -len("-corrected")] if name.endswith("-corrected") and len(name) > 10 else name
    if not _NAME.fullmatch(name):
        raise InputError(f"--name must be letters, digits, '.', '_' or '-' (no folders); got {name!r}")
    return name


def summary_rows(
    grid: object, log: Path, warnings: tuple[str, ...], outputs: list[tuple[str, Path]], max_range_m: float
) -> list[tuple[str, str]]:
    """(label, value) rows of the summary table."""
    h, w = grid.shape  # type: ignore[attr-defined]
    res = grid.resolution_m  # type: ignore[attr-defined]
    counts = grid.counts()  # type: ignore[attr-defined]
    total = h * w
    ox, oy = grid.origin_xy  # type: ignore[attr-defined]
    rows = [
        ("log", str(log)),
        ("scans used / skipped (no pose)", f"{grid.scans_used} / {grid.scans_skipped}"),  # type: ignore[attr-defined]
        ("resolution, max range", f"{res:g} m, {max_range_m:g} m"),
        ("size", f"{w} x {h} cells ({w * res:.2f} x {h * res:.2f} m), origin ({ox:g}, {oy:g})"),
    ]
    rows += [(f"cells {k}", f"{v} ({100.0 * v / total:.1f} %)") for k, v in counts.items()]
    if warnings:
        rows.append(("reader notes", "; ".join(warnings)))
    rows += [(label, str(path)) for label, path in outputs]
    return rows


def handler(args: argparse.Namespace) -> int:
    """Run ``contourfollow map-from-log``."""
    from contourfollow.io.detect import read_log
    from contourfollow.io.mapping import MappingParams, map_from_recording, write_map

    for option, value in (("--resolution", args.resolution), ("--max-range", args.max_range)):
        if not (math.isfinite(value) and value > 0.0):
            raise InputError(f"{option} must be a positive number of metres; got {value:g}")
    if not (math.isfinite(args.no_return) and args.no_return >= 0.0):
        raise InputError(f"--no-return must be a number of metres >= 0; got {args.no_return:g}")
    params = MappingParams(resolution_m=args.resolution, max_range_m=args.max_range, no_return_m=args.no_return)
    log = Path(args.log)
    name = map_name(log, args.name)
    recording, _ = read_log(log, laser=args.laser)
    with cli_output.Progress(f"map {name}") as progress:
        grid = map_from_recording(recording, params, progress=progress)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output directory {out}: {exc.strerror or exc}") from None
    meta, image = write_map(grid, out, name)
    outputs = [("map", meta), ("image", image)]
    cli_output.print_table(
        f"contourfollow map-from-log: {name}", summary_rows(grid, log, recording.warnings, outputs, params.max_range_m)
    )
    return 0
