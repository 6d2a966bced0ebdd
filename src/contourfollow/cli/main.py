"""The ``contourfollow`` command (the command-line contract of DESIGN.md).

::

    contourfollow demo [--out DIR] [--seed N] [--no-plot]
    contourfollow list
    contourfollow run SCENARIO|FILE [--out DIR] [--seed N] [--duration S] [--start X,Y,THETA_DEG|auto]
                      [--side right|left|auto] [--preset NAME] [--speed MPS] [--distance M] [--no-plot]
                      [--animate] [--bag FILE.mcap|.db3|.bag] [--map-out DIR]
                      [--fault NAME=LEVEL|NAME.FIELD=VALUE ...] [--param GROUP.NAME=VALUE ...]
    contourfollow check-gains [--preset NAME] [--omega-max RADPS] [--speed MPS] [--distance M]
    contourfollow sweep CAMPAIGN.yaml [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume] [--seeds N]
                        [--ladder-seeds M] [--max-duration S] [--report FILE.md] [--no-plot]
    contourfollow ros-sim SCENARIO|FILE [--sim-time] [--rate X] [--duration S] [--record FILE.npz] [--bag FILE]
    contourfollow map-from-log LOG --out DIR [--resolution M] [--max-range M] [--no-return M] [--name NAME]
                               [--laser front|rear]

Exit codes: 0 when the work completed (a collision is a result, not an error), 2 on bad input (one line on
stderr: ``contourfollow: error: <message>``), 130 when interrupted. Commands live in :data:`COMMANDS` (name ->
(add_arguments, handler)); later ones (bench, replay, sweep, compare) register there.

Examples
--------
>>> main(["check-gains", "--preset", "default"])  # doctest: +SKIP
0
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from contourfollow.cli import bench as cli_bench
from contourfollow.cli import compare as cli_compare
from contourfollow.cli import mapping as cli_mapping
from contourfollow.cli import navigate as cli_navigate
from contourfollow.cli import output as cli_output
from contourfollow.cli import replay as cli_replay
from contourfollow.cli import ros_sim as cli_ros_sim
from contourfollow.cli import sweep as sweep_cli
from contourfollow.errors import InputError
from contourfollow.types import Command, Pose2D, Scan, Status

if TYPE_CHECKING:
    from contourfollow.scenarios.runner import RunOutput

PROG = "contourfollow"
DEFAULT_OUT = Path("contourfollow-out")
DEMO_SCENARIO = "office"


class _UsageError(Exception):
    """An argparse usage error, reported as one line like every other bad input."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{message} (see `{self.prog} --help`)")


# --- recording the controller's inputs and outputs (for --bag) -------------------------------------------------


@dataclasses.dataclass(frozen=True)
class RecordedStep:
    """One controller step as the controller saw it: the scan, the odometry pose, the command and the status."""

    t_s: float
    scan: Scan
    odom_pose: Pose2D
    cmd: Command
    status_json: str


class RecordingController:
    """Wraps a controller and records every step; the commands it returns are the inner controller's, unchanged.

    The simulator steps a controller once per recorded row, so ``steps[i]`` belongs to row ``i`` of the
    :class:`~contourfollow.sim.result.RunResult`.
    """

    def __init__(self, inner: object) -> None:
        self.inner = inner
        self.params = getattr(inner, "params", None)
        self.steps: list[RecordedStep] = []

    def reset(self) -> None:
        self.inner.reset()  # type: ignore[attr-defined]
        self.steps = []

    @property
    def finished(self) -> bool:
        """The inner controller's task is over (a navigator at its goal): the run ends."""
        return bool(getattr(self.inner, "finished", False))

    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        from contourfollow.io.rosmsg import status_to_json

        cmd, status = self.inner.step(scan, odom_pose, t_s)  # type: ignore[attr-defined]
        self.steps.append(RecordedStep(float(t_s), scan, odom_pose, cmd, status_to_json(status, t_s)))
        return cmd, status


