"""Conversions between ROS messages and the project's types."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.io import rosmsg
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status, WallEstimate

pytest.importorskip("rosbags", reason="ROS message tests need rosbags (contourfollow[ros])")
from rosbags.typesys import Stores, get_typestore  # noqa: E402


@pytest.fixture(params=["ros2", "ros1"])
def store(request):
    from contourfollow.io.rosbag import _typestore

    return _typestore(request.param == "ros1")


def over_the_wire(store, msg):
    """Serialise and deserialise a message the way its ROS version does."""
    typ = msg.__msgtype__
    if "seq" in store.types["std_msgs/msg/Header"].__dataclass_fields__:
        return store.deserialize_ros1(store.serialize_ros1(msg, typ), typ)
    return store.deserialize_cdr(store.serialize_cdr(msg, typ), typ)


def test_time_split_and_join():
    for t in (0.0, 1e-9, 0.5, 1.999999999, 12345.678901234, -0.25, 1.7e9 + 0.123456789):
        sec, nsec = rosmsg.s_to_sec_nanosec(t)
        assert 0 <= nsec < 1_000_000_000
        assert sec + nsec / 1e9 == pytest.approx(t, abs=2e-9)
    assert rosmsg.s_to_sec_nanosec(0.9999999999) == (1, 0)
    with pytest.raises(InputError):
        rosmsg.s_to_sec_nanosec(math.inf)


def test_yaw_quaternion_round_trip_many_angles():
    angles = np.linspace(-math.pi + 1e-9, math.pi, 2001)
    back = np.array([rosmsg.yaw_from_quaternion(*rosmsg.quaternion_from_yaw(a)) for a in angles])
    np.testing.assert_allclose(back, angles, atol=1e-12)
    # angles outside (-pi, pi] come back wrapped; unnormalised quaternions give the same yaw
    assert rosmsg.yaw_from_quaternion(*rosmsg.quaternion_from_yaw(3 * math.pi / 2)) == pytest.approx(-math.pi / 2)
    x, y, z, w = rosmsg.quaternion_from_yaw(0.7)
    assert rosmsg.yaw_from_quaternion(3 * x, 3 * y, 3 * z, 3 * w) == pytest.approx(0.7)
    assert rosmsg.yaw_from_quaternion(0.0, 0.0, 0.0, 1.0) == 0.0


def test_scan_round_trip_keeps_rep117_values(store):
    r = np.linspace(0.1, 7.5, 181)
    r[3], r[4], r[5] = np.inf, np.nan, -np.inf
    scan = Scan(r, -math.pi / 2, math.pi / 180, 0.05, 8.0, 1234.5)
    msg = rosmsg.scan_to_msg(scan, store, "laser", seq=7)
    assert msg.header.frame_id == "laser"
    assert msg.angle_max == pytest.approx(math.pi / 2)
    back = rosmsg.msg_to_scan(over_the_wire(store, msg))
    assert back.n_beams == 181 and back.stamp_s == 1234.5
    np.testing.assert_allclose(back.ranges_m, r, rtol=1e-6)  # float32 on the wire
    assert np.isposinf(back.ranges_m[3]) and np.isnan(back.ranges_m[4]) and np.isneginf(back.ranges_m[5])
    assert back.angle_min_rad == pytest.approx(scan.angle_min_rad, rel=1e-7)
    assert back.angle_increment_rad == pytest.approx(scan.angle_increment_rad, rel=1e-7)
    assert (back.range_min_m, back.range_max_m) == pytest.approx((0.05, 8.0))


def test_odometry_and_twist_round_trip(store):
    for k, yaw in enumerate(np.linspace(-3.1, 3.1, 25)):
        pose = Pose2D(0.3 * k, -1.0 + k, float(yaw))
        msg = over_the_wire(store, rosmsg.pose_to_odometry(10.0 + k, pose, Command(0.4, -0.2), store))
        assert msg.header.frame_id == "odom" and msg.child_frame_id == "base_link"
        back = rosmsg.odometry_to_pose(msg)
        assert (back.x_m, back.y_m) == pytest.approx((pose.x_m, pose.y_m))
        assert back.theta_rad == pytest.approx(yaw, abs=1e-12)
        assert rosmsg.odometry_to_twist(msg) == Command(0.4, -0.2)
    cmd = Command(0.25, 0.75)
    assert rosmsg.twist_to_command(rosmsg.command_to_twist(cmd, store)) == cmd
    stamped = rosmsg.command_to_twist_stamped(cmd, 3.5, store)
    assert rosmsg.twist_to_command(stamped) == cmd and rosmsg.stamp_to_s(stamped.header.stamp) == 3.5


def test_transform_round_trip(store):
    tf = rosmsg.pose_to_transform(2.0, Pose2D(0.1, -0.2, 1.0), "/base_link", "laser", store)
    msg = over_the_wire(store, rosmsg.tf_message([tf], store))
    assert rosmsg.frame_name(msg.transforms[0].header.frame_id) == "base_link"
    back = rosmsg.transform_to_pose(msg.transforms[0])
    assert (back.x_m, back.y_m, back.theta_rad) == pytest.approx((0.1, -0.2, 1.0))


def test_status_json_is_compact_and_null_safe():
    est = WallEstimate(0.1, 0.0, 0.52, -0.03, 0.02, 0.001)
    status = Status(Mode.WALL_FOLLOWING, Side.RIGHT, est, None, "wall found", 1.0, False)
    text = rosmsg.status_to_json(status, stamp_s=4.5)
    assert " " not in text.replace("wall found", "")
    doc = rosmsg.parse_status_json(text)
    assert doc == {
        "mode": "wall_following",
        "side": "right",
        "d_wall_est_m": 0.52,
        "theta_err_rad": -0.03,
        "reason": "wall found",
        "saturated": False,
        "stamp_s": 4.5,
    }
    lost = Status(Mode.CIRCLE, Side.LEFT, WallEstimate(math.nan, 0, math.inf, 0, 0, 1), None, "lost", 2.0, True)
    doc = json.loads(rosmsg.status_to_json(lost))
    assert doc["d_wall_est_m"] is None and doc["mode"] == "circle" and doc["side"] == "left"
    none = Status(Mode.STOPPED, Side.RIGHT, None, None, "watchdog", 0.0, False)
    assert json.loads(rosmsg.status_to_json(none))["theta_err_rad"] is None
    assert "turn_response" not in json.loads(rosmsg.status_to_json(none))
    assert json.loads(rosmsg.status_to_json(none, turn_response=0.39))["turn_response"] == 0.39
    assert json.loads(rosmsg.status_to_json(none, turn_response=math.nan))["turn_response"] is None  # not measured
    assert rosmsg.string_msg(text, get_typestore(Stores.ROS2_HUMBLE)).data == text
    with pytest.raises(InputError, match="not JSON"):
        rosmsg.parse_status_json("{mode")
