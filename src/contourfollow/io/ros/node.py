"""``contourfollow-ros``: the contour follower as a ROS 2 node (rclpy), with all its logic in :class:`NodeCore`.

The node subscribes ``/scan`` (``sensor_msgs/LaserScan``) and ``/odom`` (``nav_msgs/Odometry``), publishes
``/cmd_vel`` (``geometry_msgs/Twist``) after every scan and the controller status on ``/contourfollow/status``
(``std_msgs/String`` holding JSON, see :func:`contourfollow.io.rosmsg.status_to_json`). A watchdog timer publishes a
zero command (and a ``stopped`` status) whenever no scan has arrived for ``scan_timeout_s``.

Everything but the rclpy plumbing is in :class:`NodeCore` (plain Python, tested without ROS): it takes message-like
objects (anything with the ROS field names) and the node clock's time, and returns what to publish. The scan is
paired with the odometry pose at the scan's stamp, interpolated between the odometry messages around it (as
``contourfollow replay`` does); with no odometry within ``odom_tolerance_s`` of the scan the robot is stopped, and
so it is when the odometry jumps by more than ``odom_jump_m`` between two messages (the behaviour then starts
afresh on the new odometry). A malformed ``LaserScan`` (ranges that do not match its angles, a zero or non-finite
angle) is ignored and logged once per kind: it neither moves the robot nor feeds the watchdog.

On SIGINT or SIGTERM the node publishes a zero command (and a ``stopped`` status) before it exits with status 0.

rclpy is imported inside :func:`main` only: it comes with a ROS 2 installation (``source
/opt/ros/jazzy/setup.bash``) or, for ROS 2 Jazzy on CPython 3.12, from PyPI (``pip install
'ros-jazzy-rclpy[fastrtps]' ros-jazzy-sensor-msgs ros-jazzy-nav-msgs ros-jazzy-geometry-msgs ros-jazzy-std-msgs``)::

    contourfollow-ros --ros-args -p preset:=default -p d_des_m:=0.5 -p v_mps:=0.2 -p side:=right \
        -p accel_max_mps2:=0.5
"""

from __future__ import annotations

import bisect
import dataclasses
import math
import signal
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from contourfollow.controller.centre import follower_for
from contourfollow.controller.params import FollowerParams, from_dict, preset
from contourfollow.errors import InputError
from contourfollow.io import rosmsg
from contourfollow.io.inputs import read_yaml
from contourfollow.io.recording import poses_at
from contourfollow.types import STOP, Command, Mode, Pose2D, Side, Status

PROG = "contourfollow-ros"
ROS_PACKAGES = (
    "ros-jazzy-rclpy[fastrtps] ros-jazzy-sensor-msgs ros-jazzy-nav-msgs ros-jazzy-geometry-msgs "
    "ros-jazzy-std-msgs ros-jazzy-rosgraph-msgs"
)
MISSING_RCLPY = (
    f"{PROG}: error: rclpy is not installed: source /opt/ros/jazzy/setup.bash, or on Python 3.12 "
    f"pip install {ROS_PACKAGES}"
)


