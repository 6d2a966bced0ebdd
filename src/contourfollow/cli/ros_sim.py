"""``contourfollow ros-sim SCENARIO|MAP.yaml``: the simulator as a ROS 2 robot (:mod:`contourfollow.io.ros.bridge`).

Publishes ``/scan``, ``/odom``, ``/tf`` (and ``/clock`` with ``--sim-time``) from the project's simulator and applies
what arrives on ``/cmd_vel``; run ``contourfollow-ros`` beside it. ``--record FILE.npz`` writes the run (a
``RunResult``, with its metrics and acceptance in ``FILE.json``); ``--bag FILE.mcap`` writes what went over the wire
for ``contourfollow replay``. ``--print-node-params`` prints the ``contourfollow-ros`` parameters of the scenario's
controller as a ROS 2 parameter file and exits.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from contourfollow.errors import InputError


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``contourfollow ros-sim``."""
    p.add_argument("scenario", metavar="SCENARIO|FILE", help="scenario name, scenario YAML or ROS map YAML")
    p.add_argument("--seed", type=int, default=0, help="noise and automatic-start seed (default 0)")
    p.add_argument(
        "--duration", type=float, default=0.0, metavar="S", help="simulated seconds to run (default 0: until Ctrl-C)"
    )
    p.add_argument(
        "--sim-time",
        action="store_true",
        help="publish /clock and stamp with the simulated time (nodes need use_sim_time:=true)",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=1.0,
        metavar="X",
        help="simulated seconds per wall second, with --sim-time (default 1)",
    )
    p.add_argument(
        "--lockstep",
        action="store_true",
        help="with --sim-time: the clock waits for the command answering each scan (up to 0.5 s)",
    )
    p.add_argument("--cmd-vel-stamped", action="store_true", help="take geometry_msgs/TwistStamped on /cmd_vel")
    p.add_argument("--record", metavar="FILE.npz", help="write the run (and FILE.json: metrics, acceptance)")
    p.add_argument("--bag", metavar="FILE.mcap", help="write /scan, /odom, /tf, /cmd_vel and the status as a bag")
    p.add_argument("--scan-stop-at", type=float, default=-1.0, metavar="S", help="stop publishing /scan at S")
    p.add_argument("--odom-stop-at", type=float, default=-1.0, metavar="S", help="stop publishing /odom at S")
    p.add_argument(
        "--odom-jump-at",
        type=float,
        default=-1.0,
        metavar="S",
        help="shift the odometry by --odom-jump-m along x from S on",
    )
    p.add_argument("--odom-jump-m", type=float, default=1.0, metavar="M", help="size of that jump (default 1 m)")
    p.add_argument(
        "--wait",
        type=float,
        default=30.0,
        metavar="S",
        help="wall seconds to wait for a controller before starting anyway (default 30)",
    )
    p.add_argument(
        "--print-node-params",
        action="store_true",
        help="print the scenario's contourfollow-ros parameters (a ROS 2 parameter file) and exit",
    )


def handler(args: argparse.Namespace) -> int:
    """Run the bridge; 0 when it ran to its end or was stopped by a signal, 2 on bad input or without rclpy."""
    from contourfollow.io.ros import bridge
    from contourfollow.io.ros.node import ROS_PACKAGES
    from contourfollow.scenarios import load

    scenario = load(args.scenario)
    settings = bridge.BridgeSettings(
        duration_s=args.duration,
        seed=args.seed,
        sim_time=args.sim_time,
        rate=args.rate,
        cmd_vel_stamped=args.cmd_vel_stamped,
        scan_stop_at_s=args.scan_stop_at,
        odom_stop_at_s=args.odom_stop_at,
        odom_jump_at_s=args.odom_jump_at,
        odom_jump_m=args.odom_jump_m,
        wait_s=args.wait,
        lockstep=args.lockstep,
    )
    core = bridge.BridgeCore(scenario, settings)
    if args.print_node_params:
        import yaml

        doc = {"contourfollow": {"ros__parameters": core.node_parameters()}}
        sys.stdout.write(yaml.safe_dump(doc, sort_keys=False))
        return 0
    record = Path(args.record) if args.record else None
    bag = Path(args.bag) if args.bag else None
    for path in (record, bag):
        if path is not None and not path.parent.is_dir():
            raise InputError(f"no such directory for {path}: {path.parent}")
    try:
        import rclpy
    except ImportError:
        raise InputError(
            f"ros-sim needs rclpy: source /opt/ros/jazzy/setup.bash, or on Python 3.12 pip install {ROS_PACKAGES}"
        ) from None
    bridge.run_bridge(
        rclpy, core, record=record, bag=bag, args=["contourfollow-sim"], say=lambda text: print(text, flush=True)
    )
    return 0
