"""``contourfollow ros-sim``: the project's simulator as a ROS 2 robot (rclpy), with all its logic in
:class:`BridgeCore`.

Every control period ``dt_s`` of the scenario the bridge applies the last command that arrived on ``/cmd_vel``
(``geometry_msgs/Twist``, or ``TwistStamped``) through the robot's limits, advances the true pose and the noisy
odometry, and publishes what the robot senses there: ``/scan`` (``sensor_msgs/LaserScan``, REP-117 ``inf`` beyond
range), ``/odom`` (``nav_msgs/Odometry``, frame ``odom``, child ``base_link``) and ``/tf`` (``odom`` ->
``base_link``; when ``tf2_msgs`` is installed). With ``sim_time`` it publishes ``/clock`` and runs ``rate`` times
faster than real time (nodes then need ``use_sim_time:=true``); otherwise stamps are the wall clock and it runs in
real time. The bridge keeps the last command as a base without a command timeout would: stopping the robot is the
controller's job.

:class:`BridgeCore` records one row per period (true and odometry pose, command, applied command, clearance, true
distance to the wall, the controller's status as published) and turns them into a
:class:`~contourfollow.sim.result.RunResult`, so a live run is measured with the same metrics and acceptance as an
in-process one. Faults on the wire for tests and demonstrations: ``scan_stop_at_s``, ``odom_stop_at_s`` and
``odom_jump_at_s`` (the odometry jumps by ``odom_jump_m`` along x).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.io import rosmsg
from contourfollow.scenarios import Scenario, build_dataclass, runner
from contourfollow.sim._kstep import APPROACH_MIN_MPS
from contourfollow.sim.lidar import LidarParams, simulate_scans, to_scan
from contourfollow.sim.result import RunResult
from contourfollow.sim.robot import OdometryModel, RobotParams, advance_odometry, integrate_unicycle, limit_command
from contourfollow.types import Command, Mode, Pose2D

_MODES = {m.name.lower(): int(m) for m in Mode}
LOCKSTEP_WAIT_S = 0.5  # with lockstep, how long (wall) the simulated clock waits for the answer to a scan


@dataclass(frozen=True)
class BridgeSettings:
    """What the bridge simulates and how it talks.

    ``duration_s`` of 0 runs until stopped; ``rate`` is simulated seconds per wall second (with ``sim_time`` only);
    the fault times are simulated seconds (negative: never). ``lockstep`` (with ``sim_time``): the simulated clock
    waits, up to :data:`LOCKSTEP_WAIT_S` of wall time, for the command that answers each scan, so a loaded machine
    slows the run instead of delaying the commands.
    """

    duration_s: float = 0.0
    seed: int = 0
    sim_time: bool = False
    rate: float = 1.0
    cmd_vel_stamped: bool = False
    scan_topic: str = "/scan"
    odom_topic: str = "/odom"
    cmd_vel_topic: str = "/cmd_vel"
    status_topic: str = "/contourfollow/status"
    scan_stop_at_s: float = -1.0
    odom_stop_at_s: float = -1.0
    odom_jump_at_s: float = -1.0
    odom_jump_m: float = 1.0
    wait_s: float = 30.0
    lockstep: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration_s) and self.duration_s >= 0.0):
            raise InputError(f"duration must be >= 0 (0: until stopped); got {self.duration_s}")
        if not (math.isfinite(self.rate) and self.rate > 0.0):
            raise InputError(f"rate must be > 0; got {self.rate}")
        if self.rate != 1.0 and not self.sim_time:
            raise InputError(f"rate {self.rate:g} needs the simulated clock (--sim-time): real time runs at rate 1")
        if self.lockstep and not self.sim_time:
            raise InputError("lockstep needs the simulated clock (--sim-time)")


@dataclass
class _Rows:
    t_s: list[float] = field(default_factory=list)
    pose_true: list[np.ndarray] = field(default_factory=list)
    pose_odom: list[np.ndarray] = field(default_factory=list)
    cmd: list[tuple[float, float]] = field(default_factory=list)
    applied: list[tuple[float, float]] = field(default_factory=list)
    mode: list[int] = field(default_factory=list)
    side_sign: list[int] = field(default_factory=list)
    d_wall_est_m: list[float] = field(default_factory=list)
    theta_err_rad: list[float] = field(default_factory=list)
    true_distance_m: list[float] = field(default_factory=list)
    clearance_m: list[float] = field(default_factory=list)
    saturated: list[bool] = field(default_factory=list)


class BridgeCore:
    """The simulated robot without ROS: commands in, sensor readings out, one :meth:`tick` per period.

    Parameters
    ----------
    scenario : Scenario
        World, robot, lidar, odometry model and start (an automatic start from ``seed`` when it has none).
    settings : BridgeSettings

    Examples
    --------
    >>> from contourfollow.scenarios import load
    >>> core = BridgeCore(load("straight-wall"), BridgeSettings())
    >>> reading = core.sense()
    >>> reading["t_s"], reading["scan"].n_beams
    (0.0, 181)
    """

    def __init__(self, scenario: Scenario, settings: BridgeSettings) -> None:
        if scenario.faults:
            raise InputError(
                f"scenario {scenario.name} has simulated faults; ros-sim simulates none (its own "
                "faults on the wire are --scan-stop-at, --odom-stop-at, --odom-jump-at)"
            )
        self.scenario, self.settings = scenario, settings
        self.env = runner.build_env(scenario)
        self.robot = build_dataclass(RobotParams, scenario.robot, f"{scenario.source}: robot")
        self.lidar = build_dataclass(LidarParams, scenario.lidar, f"{scenario.source}: lidar")
        self.odometry = build_dataclass(OdometryModel, scenario.odometry, f"{scenario.source}: odometry")
        params = runner.controller_params(scenario)
        self.params = dataclasses.replace(
            params, limits=dataclasses.replace(params.limits, accel_max_mps2=self.robot.accel_max_mps2)
        )
        self.dt_s = float(self.params.dt_s)
        self.start = runner.pick_start(scenario, self.env, self.params, self.robot, settings.seed, None)
        streams = np.random.SeedSequence(int(settings.seed)).spawn(1)[0].spawn(2)
        self._rng_lidar = np.random.default_rng(streams[0])
        self._rng_odom = np.random.default_rng(streams[1])
        self.pose = self.start.as_array().reshape(1, 3).copy()
        self.odom = self.pose.copy()
        self.v_prev = np.zeros(1)
        self.w_prev = np.zeros(1)
        self.step_i = 0
        self.cmd = Command(0.0, 0.0)  # the last command received
        self.cmd_fresh = False  # a command arrived since the last tick
        self.status: dict[str, Any] = {}
        self.collisions = 0
        self.collisions_robot_moving = 0  # the robot moved into the contact (the world holds still here)
        self._clear_before = math.nan  # the clearance of the tick before, m
        self.collision_t_s = math.nan
        self._in_contact = False
        self.fresh_ticks = 0  # ticks whose command answered the previous scan
        self.rows = _Rows()
        self.bag_steps: list[Any] = []
        self._last_scan: Any = None

    @property
    def t_s(self) -> float:
        """Simulated time of the current state, s."""
        return self.step_i * self.dt_s

    def on_cmd(self, cmd: Command) -> None:
        """A command from ``/cmd_vel`` (kept until the next one)."""
        self.cmd = cmd
        self.cmd_fresh = True

    def on_status(self, text: str) -> None:
        """The controller's status JSON (kept for the record)."""
        try:
            self.status = rosmsg.parse_status_json(text)
        except InputError:
            pass

    def sense(self) -> dict[str, Any]:
        """What the robot senses now: ``t_s``, ``scan`` (None after ``scan_stop_at_s``), ``odom`` (Pose2D, None
        after ``odom_stop_at_s``), ``twist`` (the odometry's), ``pose`` (true)."""
        s, t = self.settings, self.t_s
        ranges = simulate_scans(self.env, self.pose, self.lidar, [self._rng_lidar])[0]
        scan = to_scan(ranges, self.lidar, t)
        self._last_scan = scan
        odom = self.odom[0].copy()
        if 0.0 <= s.odom_jump_at_s <= t:
            odom[0] += s.odom_jump_m
        return {
            "t_s": t,
            "pose": Pose2D(*self.pose[0]),
            "scan": None if 0.0 <= s.scan_stop_at_s <= t else scan,
            "odom": None if 0.0 <= s.odom_stop_at_s <= t else Pose2D(*(float(v) for v in odom)),
            "twist": Command(float(self.v_prev[0]), float(self.w_prev[0])),
        }

    def tick(self) -> None:
        """Apply the last command over one period from the current state, record the row, advance the state."""
        t = self.t_s
        p = self.pose
        clear = float(np.asarray(self.env.clearance(p[:, :2]), dtype=float).reshape(-1)[0])
        contact = clear < self.robot.radius_m
        if contact and not self._in_contact:
            self.collisions += 1
            # a still world: a contact is the robot's own when its last move took clearance away
            if self._clear_before - clear > APPROACH_MIN_MPS * self.dt_s:
                self.collisions_robot_moving += 1
            if math.isnan(self.collision_t_s):
                self.collision_t_s = t
        self._in_contact = contact
        self._clear_before = clear
        if self.cmd_fresh:
            self.fresh_ticks += 1
        cmd = self.cmd
        v_app, w_app = limit_command(
            np.array([cmd.v_mps]), np.array([cmd.omega_radps]), self.v_prev, self.w_prev, self.dt_s, self.robot
        )
        st = self.status
        side = -1 if st.get("side") == "left" else 1
        r = self.rows
        r.t_s.append(t)
        r.pose_true.append(p[0].copy())
        r.pose_odom.append(self.odom[0].copy())
        r.cmd.append((cmd.v_mps, cmd.omega_radps))
        r.applied.append((float(v_app[0]), float(w_app[0])))
        r.mode.append(_MODES.get(str(st.get("mode")), int(Mode.STOPPED)))
        r.side_sign.append(side)
        r.d_wall_est_m.append(_num(st.get("d_wall_est_m")))
        r.theta_err_rad.append(_num(st.get("theta_err_rad")))
        r.true_distance_m.append(
            float(np.asarray(self.env.side_distance(p, np.array([float(side)]), self.lidar.range_max_m)).reshape(-1)[0])
        )
        r.clearance_m.append(clear)
        r.saturated.append(bool(st.get("saturated", False)))
        if self._last_scan is not None:
            from contourfollow.io.rosbag import BagStep

            self.bag_steps.append(
                BagStep(
                    t,
                    self._last_scan,
                    Pose2D(*self.odom[0]),
                    Command(float(self.v_prev[0]), float(self.w_prev[0])),
                    cmd,
                    json.dumps(st, separators=(",", ":")) if st else "{}",
                )
            )
        self.cmd_fresh = False
        if not contact:  # a robot in contact stays where it is (as the simulator stops the run there)
            self.pose = integrate_unicycle(p, v_app, w_app, self.dt_s)
            self.odom = advance_odometry(self.odom, v_app, w_app, self.dt_s, self.odometry, [self._rng_odom])
            self.v_prev, self.w_prev = v_app, w_app
        else:
            self.v_prev, self.w_prev = np.zeros(1), np.zeros(1)
        self.step_i += 1

    def result(self) -> RunResult:
        """The rows so far as a :class:`RunResult` (switch events from the recorded modes)."""
        r = self.rows
        n = len(r.t_s)
        mode = np.array(r.mode, np.int8)
        change = np.flatnonzero(mode[1:] != mode[:-1]) + 1 if n else np.zeros(0, int)
        arr = lambda rows, w=None: np.array(rows, float).reshape((n, w) if w else (n,))  # noqa: E731
        cmd, app = arr(r.cmd, 2), arr(r.applied, 2)
        return RunResult(
            t_s=np.arange(n) * self.dt_s,
            pose_true=arr(r.pose_true, 3),
            pose_odom=arr(r.pose_odom, 3),
            v_cmd_mps=cmd[:, 0],
            omega_cmd_radps=cmd[:, 1],
            v_applied_mps=app[:, 0],
            omega_applied_radps=app[:, 1],
            mode=mode,
            side_sign=np.array(r.side_sign, np.int8),
            d_wall_est_m=arr(r.d_wall_est_m),
            theta_err_rad=arr(r.theta_err_rad),
            d_err_m=arr(r.d_wall_est_m) - self.params.d_des_m,
            theta_wall_rad=np.full(n, np.nan),
            true_distance_m=arr(r.true_distance_m),
            clearance_m=arr(r.clearance_m),
            saturated=np.array(r.saturated, bool),
            switch_t_s=change * self.dt_s,
            switch_from=mode[change - 1] if n else np.zeros(0, np.int8),
            switch_to=mode[change] if n else mode,
            switch_reason=tuple("" for _ in change),
            collided=self.collisions > 0,
            collisions=self.collisions,
            collisions_robot_moving=self.collisions_robot_moving,
            collisions_robot_stopped=self.collisions - self.collisions_robot_moving,
            collision_t_s=self.collision_t_s,
            scan_points_xy=np.zeros((0, 2), np.float32),
            dt_s=self.dt_s,
            radius_m=float(self.robot.radius_m),
            metadata={
                "name": self.scenario.name,
                "seed": int(self.settings.seed),
                "live": True,
                "d_des_m": self.params.d_des_m,
                "v_mps": self.params.v_mps,
                "fresh_command_share": self.fresh_ticks / n if n else math.nan,
            },
        )

    def node_parameters(self) -> dict[str, Any]:
        """The ``contourfollow-ros`` parameters that make it the scenario's controller."""
        p, m = self.params, self.lidar.mount
        return {
            "d_des_m": p.d_des_m,
            "v_mps": p.v_mps,
            "side": str(p.side),
            "accel_max_mps2": float(p.limits.accel_max_mps2 or 0.0),
            "laser_x_m": m.x_m,
            "laser_y_m": m.y_m,
            "laser_yaw_rad": m.theta_rad,
            "use_sim_time": self.settings.sim_time,
            "cmd_vel_stamped": self.settings.cmd_vel_stamped,
        }


