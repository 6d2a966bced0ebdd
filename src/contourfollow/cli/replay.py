"""``contourfollow replay LOG``: the controller run open loop over a recorded CARMEN log or ROS bag.

Writes ``metrics.json`` (:func:`contourfollow.replay.stats.replay_metrics`), ``trace.csv`` (one row per scan,
:meth:`contourfollow.replay.run.ReplayResult.to_csv`) and ``plot.png`` into ``--out`` (default
``contourfollow-out/replay-<log name>``), each file atomically, and prints a summary table.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from contourfollow.cli import output as cli_output
from contourfollow.errors import InputError

DEFAULT_OUT = Path("contourfollow-out")
_LOG_SUFFIXES = (".gz", ".log", ".clf", ".txt", ".mcap", ".db3", ".bag")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``contourfollow replay``."""
    p.add_argument("log", metavar="LOG", help="CARMEN log (.log, .log.gz) or ROS bag (.bag, .db3, .mcap, bag folder)")
    p.add_argument("--out", metavar="DIR", help="output directory (default contourfollow-out/replay-<log name>)")
    p.add_argument("--preset", default="default", metavar="NAME", help="controller preset (default 'default')")
    p.add_argument("--side", choices=("right", "left", "auto"), help="followed side (default: the preset's, auto)")
    p.add_argument(
        "--distance",
        metavar="M|auto",
        help="desired wall distance in m, or 'auto': the median perpendicular range in the log",
    )
    p.add_argument("--speed", metavar="MPS|auto", help="forward speed in m/s, or 'auto': the median recorded speed")
    p.add_argument("--scan-topic", default="/scan", metavar="TOPIC", help="LaserScan topic of a bag (default /scan)")
    p.add_argument(
        "--odom-topic",
        default="/odom",
        metavar="TOPIC",
        help="Odometry topic of a bag (default /odom; without it, odom->base_link on /tf)",
    )
    p.add_argument("--laser", choices=("front", "rear"), default="front", help="laser of a CARMEN log (default front)")
    p.add_argument("--max-scans", type=int, metavar="N", help="replay only the first N scans")
    p.add_argument("--no-plot", action="store_true", help="do not write plot.png")


def _number_or_auto(text: str | None, option: str) -> float | str | None:
    if text is None or text.strip().lower() == "auto":
        return None if text is None else "auto"
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{option} must be a number or 'auto'; got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise InputError(f"{option} must be > 0; got {text}")
    return value


def log_name(path: Path) -> str:
    """The log's name without its data suffixes (``aces-corrected.log.gz`` -> ``aces-corrected``)."""
    name = path.name.rstrip("/") or path.resolve().name
    while Path(name).suffix.lower() in _LOG_SUFFIXES:
        name = name[: -len(Path(name).suffix)]
    return name or path.name


def _deg(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.2f} deg"


def summary_rows(m: dict, outputs: list[tuple[str, Path]]) -> list[tuple[str, str]]:
    """(label, value) rows of the replay summary."""
    fb = m["filter_benefit"]
    beams = ", ".join(f"{k} x{v}" for k, v in m["beam_counts"].items())
    rows = [
        ("log", f"{m['log']} ({m['format']})"),
        (
            "scans used / skipped",
            f"{m['scans_used']} / {m['scans_skipped']} (no pose near them: "
            f"{m['skipped_no_pose']}){' (truncated)' if m['truncated'] else ''}",
        ),
        ("beams per scan", beams),
        ("duration", f"{m['duration_s']:.1f} s"),
        ("side, d_des, v", f"{m['side']}, {m['d_des_m']:.3f} m, {m['v_mps']:.3f} m/s ({m['preset']})"),
    ]
    for mode, seconds in m["time_in_mode_s"].items():
        if seconds > 0 or mode != "stopped":
            rows.append(
                (
                    f"time {mode.replace('_', ' ')}",
                    f"{seconds:.1f} s ({100 * m['mode_fraction'][mode]:.1f} %, {m['scans_in_mode'][mode]} scans)",
                )
            )
    rows += [
        ("switches", str(m["switches"])),
        (
            "wall found / lost in scans",
            f"{100 * m['wall_found_fraction']:.1f} % / {100 * m['wall_lost_fraction']:.1f} %",
        ),
        ("max |omega| command", f"{m['max_abs_omega_radps']:.3f} rad/s ({m['saturated_steps']} saturated)"),
        ("recorded path", f"{m['path_length_m']:.1f} m"),
        ("straight stretches", f"{fb['stretches']} ({fb['scans']} scans)"),
        (
            "wall angle spread raw beam / scan mean",
            f"{_deg(fb['raw_beam_std_deg'])} / {_deg(fb['raw_scan_mean_std_deg'])}",
        ),
        ("wall angle spread line fit / fused", f"{_deg(fb['line_fit_std_deg'])} / {_deg(fb['fused_std_deg'])}"),
    ]
    if m["reader_warnings"]:
        rows.append(("reader notes", "; ".join(m["reader_warnings"])))
    rows += [(name, str(path)) for name, path in outputs]
    return rows


def handler(args: argparse.Namespace) -> int:
    """Run ``contourfollow replay``."""
    from contourfollow.io.detect import read_log
    from contourfollow.replay.run import replay, replay_params
    from contourfollow.replay.stats import replay_metrics, stretch_mask

    distance = _number_or_auto(args.distance, "--distance")
    speed = _number_or_auto(args.speed, "--speed")
    if args.max_scans is not None and args.max_scans < 1:
        raise InputError(f"--max-scans must be >= 1; got {args.max_scans}")
    plot = not args.no_plot
    if plot:
        from contourfollow.evaluation.plotting import require_matplotlib

        require_matplotlib()
    path = Path(args.log)
    name = log_name(path)
    recording, fmt = read_log(path, scan_topic=args.scan_topic, odom_topic=args.odom_topic, laser=args.laser)
    params = replay_params(recording, args.preset, distance_m=distance, speed_mps=speed, side=args.side)
    out_dir = Path(args.out) if args.out else DEFAULT_OUT / f"replay-{name}"
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output directory {out_dir}: {exc.strerror or exc}") from None
    with cli_output.Progress(f"replay {name}") as progress:
        res = replay(recording, params, name=name, fmt=fmt, max_scans=args.max_scans, progress=progress)
    metrics = replay_metrics(recording, res, preset_name=args.preset)
    outputs: list[tuple[str, Path]] = []
    target = out_dir / "metrics.json"
    with cli_output.atomic_path(target) as tmp:
        tmp.write_text(json.dumps(metrics, indent=2, allow_nan=False) + "\n")
    outputs.append(("metrics", target))
    target = out_dir / "trace.csv"
    with cli_output.atomic_path(target) as tmp:
        res.to_csv(tmp, straight=stretch_mask(res))
    outputs.append(("trace", target))
    if plot:
        from contourfollow.evaluation.plotting_replay import plot_replay

        target = out_dir / "plot.png"
        with cli_output.atomic_path(target) as tmp:
            plot_replay(res, tmp)
        outputs.append(("plot", target))
    cli_output.print_table(f"contourfollow replay: {name}", summary_rows(metrics, outputs))
    return 0
