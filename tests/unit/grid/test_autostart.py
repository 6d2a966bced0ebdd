"""auto_start: reproducible, valid starts beside a wall; check_start for explicit starts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gridmaps import shared_map

from contourfollow.errors import InputError
from contourfollow.sim.autostart import auto_start, auto_starts, check_start
from contourfollow.sim.grid import OccupancyGrid, load_map, shipped_map
from contourfollow.types import Pose2D


def assert_valid(env, pose: Pose2D, d_des: float, side: str, radius: float = 0.25, tol: float = 0.05) -> None:
    xy = np.array([[pose.x_m, pose.y_m]])
    sign = 1 if side == "right" else -1
    assert env.is_free(xy, radius + 0.05)[0]
    assert env.clearance(xy)[0] == pytest.approx(d_des, abs=tol)
    wall = env.side_distance(pose.as_array()[None, :], np.array([sign]), 3.0)[0]
    assert wall == pytest.approx(d_des, abs=tol)  # the wall is on the requested side at d_des
    # The beam perpendicular to the heading on that side hits the wall at about d_des.
    beam = env.cast(xy, np.array([[pose.theta_rad - sign * math.pi / 2]]), 3.0)[0, 0]
    assert beam == pytest.approx(d_des, abs=3 * tol)


@pytest.mark.parametrize("side", ["right", "left"])
def test_auto_start_on_willow_is_reproducible_and_valid(side: str) -> None:
    grid = load_map(shipped_map("willow"))
    a = auto_start(grid, np.random.default_rng(42), 0.5, side)
    b = auto_start(grid, np.random.default_rng(42), 0.5, side)
    c = auto_start(grid, np.random.default_rng(43), 0.5, side)
    assert a == b and a != c
    for pose in (a, c):
        assert_valid(grid, pose, 0.5, side)


def test_auto_starts_for_a_batch_are_distinct_and_valid() -> None:
    grid = load_map(shipped_map("willow"))
    poses = auto_starts(grid, np.random.default_rng(7), 50, 0.4, "right")
    assert len(poses) == 50 and len({(p.x_m, p.y_m) for p in poses}) == 50
    for pose in poses:
        assert_valid(grid, pose, 0.4, "right")
    assert poses[0] == auto_start(grid, np.random.default_rng(7), 0.4, "right")  # the first is auto_start's
    spread = np.ptp(np.array([[p.x_m, p.y_m] for p in poses]), axis=0)
    assert spread.min() > 10.0  # drawn over the building, not bunched in one corridor
    with pytest.raises(InputError, match="count of auto_starts"):
        auto_starts(grid, np.random.default_rng(7), 0, 0.4, "right")


def test_auto_start_on_aces() -> None:
    grid = load_map(shared_map("aces", "aces.yaml"))
    pose = auto_start(grid, np.random.default_rng(0), 0.4, "left", robot_radius_m=0.2)
    assert_valid(grid, pose, 0.4, "left", radius=0.2)


def test_auto_start_prefers_the_big_room_over_a_speck() -> None:
    occ = np.ones((60, 80), dtype=bool)
    occ[5:55, 5:50] = False  # a 4.5 m x 5 m room
    occ[20:32, 60:72] = False  # a closed 1.2 m x 1.2 m cupboard: free, but cut off
    grid = OccupancyGrid(occ, 0.1)
    for seed in range(10):
        pose = auto_start(grid, np.random.default_rng(seed), 0.5, "right")
        assert pose.x_m < 5.0
        assert_valid(grid, pose, 0.5, "right")


def test_auto_start_avoids_a_closet_it_could_only_leave_through_a_narrow_gap() -> None:
    # a 4.5 m x 5 m room and, through a 0.7 m slot (wide enough for the 0.25 m robot, not for a contour at 0.5 m),
    # a 2 m x 1.5 m closet
    occ = np.ones((60, 90), dtype=bool)
    occ[5:55, 5:50] = False
    occ[20:35, 56:76] = False
    occ[24:31, 50:56] = False  # the slot, 0.7 m wide: 0.35 m of clearance at its middle
    grid = OccupancyGrid(occ, 0.1)
    xy = grid.cell_centres().reshape(-1, 2)
    closet = (xy[:, 0] > 5.6) & (np.abs(grid.clearance(xy) - 0.5) <= 0.05)
    assert closet.sum() > 20  # the closet has poses at d_des from a wall, reachable by the robot
    xs = [auto_start(grid, np.random.default_rng(seed), 0.5, "right").x_m for seed in range(40)]
    assert max(xs) < 5.0


def test_auto_start_heading_follows_a_straight_wall() -> None:
    occ = np.zeros((40, 200), dtype=bool)
    occ[:10, :] = True  # a floor-wide wall below y = 1.0 m, free above (the map edges are walls too)
    grid = OccupancyGrid(occ, 0.05)
    pose = auto_start(grid, np.random.default_rng(1), 0.5, "right", robot_radius_m=0.2)
    assert_valid(grid, pose, 0.5, "right", radius=0.2)


def test_auto_start_on_a_segment_world() -> None:
    from contourfollow.sim.world import build_world, rectangle

    world = build_world([rectangle((0.0, 0.0), (8.0, 6.0)), rectangle((1.0, 0.0), (1.0, 1.0), solid=True)])
    pose = auto_start(world, np.random.default_rng(5), 0.6, "left")
    assert_valid(world, pose, 0.6, "left", tol=0.04)
    assert auto_start(world, np.random.default_rng(5), 0.6, "left") == pose
    for seed in range(5):  # inside the outer wall, never outside it
        p = auto_start(world, np.random.default_rng(seed), 0.6, "right")
        assert abs(p.x_m) < 4.0 and abs(p.y_m) < 3.0
    ring = build_world([rectangle((0.0, 0.0), (1.0, 1.0), solid=True)])  # an object in open space
    p = auto_start(ring, np.random.default_rng(0), 0.5, "right")
    assert_valid(ring, p, 0.5, "right", tol=0.04)


def test_auto_start_rejects_impossible_requests() -> None:
    grid = OccupancyGrid(np.zeros((10, 10), dtype=bool), 0.1)  # 1 m x 1 m: no room for 0.8 m from a wall
    with pytest.raises(InputError, match="no free pose|no free space"):
        auto_start(grid, np.random.default_rng(0), 0.8, "right")
    with pytest.raises(InputError, match="d_des_m of auto_start must be >="):
        auto_start(grid, np.random.default_rng(0), 0.2, "right", robot_radius_m=0.25)
    with pytest.raises(InputError, match="side must be"):
        auto_start(grid, np.random.default_rng(0), 0.4, "up")


def test_check_start() -> None:
    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 15] = True
    grid = OccupancyGrid(occ, 0.1)
    check_start(grid, Pose2D(1.0, 1.0, 0.0), 0.25)
    with pytest.raises(InputError, match=r"start pose \(1.400, 1.000\) is inside an obstacle or closer than 0.25 m"):
        check_start(grid, Pose2D(1.4, 1.0, 0.0), 0.25)
    with pytest.raises(InputError, match="inside an obstacle"):
        check_start(grid, Pose2D(1.55, 1.0, 0.0), 0.25)
