"""No progress in a pocket too small to follow (supervisor.track_progress, SupervisorParams.stuck_s): the robot
follows the other side from then on (only when the side is chosen automatically)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from contourfollow.controller import supervisor
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams
from contourfollow.controller.state import fresh_state
from contourfollow.sim.simulator import simulate
from contourfollow.sim.world import world_from_dict
from contourfollow.types import Mode, Pose2D


def _track(points: list[tuple[float, float, float]], radius_m: float = 1.5, stuck_s: float = 30.0) -> list[bool]:
    sf, _ = fresh_state(0)
    verdicts = []
    for x, y, t in points:
        verdicts.append(bool(supervisor.track_progress(sf, x, y, t, radius_m, stuck_s)))
    return verdicts


def test_staying_in_the_disc_is_stuck_after_stuck_s_and_again_after_as_long() -> None:
    # a 0.5 m circle, one lap every 10 s, sampled at 10 Hz for 65 s: never 1.5 m from the anchor
    pts = [
        (0.5 * math.cos(0.2 * math.pi * t), 0.5 * math.sin(0.2 * math.pi * t), t)
        for t in np.round(np.arange(0.0, 65.0, 0.1), 1)
    ]
    stuck_at = [t for (_, _, t), s in zip(pts, _track(pts), strict=True) if s]
    assert stuck_at == [30.0, 60.0]
    assert not any(_track(pts, stuck_s=0.0))  # the rule switched off


def test_leaving_the_disc_moves_the_anchor() -> None:
    # along a wall at 0.3 m/s: 1.5 m takes 5 s, so the anchor moves every 5 s and the robot is never stuck
    pts = [(0.3 * t, 0.0, t) for t in np.round(np.arange(0.0, 120.0, 0.1), 1)]
    assert not any(_track(pts))
    # 20 s in place, then off: the clock starts again where it left the disc
    pts = (
        [(0.0, 0.0, t) for t in np.arange(0.0, 20.0, 0.1)]
        + [(2.0, 0.0, 20.0)]
        + [(2.0, 0.0, 20.0 + t) for t in np.arange(0.1, 29.0, 0.1)]
    )
    assert not any(_track(pts))


ROOM = [[0.0, 0.0], [1.8, 0.0], [1.8, 1.3], [0.0, 1.3], [0.0, 0.0]]  # a closet: its contour at 0.4 m is 1.0 x 0.5 m


def _closet_run(controller: object) -> object:
    world = world_from_dict({"obstacles": [{"type": "polyline", "points": ROOM}]}, "closet")
    return simulate(world, controller, Pose2D(0.9, 0.4, 0.0), duration_s=100.0, seed=1)


def _params(side: str) -> FollowerParams:
    return FollowerParams(d_des_m=0.4, v_mps=0.2, side=side)


def test_in_a_closet_the_robot_switches_side_every_stuck_s() -> None:
    r = _closet_run(ContourFollower(_params("auto")))
    assert not r.collided
    changes = r.t_s[1:][np.diff(r.side_sign) != 0]
    # never 1.5 m from where it started: the other side every 30 s of motion (the protective zone's stops in the
    # closet pause that clock: measured 30.2, 60.7, 91.1 s)
    assert changes.size == 3
    assert np.all(
        (np.diff(np.concatenate(([0.0], changes))) >= 30.0 - 0.11) & (np.diff(np.concatenate(([0.0], changes))) <= 31.0)
    )
    # each a recorded switch for that reason, or one that landed in a re-orientation (the guard zone occupied in
    # the same step: the mode stays, and so does its reason)
    stuck = "no progress: within 1.5 m for 30 s, following the "
    for t in changes:
        recorded = any(
            abs(ts - t) < 0.11 and why.startswith(stuck) for ts, why in zip(r.switch_t_s, r.switch_reason, strict=True)
        )
        assert recorded or r.mode[int(np.argmin(np.abs(r.t_s - t)))] == Mode.REORIENTATION, t
    forced = _closet_run(ContourFollower(_params("right")))
    assert not any(why.startswith("no progress") for why in forced.switch_reason)
    assert np.all(forced.side_sign == 1)


def test_stuck_s_is_validated() -> None:
    from contourfollow.controller.params import SupervisorParams
    from contourfollow.errors import InputError

    with pytest.raises(InputError, match="stuck_s"):
        SupervisorParams(stuck_s=-1.0)
    assert dataclasses.replace(SupervisorParams(), stuck_s=0.0).stuck_s == 0.0