def _bag_steps(recorder: RecordingController, result: object) -> list[object]:
    from contourfollow.io.rosbag import BagStep

    r = result
    n = min(len(recorder.steps), r.n_steps)  # type: ignore[attr-defined]
    v, w = r.v_applied_mps, r.omega_applied_radps  # type: ignore[attr-defined]
    return [
        BagStep(
            stamp_s=s.t_s,
            scan=s.scan,
            odom_pose=s.odom_pose,
            odom_twist=Command(float(v[i]), float(w[i])),
            cmd=s.cmd,
            status_json=s.status_json,
        )
        for i, s in enumerate(recorder.steps[:n])
    ]


# --- run / demo ---------------------------------------------------------------------------------------------------


def _check_bag_name(bag: str | None) -> Path | None:
    if bag is None:
        return None
    from contourfollow.io.rosbag import BAG_SUFFIXES

    path = Path(bag)
    if path.suffix.lower() not in BAG_SUFFIXES:
        raise InputError(f"--bag file name must end in one of {', '.join(BAG_SUFFIXES)}; got {bag!r}")
    if importlib.util.find_spec("rosbags") is None:
        raise InputError("--bag needs the 'rosbags' package; install the extra: pip install 'contourfollow[ros]'")
    return path


def check_map_out(map_out: str | None) -> Path | None:
    """``--map-out DIR``: the directory, made if need be and writable (checked before the run), or None."""
    if map_out is None:
        return None
    path = _make_out_dir(Path(map_out), "--map-out directory")
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(f"cannot write to the --map-out directory {path}: permission denied")
    return path


def laser_mount(scenario: Any) -> Pose2D:
    """The pose of a scenario's laser on the robot."""
    from contourfollow.scenarios import build_dataclass
    from contourfollow.sim.lidar import LidarParams

    return build_dataclass(LidarParams, scenario.lidar, f"{scenario.source}: lidar").mount


def write_run_map(
    recorder: RecordingController, result: Any, env: Any, mount: Pose2D, d_des_m: float, map_dir: Path
) -> tuple[dict[str, Any], list[tuple[str, Path]]]:
    """The map of a recorded run at its odometry poses, written as ``map_dir/map.yaml`` and ``map.pgm``; returns
    its score's metrics.json keys and the files written."""
    import numpy as np

    from contourfollow.evaluation.mapscore import map_and_score, odom_drift_m
    from contourfollow.io.mapping import write_map

    steps = recorder.steps[: result.n_steps]
    poses = np.array([[s.odom_pose.x_m, s.odom_pose.y_m, s.odom_pose.theta_rad] for s in steps], dtype=float)
    grid, score = map_and_score(
        [s.scan for s in steps], poses.reshape(-1, 3), mount, env, result.pose_true[: len(steps), :2], d_des_m
    )
    meta, image = write_map(grid, map_dir, "map")
    keys = score.to_metrics()
    keys["map_odom_drift_m"] = odom_drift_m(poses.reshape(-1, 3), result.pose_true[: len(steps)])
    return keys, [("map", meta), ("map image", image)]


def map_row(keys: dict[str, Any]) -> tuple[str, str]:
    """The summary table's row of a map's score."""
    within, n = keys["map_walls_within_cell"], keys["map_followed_wall_cells"]
    share = "-" if within is None else f"{100.0 * within:.1f} %"
    false = keys["map_false_wall_share"]
    drift = keys.get("map_odom_drift_m", {}).get("max")
    return (
        "map vs truth",
        f"{share} of {n} followed wall cells within a cell; {keys['map_false_walls']} false walls"
        + ("" if false is None else f" ({100.0 * false:.1f} % of mapped)")
        + ("" if drift is None else f"; odometry drift up to {drift:.2f} m"),
    )


def _make_out_dir(out: Path, what: str = "output directory") -> Path:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create {what} {out}: {exc.strerror or exc}") from None
    return out


