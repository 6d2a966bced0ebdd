"""`navigate` end to end in the closed-room scenario: a goal round the boxes is reached, a goal inside the closed
room is declared unreachable within twice the room's perimeter of following; auto goals keep their distance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.scenarios import load
from contourfollow.scenarios.navigate import AUTO_GOAL_MIN_PATH_M, auto_goal, navigate
from contourfollow.sim.geodesic import FreeSpace

ROOM_PERIMETER_M = 2 * (4.0 + 3.0)  # the closed room of closed-room.yaml


@pytest.mark.parametrize("strategy", ["tangent", "bug2"])
def test_a_goal_inside_the_closed_room_is_declared_unreachable(strategy: str) -> None:
    out = navigate(load("closed-room"), 0, goal=(8.0, 5.0), strategy=strategy)
    m = out.metrics
    assert m["outcome"] == "unreachable" and m["unreachable_declared"] and not m["reached"]
    assert m["collisions"] == 0
    assert ROOM_PERIMETER_M * 0.8 <= m["followed_m"] <= 2.0 * ROOM_PERIMETER_M
    assert 1 <= m["hits"] <= 2  # Bug2 may leave where the m-line meets the far side, and meet the room again
    assert m["events"][-1]["kind"] == "unreachable"


@pytest.mark.parametrize("strategy", ["tangent", "bug2"])
def test_a_goal_behind_the_room_is_reached_near_the_shortest_path(strategy: str) -> None:
    out = navigate(load("closed-room"), 1, goal=(14.0, 5.0), strategy=strategy)
    m = out.metrics
    assert m["outcome"] == "reached" and m["collisions"] == 0
    assert m["final_goal_error_m"]["odom"] <= 0.25
    assert m["final_goal_error_m"]["true"] <= 1.0  # the odometry drifts (2 % and 5 % noise)
    assert 12.0 <= m["shortest_path_m"] <= 14.0  # 12.5 m straight, round the room's corner
    assert 1.0 <= m["path_over_shortest"] <= 1.4
    assert m["behaviour_shares"]["follow"] > 0.1 and m["hits"] >= 1
    # the run ended at the goal, not at the time budget
    assert m["time_s"] < out.setup.duration_s
    assert out.behaviours.size == out.result.n_steps and out.behaviours[-1] == 2


def test_auto_goals_are_far_enough_by_path_and_clear_of_walls() -> None:
    sc = load("closed-room")
    env = __import__("contourfollow.scenarios.runner", fromlist=["build_env"]).build_env(sc)
    start = sc.start
    assert start is not None
    fs = FreeSpace.of(env)
    d = fs.distances_m((start.x_m, start.y_m), 0.3)
    goals = {auto_goal(env, start, 0.4, seed) for seed in range(5)}
    assert len(goals) >= 4  # the seed draws
    for goal in goals:
        assert d[fs.index_of(goal)] >= AUTO_GOAL_MIN_PATH_M - 1e-9
        assert float(env.clearance(np.array([goal]))[0]) >= 0.5 - 1e-9
    assert auto_goal(env, start, 0.4, 3) == auto_goal(env, start, 0.4, 3)


def test_shortest_path_round_a_wall_matches_the_tangent_construction() -> None:
    from contourfollow.sim.geodesic import shortest_path_m
    from contourfollow.sim.world import Segment, build_world

    env = build_world([Segment((0.0, -3.0), (0.0, 3.0))])
    r = 0.3
    got = shortest_path_m(env, (-1.0, 0.0), (1.0, 0.0), r)
    # two tangents from (+-1, 0) to the circle of radius r about the wall's end (0, 3), and the arc between them
    dist = math.hypot(1.0, 3.0)
    tangent = math.sqrt(dist**2 - r**2)
    arc = r * (math.pi - 2 * (math.atan2(3.0, 1.0) + math.asin(r / dist) - math.pi / 2) - math.pi + math.pi)
    exact = 2 * tangent + max(0.0, arc)
    assert got == pytest.approx(exact, rel=0.06)
