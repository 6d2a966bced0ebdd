"""Segment worlds: shapes, YAML building, clearance, side distance, is_free."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.sim.environment import Environment
from contourfollow.sim.world import (
    Arc,
    Circle,
    Polygon,
    Polyline,
    Segment,
    SegmentWorld,
    build_world,
    rectangle,
    world_from_dict,
)


def test_circle_chords_respect_sagitta_tolerance() -> None:
    c = Circle((1.0, 2.0), 3.0)
    segs = c.to_segments(0.002)
    mid = 0.5 * (segs[:, :2] + segs[:, 2:])
    sag = 3.0 - np.hypot(mid[:, 0] - 1.0, mid[:, 1] - 2.0)
    assert sag.max() <= 0.002 + 1e-12
    assert sag.max() > 0.0015  # not needlessly fine
    ends = np.hypot(segs[:, 0] - 1.0, segs[:, 1] - 2.0)
    np.testing.assert_allclose(ends, 3.0, atol=1e-12)


def test_arc_spans_its_angles() -> None:
    a = Arc((0.0, 0.0), 1.0, 0.0, math.pi / 2)
    s = a.to_segments()
    np.testing.assert_allclose(s[0, :2], [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(s[-1, 2:], [0.0, 1.0], atol=1e-12)


def test_world_from_dict_all_types() -> None:
    w = world_from_dict(
        {
            "obstacles": [
                {"type": "polygon", "points": [[0, 0], [10, 0], [10, 10], [0, 10]]},
                {"type": "circle", "center": [5, 5], "radius": 1.0, "solid": True},
                {"type": "segment", "points": [[1, 1], [2, 1]]},
                {"type": "polyline", "points": [[1, 8], [2, 8], [2, 9]]},
                {"type": "arc", "center": [8, 8], "radius": 0.5, "start_deg": 0, "end_deg": 90},
                {"type": "rectangle", "center": [8, 2], "size": [1, 0.5], "yaw_deg": 90},
            ]
        },
        "test.yaml",
    )
    assert isinstance(w, Environment)
    assert set(np.unique(w.obstacle_id)) == set(range(6))
    assert w.bounds() == pytest.approx((0.0, 0.0, 10.0, 10.0))
    # the rotated rectangle is 0.5 wide in x, 1 tall in y
    rect = w.segments[w.obstacle_id == 5]
    assert np.ptp(np.r_[rect[:, 0], rect[:, 2]]) == pytest.approx(0.5)
    free = w.is_free(np.array([[3.0, 5.0], [5.0, 5.0], [0.1, 5.0]]), 0.25)
    assert free.tolist() == [True, False, False]  # inside the solid pillar, too close to the wall


@pytest.mark.parametrize(
    "data, words",
    [
        ({"obstacle": []}, ["'obstacle'", "w.yaml", "did you mean 'obstacles'"]),
        ({"obstacles": [{"type": "circel", "center": [0, 0], "radius": 1}]}, ["circel", "did you mean 'circle'"]),
        ({"obstacles": [{"type": "circle", "centre": [0, 0], "radius": 1}]}, ["'centre'", "did you mean 'center'"]),
        ({"obstacles": [{"type": "circle", "center": [0, 0]}]}, ["missing", "'radius'"]),
        ({"obstacles": [{"type": "circle", "center": [0, 0], "radius": -1}]}, ["radius"]),
        ({"obstacles": [{"type": "arc", "center": [0, 0], "radius": 1, "start_deg": 90, "end_deg": 10}]}, ["end_deg"]),
        ({"obstacles": [{"type": "segment", "points": [[0, 0], [1, 1], [2, 2]]}]}, ["exactly 2"]),
    ],
)
def test_world_from_dict_errors_name_source_and_key(data: dict, words: list[str]) -> None:
    with pytest.raises(InputError) as exc:
        world_from_dict(data, "w.yaml")
    for word in words:
        assert word in str(exc.value)


def test_clearance_hand_cases() -> None:
    w = build_world([Segment((0.0, 0.0), (4.0, 0.0)), rectangle((10.0, 0.0), (2.0, 2.0))])
    pts = np.array([[2.0, 3.0], [-3.0, 4.0], [10.0, 0.0], [12.0, 0.0], [6.0, 0.0]])
    np.testing.assert_allclose(w.clearance(pts), [3.0, 5.0, 1.0, 1.0, 2.0], atol=1e-12)


def test_side_distance_hand_case() -> None:
    # Wall y = -1 (right of a robot heading +x at the origin) and a pillar corner ahead-left.
    w = build_world([Segment((-5.0, -1.0), (5.0, -1.0)), Segment((0.5, 0.4), (3.0, 0.4))])
    pose = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, math.pi], [0.0, 0.0, math.pi / 2]])
    sign = np.array([1, -1, -1, 1])
    d = w.side_distance(pose, sign, 8.0)
    # right: wall at 1; left: the end (0.5, 0.4) of the upper segment; heading -x the left is y <= 0: wall at 1;
    # heading +y the right is x >= 0: wall point (0, -1) at 1, upper end (0.5, 0.4) at 0.640 -> 0.640
    np.testing.assert_allclose(d, [1.0, math.hypot(0.5, 0.4), 1.0, math.hypot(0.5, 0.4)], atol=1e-12)
    assert np.isinf(w.side_distance(pose[:1], np.array([1]), 0.9)[0])  # beyond max_m


def test_side_distance_clips_segments_crossing_the_heading_line() -> None:
    # A segment crossing the robot's x axis ahead: only its right half counts for the right side.
    w = build_world([Segment((2.0, 1.0), (2.0, -1.0))])
    d_r = w.side_distance(np.array([[0.0, 0.0, -0.1]]), np.array([1]), 8.0)[0]
    # right half-plane of heading -0.1: the clipped piece y <= -0.2 starts where the segment crosses the heading line
    y_cross = 2.0 * math.tan(0.1)
    assert d_r == pytest.approx(math.hypot(2.0, y_cross), abs=1e-12)


def test_empty_world_is_all_inf() -> None:
    w = SegmentWorld(np.zeros((0, 4)))
    assert np.isinf(w.cast(np.zeros((2, 2)), np.zeros((2, 3)), 8.0)).all()
    assert np.isinf(w.clearance(np.zeros((2, 2)))).all()
    assert w.is_free(np.zeros((1, 2)), 1.0).all()


def test_shapes_validate() -> None:
    with pytest.raises(InputError, match="radius_m of Circle must be > 0; got 0"):
        Circle((0, 0), 0)
    with pytest.raises(InputError, match="points of Polygon"):
        Polygon(((0, 0), (1, 1)))
    with pytest.raises(InputError, match="solid of Polyline"):
        Polyline(((0, 0), (1, 1)), solid=True)
