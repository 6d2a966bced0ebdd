"""The one place where ROS messages meet the project's types.

Messages are the dataclasses of a ``rosbags`` typestore (``sensor_msgs/msg/LaserScan``, ``nav_msgs/msg/Odometry``,
``geometry_msgs/msg/Twist``/``TwistStamped``/``TransformStamped``, ``tf2_msgs/msg/TFMessage``,
``std_msgs/msg/String``). Readers of messages only use attributes, so any object with the ROS field names works
(e.g. ``mcap_ros2`` or ``rclpy`` messages); builders take the ``typestore`` whose classes they instantiate, so one
function serves ROS 1 (``Header.seq``) and ROS 2. This module imports nothing from ``rosbags`` itself.

Controller status is published as ``std_msgs/msg/String`` holding compact JSON (see :func:`status_to_json`): a
custom message would force every user to build an interface package before ``ros2 topic echo``, ``rosbag play`` or
Foxglove could show it, while a JSON string is readable by all of them and can grow keys without breaking readers.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.types import Command, Pose2D, Scan, Status

LASER_SCAN = "sensor_msgs/msg/LaserScan"
ODOMETRY = "nav_msgs/msg/Odometry"
TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
TRANSFORM_STAMPED = "geometry_msgs/msg/TransformStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
STRING = "std_msgs/msg/String"


# --- time ------------------------------------------------------------------------------------------------------


def s_to_ns(t_s: float) -> int:
    """Seconds to integer nanoseconds (rounded to the nearest ns).

    Examples
    --------
    >>> s_to_ns(1.5)
    1500000000
    """
    return int(round(float(t_s) * 1e9))


def ns_to_s(t_ns: int) -> float:
    """Integer nanoseconds to seconds."""
    return int(t_ns) / 1e9


def s_to_sec_nanosec(t_s: float) -> tuple[int, int]:
    """Split seconds into ROS ``(sec, nanosec)`` with ``0 <= nanosec < 1e9`` (``sec`` negative before 0).

    Examples
    --------
    >>> s_to_sec_nanosec(2.25), s_to_sec_nanosec(-0.5)
    ((2, 250000000), (-1, 500000000))
    """
    if not math.isfinite(t_s):
        raise InputError(f"a ROS time stamp must be finite; got {t_s}")
    sec, nanosec = divmod(s_to_ns(t_s), 1_000_000_000)
    return int(sec), int(nanosec)


def stamp_to_s(stamp: Any) -> float:
    """A ROS time (``sec``, ``nanosec``; ROS 1 ``secs``/``nsecs`` also accepted) to seconds."""
    sec = getattr(stamp, "sec", None)
    if sec is None:
        sec = stamp.secs
    nanosec = getattr(stamp, "nanosec", None)
    if nanosec is None:
        nanosec = stamp.nsecs
    return int(sec) + int(nanosec) / 1e9


def make_time(typestore: Any, t_s: float) -> Any:
    """``builtin_interfaces/msg/Time`` for ``t_s`` seconds."""
    sec, nanosec = s_to_sec_nanosec(t_s)
    return typestore.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)


def make_header(typestore: Any, t_s: float, frame_id: str, seq: int = 0) -> Any:
    """``std_msgs/msg/Header`` (with ``seq`` when the typestore is ROS 1)."""
    cls = typestore.types["std_msgs/msg/Header"]
    stamp = make_time(typestore, t_s)
    # rosbags classes are dataclasses; rclpy classes list their fields in _fields_and_field_types
    fields = getattr(cls, "__dataclass_fields__", None) or getattr(cls, "_fields_and_field_types", {})
    if "seq" in fields:
        return cls(seq=int(seq), stamp=stamp, frame_id=frame_id)
    return cls(stamp=stamp, frame_id=frame_id)


# --- rotations -------------------------------------------------------------------------------------------------


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Heading (rotation about z), rad in (-pi, pi], of a quaternion; it need not be normalised.

    Examples
    --------
    >>> round(yaw_from_quaternion(*quaternion_from_yaw(2.0)), 12)
    2.0
    """
    # w^2 + x^2 - y^2 - z^2 instead of 1 - 2 (y^2 + z^2): the same for a unit quaternion, and scale-free
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def quaternion_from_yaw(yaw_rad: float) -> tuple[float, float, float, float]:
    """Quaternion ``(x, y, z, w)`` of a rotation by ``yaw_rad`` about z."""
    half = 0.5 * float(yaw_rad)
    return 0.0, 0.0, math.sin(half), math.cos(half)