def _num(value: Any) -> float:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan


# --------------------------------------------------------------------- rclpy glue


def run_bridge(
    rclpy: Any,
    core: BridgeCore,
    *,
    record: Path | None = None,
    bag: Path | None = None,
    args: list[str] | None = None,
    say: Any = print,
) -> None:
    """Run ``core`` as a ROS 2 node until its duration, SIGINT or SIGTERM; then write ``record`` (``.npz`` of the
    :class:`RunResult`, with a ``.json`` of its metrics beside it) and ``bag``."""
    from geometry_msgs.msg import Twist, TwistStamped
    from nav_msgs.msg import Odometry
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import String

    from contourfollow.io.ros.node import _StopRequest

    s = core.settings
    with _StopRequest() as stop:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node("contourfollow_sim")
        try:
            types = _ros_types()
            scan_pub = node.create_publisher(LaserScan, s.scan_topic, 10)
            odom_pub = node.create_publisher(Odometry, s.odom_topic, 10)
            tf_pub = clock_pub = None
            if types.tf is not None:
                tf_pub = node.create_publisher(types.tf, "/tf", 10)
            else:
                node.get_logger().info("tf2_msgs is not installed: /tf is not published")
            if s.sim_time:
                from rosgraph_msgs.msg import Clock

                clock_pub = node.create_publisher(Clock, "/clock", 10)
            cmd_type = TwistStamped if s.cmd_vel_stamped else Twist
            cmd_sub = node.create_subscription(
                cmd_type, s.cmd_vel_topic, lambda m: core.on_cmd(rosmsg.twist_to_command(m)), 10
            )
            node.create_subscription(String, s.status_topic, lambda m: core.on_status(m.data), 10)

            def stamp_s() -> float:
                return core.t_s if s.sim_time else node.get_clock().now().nanoseconds / 1e9

            def publish() -> None:
                seen = core.sense()
                t = stamp_s()
                if clock_pub is not None:
                    from rosgraph_msgs.msg import Clock

                    clock_pub.publish(Clock(clock=types.time(t)))
                if seen["odom"] is not None:
                    odom_pub.publish(rosmsg.pose_to_odometry(t, seen["odom"], seen["twist"], types))
                    if tf_pub is not None:
                        tf = rosmsg.pose_to_transform(t, seen["odom"], "odom", "base_link", types)
                        tf_pub.publish(rosmsg.tf_message([tf], types))
                if seen["scan"] is not None:
                    scan = dataclasses.replace(seen["scan"], stamp_s=t)
                    scan_pub.publish(rosmsg.scan_to_msg(scan, types, frame_id="laser"))

            waited = time.monotonic()
            while (
                stop.signum is None
                and rclpy.ok()
                and time.monotonic() - waited < s.wait_s
                and not (scan_pub.get_subscription_count() and cmd_sub.get_publisher_count())
            ):
                rclpy.spin_once(node, timeout_sec=0.05)
            if scan_pub.get_subscription_count() and cmd_sub.get_publisher_count():
                settle = time.monotonic()
                while time.monotonic() - settle < 0.5:  # discovery is per direction: let the other side match
                    rclpy.spin_once(node, timeout_sec=0.05)
            else:
                say(f"ros-sim: no controller on {s.cmd_vel_topic} after {s.wait_s:g} s: starting anyway")
            wall0 = time.monotonic()
            publish()
            period_s = core.dt_s / s.rate
            next_s = wall0 + period_s
            say(
                f"ros-sim: {core.scenario.name} from ({core.start.x_m:.2f}, {core.start.y_m:.2f}, "
                f"{math.degrees(core.start.theta_rad):.0f} deg), dt {core.dt_s:g} s at {s.rate:g}x real time "
                f"({'simulated /clock' if s.sim_time else 'wall clock'}); {s.scan_topic} {s.odom_topic} <- "
                f"{s.cmd_vel_topic}"
            )
            while stop.signum is None and rclpy.ok():
                if s.duration_s and core.t_s >= s.duration_s - 1e-9:
                    break
                now = time.monotonic()
                if now < next_s or (s.lockstep and not core.cmd_fresh and now < next_s + LOCKSTEP_WAIT_S):
                    rclpy.spin_once(node, timeout_sec=max(0.0, next_s - now) if now < next_s else 0.002)
                    continue
                rclpy.spin_once(node, timeout_sec=0.0)  # commands that are in, before the period ends
                core.tick()
                publish()
                next_s += period_s
                if next_s < time.monotonic() - 5 * period_s:  # far behind (a loaded machine): do not rush to catch up
                    next_s = time.monotonic() + period_s
        except (KeyboardInterrupt, _external_shutdown()):
            pass
        finally:
            node.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()
    _write_outputs(core, record, bag, say)


