"""Watchdog: stale or frozen scans stop the robot (STOP = (0, 0), Mode.STOPPED with a reason); valid scans resume."""

from __future__ import annotations

import math

import numpy as np
from helpers_wall import make_scan, scan_of_lines, unicycle

from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import preset
from contourfollow.types import Command, Mode, Pose2D, Status

DEG = math.pi / 180.0
ANG181 = -math.pi / 2 + DEG * np.arange(181)
WALL = [(0.0, 1.0, 0.0)]
PARAMS = preset("default").with_overrides(v_mps=0.2, d_des_m=0.5, side="right")  # scan_timeout 0.5 s, 5 frozen
DT = 0.1


class Loop:
    """A follower driving an exact unicycle along the wall y = 0; scans can be replaced on demand."""

    def __init__(self, start: Pose2D = Pose2D(0.0, 0.5, 0.0)) -> None:
        self.f = ContourFollower(PARAMS)
        self.pose = start
        self.t = 0.0

    def step(
        self, ranges: np.ndarray | None = None, stamp: float | None = None, pose: Pose2D | None = None
    ) -> tuple[Command, Status]:
        if pose is not None:
            self.pose = pose
        r = scan_of_lines(self.pose, WALL, ANG181) if ranges is None else ranges
        cmd, st = self.f.step(make_scan(r, -math.pi / 2, DEG, self.t if stamp is None else stamp), self.pose, self.t)
        for _ in range(10):
            self.pose = unicycle(self.pose, cmd.v_mps, cmd.omega_radps, DT / 10)
        self.t = round(self.t + DT, 9)
        return cmd, st


def _following(loop: Loop, steps: int = 10) -> None:
    for _ in range(steps):
        cmd, st = loop.step()
        assert st.mode is Mode.WALL_FOLLOWING and cmd.v_mps == PARAMS.v_mps


def test_stale_scans_stop_after_the_timeout_and_following_resumes() -> None:
    loop = Loop()
    _following(loop)
    t_last_valid = loop.t - DT
    nan = np.full(181, np.nan)
    stopped_at = None
    for _ in range(12):
        cmd, st = loop.step(nan)
        if loop.t - DT - t_last_valid <= PARAMS.scan_timeout_s + 1e-9:
            assert st.mode is not Mode.STOPPED, f"stopped {loop.t - DT - t_last_valid:.2f} s after the last scan"
        else:
            assert (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0)
            assert st.mode is Mode.STOPPED
            assert "no usable scan" in st.switch_reason
            stopped_at = stopped_at or loop.t - DT
    assert stopped_at is not None and stopped_at - t_last_valid <= PARAMS.scan_timeout_s + DT + 1e-9
    # valid scans again: following resumes
    cmd, st = loop.step()
    assert st.mode is Mode.WALL_FOLLOWING and cmd.v_mps == PARAMS.v_mps
    assert st.estimate is not None and abs(st.estimate.d_err_m) < 0.01
    _following(loop)


def test_a_first_scan_with_no_return_stops() -> None:
    f = ContourFollower(PARAMS)
    cmd, st = f.step(make_scan(np.full(181, np.nan), -math.pi / 2, DEG), Pose2D(0, 0.5, 0), 0.0)
    assert (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0) and st.mode is Mode.STOPPED


def test_all_inf_scans_while_circling_are_neither_stale_nor_frozen() -> None:
    """REP-117: +inf means 'nothing within range', a valid reading; the robot drives on looking for a wall.

    With the wall gone the robot performs the circle (it turns), and an empty scan is the same on every step:
    identical all-inf scans with advancing stamps say nothing about a frozen scanner.
    """
    loop = Loop()
    _following(loop, 3)
    for _ in range(10):
        cmd, st = loop.step(np.full(181, np.inf))
        assert st.mode is not Mode.STOPPED
        assert cmd.v_mps > 0.0


def test_same_stamp_repeated_stops_and_resumes() -> None:
    # start 0.1 m too far so that the robot turns and every scan differs: only the stamp repeats
    loop = Loop(Pose2D(0.0, 0.6, 0.0))
    _following(loop)
    stamp = 123.4
    modes = []
    for _ in range(PARAMS.frozen_scan_count + 2):
        cmd, st = loop.step(stamp=stamp)  # fresh geometry, but the driver repeats one stamp
        modes.append(st.mode)
    n = PARAMS.frozen_scan_count
    assert all(m is Mode.WALL_FOLLOWING for m in modes[: n - 1]), [m.name for m in modes]
    assert all(m is Mode.STOPPED for m in modes[n - 1 :]), [m.name for m in modes]
    assert (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0)
    assert "scanner frozen" in st.switch_reason
    cmd, st = loop.step()  # new stamps
    assert st.mode is Mode.WALL_FOLLOWING and cmd.v_mps == PARAMS.v_mps


def test_one_duplicated_stamp_after_a_straight_drive_does_not_stop() -> None:
    """Only ``frozen_scan_count`` consecutive equal stamps mean a frozen scanner; two are a duplicated message.

    On an ideal straight wall, driving straight gives identical ranges on every step (legitimate, not frozen);
    that run of identical ranges must not count towards the equal-stamp limit.
    """
    loop = Loop()
    _following(loop, 10)  # 10 identical (noise-free) scans with advancing stamps
    stamp = loop.t
    _, st = loop.step(stamp=stamp)
    _, st = loop.step(stamp=stamp)  # one duplicate
    assert st.mode is Mode.WALL_FOLLOWING, f"{st.mode.name}: {st.switch_reason}"


def test_same_ranges_while_turning_stop() -> None:
    loop = Loop()
    _following(loop)
    frozen = scan_of_lines(loop.pose, WALL, ANG181)
    pose = loop.pose
    modes = []
    for k in range(PARAMS.frozen_scan_count + 2):
        # odometry says the robot turns by 3 deg per step; the scanner keeps sending the same ranges
        cmd, st = loop.step(frozen, pose=Pose2D(pose.x_m, pose.y_m, pose.theta_rad + 3 * DEG * (k + 1)))
        modes.append(st.mode)
    assert modes[-1] is Mode.STOPPED and "scanner frozen" in st.switch_reason, [m.name for m in modes]
    assert (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0)
    assert modes.count(Mode.STOPPED) >= 2
    cmd, st = loop.step(pose=Pose2D(pose.x_m, pose.y_m, 0.0))
    assert st.mode is Mode.WALL_FOLLOWING and cmd.v_mps == PARAMS.v_mps


def test_same_ranges_driving_straight_unstamped_is_not_frozen() -> None:
    """Along an ideal straight wall, identical unstamped scans are legitimate when the robot does not turn."""
    loop = Loop()
    _following(loop)
    r = scan_of_lines(loop.pose, WALL, ANG181)
    for _ in range(3 * PARAMS.frozen_scan_count):
        cmd, st = loop.step(r, stamp=0.0, pose=Pose2D(loop.pose.x_m, 0.5, 0.0))
        assert st.mode is Mode.WALL_FOLLOWING


def test_non_finite_odometry_stops() -> None:
    loop = Loop()
    _following(loop, 3)
    cmd, st = loop.step(pose=Pose2D(math.nan, 0.5, 0.0))
    assert (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0)
    assert st.mode is Mode.STOPPED and "odometry" in st.switch_reason
