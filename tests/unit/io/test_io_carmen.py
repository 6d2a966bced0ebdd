"""CARMEN log reader: hand-made lines for every quirk, and the two shared real logs."""

from __future__ import annotations

import gzip
import math
import time
from pathlib import Path

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.io.carmen import carmen_beam_angles, read_carmen
from contourfollow.scenarios import shared_dir

LOGS = (shared_dir() or Path("/nonexistent")) / "data" / "logs"  # $CONTOURFOLLOW_SHARED_DIR or ../shared


def flaser(ranges: list[float] | np.ndarray, pose: tuple[float, float, float], t: float, kind: str = "FLASER") -> str:
    r = " ".join(f"{v:g}" for v in ranges)
    x, y, th = pose
    return f"{kind} {len(ranges)} {r} {x} {y} {th} {x} {y} {th} {t} host {t}"


def odom(pose: tuple[float, float, float], t: float) -> str:
    return f"ODOM {pose[0]} {pose[1]} {pose[2]} 0.1 0 0 {t} host {t}"


def write(tmp_path: Path, lines: list[str], name: str = "test.log", compress: bool = False) -> Path:
    data = ("\n".join(lines) + "\n").encode()
    path = tmp_path / name
    path.write_bytes(gzip.compress(data) if compress else data)
    return path


@pytest.mark.parametrize(
    ("n", "first_deg", "inc_deg", "last_deg"),
    [(180, -90.0, 1.0, 89.0), (181, -90.0, 1.0, 90.0), (360, -90.0, 0.5, 89.5), (361, -90.0, 0.5, 90.0)],
)
def test_flaser_beam_counts_follow_carmen_convention(tmp_path, n, first_deg, inc_deg, last_deg):
    path = write(tmp_path, [flaser(np.full(n, 3.0), (1.0, 2.0, 0.5), 10.0)])
    rec = read_carmen(path)
    scan = rec.scans[0]
    assert scan.n_beams == n
    assert math.degrees(scan.angle_min_rad) == pytest.approx(first_deg)
    assert math.degrees(scan.angle_increment_rad) == pytest.approx(inc_deg)
    assert math.degrees(scan.angles_rad()[-1]) == pytest.approx(last_deg)
    assert scan.stamp_s == 10.0
    np.testing.assert_allclose(rec.poses[0], [1.0, 2.0, 0.5])


def test_param_resolution_and_fov_override(tmp_path):
    lines = [
        "PARAM laser_front_laser_fov 100 nohost 0",
        "PARAM laser_front_laser_resolution 0.5 nohost 0",
        flaser(np.full(201, 3.0), (0, 0, 0), 1.0),
    ]
    scan = read_carmen(write(tmp_path, lines)).scans[0]
    assert math.degrees(scan.angle_min_rad) == pytest.approx(-50.0)
    assert math.degrees(scan.angle_increment_rad) == pytest.approx(0.5)
    # a resolution that does not fit the beam count is ignored in favour of the convention
    assert carmen_beam_angles(180, None, 0.25)[1] == pytest.approx(math.radians(1.0))


def test_mixed_beam_counts_keep_their_own_geometry(tmp_path):
    lines = [flaser(np.full(180, 2.0), (0, 0, 0), 1.0), flaser(np.full(361, 2.0), (0, 0, 0), 2.0)]
    rec = read_carmen(write(tmp_path, lines))
    assert rec.beam_counts().tolist() == [180, 361]
    assert rec.scans[0].angle_increment_rad == pytest.approx(math.radians(1.0))
    assert rec.scans[1].angle_increment_rad == pytest.approx(math.radians(0.5))


def test_max_range_readings_become_inf(tmp_path):
    r = np.full(180, 4.0)
    r[10:20] = 81.83
    r[30] = 0.0
    lines = ["PARAM robot_front_laser_max 81.9 nohost 0", flaser(r, (0, 0, 0), 1.0)]
    scan = read_carmen(write(tmp_path, lines)).scans[0]
    assert np.isinf(scan.ranges_m[10:20]).all()
    assert np.isnan(scan.ranges_m[30])
    assert np.count_nonzero(np.isfinite(scan.ranges_m)) == 169
    assert scan.range_max_m == pytest.approx(81.9)
    assert scan.valid_mask().sum() == 169


