"""ROS bags in and out with ``rosbags`` (the ``contourfollow[ros]`` extra; imported only when used).

* :func:`read_bag` reads a ROS 1 ``.bag``, a ROS 2 sqlite3 bag (``.db3`` file or its directory) or a ROS 2 MCAP bag
  (``.mcap`` file or its directory) into a :class:`Recording`: the ``LaserScan`` topic, and the robot pose at each
  scan from ``nav_msgs/Odometry`` or, without it, from ``odom -> base_link`` transforms on ``/tf``.
* :func:`write_bag` writes a run, given as a sequence of :class:`BagStep`, as ``/scan``, ``/odom``, ``/tf``
  (``odom -> base_link`` every step), ``/tf_static`` (``base_link -> laser``, latched / transient-local),
  ``/cmd_vel`` (``geometry_msgs/Twist``) and ``/contourfollow/status`` (``std_msgs/String``, JSON). Every message of
  a step has the step's stamp both in its header and as its log time. The format follows the suffix: ``.mcap``
  -> ROS 2 MCAP file, ``.db3`` -> ROS 2 sqlite3 file (both single self-describing files that ``rosbags`` and
  ``ros2 bag`` open directly), ``.bag`` -> ROS 1 bag.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.io import rosmsg
from contourfollow.io.recording import IDENTITY, Recording, poses_at, sort_by_stamp
from contourfollow.types import Command, Pose2D, Scan

BAG_SUFFIXES = (".bag", ".db3", ".mcap")


@dataclass(frozen=True)
class BagStep:
    """What one simulation step puts in a bag.

    Parameters
    ----------
    stamp_s : float
        Time of the step, s; stamps of successive steps must not decrease.
    scan : Scan
        The scan taken at the step (written with ``stamp_s`` as its stamp).
    odom_pose : Pose2D
        Robot pose in the odometry frame.
    odom_twist : Command
        Measured forward speed and turn rate (odometry twist, robot frame).
    cmd : Command
        Velocity command sent at the step.
    status_json : str
        Controller status as JSON (see :func:`contourfollow.io.rosmsg.status_to_json`).
    """

    stamp_s: float
    scan: Scan
    odom_pose: Pose2D
    odom_twist: Command
    cmd: Command
    status_json: str = "{}"


@dataclass(frozen=True)
class BagTopics:
    """Topic and frame names used by :func:`write_bag`."""

    scan: str = "/scan"
    odom: str = "/odom"
    tf: str = "/tf"
    tf_static: str = "/tf_static"
    cmd_vel: str = "/cmd_vel"
    status: str = "/contourfollow/status"
    odom_frame: str = "odom"
    base_frame: str = "base_link"
    laser_frame: str = "laser"


def _require_rosbags() -> None:
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise InputError(
            "ROS bags need the 'rosbags' package; install the extra: pip install 'contourfollow[ros]'"
        ) from None


def _typestore(ros1: bool) -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    if not ros1:
        return get_typestore(Stores.ROS2_HUMBLE)
    store = get_typestore(Stores.ROS1_NOETIC)
    if rosmsg.TF_MESSAGE not in store.types:  # noetic's store lacks tf2_msgs; same definition and md5 as ROS 1
        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", rosmsg.TF_MESSAGE))
    return store


# --- writing ---------------------------------------------------------------------------------------------------


class _Sink:
    """Thin wrapper over the rosbags writers: one ``add``/``write`` for ROS 1 and ROS 2."""

    def __init__(self, path: Path, suffix: str) -> None:
        self.ros1 = suffix == ".bag"
        self.store = _typestore(self.ros1)
        if self.ros1:
            from rosbags.rosbag1 import Writer as Writer1

            self.writer: Any = Writer1(path)
        else:
            from rosbags.rosbag2 import StoragePlugin
            from rosbags.rosbag2 import Writer as Writer2

            plugin = StoragePlugin.MCAP if suffix == ".mcap" else StoragePlugin.SQLITE3
            self.writer = Writer2(path, version=9, storage_plugin=plugin)
        self.writer.open()

    def add(self, topic: str, msgtype: str, latched: bool = False) -> Any:
        if self.ros1:
            return self.writer.add_connection(topic, msgtype, typestore=self.store, latching=1 if latched else None)
        qos = [_latched_qos()] if latched else []
        return self.writer.add_connection(topic, msgtype, typestore=self.store, offered_qos_profiles=qos)

    def write(self, conn: Any, t_ns: int, msg: Any) -> None:
        if self.ros1:
            data = self.store.serialize_ros1(msg, conn.msgtype)
        else:
            data = self.store.serialize_cdr(msg, conn.msgtype)
        self.writer.write(conn, t_ns, data)


def _latched_qos() -> Any:
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    forever = QosTime(2147483647, 4294967295)
    return Qos(
        QosHistory.KEEP_LAST,
        1,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL,
        forever,
        forever,
        QosLiveliness.AUTOMATIC,
        forever,
        False,
    )


def _write_steps(sink: _Sink, steps: Iterable[BagStep], laser_mount: Pose2D, topics: BagTopics) -> int:
    ts = sink.store
    conns = {
        "tf_static": sink.add(topics.tf_static, rosmsg.TF_MESSAGE, latched=True),
        "tf": sink.add(topics.tf, rosmsg.TF_MESSAGE),
        "odom": sink.add(topics.odom, rosmsg.ODOMETRY),
        "scan": sink.add(topics.scan, rosmsg.LASER_SCAN),
        "cmd": sink.add(topics.cmd_vel, rosmsg.TWIST),
        "status": sink.add(topics.status, rosmsg.STRING),
    }
    last = -np.inf
    count = 0
    for count, step in enumerate(steps, 1):
        t = float(step.stamp_s)
        if not np.isfinite(t) or t < last:
            raise InputError(f"BagStep.stamp_s must be finite and non-decreasing; step {count} has {t} after {last}")
        if sink.ros1 and t < 0.0:
            raise InputError(f"ROS 1 bags cannot hold negative stamps; step {count} has stamp_s {t}")
        last = t
        t_ns = rosmsg.s_to_ns(t)
        if count == 1:
            mount = rosmsg.pose_to_transform(t, laser_mount, topics.base_frame, topics.laser_frame, ts)
            sink.write(conns["tf_static"], t_ns, rosmsg.tf_message([mount], ts))
        odom_tf = rosmsg.pose_to_transform(t, step.odom_pose, topics.odom_frame, topics.base_frame, ts)
        sink.write(conns["tf"], t_ns, rosmsg.tf_message([odom_tf], ts))
        odom = rosmsg.pose_to_odometry(
            t, step.odom_pose, step.odom_twist, ts, topics.odom_frame, topics.base_frame, seq=count - 1
        )
        sink.write(conns["odom"], t_ns, odom)
        scan = Scan(
            step.scan.ranges_m,
            step.scan.angle_min_rad,
            step.scan.angle_increment_rad,
            step.scan.range_min_m,
            step.scan.range_max_m,
            t,
        )
        sink.write(conns["scan"], t_ns, rosmsg.scan_to_msg(scan, ts, topics.laser_frame, seq=count - 1))
        sink.write(conns["cmd"], t_ns, rosmsg.command_to_twist(step.cmd, ts))
        sink.write(conns["status"], t_ns, rosmsg.string_msg(step.status_json, ts))
    return count


def write_bag(
    path: str | Path,
    steps: Iterable[BagStep],
    *,
    laser_mount: Pose2D = IDENTITY,
    topics: BagTopics | None = None,
    overwrite: bool = False,
) -> Path:
    """Write a run as a ROS bag; the format follows the suffix (``.mcap``, ``.db3``: ROS 2; ``.bag``: ROS 1).

    Parameters
    ----------
    path : str or Path
        Output file.
    steps : iterable of BagStep
        The run, one record per control step, stamps non-decreasing.
    laser_mount : Pose2D
        Pose of the laser in the robot frame, written once on ``/tf_static``.
    topics : BagTopics, optional
        Topic and frame names (defaults: ``/scan``, ``/odom``, ``/tf``, ``/tf_static``, ``/cmd_vel``,
        ``/contourfollow/status``; frames ``odom``, ``base_link``, ``laser``).
    overwrite : bool
        Replace an existing file instead of refusing.

    Returns
    -------
    Path
        The file written.

    Examples
    --------
    >>> write_bag("run.mcap", steps, laser_mount=Pose2D(0.1, 0.0, 0.0))  # doctest: +SKIP
    """
    _require_rosbags()
    path = Path(path)
    topics = topics or BagTopics()
    suffix = path.suffix.lower()
    if suffix not in BAG_SUFFIXES:
        raise InputError(f"bag file name must end in one of {', '.join(BAG_SUFFIXES)}; got {path.name!r}")
    if path.exists():
        if not overwrite or path.is_dir():
            raise InputError(f"{path} exists; not overwriting (pass overwrite=True to replace a file)")
        path.unlink()
    if not path.parent.is_dir():
        raise InputError(f"directory {path.parent} does not exist")
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.stem}-", dir=path.parent))
    try:
        target = tmp / (path.name if suffix == ".bag" else path.stem)
        sink = _Sink(target, suffix)
        try:
            _write_steps(sink, steps, laser_mount, topics)
        except BaseException:
            sink.writer.abort()
            raise
        sink.writer.close()
        produced = target if suffix == ".bag" else target / f"{path.stem}{suffix}"
        produced.replace(path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return path


# --- reading ---------------------------------------------------------------------------------------------------


def _resolve_bag(path: Path) -> Path:
    if not path.exists():
        raise InputError(f"bag {path} does not exist")
    if path.is_dir():
        if (path / "metadata.yaml").exists():
            return path
        files = sorted(p for p in path.iterdir() if p.suffix in (".mcap", ".db3"))
        if len(files) == 1:
            return files[0]
        raise InputError(f"{path} is not a ROS 2 bag directory (no metadata.yaml and not exactly one .mcap/.db3)")
    if path.suffix not in BAG_SUFFIXES:
        raise InputError(f"bag file name must end in one of {', '.join(BAG_SUFFIXES)}; got {path.name!r}")
    return path


def _topic_list(topics: dict[str, str]) -> str:
    return ", ".join(f"{name} [{kind}]" for name, kind in sorted(topics.items())) or "none"


def read_bag(
    path: str | Path,
    scan_topic: str = "/scan",
    odom_topic: str | None = "/odom",
    *,
    tf_topic: str = "/tf",
    odom_frame: str = "odom",
    base_frame: str = "base_link",
    pose_tolerance_s: float = 0.2,
    max_interp_gap_s: float = 1.0,
) -> Recording:
    """Read laser scans and the robot pose at each scan from a ROS 1 or ROS 2 bag.

    Parameters
    ----------
    path : str or Path
        ``.bag`` (ROS 1), ``.db3`` or ``.mcap`` file (ROS 2), or a ROS 2 bag directory.
    scan_topic : str
        ``sensor_msgs/LaserScan`` topic.
    odom_topic : str or None
        ``nav_msgs/Odometry`` topic; when absent (or None) poses come from ``odom_frame -> base_frame`` on
        ``tf_topic``.
    tf_topic, odom_frame, base_frame : str
        Where to find poses without odometry, and the robot frame for the laser mount (from ``/tf_static``).
    pose_tolerance_s, max_interp_gap_s : float
        A scan's pose is interpolated between the odometry samples around it when they are at most
        ``max_interp_gap_s`` apart, else taken from the nearest sample within ``pose_tolerance_s``, else NaN.

    Returns
    -------
    Recording
        Scans (stamp from the header; the log time when the header stamp is 0) and poses.

    Raises
    ------
    InputError
        Unreadable bag, or no ``scan_topic`` in it (the message lists the topics the bag has).
    """
    _require_rosbags()
    from rosbags.highlevel import AnyReader

    source = Path(path)
    bag = _resolve_bag(source)
    ros1 = bag.suffix == ".bag"
    try:
        with AnyReader([bag], default_typestore=_typestore(ros1)) as reader:
            return _read(
                reader,
                source,
                scan_topic,
                odom_topic,
                tf_topic,
                odom_frame,
                base_frame,
                pose_tolerance_s,
                max_interp_gap_s,
            )
    except InputError:
        raise
    except Exception as err:  # rosbags raises several unrelated types for bad files
        raise InputError(f"cannot read bag {source}: {type(err).__name__}: {err}") from None


def _read(
    reader: Any,
    source: Path,
    scan_topic: str,
    odom_topic: str | None,
    tf_topic: str,
    odom_frame: str,
    base_frame: str,
    pose_tolerance_s: float,
    max_interp_gap_s: float,
) -> Recording:
    topics = {c.topic: c.msgtype for c in reader.connections}
    if topics.get(scan_topic) != rosmsg.LASER_SCAN:
        what = "no topic" if scan_topic not in topics else f"a {topics[scan_topic]} (not LaserScan) on"
        raise InputError(f"bag {source} has {what} {scan_topic!r}; topics: {_topic_list(topics)}")
    warnings: list[str] = []
    use_odom = odom_topic is not None and topics.get(odom_topic) == rosmsg.ODOMETRY
    if odom_topic is not None and not use_odom:
        warnings.append(f"no Odometry topic {odom_topic!r}; poses from {odom_frame}->{base_frame} on {tf_topic!r}")
    wanted = {scan_topic, odom_topic if use_odom else tf_topic, "/tf_static", tf_topic}
    conns = [
        c
        for c in reader.connections
        if c.topic in wanted and topics[c.topic] in (rosmsg.LASER_SCAN, rosmsg.ODOMETRY, rosmsg.TF_MESSAGE)
    ]
    scans: list[Scan] = []
    scan_frame = ""
    zero_stamps = 0
    odom_t: list[float] = []
    odom_p: list[tuple[float, float, float]] = []
    mounts: dict[str, Pose2D] = {}
    for conn, t_ns, raw in reader.messages(connections=conns):
        msg = reader.deserialize(raw, conn.msgtype)
        if conn.topic == scan_topic:
            stamp = rosmsg.stamp_to_s(msg.header.stamp)
            if stamp == 0.0 and t_ns != 0:
                zero_stamps += 1
                stamp = rosmsg.ns_to_s(t_ns)
            scans.append(rosmsg.msg_to_scan(msg, stamp))
            scan_frame = scan_frame or rosmsg.frame_name(msg.header.frame_id)
        elif conn.msgtype == rosmsg.ODOMETRY:
            stamp = rosmsg.stamp_to_s(msg.header.stamp) or rosmsg.ns_to_s(t_ns)
            pose = rosmsg.odometry_to_pose(msg)
            odom_t.append(stamp)
            odom_p.append((pose.x_m, pose.y_m, pose.theta_rad))
        else:
            for tf in msg.transforms:
                parent, child = rosmsg.frame_name(tf.header.frame_id), rosmsg.frame_name(tf.child_frame_id)
                if parent == base_frame:
                    mounts.setdefault(child, rosmsg.transform_to_pose(tf))
                elif not use_odom and conn.topic == tf_topic and parent == odom_frame and child == base_frame:
                    pose = rosmsg.transform_to_pose(tf)
                    odom_t.append(rosmsg.stamp_to_s(tf.header.stamp) or rosmsg.ns_to_s(t_ns))
                    odom_p.append((pose.x_m, pose.y_m, pose.theta_rad))
    if not scans:
        raise InputError(f"bag {source} has no messages on {scan_topic!r}")
    if zero_stamps:
        warnings.append(f"{zero_stamps} scans had a zero header stamp; used the bag log time")
    t_arr = np.asarray(odom_t, dtype=float)
    p_arr = np.asarray(odom_p, dtype=float).reshape(-1, 3)
    order = sort_by_stamp(t_arr, "odometry", warnings)
    t_arr, p_arr = t_arr[order], p_arr[order]
    if t_arr.size == 0:
        warnings.append("no odometry or odom->base_link transforms; poses are NaN")
    stamps = np.array([s.stamp_s for s in scans])
    order_scans = np.argsort(stamps, kind="stable")
    poses = np.empty((len(scans), 3))
    poses[order_scans] = poses_at(
        stamps[order_scans], t_arr, p_arr, tolerance_s=pose_tolerance_s, max_interp_gap_s=max_interp_gap_s
    )
    mount = IDENTITY
    if scan_frame and scan_frame != base_frame:
        if scan_frame in mounts:
            mount = mounts[scan_frame]
        else:
            warnings.append(f"no transform {base_frame}->{scan_frame}; laser_mount set to identity")
    missing = int(np.count_nonzero(~np.all(np.isfinite(poses), axis=1)))
    if missing and t_arr.size:
        warnings.append(f"{missing} scans have no pose within {pose_tolerance_s:g} s")
    return Recording.build(
        scans, poses, source=source, warnings=warnings, laser_mount=mount, odom_stamps_s=t_arr, odom_poses=p_arr
    )
