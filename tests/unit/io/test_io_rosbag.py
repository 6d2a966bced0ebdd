"""ROS bags: write a simulated run in three formats, read it back with our reader and with the mcap packages."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.io import rosmsg
from contourfollow.io.rosbag import BagStep, BagTopics, read_bag, write_bag
from contourfollow.types import Command, Pose2D, Scan

pytest.importorskip("rosbags", reason="bag tests need rosbags (contourfollow[ros])")

MOUNT = Pose2D(0.12, -0.03, 0.0)
N_STEPS = 120


def make_steps(n: int = N_STEPS, dt_s: float = 0.1, t0_s: float = 0.0) -> list[BagStep]:
    steps = []
    for k in range(n):
        t = t0_s + k * dt_s
        beams = 181 if k % 3 else 360  # beam count changes between scans
        r = 1.5 + 0.5 * np.sin(np.linspace(0, 3, beams) + 0.1 * k)
        r[k % beams] = np.inf
        r[(k + 7) % beams] = np.nan
        inc = math.pi / (beams - 1) if beams % 2 else math.pi / beams
        scan = Scan(r, -math.pi / 2, inc, 0.05, 8.0, t)
        pose = Pose2D(0.03 * k, 0.5 * math.sin(0.05 * k), math.remainder(0.08 * k, 2 * math.pi))
        status = json.dumps(
            {
                "mode": "wall_following",
                "side": "right",
                "d_wall_est_m": 0.5 + 0.001 * k,
                "theta_err_rad": 0.0,
                "reason": "",
            },
            separators=(",", ":"),
        )
        steps.append(BagStep(t, scan, pose, Command(0.3, 0.08), Command(0.3, 0.05 * math.sin(k)), status))
    return steps


@pytest.fixture(scope="module")
def steps() -> list[BagStep]:
    return make_steps()


@pytest.fixture(scope="module", params=[".mcap", ".db3", ".bag"])
def bag(request, tmp_path_factory, steps) -> Path:
    path = tmp_path_factory.mktemp("bags") / f"run{request.param}"
    assert write_bag(path, steps, laser_mount=MOUNT) == path
    return path


def test_bag_is_one_file(bag):
    assert bag.is_file() and bag.stat().st_size > 10_000
    assert sorted(p.name for p in bag.parent.iterdir()) == [bag.name]  # no temporary directories left


def test_read_back_same_scans_and_poses(bag, steps):
    rec = read_bag(bag)
    assert rec.n_scans == len(steps) and rec.warnings == ()
    np.testing.assert_allclose(rec.stamps_s(), [s.stamp_s for s in steps], atol=1e-9)
    for got, step in zip(rec.scans, steps, strict=True):
        want = step.scan
        assert got.n_beams == want.n_beams
        np.testing.assert_allclose(got.ranges_m, want.ranges_m, rtol=1e-6)
        np.testing.assert_array_equal(np.isinf(got.ranges_m), np.isinf(want.ranges_m))
        np.testing.assert_array_equal(np.isnan(got.ranges_m), np.isnan(want.ranges_m))
        assert got.angle_increment_rad == pytest.approx(want.angle_increment_rad, rel=1e-6)
        assert (got.range_min_m, got.range_max_m) == pytest.approx((0.05, 8.0))
    want_poses = np.array([s.odom_pose.as_array() for s in steps])
    np.testing.assert_allclose(rec.poses, want_poses, atol=1e-12)
    assert (rec.laser_mount.x_m, rec.laser_mount.y_m, rec.laser_mount.theta_rad) == pytest.approx(
        (MOUNT.x_m, MOUNT.y_m, MOUNT.theta_rad)
    )
    assert rec.odom_stamps_s.size == len(steps)


def test_poses_from_tf_when_no_odometry(bag, steps):
    rec = read_bag(bag, odom_topic="/no_such_odom")
    assert any("poses from odom->base_link" in w for w in rec.warnings)
    np.testing.assert_allclose(rec.poses, [s.odom_pose.as_array() for s in steps], atol=1e-12)


def test_scan_between_odometry_samples_is_interpolated(tmp_path, steps):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    bagdir = tmp_path / "interp"
    odom = {0.0: Pose2D(0.0, 0.0, 3.0), 1.0: Pose2D(1.0, 2.0, -3.0), 2.0: Pose2D(1.0, 4.0, -2.0)}
    scan_times = [0.5, 1.25, 2.1, 5.0]
    with Writer(bagdir, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        c_odom = writer.add_connection("/odom", rosmsg.ODOMETRY, typestore=store)
        c_scan = writer.add_connection("/scan", rosmsg.LASER_SCAN, typestore=store)
        for t, pose in odom.items():
            msg = rosmsg.pose_to_odometry(t, pose, Command(0.0, 0.0), store)
            writer.write(c_odom, rosmsg.s_to_ns(t), store.serialize_cdr(msg, rosmsg.ODOMETRY))
        for t in scan_times:
            scan = Scan(steps[1].scan.ranges_m, -1.0, 0.01, 0.0, 8.0, t)
            data = store.serialize_cdr(rosmsg.scan_to_msg(scan, store), rosmsg.LASER_SCAN)
            writer.write(c_scan, rosmsg.s_to_ns(t), data)
    rec = read_bag(bagdir)
    # halfway between 0 and 1 s; the heading takes the short way across +-pi
    np.testing.assert_allclose(rec.poses[0], [0.5, 1.0, math.pi], atol=1e-12)
    np.testing.assert_allclose(rec.poses[1], [1.0, 2.5, -2.75], atol=1e-12)
    np.testing.assert_allclose(rec.poses[2], [1.0, 4.0, -2.0])  # after the last sample: nearest within 0.2 s
    assert np.isnan(rec.poses[3]).all()
    assert "1 scans have no pose within 0.2 s" in rec.warnings


def test_mcap_decodes_independently(tmp_path, steps):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path = write_bag(tmp_path / "check.mcap", steps, laser_mount=MOUNT)
    counts: dict[str, int] = {}
    last_ns = -1
    scans = []
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        messages = list(reader.iter_decoded_messages(log_time_order=False))  # file order, as written
    for schema, channel, message, ros_msg in messages:
        assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
        assert message.log_time >= last_ns
        last_ns = message.log_time
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        if channel.topic == "/scan":
            stamp = ros_msg.header.stamp
            assert stamp.sec * 1_000_000_000 + stamp.nanosec == message.log_time
            scans.append(rosmsg.msg_to_scan(ros_msg))
        elif channel.topic == "/contourfollow/status":
            assert json.loads(ros_msg.data)["mode"] == "wall_following"
        elif channel.topic == "/tf_static":
            tf = ros_msg.transforms[0]
            assert (tf.header.frame_id, tf.child_frame_id) == ("base_link", "laser")
            assert tf.transform.translation.x == pytest.approx(MOUNT.x_m)
        elif channel.topic == "/cmd_vel":
            assert ros_msg.linear.x == pytest.approx(0.3)
    n = len(steps)
    assert counts == {"/tf_static": 1, "/tf": n, "/odom": n, "/scan": n, "/cmd_vel": n, "/contourfollow/status": n}
    assert [s.n_beams for s in scans] == [s.scan.n_beams for s in steps]


def test_missing_topic_lists_topics(bag):
    with pytest.raises(InputError) as info:
        read_bag(bag, scan_topic="/base_scan")
    text = str(info.value)
    assert "'/base_scan'" in text and "/scan [sensor_msgs/msg/LaserScan]" in text
    assert "/odom [nav_msgs/msg/Odometry]" in text and "/contourfollow/status" in text and "\n" not in text
    with pytest.raises(InputError, match="not LaserScan"):
        read_bag(bag, scan_topic="/odom")


def test_write_refuses_bad_input(tmp_path, steps):
    with pytest.raises(InputError, match="must end in one of"):
        write_bag(tmp_path / "run.txt", steps)
    path = write_bag(tmp_path / "run.mcap", steps[:3])
    with pytest.raises(InputError, match="exists"):
        write_bag(path, steps[:3])
    write_bag(path, steps[:4], overwrite=True)
    assert read_bag(path).n_scans == 4
    backwards = [steps[1], steps[0]]
    with pytest.raises(InputError, match="non-decreasing"):
        write_bag(tmp_path / "back.db3", backwards)
    assert not (tmp_path / "back.db3").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


def test_custom_topic_names(tmp_path, steps):
    topics = BagTopics(scan="/base_scan", odom="/odometry/filtered", laser_frame="hokuyo")
    path = write_bag(tmp_path / "names.bag", steps[:10], topics=topics, laser_mount=MOUNT)
    rec = read_bag(path, scan_topic="/base_scan", odom_topic="/odometry/filtered")
    assert rec.n_scans == 10 and rec.laser_mount.x_m == pytest.approx(MOUNT.x_m)


def test_read_bag_errors(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_bag(tmp_path / "nope.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(InputError, match="cannot read bag"):
        read_bag(junk)
    (tmp_path / "empty_dir").mkdir()
    with pytest.raises(InputError, match="not a ROS 2 bag directory"):
        read_bag(tmp_path / "empty_dir")


def test_ros2_directory_form_is_read(tmp_path, steps):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    bagdir = tmp_path / "dirbag"
    with Writer(bagdir, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/scan", rosmsg.LASER_SCAN, typestore=store)
        for step in steps[:5]:
            writer.write(
                conn,
                rosmsg.s_to_ns(step.stamp_s),
                store.serialize_cdr(rosmsg.scan_to_msg(step.scan, store), rosmsg.LASER_SCAN),
            )
    rec = read_bag(bagdir)
    assert rec.n_scans == 5 and np.isnan(rec.poses).all()
    assert any("poses are NaN" in w for w in rec.warnings)
