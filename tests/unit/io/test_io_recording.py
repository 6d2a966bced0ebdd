"""Recording: the common in-memory form of recorded data."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.io.recording import Recording, count_backwards, poses_at
from contourfollow.types import Pose2D, Scan


def scan(t: float, n: int = 4, value: float = 1.0) -> Scan:
    return Scan(np.full(n, value), -0.5, 0.25, 0.0, 5.0, t)


def test_build_sorts_stably_and_warns():
    scans = [scan(2.0, value=1.0), scan(1.0, value=2.0), scan(2.0, value=3.0), scan(0.5, value=4.0)]
    poses = np.arange(12.0).reshape(4, 3)
    rec = Recording.build(scans, poses, source="x.log", warnings=["note"])
    assert rec.stamps_s().tolist() == [0.5, 1.0, 2.0, 2.0]
    assert [s.ranges_m[0] for s in rec.scans] == [4.0, 2.0, 1.0, 3.0]  # equal stamps keep their order
    np.testing.assert_array_equal(rec.poses[:, 0], [9.0, 3.0, 0.0, 6.0])
    assert rec.warnings == ("note", "2 scan timestamps went backwards; sorted")
    assert not rec.poses.flags.writeable and rec.source is not None and rec.source.name == "x.log"


def test_constructor_validates():
    with pytest.raises(InputError, match="sorted by stamp_s"):
        Recording((scan(2.0), scan(1.0)), np.zeros((2, 3)))
    with pytest.raises(InputError, match=r"shape \(2, 3\)"):
        Recording((scan(1.0), scan(2.0)), np.zeros((3, 3)))
    with pytest.raises(InputError, match="one row per odom stamp"):
        Recording((scan(1.0),), np.zeros((1, 3)), odom_stamps_s=np.zeros(2), odom_poses=np.zeros((1, 3)))
    empty = Recording((), np.zeros((0, 3)))
    assert empty.n_scans == 0 and empty.duration_s() == 0.0


def test_beam_counts_may_change_and_pose_lookup():
    rec = Recording.build(
        [scan(0.0, 180), scan(1.0, 361)], np.array([[1.0, 2.0, 0.0], [np.nan] * 3]), laser_mount=Pose2D(0.5, 0.0, 0.0)
    )
    assert rec.beam_counts().tolist() == [180, 361] and len(rec) == 2 and rec.duration_s() == 1.0
    assert rec.pose_at(0) == Pose2D(1.0, 2.0, 0.0) and rec.pose_at(1) is None
    assert rec.laser_pose_at(0) == Pose2D(1.5, 2.0, 0.0) and rec.laser_pose_at(1) is None


def test_poses_at_nearest_and_interpolated():
    t = np.array([0.0, 1.0, 3.0])
    p = np.array([[0.0, 0.0, 3.0], [1.0, 1.0, -3.0], [3.0, 1.0, 0.0]])
    got = poses_at(np.array([-0.1, 0.5, 2.0, 3.15, 4.0]), t, p, tolerance_s=0.2, max_interp_gap_s=1.0)
    np.testing.assert_allclose(got[0], p[0])  # before the first sample, within tolerance
    np.testing.assert_allclose(got[1], [0.5, 0.5, np.pi], atol=1e-12)  # short way across +-pi
    assert np.isnan(got[2]).all()  # gap of 2 s is too long to interpolate, nearest is 1 s away
    np.testing.assert_allclose(got[3], p[2])
    assert np.isnan(got[4]).all()
    assert np.isnan(poses_at(np.array([1.0]), np.empty(0), np.empty((0, 3)), tolerance_s=1.0)).all()
    assert count_backwards(np.array([3.0, 2.0, 1.0])) == 2


def test_missing_rosbags_names_the_extra(monkeypatch, tmp_path):
    from contourfollow.io import rosbag

    monkeypatch.setitem(sys.modules, "rosbags", None)  # makes `import rosbags` raise ImportError
    with pytest.raises(InputError, match=r"contourfollow\[ros\]"):
        rosbag.read_bag(tmp_path / "x.mcap")
    with pytest.raises(InputError, match=r"contourfollow\[ros\]"):
        rosbag.write_bag(tmp_path / "x.mcap", [])


def test_poses_at_a_sample_time_is_that_sample_exactly():
    from contourfollow.io.recording import poses_at

    stamps = np.array([0.0, 0.1, 0.2])
    poses = np.array([[0.7, 0.0, 0.0], [0.1, 0.3, 0.7], [0.2, 0.5, 0.9]])
    assert 0.7 + 1.0 * (0.1 - 0.7) != 0.1  # what interpolation alone would give at t = 0.1
    out = poses_at(stamps, stamps, poses, tolerance_s=0.05, max_interp_gap_s=1.0)
    assert np.array_equal(out, poses)
