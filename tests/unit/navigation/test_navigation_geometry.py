"""The navigation layer's pure geometry and parameters, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.navigation import geometry as g
from contourfollow.navigation.navigator import behaviour_shares
from contourfollow.navigation.params import NavigatorParams


@pytest.mark.parametrize("across", [0.0, 0.1, 0.2, 0.29])
def test_corridor_free_is_where_the_disc_first_touches_a_point(across: float) -> None:
    pts = np.array([[3.0, across], [1.0, 2.0]])  # the second point is outside the corridor
    free = g.corridor_free_m(pts, 0.0, 0.3, 8.0)
    assert free == pytest.approx(3.0 - math.sqrt(0.3**2 - across**2), abs=1e-6)


def test_corridor_free_along_a_bearing_is_the_same_problem_rotated() -> None:
    rot = math.radians(40.0)
    pts = np.array([[3.0 * math.cos(rot), 3.0 * math.sin(rot)]])
    assert g.corridor_free_m(pts, rot, 0.3, 8.0) == pytest.approx(2.7, abs=1e-6)
    assert g.corridor_free_m(pts, 0.0, 0.3, 8.0) == 8.0  # nothing in the corridor straight ahead
    assert g.corridor_free_m(np.zeros((0, 2)), 0.0, 0.3, 5.5) == 5.5
    assert g.corridor_free_m(np.array([[-1.0, 0.0]]), 0.0, 0.3, 8.0) == 8.0  # behind the disc


def test_line_distance_is_the_distance_to_the_segment() -> None:
    a, b = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    assert g.line_distance_m(np.array([2.0, -1.5]), a, b) == pytest.approx(1.5)
    assert g.line_distance_m(np.array([7.0, 4.0]), a, b) == pytest.approx(5.0)  # beyond the end: to b
    assert g.line_distance_m(np.array([1.0, 1.0]), a, a) == pytest.approx(math.sqrt(2.0))


@pytest.mark.parametrize("open_side, expected", [("right", "left"), ("left", "right")])
def test_the_side_kept_is_the_one_that_turns_towards_the_open_end(open_side: str, expected: str) -> None:
    y = np.linspace(-1.0, 3.0, 81) if open_side == "right" else np.linspace(-3.0, 1.0, 81)
    wall = np.column_stack((np.full(y.size, 1.0), y))
    assert g.side_towards_goal(wall, 0.0, 0.3, 1.5, 8.0) == expected


def test_in_view_follows_the_field_of_view() -> None:
    beams = np.radians(np.arange(-90.0, 91.0))
    assert g.in_view(math.radians(80.0), beams, math.radians(5.0))
    assert not g.in_view(math.radians(88.0), beams, math.radians(5.0))
    assert not g.in_view(math.radians(180.0), beams, 0.0)


def test_behaviour_shares_count_the_steps() -> None:
    shares = behaviour_shares(np.array([0, 0, 0, 1, 1, 3], np.int8))
    assert shares == pytest.approx({"go_to_goal": 0.5, "follow": 1 / 3, "reached": 0.0, "unreachable": 1 / 6})
    assert sum(shares.values()) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"strategy": "bug1"}, "strategy"),
        ({"side": "middle"}, "side"),
        ({"goal_tolerance_m": 0.0}, "goal_tolerance_m"),
        ({"loop_tolerance_m": float("nan")}, "loop_tolerance_m"),
        ({"loop_drift_frac": -0.1}, "loop_drift_frac"),
    ],
)
def test_navigator_params_name_the_bad_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(InputError, match=field):
        NavigatorParams(**kwargs)  # type: ignore[arg-type]