@dataclass(frozen=True)
class NodeSettings:
    """The node's ROS parameters (names as declared; ``d_des_m``/``v_mps``/``accel_max_mps2`` of 0 keep the
    preset's value). ``accel_max_mps2`` is the deceleration the robot can count on: the controller's speed governor
    keeps it able to stop before what lies ahead (``RobotLimits``; the preset's is 0.5 m/s^2). ``params_file``: a
    YAML file of controller parameters, nested as in a parameter file (``supervisor: {retarget_rad: 0.35}``),
    applied to the preset before the other overrides ('' for none).

    Examples
    --------
    >>> NodeSettings(d_des_m=0.6).follower_params().d_des_m
    0.6
    """

    preset: str = "default"
    params_file: str = ""
    d_des_m: float = 0.0
    v_mps: float = 0.0
    accel_max_mps2: float = 0.0
    side: str = "auto"
    scan_topic: str = "/scan"
    odom_topic: str = "/odom"
    cmd_vel_topic: str = "/cmd_vel"
    status_topic: str = "/contourfollow/status"
    scan_timeout_s: float = 0.5
    watchdog_period_s: float = 0.1
    odom_tolerance_s: float = 0.2
    laser_x_m: float = 0.0
    laser_y_m: float = 0.0
    laser_yaw_rad: float = 0.0
    cmd_vel_stamped: bool = False
    odom_jump_m: float = 0.5

    def __post_init__(self) -> None:
        for name in ("scan_timeout_s", "watchdog_period_s", "odom_tolerance_s", "odom_jump_m"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise InputError(f"parameter {name} must be > 0; got {value}")
        if not self.watchdog_period_s < self.scan_timeout_s:
            raise InputError(
                f"parameter watchdog_period_s must be < scan_timeout_s ({self.scan_timeout_s}); "
                f"got {self.watchdog_period_s}"
            )
        for name in ("d_des_m", "v_mps", "accel_max_mps2"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"parameter {name} must be >= 0 (0 = the preset's); got {value}")

    def follower_params(self) -> FollowerParams:
        """The controller parameters: the preset, the parameter file, the overrides and the laser mount."""
        p = preset(self.preset)
        if self.params_file:
            path = Path(self.params_file)
            data = read_yaml(path)
            if not isinstance(data, dict):
                raise InputError(f"parameter file {path} must hold a mapping of parameters; got {type(data).__name__}")
            p = from_dict(data, base=p, source=str(path))
        changes: dict[str, Any] = {
            "side": self.side,
            "laser_mount": Pose2D(self.laser_x_m, self.laser_y_m, self.laser_yaw_rad),
        }
        if self.d_des_m > 0.0:
            changes["d_des_m"] = self.d_des_m
        limits: dict[str, Any] = {}
        if self.v_mps > 0.0:
            changes["v_mps"] = self.v_mps
            if self.v_mps > p.limits.v_max_mps:
                limits["v_max_mps"] = self.v_mps
        if self.accel_max_mps2 > 0.0:
            limits["accel_max_mps2"] = self.accel_max_mps2
        if limits:
            changes["limits"] = dataclasses.replace(p.limits, **limits)
        return dataclasses.replace(p, **changes)


@dataclass(frozen=True)
class NodeOutput:
    """What to publish: the velocity command, the status JSON, and the time they belong to (s)."""

    cmd: Command
    status_json: str
    stamp_s: float


class NodeCore:
    """The node's logic without ROS: scans and odometry in, commands and status out.

    Parameters
    ----------
    settings : NodeSettings
        Parameters; the controller is built from :meth:`NodeSettings.follower_params`.
    odom_window_s : float
        How much odometry history is kept for pairing with scan stamps, s.

    Examples
    --------
    >>> core = NodeCore(NodeSettings())
    >>> core.on_timer(now_s=5.0).cmd  # no scan yet: the watchdog stops the robot
    Command(v_mps=0.0, omega_radps=0.0)
    """

    def __init__(
        self, settings: NodeSettings | None = None, odom_window_s: float = 2.0, log: Callable[[str], None] | None = None
    ) -> None:
        self.settings = settings or NodeSettings()
        self.params = self.settings.follower_params()
        self.follower = follower_for(self.params)
        self.odom_window_s = float(odom_window_s)
        self.log = log or (lambda text: None)
        self._odom_t: list[float] = []
        self._odom_p: list[tuple[float, float, float]] = []
        self._last_scan_s: float | None = None  # node-clock arrival time of the last scan
        self._stale = False
        self._odom_fault: str | None = None  # an odometry jump, reported with the next scan
        self.ignored_scans: dict[str, int] = {}  # malformed LaserScans ignored, by kind

    # ---------------------------------------------------------------- callbacks
    def on_odom(self, msg: Any) -> None:
        """Keep the pose of an ``Odometry`` message (in stamp order; old samples are dropped).

        A pose more than ``odom_jump_m`` from the previous one, or a stamp more than the kept history before the
        newest (the clock started again), clears the history and restarts the behaviour; a jump also stops the
        robot at the next scan, with the reason on the status.
        """
        t = rosmsg.stamp_to_s(msg.header.stamp)
        pose = rosmsg.odometry_to_pose(msg)
        if not pose.is_finite():
            return
        if self._odom_t:
            t_last = self._odom_t[-1]
            x0, y0, _ = self._odom_p[-1]
            jump_m = math.hypot(pose.x_m - x0, pose.y_m - y0)
            if t < t_last - self.odom_window_s:  # a new clock (a restarted simulator or bag)
                self._restart()
            elif t >= t_last and jump_m > self.settings.odom_jump_m:
                self._restart()
                self._odom_fault = f"odometry jumped {jump_m:.2f} m between two messages"
                self.log(
                    f"{self._odom_fault} (> odom_jump_m {self.settings.odom_jump_m:g} m): stopping, "
                    "the behaviour starts afresh"
                )
        k = bisect.bisect_right(self._odom_t, t)
        self._odom_t.insert(k, t)
        self._odom_p.insert(k, (pose.x_m, pose.y_m, pose.theta_rad))
        cut = bisect.bisect_left(self._odom_t, self._odom_t[-1] - self.odom_window_s)
        if cut:
            del self._odom_t[:cut], self._odom_p[:cut]

    def on_scan(self, msg: Any, now_s: float) -> NodeOutput | None:
        """One control step for a ``LaserScan`` that arrived at node time ``now_s`` (None: a malformed scan,
        ignored and logged once per kind).

        The scan's header stamp is the controller's time (the arrival time when the stamp is 0).
        """
        try:
            stamp = rosmsg.stamp_to_s(msg.header.stamp) or float(now_s)
            scan = rosmsg.msg_to_scan(msg, stamp)
        except InputError as err:
            self._ignore_scan(str(err))
            return None
        if self._stale:  # scans stopped for a while: the behaviour starts afresh (as after any stop)
            self.follower.reset()
            self._stale = False
        self._last_scan_s = float(now_s)
        if self._odom_fault is not None:
            why, self._odom_fault = self._odom_fault, None
            return self._stop(why, stamp)
        pose = self.pose_at(stamp)
        if pose is None:
            return self._stop(f"no odometry within {self.settings.odom_tolerance_s:g} s of the scan", stamp)
        cmd, status = self.follower.step(scan, pose, stamp)
        return NodeOutput(cmd, rosmsg.status_to_json(status, stamp, self.follower.turn_response), stamp)

    def on_timer(self, now_s: float) -> NodeOutput | None:
        """Watchdog: a stop when no scan arrived for ``scan_timeout_s`` (or none yet), else None.

        The timer ticks every ``watchdog_period_s``: it stops the robot at the first tick after which the next one
        would come later than ``scan_timeout_s`` after the last scan, so that the stop is never late.
        """
        last = self._last_scan_s
        s = self.settings
        if last is not None and now_s < last - s.scan_timeout_s:  # the clock started again
            self._last_scan_s = last = None
        if last is not None and now_s - last <= s.scan_timeout_s - s.watchdog_period_s:
            return None
        self._stale = True
        why = "no scan received yet" if last is None else f"no scan for {now_s - last:.2f} s"
        return self._stop(why, float(now_s))

    def on_shutdown(self, now_s: float) -> NodeOutput:
        """The last output of a node that is shutting down: a stop."""
        return self._stop("shutdown", float(now_s))

    # ---------------------------------------------------------------- helpers
    def _restart(self) -> None:
        self._odom_t.clear()
        self._odom_p.clear()
        self.follower.reset()

    def _ignore_scan(self, error: str) -> None:
        kind = (
            "wrong number of ranges"
            if "ranges but its angles" in error
            else "zero angle_increment"
            if "angle_increment_rad must be non-zero" in error
            else "non-finite angle or range limit"
            if "must be finite" in error
            else "bad range limits"
            if "range_min_m" in error
            else "malformed"
        )
        count = self.ignored_scans.get(kind, 0)
        self.ignored_scans[kind] = count + 1
        if count == 0:
            self.log(f"ignoring malformed LaserScans ({kind}; said once): {' '.join(error.split())}")

    def pose_at(self, t_s: float) -> Pose2D | None:
        """Odometry pose at ``t_s`` (interpolated within 1 s gaps, else the nearest within the tolerance)."""
        if not self._odom_t:
            return None
        row = poses_at(
            np.array([t_s]),
            np.asarray(self._odom_t),
            np.asarray(self._odom_p),
            tolerance_s=self.settings.odom_tolerance_s,
            max_interp_gap_s=1.0,
        )[0]
        return Pose2D(*(float(v) for v in row)) if np.all(np.isfinite(row)) else None

    def _stop(self, reason: str, t_s: float) -> NodeOutput:
        side = self.follower.side or Side.RIGHT
        status = Status(Mode.STOPPED, side, None, None, reason, t_s, False)
        return NodeOutput(STOP, rosmsg.status_to_json(status, t_s), t_s)


# --------------------------------------------------------------------- rclpy glue


def settings_from_parameters(values: dict[str, Any]) -> NodeSettings:
    """:class:`NodeSettings` from ROS parameter values (``-p d_des_m:=1`` gives an int: numbers become floats)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(NodeSettings):
        if f.name not in values:
            continue
        value = values[f.name]
        if isinstance(f.default, bool):
            if not isinstance(value, bool):
                raise InputError(f"parameter {f.name} must be true or false; got {value!r}")
            out[f.name] = value
            continue
        try:
            out[f.name] = float(value) if isinstance(f.default, float) else str(value)
        except (TypeError, ValueError):
            raise InputError(f"parameter {f.name} must be a number; got {value!r}") from None
    return NodeSettings(**out)


def _settings_from_node(node: Any) -> NodeSettings:
    from rcl_interfaces.msg import ParameterDescriptor

    values = {}
    for f in dataclasses.fields(NodeSettings):
        node.declare_parameter(f.name, f.default, ParameterDescriptor(dynamic_typing=True))
        values[f.name] = node.get_parameter(f.name).value
    return settings_from_parameters(values)


def _message_types() -> Any:
    """The rclpy message classes under the names :mod:`contourfollow.io.rosmsg` builders look up."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Twist, TwistStamped, Vector3
    from std_msgs.msg import Header, String

    return SimpleNamespace(
        types={
            rosmsg.TWIST: Twist,
            rosmsg.TWIST_STAMPED: TwistStamped,
            "geometry_msgs/msg/Vector3": Vector3,
            rosmsg.STRING: String,
            "std_msgs/msg/Header": Header,
            "builtin_interfaces/msg/Time": Time,
        }
    )


class _StopRequest:
    """SIGINT/SIGTERM handlers that ask the spin loop to stop (the previous handlers come back on exit)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> _StopRequest:
        for sig in self.SIGNALS:
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        self.signum = signum

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def run_node(rclpy: Any, args: Sequence[str] | None = None) -> None:
    """Initialise ``rclpy`` with ``args``, create the node and spin it until SIGINT, SIGTERM or an external shutdown;
    a zero command is published before the node goes (rclpy's own signal handlers are not installed, so the
    context is still up when the stop is sent)."""
    from nav_msgs.msg import Odometry
    from rclpy.duration import Duration
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import qos_profile_sensor_data
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import String

    with _StopRequest() as stop:
        rclpy.init(args=list(args) if args is not None else None, signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node("contourfollow")
        try:
            log = node.get_logger()
            core = NodeCore(_settings_from_node(node), log=log.warning)
            core.follower.warm_up()  # compiled before the first scan: none waits a minute for the compiler
            s = core.settings
            types = _message_types()
            cmd_type = types.types[rosmsg.TWIST_STAMPED if s.cmd_vel_stamped else rosmsg.TWIST]
            cmd_pub = node.create_publisher(cmd_type, s.cmd_vel_topic, 10)
            status_pub = node.create_publisher(String, s.status_topic, 10)

            def now_s() -> float:
                return node.get_clock().now().nanoseconds / 1e9

            def twist(cmd: Command, t_s: float) -> Any:
                if s.cmd_vel_stamped:
                    return rosmsg.command_to_twist_stamped(cmd, t_s, types)
                return rosmsg.command_to_twist(cmd, types)

            def publish(out: NodeOutput | None) -> None:
                if out is not None:
                    cmd_pub.publish(twist(out.cmd, out.stamp_s))
                    status_pub.publish(rosmsg.string_msg(out.status_json, types))

            node.create_subscription(Odometry, s.odom_topic, core.on_odom, qos_profile_sensor_data)
            node.create_subscription(
                LaserScan, s.scan_topic, lambda msg: publish(core.on_scan(msg, now_s())), qos_profile_sensor_data
            )
            node.create_timer(s.watchdog_period_s, lambda: publish(core.on_timer(now_s())))
            p = core.params
            log.info(
                f"contour following: side {p.side}, d_des {p.d_des_m:g} m, v {p.v_mps:g} m/s "
                f"(preset {s.preset}); {s.scan_topic} + {s.odom_topic} -> {s.cmd_vel_topic}"
            )
            try:
                while stop.signum is None and rclpy.ok():
                    rclpy.spin_once(node, timeout_sec=0.05)
            except (KeyboardInterrupt, ExternalShutdownException):
                pass
            if rclpy.ok():  # leave the robot standing
                publish(core.on_shutdown(now_s()))
                for pub in (cmd_pub, status_pub):
                    pub.wait_for_all_acked(Duration(seconds=1.0))
                why = "a signal" if stop.signum is None else signal.Signals(stop.signum).name
                log.info(f"stopped on {why}: zero command sent")
        finally:
            node.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``contourfollow-ros``: 0 after a clean shutdown, 2 without rclpy or with bad parameters."""
    try:
        import rclpy
    except ImportError:
        sys.stderr.write(MISSING_RCLPY + "\n")
        return 2
    try:
        run_node(rclpy, sys.argv if argv is None else [PROG, *argv])
    except InputError as err:
        sys.stderr.write(f"{PROG}: error: {' '.join(str(err).split())}\n")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