def test_max_range_detected_without_param(tmp_path):
    r = np.full(180, 4.0)
    r[:40] = 50.0
    rec = read_carmen(write(tmp_path, [flaser(r, (0, 0, 0), 1.0)]))
    assert np.isinf(rec.scans[0].ranges_m[:40]).all() and rec.scans[0].range_max_m == 50.0
    assert any("as no-return" in w for w in rec.warnings)
    # an explicit max range wins
    rec = read_carmen(write(tmp_path, [flaser(r, (0, 0, 0), 1.0)], "b.log"), max_range_m=80.0)
    assert np.isfinite(rec.scans[0].ranges_m).all()


def test_zero_stamp_odom_dropped_and_backwards_sorted(tmp_path):
    lines = [
        odom((0.0, 0.0, 0.0), 1.0),
        flaser(np.full(180, 2.0), (0.0, 0.0, 0.0), 1.0),
        odom((9.0, 9.0, 9.0), 0.0),
        odom((1.0, 0.0, 0.0), 3.0),
        flaser(np.full(180, 3.0), (1.0, 0.0, 0.0), 3.0),
        odom((9.0, 9.0, 9.0), 0.0),
        odom((0.5, 0.0, 0.0), 2.0),  # backwards
        flaser(np.full(180, 4.0), (0.5, 0.0, 0.0), 2.0),  # backwards
        odom((9.0, 9.0, 9.0), 0.0),
    ]
    rec = read_carmen(write(tmp_path, lines))
    assert rec.stamps_s().tolist() == [1.0, 2.0, 3.0]
    assert [s.ranges_m[0] for s in rec.scans] == [2.0, 4.0, 3.0]
    np.testing.assert_allclose(rec.poses[:, 0], [0.0, 0.5, 1.0])
    assert rec.odom_stamps_s.tolist() == [1.0, 2.0, 3.0]
    assert "dropped 3 zero-stamp ODOM lines" in rec.warnings
    assert "1 scan timestamps went backwards; sorted" in rec.warnings
    assert "1 ODOM timestamps went backwards; sorted" in rec.warnings


def test_non_finite_flaser_pose_uses_nearest_odom(tmp_path):
    lines = [
        odom((5.0, 6.0, 0.3), 10.2),
        flaser(np.full(180, 2.0), (math.nan, 0, 0), 10.0),
        flaser(np.full(180, 2.0), (math.nan, 0, 0), 20.0),
    ]
    rec = read_carmen(write(tmp_path, lines))
    np.testing.assert_allclose(rec.poses[0], [5.0, 6.0, 0.3])
    assert np.isnan(rec.poses[1]).all() and rec.pose_at(1) is None
    assert "1 scans have no pose (no ODOM within 0.5 s)" in rec.warnings


def test_flaser_laser_offset_moves_pose_back_to_robot(tmp_path):
    lines = [
        "PARAM robot_frontlaser_offset 0.2 nohost 0",
        flaser(np.full(180, 2.0), (1.2, 0.0, 0.0), 1.0),
        flaser(np.full(180, 2.0), (0.0, 1.2, math.pi / 2), 2.0),
    ]
    rec = read_carmen(write(tmp_path, lines))
    np.testing.assert_allclose(rec.poses, [[1.0, 0.0, 0.0], [0.0, 1.0, math.pi / 2]], atol=1e-12)
    assert rec.laser_mount.x_m == 0.2
    laser = rec.laser_pose_at(1)
    assert laser is not None and laser.y_m == pytest.approx(1.2)


def test_robotlaser1(tmp_path):
    n = 361
    ranges = " ".join(["2.5"] * (n - 1) + ["80"])
    line = (
        f"ROBOTLASER1 0 -1.5708 3.14159 0.00872665 80 0.01 0 {n} {ranges} 0 "
        "1.1 2.0 0.5 1.0 2.0 0.5 0.3 0.1 0.5 0.2 0 123.5 host 123.6"
    )
    rec = read_carmen(write(tmp_path, [line, flaser(np.full(180, 2.0), (0, 0, 0), 123.5)]))
    scan = rec.scans[0]
    assert rec.n_scans == 1 and scan.n_beams == n
    assert scan.angle_min_rad == pytest.approx(-1.5708)
    assert scan.angle_increment_rad == pytest.approx(0.00872665)
    assert scan.range_max_m == 80.0 and np.isinf(scan.ranges_m[-1]) and scan.ranges_m[0] == 2.5
    assert scan.stamp_s == 123.5
    np.testing.assert_allclose(rec.poses[0], [1.0, 2.0, 0.5])
    mount = rec.laser_mount
    assert math.hypot(mount.x_m, mount.y_m) == pytest.approx(0.1) and mount.theta_rad == pytest.approx(0.0)
    assert any("ignored 1 FLASER lines" in w for w in rec.warnings)