def _external_shutdown() -> type[BaseException]:
    from rclpy.executors import ExternalShutdownException

    return ExternalShutdownException


def _write_outputs(core: BridgeCore, record: Path | None, bag: Path | None, say: Any) -> None:
    result = core.result()
    if record is not None:
        from contourfollow.evaluation import metrics as metrics_mod

        result.to_npz(record)
        m = metrics_mod.compute(
            result,
            scenario=core.scenario.name,
            seed=core.settings.seed,
            d_des_m=core.params.d_des_m,
            lap_centre_xy=core.scenario.lap_centre,
        )
        out = runner.RunOutput(core.scenario, core.params, core.env, core.start, result, m)
        doc = {
            "scenario": core.scenario.name,
            "duration_s": result.duration_s,
            "steps": result.n_steps,
            "collisions": m.collisions,
            "collisions_robot_moving": m.collisions_robot_moving,
            "collisions_robot_stopped": m.collisions_robot_stopped,
            "settled_p95_m": m.distance_error_m.p95,
            "settled_p95_limit_m": runner.settled_p95_limit_m(out),
            "path_length_m": m.path_length_m,
            "laps": m.laps,
            "final_pose": result.pose_true[-1].tolist() if result.n_steps else None,
            "fresh_command_share": result.metadata["fresh_command_share"],
            "mode_shares": mode_shares(result.mode),
            "acceptance_failures": runner.judged_failures(out, core.settings.duration_s or None),
        }
        record.with_suffix(".json").write_text(json.dumps(doc, indent=1, default=float) + "\n")
        say(f"ros-sim: {result.n_steps} steps recorded in {record}")
    if bag is not None and core.bag_steps:
        from contourfollow.io.rosbag import write_bag

        write_bag(bag, core.bag_steps, laser_mount=core.lidar.mount, overwrite=True)
        say(f"ros-sim: bag written to {bag}")


