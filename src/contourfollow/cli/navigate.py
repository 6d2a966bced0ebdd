"""``contourfollow navigate SCENARIO|MAP.yaml --goal X,Y|auto``: go to a goal around unknown obstacles; arguments
and output only (the work is :func:`contourfollow.scenarios.navigate.navigate`)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

from contourfollow.cli import output as cli_output
from contourfollow.errors import InputError

DEFAULT_OUT = Path("contourfollow-out")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``navigate``: ``run``'s, with ``--goal`` and ``--strategy``."""
    from contourfollow.navigation.params import STRATEGIES

    p.add_argument("scenario", metavar="SCENARIO|FILE", help="a registered scenario, a scenario YAML or a ROS map YAML")
    p.add_argument("--goal", required=True, metavar="X,Y|auto", help="goal in m (map frame), or 'auto' (from the seed)")
    p.add_argument(
        "--strategy", choices=STRATEGIES, default=STRATEGIES[0], help=f"leave rule (default {STRATEGIES[0]})"
    )
    p.add_argument("--out", metavar="DIR", help="output directory (default contourfollow-out/<name>-navigate)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of all noise and of --goal auto (default 0)")
    p.add_argument("--no-plot", action="store_true", help="do not write plot.png")
    p.add_argument("--duration", type=float, metavar="S", help="time budget in s (default: 10 x the shortest path)")
    p.add_argument("--start", metavar="X,Y,THETA|auto", help="start pose (m, m, degrees) or 'auto'")
    p.add_argument(
        "--side",
        choices=("auto", "right", "left", "centre"),
        default="auto",
        help="side on which contours are kept (default auto: the side that turns towards the goal; centre: as auto, "
        "holding a corridor's middle where both walls are seen)",
    )
    p.add_argument("--preset", metavar="NAME", help="controller preset (keeps the scenario's distance and speed)")
    p.add_argument("--speed", type=float, metavar="MPS", help="forward speed in m/s")
    p.add_argument("--distance", type=float, metavar="M", help="desired distance to contours in m")
    p.add_argument("--fault", action="append", metavar="NAME=LEVEL", help="add a simulated fault (as for run)")
    p.add_argument("--param", action="append", metavar="GROUP.NAME=VALUE", help="override a controller parameter")
    p.add_argument("--bag", metavar="FILE", help="also write the run as a ROS bag (.mcap, .db3 or .bag)")
    p.add_argument(
        "--map-out",
        metavar="DIR",
        help="also write the map of the run's scans at its odometry poses (DIR/map.yaml, map.pgm) and score it",
    )


def handler(args: argparse.Namespace) -> int:
    """Run the navigation task and write metrics.json, trace.csv and plot.png (and the map of ``--map-out``)."""
    from contourfollow.cli.main import (
        RecordingController,
        _check_bag_name,
        _make_out_dir,
        check_map_out,
        map_row,
        param_overrides,
        write_run_map,
    )
    from contourfollow.scenarios import load, parse_start
    from contourfollow.scenarios import navigate as nav_mod
    from contourfollow.sim.faults import FaultSet

    scenario = load(args.scenario)
    if scenario.unavailable is not None:
        raise InputError(f"scenario {scenario.name} cannot run: {scenario.unavailable}")
    goal = nav_mod.parse_goal(args.goal)
    start = None
    if args.start is not None:
        if args.start.strip().lower() == "auto":
            scenario = dataclasses.replace(scenario, start=None)
        else:
            start = parse_start(args.start, "--start")
    params = param_overrides(args.param)
    faults = FaultSet.from_cli(args.fault)
    bag = _check_bag_name(args.bag)
    map_dir = check_map_out(args.map_out)
    plot = not args.no_plot
    if plot:
        from contourfollow.evaluation.plotting import require_matplotlib

        require_matplotlib()
    out_dir = _make_out_dir(Path(args.out) if args.out else DEFAULT_OUT / f"{scenario.name}-navigate")
    recorders: list[Any] = []

    def wrap(controller: Any) -> Any:
        recorders.append(RecordingController(controller))
        return recorders[-1]

    with cli_output.Progress(f"{scenario.name} seed {args.seed} navigate") as progress:
        out = nav_mod.navigate(
            scenario,
            args.seed,
            goal=goal,
            strategy=args.strategy,
            duration_s=args.duration,
            start=start,
            side=args.side,
            preset_name=args.preset,
            speed_mps=args.speed,
            distance_m=args.distance,
            params=params or None,
            faults=faults,
            progress=progress,
            wrap=wrap if bag is not None or map_dir is not None else None,
        )
    for note in getattr(out.setup.env, "warnings", ()):
        sys.stderr.write(f"contourfollow: warning: {note}\n")
    map_files: list[tuple[str, Path]] = []
    if map_dir is not None:
        keys, map_files = write_run_map(
            recorders[0], out.result, out.setup.env, out.setup.lidar.mount, out.setup.params.d_des_m, map_dir
        )
        out = dataclasses.replace(out, metrics={**out.metrics, **keys})
    written = write_outputs(out, out_dir, plot=plot)
    if bag is not None:
        from contourfollow.cli.main import _bag_steps
        from contourfollow.io.rosbag import write_bag

        write_bag(bag, _bag_steps(recorders[0], out.result), laser_mount=out.setup.lidar.mount, overwrite=True)  # type: ignore[arg-type]
        written.append(("bag", bag))
    m = out.metrics
    rows = [
        ("outcome", m["outcome"]),
        ("goal", f"({m['goal_xy_m'][0]:.2f}, {m['goal_xy_m'][1]:.2f}) m, {m['strategy']}"),
        (
            "path",
            f"{m['path_length_m']:.1f} m"
            + (f" (shortest {m['shortest_path_m']:.1f} m)" if m["shortest_path_m"] else ""),
        ),
        ("time", f"{m['time_s']:.1f} s"),
        (
            "goal error",
            f"odometry {m['final_goal_error_m']['odom']:.2f} m, true {m['final_goal_error_m']['true']:.2f} m",
        ),
        ("contours met", str(m["hits"])),
        ("collisions", str(m["collisions_robot_moving"])),
    ]
    if map_files:
        rows.append(map_row(out.metrics))
    rows += [(name, str(path)) for name, path in written + map_files]
    cli_output.print_table(f"contourfollow navigate: {scenario.name}", rows)
    return 0


def write_outputs(out: Any, out_dir: Path, *, plot: bool) -> list[tuple[str, Path]]:
    """metrics.json, trace.csv (the run's columns and the navigator's behaviour) and plot.png, each atomically."""
    written: list[tuple[str, Path]] = []
    path = out_dir / "metrics.json"
    with cli_output.atomic_path(path) as tmp:
        tmp.write_text(json.dumps(out.metrics, indent=2, allow_nan=False) + "\n")
    written.append(("metrics", path))
    path = out_dir / "trace.csv"
    with cli_output.atomic_path(path) as tmp:
        out.to_csv(tmp)
    written.append(("trace", path))
    if plot:
        from contourfollow.evaluation.plotting_nav import plot_navigation

        path = out_dir / "plot.png"
        with cli_output.atomic_path(path) as tmp:
            plot_navigation(out, tmp)
        written.append(("plot", path))
    return written