def test_rear_laser_selected_on_request(tmp_path):
    lines = [flaser(np.full(180, 2.0), (0, 0, 0), 1.0), flaser(np.full(181, 3.0), (0, 0, 0), 1.0, kind="RLASER")]
    front = read_carmen(write(tmp_path, lines))
    rear = read_carmen(write(tmp_path, lines, "r.log"), laser="rear")
    assert front.scans[0].n_beams == 180 and rear.scans[0].n_beams == 181
    assert rear.laser_mount.theta_rad == pytest.approx(math.pi)
    with pytest.raises(InputError, match="laser must be one of"):
        read_carmen(write(tmp_path, lines, "x.log"), laser="side")


def test_gzip_detected_by_magic_not_name(tmp_path):
    lines = [flaser(np.full(180, 2.0), (0, 0, 0), t) for t in (1.0, 2.0)]
    plain = read_carmen(write(tmp_path, lines, "plain.log.gz"))  # misleading name, plain text
    packed = read_carmen(write(tmp_path, lines, "packed.log", compress=True))  # gzip without .gz
    assert plain.n_scans == packed.n_scans == 2
    np.testing.assert_array_equal(plain.scans[1].ranges_m, packed.scans[1].ranges_m)


def test_malformed_line_skipped_with_warning(tmp_path):
    lines = [flaser(np.full(180, 2.0), (0, 0, 0), 1.0), "FLASER 180 1.0 2.0", "ODOM 1 2"]
    rec = read_carmen(write(tmp_path, lines))
    assert rec.n_scans == 1
    assert "skipped 1 malformed FLASER lines (first at line 2)" in rec.warnings
    assert "skipped 1 malformed ODOM lines (first at line 3)" in rec.warnings


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "is empty"),
        (b"   \n\n", "is empty"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(256)), "binary"),
        (b"hello world\nthis is a readme\n", "not a CARMEN log"),
        (b"ODOM 0 0 0 0 0 0 1.0 host 1.0\n", "no front laser scans"),
        (b"\x1f\x8b\x08\x00garbage", "cannot be decompressed"),
    ],
)
def test_not_carmen_is_one_line_input_error(tmp_path, content, message):
    path = tmp_path / "bad.log"
    path.write_bytes(content)
    with pytest.raises(InputError, match=message) as info:
        read_carmen(path)
    text = str(info.value)
    assert "\n" not in text and str(path) in text


def test_missing_file_is_input_error(tmp_path):
    with pytest.raises(InputError, match="cannot read CARMEN log"):
        read_carmen(tmp_path / "nope.log")


@pytest.mark.parametrize(("name", "n_scans", "n_odom"), [("aces", 440, 7374), ("intel", 910, 13700)])
def test_shared_real_logs(name, n_scans, n_odom):
    path = LOGS / f"{name}-corrected.log.gz"
    if not path.exists():
        pytest.skip(f"shared log {path} not present (the shared data folder is outside the project)")
    t0 = time.perf_counter()
    rec = read_carmen(path)
    elapsed = time.perf_counter() - t0
    assert elapsed < 2.0
    assert rec.n_scans == n_scans
    assert set(rec.beam_counts().tolist()) == {180}
    assert np.isfinite(rec.poses).all()
    assert rec.odom_poses.shape == (n_odom, 3)
    assert np.all(np.diff(rec.stamps_s()) >= 0)
    scan = rec.scans[0]
    assert math.degrees(scan.angle_min_rad) == pytest.approx(-90.0)
    assert math.degrees(scan.angles_rad()[-1]) == pytest.approx(89.0)
    # the no-return readings became inf; everything else is a plausible indoor range
    finite = np.concatenate([s.ranges_m[np.isfinite(s.ranges_m)] for s in rec.scans])
    assert finite.max() < scan.range_max_m and finite.min() > 0.0
    assert any("zero-stamp ODOM" in w for w in rec.warnings)
    if name == "intel":
        assert "696 ODOM timestamps went backwards; sorted" in rec.warnings
        assert "4 scan timestamps went backwards; sorted" in rec.warnings
