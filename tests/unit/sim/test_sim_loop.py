"""Closed loop: collisions, recording, events, determinism, batch = single."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.sim import (
    PERFECT_ODOMETRY,
    LidarParams,
    OdometryModel,
    RobotParams,
    RunResult,
    Segment,
    build_world,
    rectangle,
    simulate,
    simulate_batch,
)
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status, WallEstimate

NO_LIMITS = RobotParams(accel_max_mps2=None, alpha_max_radps2=None)


class Scripted:
    """Constant command; optionally switches mode at ``switch_at_s`` and reports a fake estimate."""

    def __init__(self, v: float, w: float = 0.0, side: Side = Side.RIGHT, switch_at_s: float | None = None) -> None:
        self.v, self.w, self.side, self.switch_at_s = v, w, side, switch_at_s
        self.seen: list[tuple[Scan, Pose2D, float]] = []

    def reset(self) -> None:
        self.seen = []

    def step(self, scan: Scan, odom: Pose2D, t: float) -> tuple[Command, Status]:
        self.seen.append((scan, odom, t))
        switched = self.switch_at_s is not None and t >= self.switch_at_s - 1e-9
        mode = Mode.CIRCLE if switched else Mode.WALL_FOLLOWING
        est = None if switched else WallEstimate(0.1, 0.0, float(np.nanmin(scan.ranges_m[:30])), 0.01, 0.02, 1e-3)
        return Command(self.v, self.w), Status(
            mode, self.side, est, None, "wall lost" if switched else "", 0.0, abs(self.w) > 1.0
        )


WALL_X2 = build_world([Segment((2.0, -5.0), (2.0, 5.0))])


def test_drive_into_wall_collides_at_the_right_time() -> None:
    w = build_world([Segment((2.02, -5.0), (2.02, 5.0))])
    r = simulate(w, Scripted(0.5), Pose2D(0, 0, 0), duration_s=10, seed=0, robot=NO_LIMITS, odometry=PERFECT_ODOMETRY)
    assert r.collided and r.collisions == 1
    assert r.collision_t_s == pytest.approx(3.54, abs=1e-6)  # x + 0.25 = 2.02 at 0.5 m/s
    assert r.t_s[-1] == pytest.approx(3.6) and r.clearance_m[-1] < 0.25 <= r.clearance_m[-2]
    assert r.n_steps == 37


def test_collision_time_with_acceleration_limit() -> None:
    r = simulate(WALL_X2, Scripted(0.5), Pose2D(0, 0, 0), duration_s=10, seed=0, odometry=PERFECT_ODOMETRY)
    # ramp 0.05, 0.10, ... 0.50 m/s over 10 steps covers 0.275 m; the remaining 1.475 m at 0.5 m/s take 2.95 s
    assert r.collision_t_s == pytest.approx(3.95, abs=1e-6)
    assert np.all(np.abs(np.diff(r.v_applied_mps)) <= 0.05 + 1e-12)
    np.testing.assert_allclose(r.v_cmd_mps, 0.5)


def test_contacts_are_counted_when_not_stopping() -> None:
    walls = build_world([Segment((2.0, -5.0), (2.0, 5.0)), Segment((5.0, -5.0), (5.0, 5.0))])
    r = simulate(walls, Scripted(1.0), Pose2D(0, 0, 0), duration_s=8, seed=0, robot=NO_LIMITS, stop_on_collision=False)
    assert r.collisions == 2 and r.collided
    assert r.collision_t_s == pytest.approx(1.75, abs=1e-6)
    assert r.n_steps == 80


def test_recording_true_distance_estimate_and_events() -> None:
    w = build_world([Segment((-10.0, -1.0), (30.0, -1.0))])
    ctrl = Scripted(0.4, side=Side.RIGHT, switch_at_s=1.0)
    r = simulate(w, ctrl, Pose2D(0, 0, 0), duration_s=3, seed=1, name="corridor", metadata={"scenario": "x"})
    assert r.n_steps == 30
    np.testing.assert_allclose(r.true_distance_m, 1.0, atol=1e-9)
    np.testing.assert_allclose(r.clearance_m, 1.0, atol=1e-9)
    assert np.all(r.side_sign == 1)
    assert np.all(r.mode[:10] == Mode.WALL_FOLLOWING) and np.all(r.mode[10:] == Mode.CIRCLE)
    assert np.all(np.isfinite(r.d_wall_est_m[:10])) and np.all(np.isnan(r.d_wall_est_m[10:]))
    np.testing.assert_allclose(r.theta_wall_rad[:10], 0.1)
    assert r.switch_t_s.tolist() == pytest.approx([1.0])
    assert r.switch_from.tolist() == [0] and r.switch_to.tolist() == [2] and r.switch_reason == ("wall lost",)
    assert r.metadata["name"] == "corridor" and r.metadata["seed"] == 1 and r.metadata["scenario"] == "x"
    assert r.metadata["d_des_m"] is None  # Scripted has no params
    assert not r.collided and math.isnan(r.collision_t_s)
    # end-points of every 5th scan, on the wall (within noise), float32, no NaN
    assert r.scan_points_xy.dtype == np.float32 and np.isfinite(r.scan_points_xy).all()
    assert r.scan_points_xy.shape[0] > 6 * 80  # beams -90..-7 deg reach the wall within 8 m
    assert np.abs(r.scan_points_xy[:, 1] + 1.0).max() < 0.06
    # the left side sees nothing
    r_left = simulate(w, Scripted(0.4, side=Side.LEFT), Pose2D(0, 0, 0), duration_s=1, seed=1)
    assert np.all(np.isinf(r_left.true_distance_m))


def test_controller_sees_odometry_and_noisy_scan_not_truth() -> None:
    w = build_world([rectangle((0.0, 0.0), (10.0, 10.0))])
    ctrl = Scripted(0.5, 0.4)
    r = simulate(w, ctrl, Pose2D(0, 0, 0), duration_s=5, seed=2, odometry=OdometryModel(0.05, 0.1))
    odom = np.array([[p.x_m, p.y_m, p.theta_rad] for _, p, _ in ctrl.seen])
    np.testing.assert_array_equal(odom, r.pose_odom)
    assert np.abs(r.pose_odom - r.pose_true).max() > 1e-3
    assert [t for _, _, t in ctrl.seen] == pytest.approx(r.t_s.tolist())
    scan0 = ctrl.seen[0][0]
    assert scan0.n_beams == 181 and scan0.ranges_m[90] != 5.0 and scan0.ranges_m[90] == pytest.approx(5.0, abs=0.05)


def test_same_seed_gives_byte_identical_csv(tmp_path) -> None:
    w = build_world([rectangle((0.0, 0.0), (6.0, 6.0))])
    paths = []
    for k, seed in enumerate((11, 11, 12)):
        r = simulate(w, Scripted(0.3, 0.5), Pose2D(0.5, 0.0, 0.0), duration_s=4, seed=seed)
        paths.append(tmp_path / f"trace{k}.csv")
        r.to_csv(paths[-1])
    a, b, c = (p.read_bytes() for p in paths)
    assert a == b and a != c
    header = a.splitlines()[0].decode()
    assert header.startswith("t_s,x_true_m,y_true_m,theta_true_rad,x_odom_m")
    assert len(a.splitlines()) == 41
    assert b"0.100000," in a.splitlines()[2]


def test_npz_round_trip(tmp_path) -> None:
    r = simulate(WALL_X2, Scripted(0.5, switch_at_s=0.5), Pose2D(0, 0, 0), duration_s=10, seed=0)
    r.to_npz(tmp_path / "run.npz")
    q = RunResult.from_npz(tmp_path / "run.npz")
    np.testing.assert_array_equal(q.pose_true, r.pose_true)
    assert q.switch_reason == r.switch_reason and q.collided and q.collision_t_s == r.collision_t_s
    assert q.metadata == r.metadata


def test_batch_robot_zero_reproduces_single_run() -> None:
    w = build_world([rectangle((0.0, 0.0), (8.0, 8.0))])
    starts = [Pose2D(0, 0, 0), Pose2D(1, 1, 1.0), Pose2D(-2, 0, 3.0)]
    batch = simulate_batch(w, [Scripted(0.6, 0.2) for _ in starts], starts, duration_s=12, seed=5)
    single = simulate(w, Scripted(0.6, 0.2), starts[0], duration_s=12, seed=5)
    np.testing.assert_array_equal(batch[0].pose_true, single.pose_true)
    np.testing.assert_array_equal(batch[0].pose_odom, single.pose_odom)
    np.testing.assert_array_equal(batch[0].scan_points_xy, single.scan_points_xy)
    assert batch[0].collision_t_s == single.collision_t_s
    # robots stop independently
    assert len({b.n_steps for b in batch}) > 1 and all(b.collided for b in batch)
    par = simulate_batch(w, [Scripted(0.6, 0.2) for _ in starts], starts, duration_s=12, seed=5, parallel=True)
    np.testing.assert_array_equal(par[2].pose_true, batch[2].pose_true)


def test_progress_and_input_errors() -> None:
    seen: list[float] = []
    simulate(WALL_X2, Scripted(0.0), Pose2D(0, 0, 0), duration_s=2, seed=0, progress=seen.append)
    assert seen[-1] == 1.0 and seen == sorted(seen) and len(seen) >= 2
    with pytest.raises(InputError, match="duration_s of simulate must be > 0"):
        simulate(WALL_X2, Scripted(0.0), Pose2D(0, 0, 0), duration_s=0, seed=0)
    with pytest.raises(InputError, match="seed of simulate"):
        simulate(WALL_X2, Scripted(0.0), Pose2D(0, 0, 0), duration_s=1, seed=-1)
    with pytest.raises(InputError, match="as many controllers as starts"):
        simulate_batch(WALL_X2, [Scripted(0.0)], [Pose2D(0, 0, 0)] * 2, duration_s=1, seed=0)


def test_start_in_collision_is_recorded_at_time_zero() -> None:
    r = simulate(WALL_X2, Scripted(0.5), Pose2D(1.9, 0, 0), duration_s=2, seed=0, lidar=LidarParams(sigma_m=0))
    assert r.collided and r.collision_t_s == 0.0 and r.n_steps == 1
