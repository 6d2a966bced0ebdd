"""contourfollow-ros: NodeCore (all the node's logic) with stand-in messages, the rclpy glue against a stand-in
rclpy, and the entry point without rclpy (exit 2, one line)."""

from __future__ import annotations

import importlib.metadata
import importlib.util
import json
import math
import re
import signal
import subprocess
import sys
import types
from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np
import pytest

from contourfollow.controller.centre import CentreFollower
from contourfollow.controller.follower import ContourFollower
from contourfollow.errors import InputError
from contourfollow.io.ros import node as ros_node
from contourfollow.io.ros.node import MISSING_RCLPY, NodeCore, NodeSettings, settings_from_parameters
from contourfollow.types import Pose2D, Scan

WALL_M = 0.5  # a straight wall 0.5 m to the right of the line y = 0


def stamp(t_s: float) -> NS:
    sec, nanosec = divmod(round(t_s * 1e9), 1_000_000_000)
    return NS(sec=int(sec), nanosec=int(nanosec))


def odom_msg(t_s: float, x: float, y: float = 0.0, yaw: float = 0.0) -> NS:
    q = NS(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    return NS(
        header=NS(stamp=stamp(t_s), frame_id="odom"),
        child_frame_id="base_link",
        pose=NS(pose=NS(position=NS(x=x, y=y, z=0.0), orientation=q)),
    )


def wall_ranges(y: float = 0.0, yaw: float = 0.0, n: int = 181) -> np.ndarray:
    a = yaw + np.radians(np.arange(n) - 90.0)
    with np.errstate(divide="ignore"):
        r = np.where(np.sin(a) < 0, (y + WALL_M) / -np.sin(a), np.inf)
    return np.where(r <= 8.0, r, np.inf).astype(np.float32)


def scan_msg(t_s: float, ranges: np.ndarray, increment: float = math.pi / 180, range_max: float = 8.0) -> NS:
    return NS(
        header=NS(stamp=stamp(t_s), frame_id="laser"),
        angle_min=-math.pi / 2,
        angle_max=-math.pi / 2 + increment * (len(ranges) - 1),
        angle_increment=increment,
        time_increment=0.0,
        scan_time=0.1,
        range_min=0.02,
        range_max=range_max,
        ranges=ranges,
        intensities=[],
    )


def drive(core: NodeCore, seconds: float, t0: float = 100.0, v: float = 0.2):
    """Odometry at 50 Hz, scans at 10 Hz (stamped 5 ms after an odometry sample) of a robot driving along the wall."""
    outs = []
    for k in range(int(seconds * 50)):
        t = t0 + k * 0.02
        core.on_odom(odom_msg(t, v * (t - t0)))
        if k % 5 == 4:
            ts = t + 0.005
            outs.append((ts, core.on_scan(scan_msg(ts, wall_ranges()), now_s=ts + 0.01)))
    return outs


def test_follows_the_wall_and_matches_the_controller_step_by_step() -> None:
    core = NodeCore(NodeSettings(side="right"))
    reference = ContourFollower(core.params)
    outs = drive(core, 5.0)
    assert len(outs) == 50
    for ts, out in outs:
        # the pose at the scan stamp, between the odometry samples 5 ms before and 15 ms after it
        pose = Pose2D(0.2 * (ts - 100.0), 0.0, 0.0)
        cmd, status = reference.step(Scan(wall_ranges(), -math.pi / 2, math.pi / 180, 0.02, 8.0, ts), pose, ts)
        assert out.cmd.v_mps == pytest.approx(cmd.v_mps, abs=1e-12)
        assert out.cmd.omega_radps == pytest.approx(cmd.omega_radps, abs=1e-9)
    doc = json.loads(outs[-1][1].status_json)
    assert doc["mode"] == "wall_following" and doc["side"] == "right"
    assert doc["d_wall_est_m"] == pytest.approx(WALL_M, abs=1e-3) and doc["stamp_s"] == pytest.approx(outs[-1][0])
    assert outs[-1][1].cmd.v_mps == pytest.approx(0.2) and abs(outs[-1][1].cmd.omega_radps) < 0.01
    # straight along the wall the commands never change enough to measure how the robot turns
    assert doc["turn_response"] is None and math.isnan(core.follower.turn_response)


def test_side_centre_holds_the_middle_of_a_corridor() -> None:
    core = NodeCore(NodeSettings(side="centre"))
    core.follower.warm_up()
    assert type(core.follower) is CentreFollower
    a = np.radians(np.arange(181) - 90.0)
    with np.errstate(divide="ignore"):  # walls 0.5 m to the right and 1.1 m to the left
        ranges = np.where(np.sin(a) < 0, 0.5 / -np.sin(a), 1.1 / np.sin(a))
    ranges = np.where(np.abs(a) > np.radians(45), ranges, np.inf).astype(np.float32)
    core.on_odom(odom_msg(100.0, 0.0))
    out = core.on_scan(scan_msg(100.0, ranges), now_s=100.01)
    doc = json.loads(out.status_json)
    assert core.follower.half_width_m == pytest.approx(0.8, abs=1e-3)
    assert doc["side"] == "right" and doc["d_wall_est_m"] == pytest.approx(0.5, abs=1e-3)
    assert out.cmd.omega_radps > 0.05  # away from the nearer wall, towards the middle


def test_pose_at_interpolates_odometry_in_stamp_order_and_forgets_old_samples() -> None:
    core = NodeCore(NodeSettings(odom_tolerance_s=0.2), odom_window_s=2.0)
    core.on_odom(odom_msg(1.1, 0.02, yaw=0.2))
    core.on_odom(odom_msg(1.0, 0.0, yaw=0.0))  # arrives late
    p = core.pose_at(1.05)
    assert (p.x_m, p.theta_rad) == pytest.approx((0.01, 0.1))
    assert core.pose_at(1.25).x_m == pytest.approx(0.02)  # nearest within 0.2 s
    assert core.pose_at(1.5) is None
    core.on_odom(odom_msg(5.0, 1.0))
    assert core.pose_at(1.05) is None  # samples more than 2 s older than the newest are gone


def test_stops_without_odometry_and_ignores_a_bad_scan_logging_it_once() -> None:
    logged: list[str] = []
    core = NodeCore(log=logged.append)
    out = core.on_scan(scan_msg(3.0, wall_ranges()), now_s=3.0)
    assert out.cmd.v_mps == 0.0 and out.cmd.omega_radps == 0.0
    assert json.loads(out.status_json)["reason"] == "no odometry within 0.2 s of the scan"
    core.on_odom(odom_msg(3.0, 0.0))
    bad = scan_msg(3.1, wall_ranges(), range_max=0.01)  # range_max below range_min
    assert core.on_scan(bad, now_s=3.1) is None and core.on_scan(bad, now_s=3.2) is None
    assert core.ignored_scans == {"bad range limits": 2} and len(logged) == 1
    assert logged[0].startswith("ignoring malformed LaserScans (bad range limits; said once): Scan needs 0 <=")
    # bad scans feed no watchdog: the stop comes one watchdog period (0.1 s) before the timeout is over
    assert core.on_timer(now_s=3.35) is None and core.on_timer(now_s=3.45) is not None


def test_odometry_jump_stops_once_with_the_reason_then_the_behaviour_restarts() -> None:
    logged: list[str] = []
    core = NodeCore(NodeSettings(side="right", odom_jump_m=0.5), log=logged.append)
    for k in range(5):
        core.on_odom(odom_msg(1.0 + 0.1 * k, 0.02 * k))
        assert core.on_scan(scan_msg(1.0 + 0.1 * k, wall_ranges()), now_s=1.0 + 0.1 * k).cmd.v_mps > 0.0
    core.on_odom(odom_msg(1.5, 0.08 + 0.8))  # 0.8 m in 0.1 s
    out = core.on_scan(scan_msg(1.5, wall_ranges()), now_s=1.5)
    assert out.cmd.v_mps == 0.0
    assert json.loads(out.status_json)["reason"] == "odometry jumped 0.80 m between two messages"
    assert len(logged) == 1 and core.pose_at(1.4).x_m == pytest.approx(0.88)  # only the pose after the jump is kept
    core.on_odom(odom_msg(1.6, 0.9))
    assert json.loads(core.on_scan(scan_msg(1.6, wall_ranges()), now_s=1.6).status_json)["mode"] != "stopped"


def test_a_clock_that_starts_again_clears_the_odometry_history() -> None:
    core = NodeCore(NodeSettings(side="right"))
    core.on_odom(odom_msg(100.0, 5.0))
    core.on_scan(scan_msg(100.0, wall_ranges()), now_s=100.0)
    core.on_odom(odom_msg(0.5, 0.0))  # a restarted simulator: stamps from 0 again
    assert core.pose_at(0.5) == Pose2D(0.0, 0.0, 0.0) and core.pose_at(100.0) is None
    assert core.on_timer(now_s=0.5) is not None  # no scan since the clock restarted: stopped


def test_zero_header_stamp_uses_the_arrival_time() -> None:
    core = NodeCore()
    core.on_odom(odom_msg(7.0, 0.0))
    msg = scan_msg(0.0, wall_ranges())
    assert json.loads(core.on_scan(msg, now_s=7.0).status_json)["stamp_s"] == 7.0


def test_watchdog_stops_on_stale_scans_and_the_behaviour_restarts_after() -> None:
    core = NodeCore(NodeSettings(scan_timeout_s=0.5, side="right"))
    first = core.on_timer(now_s=1.0)
    assert first.cmd.v_mps == 0.0 and json.loads(first.status_json)["reason"] == "no scan received yet"
    outs = drive(core, 2.0, t0=100.0)
    last_arrival = outs[-1][0] + 0.01
    assert core.on_timer(now_s=last_arrival + 0.35) is None
    stale = core.on_timer(now_s=last_arrival + 0.45)  # the next tick (0.55 s) would be late: stop now
    assert (stale.cmd.v_mps, stale.cmd.omega_radps) == (0.0, 0.0)
    assert json.loads(stale.status_json) == {
        "mode": "stopped",
        "side": "right",
        "d_wall_est_m": None,
        "theta_err_rad": None,
        "reason": "no scan for 0.45 s",
        "saturated": False,
        "stamp_s": pytest.approx(last_arrival + 0.45),
    }
    later = drive(core, 0.2, t0=110.0)
    assert json.loads(later[0][1].status_json)["reason"] == "start: wall in sight"  # a fresh start
    assert later[0][1].cmd.v_mps > 0.0


def test_parameters() -> None:
    s = settings_from_parameters({"preset": "paper-cf", "d_des_m": 1, "v_mps": 0, "side": "left", "unknown": 3})
    p = s.follower_params()
    assert (p.d_des_m, p.v_mps, p.side) == (1.0, 0.15, "left")  # v 0 keeps the preset's
    assert NodeSettings(v_mps=0.8).follower_params().limits.v_max_mps == 0.8
    fast = NodeSettings(v_mps=0.8, accel_max_mps2=1.2).follower_params().limits
    assert (fast.v_max_mps, fast.accel_max_mps2) == (0.8, 1.2)
    assert NodeSettings().follower_params().limits.accel_max_mps2 == 0.5  # 0 keeps the preset's
    with pytest.raises(InputError, match="parameter accel_max_mps2 must be >= 0"):
        NodeSettings(accel_max_mps2=-1.0)
    assert NodeSettings(laser_x_m=0.1, laser_yaw_rad=math.pi).follower_params().laser_mount == Pose2D(0.1, 0, math.pi)
    with pytest.raises(InputError, match="parameter d_des_m must be a number; got 'near'"):
        settings_from_parameters({"d_des_m": "near"})
    with pytest.raises(InputError, match="parameter scan_timeout_s must be > 0; got 0.0"):
        NodeSettings(scan_timeout_s=0.0)
    with pytest.raises(InputError, match="unknown preset 'fast'"):
        NodeSettings(preset="fast").follower_params()


def test_parameter_file(tmp_path: Path) -> None:
    f = tmp_path / "robot.yaml"
    f.write_text("supervisor: {retarget_rad: 0.35}\nloss: {nearer_m: 0.13}\nd_des_m: 0.6\n")
    p = settings_from_parameters({"params_file": str(f), "d_des_m": 0.45}).follower_params()
    assert (p.supervisor.retarget_rad, p.loss.nearer_m) == (0.35, 0.13)
    assert p.d_des_m == 0.45  # the node's own override comes after the file
    assert NodeSettings(params_file=str(f)).follower_params().d_des_m == 0.6
    assert NodeCore(NodeSettings(params_file=str(f))).params.supervisor.retarget_rad == 0.35
    for text, needle in (
        ("supervisor: {retrget_rad: 0.3}\n", "unknown key 'retrget_rad' in"),
        ("[1, 2]\n", "must hold a mapping of parameters; got list"),
        ("loss: {nearer_m: [\n", "malformed YAML in"),
    ):
        f.write_text(text)
        with pytest.raises(InputError, match=re.escape(needle)):
            NodeSettings(params_file=str(f)).follower_params()
    with pytest.raises(InputError, match="cannot read"):
        NodeSettings(params_file=str(tmp_path / "missing.yaml")).follower_params()


# --------------------------------------------------------------------------- the rclpy glue, against a stand-in


class _Msg:
    def __init__(self, **fields: object) -> None:
        self.__dict__.update(fields)


def _stand_in_ros(monkeypatch, script):
    """Modules rclpy, rclpy.qos, rcl_interfaces.msg and the four message packages, as far as the node uses them.

    ``script(node)`` runs inside ``rclpy.spin``; parameters come from ``-p name:=value`` in the init args.
    """
    log: dict[str, object] = {"published": [], "ok": True}

    class Node:
        def __init__(self, name: str, overrides: dict[str, str]) -> None:
            self.name, self.overrides, self.params, self.subs, self.timers = name, overrides, {}, {}, []
            self.clock_s = 0.0

        def declare_parameter(self, name, default, descriptor):
            assert descriptor.dynamic_typing is True
            raw = self.overrides.get(name)
            if raw in ("true", "false"):
                raw = raw == "true"
            elif raw is not None and raw[0].isdigit():
                raw = float(raw)
            self.params[name] = default if raw is None else raw

        def get_parameter(self, name):
            return NS(value=self.params[name])

        def create_publisher(self, msg_type, topic, depth):
            return NS(
                publish=lambda msg: log["published"].append((topic, msg)), wait_for_all_acked=lambda timeout: True
            )

        def create_subscription(self, msg_type, topic, callback, qos):
            self.subs[topic] = (msg_type, callback, qos)

        def create_timer(self, period, callback):
            self.timers.append((period, callback))

        def get_clock(self):
            return NS(now=lambda: NS(nanoseconds=round(self.clock_s * 1e9)))

        def get_logger(self):
            return NS(info=lambda text: log.setdefault("info", text), warning=lambda text: None)

        def destroy_node(self):
            log["destroyed"] = True

    def init(args=None, signal_handler_options=None):
        log["args"], log["signal_handlers"] = args, signal_handler_options

    def create_node(name):
        args = log["args"] or []
        overrides = dict(a.split(":=", 1) for a in args if ":=" in a)
        log["node"] = Node(name, overrides)
        return log["node"]

    def spin_once(node, timeout_sec):
        script(node)
        signal.raise_signal(signal.SIGTERM)  # the node's handler asks the loop to stop

    def shutdown():
        log["ok"] = False

    rclpy = types.ModuleType("rclpy")
    rclpy.init, rclpy.create_node, rclpy.spin_once, rclpy.shutdown = init, create_node, spin_once, shutdown
    rclpy.ok = lambda: log["ok"]
    modules = {
        "rclpy": rclpy,
        "rclpy.qos": NS(qos_profile_sensor_data="sensor-data"),
        "rclpy.duration": NS(Duration=lambda seconds: seconds),
        "rclpy.executors": NS(ExternalShutdownException=type("ExternalShutdownException", (Exception,), {})),
        "rclpy.signals": NS(SignalHandlerOptions=NS(NO="no")),
        "rcl_interfaces": types.ModuleType("rcl_interfaces"),
        "rcl_interfaces.msg": NS(ParameterDescriptor=_Msg),
    }
    for pkg, names in (
        ("geometry_msgs", ("Twist", "TwistStamped", "Vector3")),
        ("std_msgs", ("String", "Header")),
        ("nav_msgs", ("Odometry",)),
        ("sensor_msgs", ("LaserScan",)),
        ("builtin_interfaces", ("Time",)),
    ):
        modules[pkg] = types.ModuleType(pkg)
        modules[f"{pkg}.msg"] = NS(**{n: type(n, (_Msg,), {}) for n in names})
    for name, module in modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    return log


def test_the_node_wires_topics_parameters_and_the_watchdog(monkeypatch) -> None:
    def script(node) -> None:
        assert set(node.subs) == {"/laser", "/odom"}
        assert node.subs["/laser"][2] == node.subs["/odom"][2] == "sensor-data"  # best effort: takes any publisher
        assert node.timers[0][0] == 0.1
        on_odom, on_scan, on_timer = node.subs["/odom"][1], node.subs["/laser"][1], node.timers[0][1]
        for k in range(20):
            node.clock_s = 50.0 + 0.1 * k
            on_odom(odom_msg(node.clock_s, 0.02 * k))
            on_scan(scan_msg(node.clock_s, wall_ranges()))
            on_timer()
        node.clock_s += 1.0
        on_timer()  # stale: a zero command

    log = _stand_in_ros(monkeypatch, script)
    code = ros_node.main(["--ros-args", "-p", "scan_topic:=/laser", "-p", "d_des_m:=0.5", "-p", "side:=right"])
    assert code == 0 and log["destroyed"] and log["ok"] is False
    assert log["args"][1:] == ["--ros-args", "-p", "scan_topic:=/laser", "-p", "d_des_m:=0.5", "-p", "side:=right"]
    cmds = [m for topic, m in log["published"] if topic == "/cmd_vel"]
    status = [json.loads(m.data) for topic, m in log["published"] if topic == "/contourfollow/status"]
    assert len(cmds) == 20 + 1 + 1 and len(status) == 22  # one per scan, the watchdog's, the final stop
    assert status[-3]["mode"] == "wall_following" and status[-2]["reason"] == "no scan for 1.00 s"
    assert status[-1]["mode"] == "stopped" and status[-1]["reason"] == "shutdown"
    assert log["signal_handlers"] == "no"  # rclpy's handlers would shut the context down before the stop
    assert cmds[-3].linear.x == pytest.approx(0.2) and (cmds[-1].linear.x, cmds[-1].angular.z) == (0.0, 0.0)
    assert "side right, d_des 0.5 m, v 0.2 m/s" in log["info"]


def test_stamped_commands(monkeypatch) -> None:
    def script(node) -> None:
        node.clock_s = 20.0
        node.subs["/odom"][1](odom_msg(20.0, 0.0))
        node.subs["/scan"][1](scan_msg(20.0, wall_ranges()))

    log = _stand_in_ros(monkeypatch, script)
    assert ros_node.main(["--ros-args", "-p", "cmd_vel_stamped:=true"]) == 0
    cmds = [m for topic, m in log["published"] if topic == "/cmd_vel"]
    assert [type(m).__name__ for m in cmds] == ["TwistStamped", "TwistStamped"]  # the scan's, the final stop
    assert (cmds[0].header.stamp.sec, cmds[0].header.frame_id) == (20, "base_link")
    assert cmds[0].twist.linear.x == pytest.approx(0.2)
    with pytest.raises(InputError, match="parameter cmd_vel_stamped must be true or false; got 'yes'"):
        settings_from_parameters({"cmd_vel_stamped": "yes"})


def test_bad_parameter_is_one_line_and_exit_2(monkeypatch, capsys) -> None:
    log = _stand_in_ros(monkeypatch, lambda node: None)
    assert ros_node.main(["--ros-args", "-p", "preset:=fastest"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("contourfollow-ros: error: unknown preset 'fastest'")
    assert log["destroyed"] and log["ok"] is False


# --------------------------------------------------------------------------- the entry point without rclpy


def test_entry_point_is_declared() -> None:
    (ep,) = importlib.metadata.entry_points(group="console_scripts", name="contourfollow-ros")
    assert ep.value == "contourfollow.io.ros.node:main"


@pytest.mark.skipif(importlib.util.find_spec("rclpy") is not None, reason="rclpy is installed (a sourced ROS 2)")
def test_without_rclpy_the_command_exits_2_with_one_line() -> None:
    script = Path(sys.executable).parent / "contourfollow-ros"
    assert script.exists(), "the console script is missing: reinstall the package (make install)"
    proc = subprocess.run(
        [str(script), "--ros-args", "-p", "preset:=default"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [MISSING_RCLPY] and proc.stdout == ""
    assert "pip install ros-jazzy-rclpy" in MISSING_RCLPY and "source /opt/ros/jazzy/setup.bash" in MISSING_RCLPY
