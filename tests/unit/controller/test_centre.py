"""Corridor centre: the wall fit of each side, the held half width and the centre follower in a closed loop.

The loop is the test's own: a unicycle that applies the command exactly at a 0.1 s control period and a 181-beam
1 degree scanner ray-cast in closed form onto wall segments. The corridor runs along +x between y = 0 (right) and
y = 2 (left); openings are gaps in the segments.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from contourfollow import ContourFollower, InputError, Pose2D, Scan, Side
from contourfollow.controller.centre import CentreFollower, CorridorWidth, SideWall, follower_for, side_wall
from contourfollow.controller.params import CentreParams, FollowerParams, preset
from contourfollow.navigation.navigator import Navigator
from contourfollow.navigation.params import NavigatorParams

DT = 0.1
ANGLES = np.radians(np.arange(-90.0, 90.5, 1.0))
WIDTH = 2.0
CENTRE = dataclasses.replace(preset("default"), side="centre", d_des_m=0.5, v_mps=0.3)

Segment = tuple[float, float, float, float]


def corridor(openings_right: tuple[tuple[float, float], ...] = (), length_m: float = 60.0) -> list[Segment]:
    """The two walls as segments, the right one with gaps at ``openings_right`` (x ranges)."""
    left = [(-5.0, WIDTH, length_m, WIDTH)]
    right, x0 = [], -5.0
    for a, b in openings_right:
        right.append((x0, 0.0, a, 0.0))
        x0 = b
    right.append((x0, 0.0, length_m, 0.0))
    return left + right


def cast(pose: Pose2D, segments: list[Segment]) -> np.ndarray:
    """Ranges from the robot at ``pose`` onto ``segments`` (inf where a beam meets none within 8 m)."""
    phi = pose.theta_rad + ANGLES
    ux, uy = np.cos(phi), np.sin(phi)
    best = np.full(ANGLES.size, np.inf)
    for x0, y0, x1, y1 in segments:
        ex, ey = x1 - x0, y1 - y0
        den = ux * ey - uy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((x0 - pose.x_m) * ey - (y0 - pose.y_m) * ex) / den
            s = ((x0 - pose.x_m) * uy - (y0 - pose.y_m) * ux) / den
        ok = np.isfinite(t) & (t > 0) & (s >= 0) & (s <= 1)
        best = np.where(ok & (t < best), t, best)
    best[best > 8.0] = np.inf
    return best


def drive(
    follower: CentreFollower, segments: list[Segment], start: Pose2D, duration_s: float
) -> tuple[np.ndarray, list[Side], list[str]]:
    """Closed loop; returns the true poses (n, 3), the followed side and the notes of each step."""
    x, y, th = start.x_m, start.y_m, start.theta_rad
    poses, sides, notes = [], [], []
    for i in range(int(round(duration_s / DT))):
        pose = Pose2D(x, y, th)
        scan = Scan(cast(pose, segments), -math.pi / 2, math.radians(1.0), 0.02, 8.0, stamp_s=i * DT)
        cmd, status = follower.step(scan, pose, i * DT)
        poses.append((x, y, th))
        sides.append(status.side)
        notes.extend(status.notes)
        for _ in range(10):  # exact unicycle motion over the period
            x += cmd.v_mps * math.cos(th) * DT / 10
            y += cmd.v_mps * math.sin(th) * DT / 10
            th += cmd.omega_radps * DT / 10
    return np.array(poses), sides, notes


def window_points(d_m: float, tilt_rad: float, sign: int) -> tuple[np.ndarray, np.ndarray]:
    """Robot-frame end-points of the beams on side ``sign`` onto a wall ``d_m`` away, turned ``tilt_rad``."""
    n = (math.sin(tilt_rad), -math.cos(tilt_rad)) if sign > 0 else (-math.sin(tilt_rad), math.cos(tilt_rad))
    phi = ANGLES
    den = n[0] * np.cos(phi) + n[1] * np.sin(phi)
    hit = den > 1e-6
    r = np.full(phi.size, np.nan)
    r[hit] = d_m / den[hit]
    return np.column_stack((r * np.cos(phi), r * np.sin(phi))), phi


def test_side_wall_fits_the_line_through_spikes() -> None:
    rng = np.random.default_rng(3)
    pts, ang = window_points(0.9, math.radians(8.0), +1)
    pts = pts + rng.normal(0.0, 0.005, pts.shape)
    spikes = np.flatnonzero(np.abs(ang + math.pi / 2) < math.radians(20))[::8]  # 5 false short echoes
    pts[spikes] *= 0.4
    w = side_wall(pts, ang, +1, CentreParams())
    assert w.seen
    assert abs(w.distance_m - 0.9) < 0.005
    assert abs(w.angle_rad - math.radians(8.0)) < math.radians(0.5)
    # the left wall, 1.3 m away, parallel
    pts_l, _ = window_points(1.3, 0.0, -1)
    w_l = side_wall(pts_l, ang, -1, CentreParams())
    assert w_l.seen and abs(w_l.distance_m - 1.3) < 1e-9 and abs(w_l.angle_rad) < 1e-9


def test_side_wall_is_unseen_through_a_door_and_across_a_turn() -> None:
    pts, ang = window_points(0.9, 0.0, +1)
    door = (ang > -math.pi / 2 - math.radians(5)) & (ang < -math.pi / 2 + math.radians(20))  # 25 of 41 beams
    open_pts = pts.copy()
    open_pts[door] = np.nan
    w = side_wall(open_pts, ang, +1, CentreParams())
    assert not w.seen and w.share < 0.6
    turned, _ = window_points(0.9, math.radians(50.0), +1)  # turning at a corner: the wall 50 degrees off
    assert not side_wall(turned, ang, +1, CentreParams()).seen


def test_corridor_width_takes_a_jump_only_after_the_settle_travel() -> None:
    p = CentreParams()
    w = CorridorWidth(p, DT, lo_m=0.3, initial_m=0.5)
    assert w.update(SideWall(1.0, 0.0, 1.0, True), SideWall(1.0, 0.0, 1.0, True), 0.03) == 1.0
    far = SideWall(2.0, 0.0, 1.0, True)  # a junction: the left "wall" 2 m away, the half width would be 1.5
    held = [w.update(SideWall(1.0, 0.0, 1.0, True), far, 0.1) for _ in range(19)]
    assert held == [1.0] * 19  # 1.9 m of travel: held
    after = [w.update(SideWall(1.0, 0.0, 1.0, True), far, 0.1) for _ in range(60)]
    assert after[0] > 1.0 and abs(after[-1] - 1.5) < 0.01  # seen over 2 m: taken, low-passed
    # one side unseen, or the two lines not parallel: nothing changes
    assert w.update(SideWall(0.5, 0.0, 1.0, True), SideWall(math.nan, math.nan, 0.0, False), 0.1) == after[-1]
    assert w.update(SideWall(0.5, 0.0, 1.0, True), SideWall(0.5, 0.3, 1.0, True), 0.1) == after[-1]


def test_centre_follower_holds_the_middle_from_off_centre() -> None:
    # measured when written: |y - 1| at the end 0.2 mm, p95 over the last 25 s 0.5 mm
    poses, sides, _ = drive(CentreFollower(CENTRE), corridor(), Pose2D(0.0, 0.6, 0.0), 40.0)
    offset = np.abs(poses[:, 1] - WIDTH / 2)
    assert offset[0] == pytest.approx(0.4)
    assert np.percentile(offset[150:], 95) < 0.005
    assert offset[-1] < 0.005
    assert set(sides) == {Side.RIGHT}
    assert poses[-1, 0] > 10.0  # it kept moving at the asked-for speed


def test_centre_follower_hands_over_at_a_door_on_the_followed_side() -> None:
    # a 1.2 m door on the right at x = 6; measured when written: the left wall taken at x = 5.6, |y - 1| <= 3 mm
    follower = CentreFollower(CENTRE)
    poses, sides, notes = drive(follower, corridor(((6.0, 7.2),)), Pose2D(0.0, 1.0, 0.0), 45.0)
    first_left = sides.index(Side.LEFT)
    assert 4.5 < poses[first_left, 0] < 6.0  # before the robot is beside the door
    assert sides[-1] is Side.LEFT
    assert any("right wall opened" in n for n in notes)
    offset = np.abs(poses[:, 1] - WIDTH / 2)
    assert offset.max() < 0.02
    assert follower.half_width_m == pytest.approx(WIDTH / 2, abs=0.005)


def test_the_classes_for_the_sides() -> None:
    with pytest.raises(InputError, match="CentreFollower"):
        ContourFollower(CENTRE)
    with pytest.raises(InputError, match="side 'centre'"):
        CentreFollower(preset("default"))
    assert type(follower_for(CENTRE)) is CentreFollower
    assert type(follower_for(preset("default"))) is ContourFollower
    with pytest.raises(InputError, match="'centre'"):
        FollowerParams(side="middle")
    nav = Navigator((5.0, 0.0), CENTRE, NavigatorParams(side="centre"))
    assert {type(f) for f in nav._followers.values()} == {CentreFollower}
    assert nav._followers["left"].first_side is Side.LEFT