def _run_and_write(scenario_arg: str, args: argparse.Namespace, default_out: Path | None = None) -> int:
    """Load, run, write the outputs and print the summary (shared by ``run`` and ``demo``)."""
    from contourfollow.scenarios import load, parse_start, runner

    scenario = load(scenario_arg)
    if scenario.unavailable is not None:
        raise InputError(f"scenario {scenario.name} cannot run: {scenario.unavailable}")
    start: Pose2D | None = None
    start_text = getattr(args, "start", None)
    if start_text is not None:
        if start_text.strip().lower() == "auto":
            scenario = dataclasses.replace(scenario, start=None)
        else:
            start = parse_start(start_text, "--start")
    overrides = {
        "preset_name": getattr(args, "preset", None),
        "speed_mps": getattr(args, "speed", None),
        "distance_m": getattr(args, "distance", None),
        "side": getattr(args, "side", None),
    }
    params = param_overrides(getattr(args, "param", None))
    if params:
        from contourfollow.controller.params import from_dict

        from_dict(params, base=scenario.controller, source="--param")  # an error in the user's words
        overrides["params"] = params
    from contourfollow.sim.faults import FaultSet

    faults = FaultSet.from_cli(getattr(args, "fault", None))
    bag = _check_bag_name(getattr(args, "bag", None))
    map_dir = check_map_out(getattr(args, "map_out", None))
    plot = not args.no_plot
    animate = bool(getattr(args, "animate", False))
    if plot or animate:
        from contourfollow.evaluation.plotting import require_matplotlib

        require_matplotlib()
    out_dir = _make_out_dir(Path(args.out) if args.out else (default_out or DEFAULT_OUT / scenario.name))
    recorder = None
    if bag is not None or map_dir is not None:
        from contourfollow.controller.centre import follower_for  # the runner's default controller

        recorder = RecordingController(follower_for(runner.controller_params(scenario, **overrides)))
    from contourfollow.controller.saturation import top_speed_warning

    too_fast = top_speed_warning(runner.controller_params(scenario, **overrides))
    if too_fast is not None:
        sys.stderr.write(f"{PROG}: warning: {too_fast}\n")
    with cli_output.Progress(f"{scenario.name} seed {args.seed}") as progress:
        out = runner.run(
            scenario,
            args.seed,
            duration_s=getattr(args, "duration", None),
            start=start,
            progress=progress,
            controller=recorder,
            faults=faults,
            **overrides,
        )
    for note in getattr(out.env, "warnings", ()):
        sys.stderr.write(f"{PROG}: warning: {note}\n")
    out = _with_acceptance(out, getattr(args, "duration", None))
    if params:  # what was changed, beside the results it gave
        out = _with_extra(out, "params", params)
    map_files: list[tuple[str, Path]] = []
    if map_dir is not None and recorder is not None:
        keys, map_files = write_run_map(
            recorder, out.result, out.env, laser_mount(out.scenario), out.params.d_des_m, map_dir
        )
        for key, value in keys.items():
            out = _with_extra(out, key, value)
    outputs = _write_outputs(out, out_dir, plot=plot, animate=animate, bag=bag, recorder=recorder) + map_files
    rows = cli_output.summary_rows(
        out.metrics,
        omega_max_radps=out.params.limits.omega_max_radps,
        n_steps=out.result.n_steps,
        outputs=outputs,
        d_des_m=out.params.d_des_m,
    )
    if "faults" in out.metrics.extra:
        rows.insert(5, ("faults", FaultSet.parse(out.metrics.extra["faults"]).label()))
    if map_files:
        rows.insert(-len(outputs), map_row(out.metrics.extra))
    cli_output.print_table(f"contourfollow run: {scenario.name}", rows)
    return 0


