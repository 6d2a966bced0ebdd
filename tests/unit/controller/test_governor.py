"""The speed governor (RobotLimits.accel_max_mps2): stopping distance, free length of the commanded path, the
guard zone's reach, the circle's speed, and what they change in closed loop at 0.5 m/s on a real map."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers_kernel import free_along_arc_of

from contourfollow.controller import laws, perception
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams, RobotLimits, preset
from contourfollow.errors import InputError
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import controller_params, run


def test_stopping_speed_inverts_the_stopping_distance() -> None:
    assert laws.stopping_distance(0.5, 0.5, 0.1) == pytest.approx(0.05 + 0.25)
    for v in (0.05, 0.3, 0.5, 1.0):
        assert laws.stopping_speed(laws.stopping_distance(v, 0.5, 0.1), 0.5, 0.1) == pytest.approx(v)
    assert laws.stopping_speed(0.0, 0.5, 0.1) == 0.0
    assert laws.stopping_speed(-0.2, 0.5, 0.1) == 0.0
    assert laws.stopping_speed(math.inf, 0.5, 0.1) == math.inf


def test_circle_speed_keeps_the_turn_rate_below_the_limit() -> None:
    assert laws.circle_speed(0.3, 0.4, 1.0) == 0.3  # 0.75 rad/s: unchanged
    assert laws.circle_speed(0.5, 0.4, 1.0) == pytest.approx(0.36)  # 1.25 rad/s needed: 0.9 rad/s
    assert laws.circle_speed(0.5, math.inf, 1.0) == 0.5  # the straight search


def test_free_along_a_straight_path() -> None:
    xy = np.array([[1.0, 0.1], [0.6, 0.35], [-0.5, 0.0], [2.0, -0.2]])
    # (0.6, 0.35) is outside the 0.28 m band, (-0.5, 0) behind: the disc of 0.28 m first touches (1.0, 0.1), when
    # the centre is sqrt(0.28^2 - 0.1^2) short of its x (2.0, -0.2) later, 0.196 m short of 2.0)
    assert free_along_arc_of(xy, 0.3, 0.0, 0.28) == pytest.approx(1.0 - math.sqrt(0.28**2 - 0.1**2))
    assert free_along_arc_of(xy[1:3], 0.3, 0.0, 0.28) == math.inf
    assert free_along_arc_of(xy, 0.0, 0.5, 0.28) == math.inf  # not moving: nothing to stop for


@pytest.mark.parametrize("turn", [1.0, -1.0])
def test_free_along_an_arc_is_the_arc_length_to_the_point(turn: float) -> None:
    radius = 0.5  # v 0.5, omega +-1: a circle of 0.5 m round (0, +-0.5)
    quarter = np.array([[radius, turn * radius]])  # a quarter turn ahead, on the path
    # the disc touches it where the centre is a chord of 0.28 m short of it on the circle: an angle 2 asin(0.28 / 1.0)
    touch = radius * (math.pi / 2 - 2.0 * math.asin(0.28 / (2.0 * radius)))
    assert free_along_arc_of(quarter, 0.5, turn, 0.28) == pytest.approx(touch)
    mirrored = np.array([[radius, -turn * radius]])  # on the other side: hypot(0.5, 1.0) - 0.5 = 0.62 m off the path
    assert free_along_arc_of(mirrored, 0.5, turn, 0.28) == math.inf
    behind = np.array([[-radius, turn * radius]])  # three quarters of a turn ahead: beyond half a turn
    assert free_along_arc_of(behind, 0.5, turn, 0.28) == math.inf


def test_guard_zone_reaches_the_stopping_distance() -> None:
    base = preset("default").with_overrides(d_des_m=0.4, v_mps=0.3)
    assert perception.guard_front_m(base) == pytest.approx(0.4)  # 0.28 + 0.03 + 0.09 = 0.4: d_des decides
    fast = base.with_overrides(v_mps=0.5)
    assert perception.guard_front_m(fast) == pytest.approx(0.28 + 0.05 + 0.25)
    blind = fast.with_overrides(limits=RobotLimits(accel_max_mps2=None))
    assert perception.guard_front_m(blind) == pytest.approx(0.4)


def test_deceleration_is_validated() -> None:
    with pytest.raises(InputError, match="accel_max_mps2"):
        RobotLimits(accel_max_mps2=0.0)
    with pytest.raises(InputError, match="accel_max_mps2"):
        FollowerParams(limits=RobotLimits(accel_max_mps2=-1.0))


@pytest.mark.parametrize("seed", [0, 3])
def test_no_collision_at_half_a_metre_per_second_on_willow(seed: int) -> None:
    """The same runs with the deceleration unknown to the controller collide (measured at 98 s and 30 s: the
    circle turns into the wall and the robot needs 1 s and 0.25 m to stop); with it they run 150 s without contact.
    (With neither the governor nor the circle's speed limit, they collided at 12 s and 4 s.)"""
    sc = load("willow")
    out = run(sc, seed, speed_mps=0.5, duration_s=150.0)
    assert not out.result.collided and np.nanmin(out.result.clearance_m) > 0.25
    assert out.metrics.path_length_m > 0.4 * 0.5 * 150.0  # it keeps going
    assert out.params.limits.accel_max_mps2 == 0.5  # the simulated robot's, passed on
    p = controller_params(sc, speed_mps=0.5)
    # (the protective stop, which brakes at 1 m/s^2 when the deceleration is unknown, is off too: it alone keeps
    # these runs off the wall as well)
    blind_params = dataclasses.replace(
        p,
        limits=dataclasses.replace(p.limits, accel_max_mps2=None),
        rules=dataclasses.replace(p.rules, protective_stop=False),
    )
    blind = run(sc, seed, speed_mps=0.5, duration_s=150.0, controller=ContourFollower(blind_params))
    assert blind.result.collided
