"""A contour too small to be a wall (supervisor.track_orbit, SupervisorParams.small_orbit_m) and the two-point guard
zone (GuardZoneParams.min_points)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers_kernel import (
    SupervisorInputs,
    guard_zone_of,
    orbit_closed_after,
    orbit_turned,
    supervisor_state,
    transition,
)
from helpers_wall import make_scan, scan_of_circle, unicycle

from contourfollow.controller import perception
from contourfollow.controller import state as L
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import SupervisorParams, preset
from contourfollow.types import Mode, Pose2D

DEG = math.pi / 180.0
ANG181 = -math.pi / 2 + DEG * np.arange(181)
P = SupervisorParams()  # small_orbit_m 1.5


def _turned_after(points: list[tuple[float, float, float]], radius_m: float = P.small_orbit_m) -> float:
    """The net turn supervisor.track_orbit has summed after ``points`` (the orbit closes at |turn| >= 2 pi, the
    rule of step.py)."""
    return orbit_turned(points, radius_m)[-1]


def test_one_turn_round_a_post_closes_the_orbit_either_way() -> None:
    for direction in (+1, -1):
        # 0.45 m round a point, 5 degree steps: the heading turns by 2 pi in 72 steps
        pts = [
            (0.45 * math.sin(direction * k * 5 * DEG), 0.45 * math.cos(k * 5 * DEG), -direction * k * 5 * DEG)
            for k in range(74)
        ]
        assert abs(_turned_after(pts[:70])) < 2 * math.pi  # 69 steps of 5 deg: not yet closed
        turned = _turned_after(pts)
        assert abs(turned) == pytest.approx(73 * 5 * DEG)
        assert abs(turned) >= 2 * math.pi  # closed
        assert math.copysign(1.0, turned) == -direction  # summed the way the robot turned
        # the rule switched off (small_orbit_m = 0): every step leaves the disc, the turn never adds up
        assert max(abs(t) for t in orbit_turned(pts, 0.0)) == 0.0
        assert not orbit_closed_after(pts[:70], P.small_orbit_m) and orbit_closed_after(pts, P.small_orbit_m)
        assert not orbit_closed_after(pts, 0.0)


def test_a_wall_or_a_large_contour_never_closes_it() -> None:
    straight = [(0.03 * k, 0.0, 0.0) for k in range(2000)]
    assert _turned_after(straight) == 0.0
    # 3 laps round a 2 m circle: every point of it is within 4 m of the anchor, but the robot leaves the 1.5 m disc
    big = [(2.0 * math.sin(k * DEG), 2.0 * math.cos(k * DEG), -k * DEG) for k in range(3 * 360)]
    worst = max(abs(t) for t in orbit_turned(big, P.small_orbit_m))
    assert worst < math.pi / 2


def _inp(small: bool, x: float = 0.0, found: bool = False, t: float = 20.0) -> SupervisorInputs:
    return SupervisorInputs(t, 0.0, False, False, math.nan, False, found, 0.0, 0.0, x, 0.0, small)


def test_small_object_starts_a_search_that_ignores_walls_near_where_it_left() -> None:
    wf = supervisor_state(Mode.WALL_FOLLOWING, 9.0, L.W_START_WALL)
    s, switched = transition(wf, _inp(True, x=2.0), +1, 0.0, P)
    assert switched and s.mode is Mode.CIRCLE and s.searching and "once round" in s.reason
    assert (s.left_x_m, s.left_y_m) == (2.0, 0.0)
    near, switched = transition(s, _inp(False, x=2.0 + 1.49, found=True, t=21.0), +1, 0.0, P)
    assert not switched and near == s  # the rows unchanged
    far, switched = transition(s, _inp(False, x=2.0 + 1.5, found=True, t=21.0), +1, 0.0, P)
    assert switched and far.mode is Mode.WALL_FOLLOWING
    # re-orientation finishes first; a search does not restart itself
    ro = supervisor_state(Mode.REORIENTATION, 9.0, L.W_GUARD_INVADED, int(Mode.WALL_FOLLOWING), theta_target_rad=1.0)
    occupied = dataclasses.replace(_inp(True), guard_hit=True, guard_hit_grown=True, impact_angle_rad=0.0)
    assert transition(ro, occupied, +1, 0.0, P)[0].mode is Mode.REORIENTATION
    assert transition(s, _inp(True, t=21.0), +1, 0.0, P) == (s, False)


def _post_run(controller: object, seconds: float = 60.0) -> tuple[list[str], float]:
    """A 0.1 m post alone in open space, the robot beside it at 0.45 m: the switch reasons and the final distance."""
    pose = Pose2D(0.0, 0.45, 0.0)
    reasons: list[str] = []
    last = None
    for k in range(int(seconds / 0.1)):
        t = 0.1 * k
        r = scan_of_circle(pose, (0.0, 0.0), 0.05, ANG181, inside=False)
        cmd, st = controller.step(make_scan(r, -math.pi / 2, DEG, stamp_s=t), pose, t)  # type: ignore[attr-defined]
        if st.switch_reason != last:
            reasons.append(st.switch_reason)
            last = st.switch_reason
        for _ in range(10):
            pose = unicycle(pose, cmd.v_mps, cmd.omega_radps, 0.01)
    return reasons, math.hypot(pose.x_m, pose.y_m)


def _post_params(small_orbit_m: float) -> object:
    p = preset("default").with_overrides(v_mps=0.2, d_des_m=0.45, side="right")
    return p.with_overrides(supervisor=dataclasses.replace(p.supervisor, small_orbit_m=small_orbit_m))


def test_the_robot_leaves_a_post_after_one_round_and_orbits_it_without_the_rule() -> None:
    reasons, dist = _post_run(ContourFollower(_post_params(1.5)))  # type: ignore[arg-type]
    assert any("once round" in r for r in reasons)
    assert dist > 5.0  # drove off: 60 s at 0.2 m/s after one lap of ~3 m
    reasons_off, dist_off = _post_run(ContourFollower(_post_params(0.0)))  # type: ignore[arg-type]
    assert not any("once round" in r for r in reasons_off)
    assert dist_off < 1.0  # still going round the post


def _points(xy: list[tuple[float, float]]) -> perception.ScanPoints:
    a = np.array(xy, float)
    b = np.arctan2(a[:, 1], a[:, 0])
    o = np.argsort(b)
    return perception.ScanPoints(a[o], b[o], np.arange(len(xy))[o], DEG, len(xy))


def test_one_return_in_the_guard_zone_is_not_enough() -> None:
    far = [(2.0, -1.0), (2.0, 1.0)]
    one = _points(far + [(0.3, 0.0)])
    two = _points(far + [(0.3, 0.0), (0.3, 0.006)])
    three = _points(far + [(0.3, 0.0), (0.3, 0.006), (0.3, -0.006)])
    g = preset("default").guard  # min_points 2, instant_points 3
    counts = {k: guard_zone_of(p, 0.4, 0.28)[0] for k, p in (("one", one), ("two", two), ("three", three))}
    assert counts == {"one": 1, "two": 2, "three": 3}
    invaded = perception.guard_invaded
    assert not invaded(counts["one"], counts["one"], g.min_points, g.instant_points)
    # two points invade the zone only when the scan before had two as well; three at once
    assert not invaded(counts["two"], 0, g.min_points, g.instant_points)
    assert invaded(counts["two"], counts["two"], g.min_points, g.instant_points)
    assert invaded(counts["three"], 0, g.min_points, g.instant_points)
    _, bearing, rng = guard_zone_of(two, 0.4, 0.28)
    assert bearing == pytest.approx(0.0) and rng == pytest.approx(0.3)
    assert math.isnan(guard_zone_of(_points(far), 0.4, 0.28)[2])