def param_overrides(items: Sequence[str] | None) -> dict[str, Any]:
    """``--param GROUP.NAME=VALUE`` strings (values read as YAML) as the nested mapping of a parameter file, e.g.
    ``["supervisor.retarget_rad=0.35"]`` -> ``{"supervisor": {"retarget_rad": 0.35}}``; the names and values are
    checked when the controller's parameters are built (an unknown name is an error with a did-you-mean)."""
    import yaml

    out: dict[str, Any] = {}
    for text in items or ():
        key, sep, raw = str(text).partition("=")
        path = [part.strip() for part in key.split(".")]
        if not sep or not all(path) or not raw.strip():
            raise InputError(
                f"--param must be NAME=VALUE or GROUP.NAME=VALUE (e.g. supervisor.retarget_rad=0.35); got {text!r}"
            )
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError:
            raise InputError(f"--param value in {text!r} is not a number or word") from None
        node = out
        for part in path[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise InputError(f"--param {key.strip()}: {part} is set to a value and used as a group")
        if isinstance(node.get(path[-1]), dict):
            raise InputError(f"--param {key.strip()}: {path[-1]} is a group of parameters, not a value")
        node[path[-1]] = value
    return out


def _with_acceptance(out: Any, duration_s: float | None) -> Any:
    """The run with its scenario's acceptance verdict in the metrics (``acceptance``: passed, failures, the
    :class:`~contourfollow.scenarios.Acceptance` fields they failed, and whether progress and the whole-run
    criteria were judged: not when ``--duration`` cut the run short of the scenario's duration)."""
    from contourfollow.scenarios import runner

    fails = runner.judged_failures(out, duration_s)
    verdict = {
        "passed": not fails,
        "failures": fails,
        "criteria_failed": [what for what, msg in runner.acceptance_failures(out) if msg in fails],
        "progress_judged": runner.progress_judged(out, duration_s),
    }
    return _with_extra(out, "acceptance", verdict)


def _with_extra(out: Any, key: str, value: Any) -> Any:
    """The run with ``value`` under ``key`` in its metrics' extra entries (written to metrics.json)."""
    return dataclasses.replace(out, metrics=dataclasses.replace(out.metrics, extra={**out.metrics.extra, key: value}))


def _write_outputs(
    out: RunOutput, out_dir: Path, *, plot: bool, animate: bool, bag: Path | None, recorder: RecordingController | None
) -> list[tuple[str, Path]]:
    written: list[tuple[str, Path]] = []
    path = out_dir / "metrics.json"
    with cli_output.atomic_path(path) as tmp:
        out.metrics.to_json(tmp)
    written.append(("metrics", path))
    path = out_dir / "trace.csv"
    with cli_output.atomic_path(path) as tmp:
        out.result.to_csv(tmp)
    written.append(("trace", path))
    if plot or animate:
        from contourfollow.evaluation import plotting

        if plot:
            path = out_dir / "plot.png"
            with cli_output.atomic_path(path) as tmp:
                plotting.plot_run(out, tmp)
            written.append(("plot", path))
        if animate:
            path = out_dir / "animation.gif"
            with cli_output.atomic_path(path) as tmp:
                plotting.animate_run(out, tmp)
            written.append(("animation", path))
    if bag is not None and recorder is not None:
        from contourfollow.io.rosbag import write_bag

        mount = laser_mount(out.scenario)
        write_bag(bag, _bag_steps(recorder, out.result), laser_mount=mount, overwrite=True)  # type: ignore[arg-type]
        written.append(("bag", bag))
    return written


def cmd_run(args: argparse.Namespace) -> int:
    """``contourfollow run``."""
    return _run_and_write(args.scenario, args)


def cmd_demo(args: argparse.Namespace) -> int:
    """``contourfollow demo``: the office scenario (or the first registered one) with its own settings."""
    from contourfollow.scenarios import builtin_names

    names = builtin_names()
    if not names:
        raise InputError("no scenarios are registered")
    name = DEMO_SCENARIO if DEMO_SCENARIO in names else names[0]
    return _run_and_write(name, args, default_out=DEFAULT_OUT / "demo")


def cmd_list(args: argparse.Namespace) -> int:
    """``contourfollow list``: one line per registered scenario."""
    from contourfollow.scenarios import list_scenarios

    items = list_scenarios()
    wide = max((len(n) for n, _ in items), default=0)
    for name, description in items:
        sys.stdout.write(f"{name:<{wide}}  {description.splitlines()[0] if description else ''}\n")
    return 0


def cmd_check_gains(args: argparse.Namespace) -> int:
    """``contourfollow check-gains``: the saturation bounds of a preset's wall-following gains."""
    import dataclasses

    from contourfollow.controller.params import preset
    from contourfollow.controller.saturation import analyse, scheduled_params, speed_table

    p = preset(args.preset)
    omega = p.limits.omega_max_radps if args.omega_max is None else args.omega_max
    speed = p.v_mps if args.speed is None else args.speed
    distance = p.d_des_m if args.distance is None else args.distance
    if not (math.isfinite(distance) and distance > 0):
        raise InputError(f"--distance must be > 0; got {distance}")
    for name, value in (("omega_max", omega), ("--speed", speed)):
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{name} must be > 0; got {value}")
    accel = p.limits.accel_max_mps2 if args.accel is None else args.accel
    limits = dataclasses.replace(
        p.limits, v_max_mps=max(p.limits.v_max_mps, speed), omega_max_radps=omega, accel_max_mps2=accel
    )
    p = dataclasses.replace(p, v_mps=speed, limits=limits)
    w = scheduled_params(p).wall
    report = analyse(w, omega, speed)
    lines = cli_output.bound_lines(
        args.preset, report, w.K_theta_radps, w.k_theta_per_rad, w.k1_per_m2, w.d_s_m, distance
    )
    lines += cli_output.speed_lines(speed_table(p, omega), accel, p.dt_s)
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


# --- the parser ---------------------------------------------------------------------------------------------------


def _add_run_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", metavar="DIR", help="output directory (default contourfollow-out/<name>)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of all noise (default 0)")
    p.add_argument("--no-plot", action="store_true", help="do not write plot.png")


def _add_run(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="SCENARIO|FILE", help="a registered scenario, a scenario YAML or a ROS map YAML")
    _add_run_common(p)
    p.add_argument("--duration", type=float, metavar="S", help="simulated time in s (default: the scenario's)")
    p.add_argument("--start", metavar="X,Y,THETA|auto", help="start pose (m, m, degrees) or 'auto'")
    p.add_argument(
        "--side",
        choices=("right", "left", "auto", "centre"),
        help="side of the followed contour, or centre: the middle of a corridor",
    )
    p.add_argument("--preset", metavar="NAME", help="controller preset (keeps the scenario's distance and speed)")
    p.add_argument("--speed", type=float, metavar="MPS", help="forward speed in m/s")
    p.add_argument("--distance", type=float, metavar="M", help="desired distance to the contour in m")
    p.add_argument("--animate", action="store_true", help="also write animation.gif")
    p.add_argument("--bag", metavar="FILE", help="also write the run as a ROS bag (.mcap, .db3 or .bag)")
    p.add_argument(
        "--map-out",
        metavar="DIR",
        help="also write the map of the run's scans at its odometry poses (DIR/map.yaml, map.pgm) and score it",
    )
    p.add_argument(
        "--fault",
        action="append",
        metavar="NAME=LEVEL",
        help="add a simulated fault, repeatable: dropout=0.1, latency=0.1, frozen.restamp=true, glass "
        "(defaults); names: noise, dropout, spikes, mixed_pixels, frozen, blackout, latency, "
        "odom_scale, slip, lag, rate_limit, glass, moving_obstacle",
    )
    p.add_argument(
        "--param",
        action="append",
        metavar="GROUP.NAME=VALUE",
        help="override a controller parameter, repeatable, as in a parameter file: "
        "supervisor.retarget_rad=0.35, loss.nearer_m=0.13, v_mps=0.25",
    )


def _add_demo(p: argparse.ArgumentParser) -> None:
    _add_run_common(p)


def _add_list(p: argparse.ArgumentParser) -> None:
    del p


def _add_check_gains(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", default="default", metavar="NAME", help="parameter preset (default 'default')")
    p.add_argument("--omega-max", type=float, metavar="RADPS", help="turn-rate limit (default: the preset's)")
    p.add_argument("--speed", type=float, metavar="MPS", help="top speed (default: the preset's v_mps)")
    p.add_argument(
        "--accel", type=float, metavar="MPS2", help="the robot's deceleration (default: the preset's accel_max_mps2)"
    )
    p.add_argument(
        "--distance",
        type=float,
        metavar="M",
        help="desired distance, for the smallest round object followed (default: the preset's d_des_m)",
    )


Handler = Callable[[argparse.Namespace], int]
#: name -> (help, add_arguments, handler); later commands (bench, replay, sweep, compare) are added here.
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Handler]] = {
    "demo": ("run the demo scenario and write its outputs", _add_demo, cmd_demo),
    "list": ("list the registered scenarios", _add_list, cmd_list),
    "run": ("run a scenario, scenario YAML or ROS map YAML", _add_run, cmd_run),
    "navigate": (
        "go to a goal around unknown obstacles (Bug2 or the tangent leave rule)",
        cli_navigate.add_arguments,
        cli_navigate.handler,
    ),
    "check-gains": ("check a preset's gains against the saturation bounds", _add_check_gains, cmd_check_gains),
    "replay": ("replay a CARMEN log or ROS bag through the controller", cli_replay.add_arguments, cli_replay.handler),
    "sweep": (
        "run a campaign of scenarios x seeds x faults x variants; results in SQLite",
        sweep_cli.add_arguments,
        sweep_cli.run,
    ),
    "bench": (
        "measure ray casting, the closed loop and the controller step",
        cli_bench.add_arguments,
        cli_bench.cmd_bench,
    ),
    "compare": (
        "run every controller on every scenario and speed; a table and COMPARISON.md",
        cli_compare.add_arguments,
        cli_compare.handler,
    ),
    "map-from-log": (
        "build a ROS map_server map from a log with corrected poses",
        cli_mapping.add_arguments,
        cli_mapping.handler,
    ),
    "ros-sim": (
        "the simulator as a ROS 2 robot: /scan, /odom, /tf out, /cmd_vel in",
        cli_ros_sim.add_arguments,
        cli_ros_sim.handler,
    ),
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every command in :data:`COMMANDS`."""
    parser = _Parser(prog=PROG, description="Contour following with a 2D laser scanner: simulate, measure, plot.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (help_text, add_arguments, handler) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        add_arguments(p)
        p.set_defaults(handler=handler)
    return parser


def _fail(message: str) -> int:
    text = " ".join(str(message).split())  # one line, whatever the message held
    sys.stderr.write(f"{PROG}: error: {text}\n")
    sys.stderr.flush()
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 done, 2 bad input, 130 interrupted)."""
    import yaml

    try:
        args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
        return int(args.handler(args))
    except _UsageError as exc:
        return _fail(str(exc))
    except InputError as exc:
        return _fail(str(exc))
    except yaml.YAMLError as exc:
        return _fail(f"malformed YAML: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}")
    except FileNotFoundError as exc:
        return _fail(f"file not found: {exc.filename or exc}")
    except (IsADirectoryError, NotADirectoryError, PermissionError) as exc:
        return _fail(f"{exc.strerror or type(exc).__name__}: {exc.filename or exc}")
    except KeyboardInterrupt:
        sys.stderr.write(f"\n{PROG}: interrupted (files already written are complete; no partial files are left)\n")
        return 130
    except SystemExit as exc:  # --help and --version
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)


if __name__ == "__main__":
    sys.exit(main())