def mode_shares(mode: np.ndarray) -> dict[str, float]:
    """Share of rows in each behaviour, by mode name."""
    mode = np.asarray(mode)
    n = max(1, mode.size)
    return {m.name.lower(): float(np.count_nonzero(mode == int(m))) / n for m in Mode}


def _ros_types() -> Any:
    """The rclpy message classes under the names :mod:`contourfollow.io.rosmsg` builders look up."""
    from types import SimpleNamespace

    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import (
        Point,
        Pose,
        PoseWithCovariance,
        Quaternion,
        Transform,
        TransformStamped,
        Twist,
        TwistWithCovariance,
        Vector3,
    )
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Header

    names = {
        "builtin_interfaces/msg/Time": Time,
        "std_msgs/msg/Header": Header,
        rosmsg.LASER_SCAN: LaserScan,
        rosmsg.ODOMETRY: Odometry,
        "geometry_msgs/msg/Point": Point,
        "geometry_msgs/msg/Quaternion": Quaternion,
        "geometry_msgs/msg/Pose": Pose,
        "geometry_msgs/msg/PoseWithCovariance": PoseWithCovariance,
        rosmsg.TWIST: Twist,
        "geometry_msgs/msg/TwistWithCovariance": TwistWithCovariance,
        "geometry_msgs/msg/Vector3": Vector3,
        "geometry_msgs/msg/Transform": Transform,
        rosmsg.TRANSFORM_STAMPED: TransformStamped,
    }
    tf = None
    try:
        from tf2_msgs.msg import TFMessage

        names[rosmsg.TF_MESSAGE] = tf = TFMessage
    except ImportError:
        pass

    def time_msg(t_s: float) -> Any:
        sec, nsec = rosmsg.s_to_sec_nanosec(t_s)
        return Time(sec=sec, nanosec=nsec)

    return SimpleNamespace(types=names, tf=tf, time=time_msg)