def _quaternion_msg(typestore: Any, yaw_rad: float) -> Any:
    x, y, z, w = quaternion_from_yaw(yaw_rad)
    return typestore.types["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)


def _yaw_of(q: Any) -> float:
    return yaw_from_quaternion(float(q.x), float(q.y), float(q.z), float(q.w))


# --- LaserScan -------------------------------------------------------------------------------------------------


def scan_to_msg(scan: Scan, typestore: Any, frame_id: str = "laser", seq: int = 0) -> Any:
    """``sensor_msgs/msg/LaserScan`` of a :class:`Scan` (ranges as float32; ``inf``/``NaN`` kept, REP-117)."""
    n = scan.n_beams
    return typestore.types[LASER_SCAN](
        header=make_header(typestore, scan.stamp_s, frame_id, seq),
        angle_min=scan.angle_min_rad,
        angle_max=scan.angle_min_rad + scan.angle_increment_rad * max(n - 1, 0),
        angle_increment=scan.angle_increment_rad,
        time_increment=0.0,
        scan_time=0.0,
        range_min=scan.range_min_m,
        range_max=scan.range_max_m,
        ranges=np.asarray(scan.ranges_m, dtype=np.float32),
        intensities=np.empty(0, dtype=np.float32),
    )


def msg_to_scan(msg: Any, stamp_s: float | None = None) -> Scan:
    """A :class:`Scan` from a ``LaserScan`` message (stamp from its header unless ``stamp_s`` is given).

    ``inf``/``NaN`` ranges are kept as they are (REP-117), ``range_min``/``range_max`` copied. The number of
    ranges must match the angles, ``(angle_max - angle_min) / angle_increment + 1``, within one beam (drivers round
    differently); otherwise :class:`InputError`.
    """
    t = stamp_to_s(msg.header.stamp) if stamp_s is None else float(stamp_s)
    ranges = np.asarray(msg.ranges, dtype=float)
    inc, a0, a1 = float(msg.angle_increment), float(msg.angle_min), float(msg.angle_max)
    if ranges.size > 1 and inc != 0.0 and all(math.isfinite(v) for v in (inc, a0, a1)):
        beams = (a1 - a0) / inc + 1.0
        if abs(ranges.size - beams) > 1.0 + 1e-6:
            raise InputError(
                f"LaserScan has {ranges.size} ranges but its angles make {beams:.1f} beams (angle_min "
                f"{a0:.4f}, angle_max {a1:.4f}, angle_increment {inc:.6f} rad)"
            )
    return Scan(
        ranges,
        float(msg.angle_min),
        float(msg.angle_increment),
        float(msg.range_min),
        float(msg.range_max),
        t,
    )


# --- Odometry, Twist -------------------------------------------------------------------------------------------


def _pose_msg(typestore: Any, pose: Pose2D) -> Any:
    point = typestore.types["geometry_msgs/msg/Point"](x=pose.x_m, y=pose.y_m, z=0.0)
    orientation = _quaternion_msg(typestore, pose.theta_rad)
    return typestore.types["geometry_msgs/msg/Pose"](position=point, orientation=orientation)


def _twist_msg(typestore: Any, cmd: Command) -> Any:
    vec = typestore.types["geometry_msgs/msg/Vector3"]
    return typestore.types[TWIST](linear=vec(x=cmd.v_mps, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=cmd.omega_radps))


def pose_to_odometry(
    t_s: float,
    pose: Pose2D,
    twist: Command,
    typestore: Any,
    frame_id: str = "odom",
    child_frame_id: str = "base_link",
    seq: int = 0,
) -> Any:
    """``nav_msgs/msg/Odometry``: pose in ``frame_id``, twist in ``child_frame_id`` (zero covariances)."""
    zeros = np.zeros(36, dtype=np.float64)
    return typestore.types[ODOMETRY](
        header=make_header(typestore, t_s, frame_id, seq),
        child_frame_id=child_frame_id,
        pose=typestore.types["geometry_msgs/msg/PoseWithCovariance"](pose=_pose_msg(typestore, pose), covariance=zeros),
        twist=typestore.types["geometry_msgs/msg/TwistWithCovariance"](
            twist=_twist_msg(typestore, twist), covariance=zeros.copy()
        ),
    )


def odometry_to_pose(msg: Any) -> Pose2D:
    """Planar pose of an ``Odometry`` message (z, roll and pitch dropped)."""
    p = msg.pose.pose
    return Pose2D(float(p.position.x), float(p.position.y), _yaw_of(p.orientation))


def odometry_to_twist(msg: Any) -> Command:
    """Forward and turn rate of an ``Odometry`` message's twist (child frame)."""
    return twist_to_command(msg.twist.twist)


def command_to_twist(cmd: Command, typestore: Any) -> Any:
    """``geometry_msgs/msg/Twist``: ``linear.x = v_mps``, ``angular.z = omega_radps``."""
    return _twist_msg(typestore, cmd)


def command_to_twist_stamped(cmd: Command, t_s: float, typestore: Any, frame_id: str = "base_link") -> Any:
    """``geometry_msgs/msg/TwistStamped`` of a command."""
    header = make_header(typestore, t_s, frame_id)
    return typestore.types[TWIST_STAMPED](header=header, twist=_twist_msg(typestore, cmd))


def twist_to_command(msg: Any) -> Command:
    """A :class:`Command` from a ``Twist`` or ``TwistStamped`` message."""
    twist = msg.twist if hasattr(msg, "header") and hasattr(msg, "twist") else msg
    return Command(float(twist.linear.x), float(twist.angular.z))


# --- tf --------------------------------------------------------------------------------------------------------


def pose_to_transform(t_s: float, pose: Pose2D, parent: str, child: str, typestore: Any) -> Any:
    """``geometry_msgs/msg/TransformStamped`` placing frame ``child`` at ``pose`` in frame ``parent``."""
    vec = typestore.types["geometry_msgs/msg/Vector3"]
    transform = typestore.types["geometry_msgs/msg/Transform"](
        translation=vec(x=pose.x_m, y=pose.y_m, z=0.0), rotation=_quaternion_msg(typestore, pose.theta_rad)
    )
    return typestore.types[TRANSFORM_STAMPED](
        header=make_header(typestore, t_s, parent), child_frame_id=child, transform=transform
    )


def transform_to_pose(msg: Any) -> Pose2D:
    """Planar pose of a ``TransformStamped`` (or ``Transform``) message."""
    tf = getattr(msg, "transform", msg)
    return Pose2D(float(tf.translation.x), float(tf.translation.y), _yaw_of(tf.rotation))


def tf_message(transforms: Sequence[Any], typestore: Any) -> Any:
    """``tf2_msgs/msg/TFMessage`` holding ``transforms``."""
    return typestore.types[TF_MESSAGE](transforms=list(transforms))


def frame_name(frame_id: str) -> str:
    """A tf frame name without the leading ``/`` that ROS 1 allowed."""
    return frame_id.lstrip("/")


# --- status ----------------------------------------------------------------------------------------------------


def _finite_or_none(value: float | None) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def status_to_json(status: Status, stamp_s: float | None = None, turn_response: float | None = None) -> str:
    """Compact JSON of a controller :class:`Status` for a ``std_msgs/msg/String``.

    Keys: ``mode`` (``"wall_following"``, ``"reorientation"``, ``"circle"``, ``"stopped"``), ``side``
    (``"right"``/``"left"``), ``d_wall_est_m`` and ``theta_err_rad`` (``null`` without an estimate or when not
    finite), ``reason`` (the last switch reason), ``saturated`` (bool), and when given ``stamp_s`` and
    ``turn_response`` (the controller's measure of how crisply the robot follows its turn command,
    :mod:`contourfollow.controller.response`; ``null`` until measured).
    """
    est = status.estimate
    doc: dict[str, Any] = {
        "mode": status.mode.name.lower(),
        "side": status.side.value,
        "d_wall_est_m": _finite_or_none(est.d_wall_m) if est is not None else None,
        "theta_err_rad": _finite_or_none(est.theta_err_rad) if est is not None else None,
        "reason": status.switch_reason,
        "saturated": bool(status.saturated),
    }
    if stamp_s is not None:
        doc["stamp_s"] = _finite_or_none(stamp_s)
    if turn_response is not None:
        doc["turn_response"] = _finite_or_none(turn_response)
    return json.dumps(doc, separators=(",", ":"), allow_nan=False)


def parse_status_json(text: str) -> dict[str, Any]:
    """The dictionary of a status JSON string (see :func:`status_to_json`)."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"status message is not JSON: {err.msg} at character {err.pos}") from None
    if not isinstance(doc, dict):
        raise InputError(f"status JSON must be an object; got {type(doc).__name__}")
    return doc


def string_msg(text: str, typestore: Any) -> Any:
    """``std_msgs/msg/String`` holding ``text``."""
    return typestore.types[STRING](data=text)
