"""Gaps the guard zone cannot pass through are wall (perception.close_gaps): a dotted wall is followed like a solid
one, a doorway stays open."""

from __future__ import annotations

import math

import numpy as np

from contourfollow.controller import perception
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams
from contourfollow.sim.lidar import LidarParams
from contourfollow.sim.simulator import simulate
from contourfollow.sim.world import world_from_dict
from contourfollow.types import Mode, Pose2D, Scan

INC = math.radians(1.0)
WIDTH = 2.0 * FollowerParams().guard.d_lat_m  # 0.56 m


def _scan_of_posts(x_posts: np.ndarray, y_m: float, half_width_m: float) -> Scan:
    """181 x 1 deg scan from the origin (beam 0 to the right) of square posts centred on (x, y_m); inf elsewhere."""
    a = -math.pi / 2 + INC * np.arange(181)
    r = np.full(181, np.inf)
    for x in x_posts:
        # the post's near face y = y_m + half (y_m < 0: the face towards the robot is y_m + half)
        face = y_m + half_width_m
        with np.errstate(divide="ignore", invalid="ignore"):
            t = face / np.sin(a)
            hit = (t > 0) & (np.abs(t * np.cos(a) - x) <= half_width_m)
        r = np.where(hit & (t < r), t, r)
    return Scan(r, -math.pi / 2, INC, 0.02, 8.0)


def test_a_dotted_wall_reads_as_the_line_through_its_posts() -> None:
    posts = np.arange(-3.0, 3.01, 0.3)  # 0.04 m posts every 0.3 m, 0.4 m to the right: most beams pass between
    scan = _scan_of_posts(posts, -0.42, 0.02)
    closed = perception.close_gaps_of(scan, Pose2D(0, 0, 0), WIDTH)
    a = -math.pi / 2 + INC * np.arange(181)
    side = np.abs(np.degrees(a) + 90.0) <= 35.0  # beams within 35 deg of the perpendicular (further on, a post
    # spans fewer than the three beams an edge needs, and beams 1 deg apart skip whole posts at the grazing angle)
    line = 0.4 / np.abs(np.sin(a[side]))
    assert np.isinf(scan.ranges_m[side]).mean() > 0.5
    assert np.isfinite(closed.ranges_m[side]).all()
    assert np.max(np.abs(closed.ranges_m[side] - line) / line) < 1e-9
    # a return nearer than the chord is kept
    near = scan.ranges_m.copy()
    near[5] = 0.3
    assert perception.close_gaps_of(Scan(near, -math.pi / 2, INC, 0.02, 8.0), Pose2D(0, 0, 0), WIDTH).ranges_m[5] == 0.3


def test_a_false_echo_is_no_edge_of_a_gap() -> None:
    # a solid wall 0.4 m to the right; false short echoes (spikes) on single beams
    a = -math.pi / 2 + INC * np.arange(181)
    with np.errstate(divide="ignore"):
        wall = np.where(a < -0.2, -0.4 / np.sin(a), np.inf)
    spiky = wall.copy()
    spiky[[10, 20, 40, 60]] = [0.15, 0.3, 0.2, 0.5]
    closed = perception.close_gaps_of(Scan(spiky, -math.pi / 2, INC, 0.02, 8.0), Pose2D(0, 0, 0), WIDTH).ranges_m
    # without the rule the chord from each spike to the wall two beams on pulled the beam after it in
    assert np.array_equal(closed, spiky)
    # a gap beside a spike is still closed from the wall's own returns
    spiky[30:34] = np.inf
    closed = perception.close_gaps_of(Scan(spiky, -math.pi / 2, INC, 0.02, 8.0), Pose2D(0, 0, 0), WIDTH).ranges_m
    assert np.allclose(closed[30:34], wall[30:34], rtol=1e-9)
    spiky[34] = 0.25  # the gap's far edge a spike: the wall's next return closes it
    closed = perception.close_gaps_of(Scan(spiky, -math.pi / 2, INC, 0.02, 8.0), Pose2D(0, 0, 0), WIDTH).ranges_m
    assert np.allclose(closed[30:34], wall[30:34], rtol=1e-9) and closed[34] == 0.25


def test_a_doorway_wider_than_the_guard_zone_stays_open() -> None:
    # a wall 0.4 m to the right with a 0.8 m doorway from x = 0.5 to 1.3 (a far wall 3 m behind it)
    a = -math.pi / 2 + INC * np.arange(181)
    with np.errstate(divide="ignore"):
        t = -0.4 / np.sin(a)
    x = t * np.cos(a)
    r = np.where((t > 0) & ((x < 0.5) | (x > 1.3)), t, np.inf)
    scan = Scan(r, -math.pi / 2, INC, 0.02, 8.0)
    out = perception.close_gaps_of(scan, Pose2D(0, 0, 0), WIDTH).ranges_m
    assert np.array_equal(out, r)
    # the same opening 0.5 m wide is closed
    r2 = np.where((t > 0) & ((x < 0.5) | (x > 1.0)), t, np.inf)
    out2 = perception.close_gaps_of(Scan(r2, -math.pi / 2, INC, 0.02, 8.0), Pose2D(0, 0, 0), WIDTH).ranges_m
    gap = (t > 0) & (x >= 0.5) & (x <= 1.0)
    assert gap.sum() >= 5 and np.allclose(out2[gap], t[gap], rtol=1e-9)


def _post_wall_run(controller: object, spacing_m: float) -> object:
    """30 s beside a row of 0.04 m posts (faces on y = 0), with a 270 deg scanner: a 180 deg one does not see the
    post behind a gap that lies at its edge, beside the robot, and no closing can close what it does not see."""
    posts = [
        {"type": "polygon", "points": [[x - 0.02, -0.04], [x + 0.02, -0.04], [x + 0.02, 0.0], [x - 0.02, 0.0]]}
        for x in np.arange(-2.0, 14.0, spacing_m)
    ]
    world = world_from_dict({"obstacles": posts}, "posts")
    lidar = LidarParams(n_beams=271, angle_min_rad=-0.75 * math.pi, angle_increment_rad=INC)
    return simulate(world, controller, Pose2D(0.0, 0.4, 0.0), duration_s=30.0, seed=2, lidar=lidar)


def test_the_follower_follows_a_row_of_posts_like_a_wall() -> None:
    params = FollowerParams(d_des_m=0.4, v_mps=0.3, side="right")
    r = _post_wall_run(ContourFollower(params), 0.3)
    assert not r.collided
    settled = r.t_s >= 5.0
    y = r.pose_true[settled, 1]
    assert np.abs(y - 0.4).max() < 0.05  # 0.4 m off the line of the posts' faces
    assert r.pose_true[-1, 0] > 8.0  # 30 s at 0.3 m/s: along the row, not round each post
    assert np.mean(r.mode[settled] == int(Mode.WALL_FOLLOWING)) > 0.95


def test_posts_farther_apart_than_the_guard_zone_are_objects() -> None:
    params = FollowerParams(d_des_m=0.4, v_mps=0.3, side="right")
    r = _post_wall_run(ContourFollower(params), 1.0)  # 0.96 m gaps: the robot goes round the first post
    assert not r.collided
    assert np.mean(r.mode[r.t_s >= 5.0] == int(Mode.WALL_FOLLOWING)) < 0.9
