"""Every engineering rule can be switched off (``FollowerParams.rules``): switched off, its parameters take their
neutral values in the packed rows, and the behaviour it was added for goes away."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from contourfollow.controller import state as L
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import EngineeringRules, FollowerParams, from_dict
from contourfollow.controller.perception import guard_front_m
from contourfollow.sim.lidar import LidarParams
from contourfollow.sim.simulator import simulate
from contourfollow.sim.world import world_from_dict
from contourfollow.types import Mode, Pose2D, Scan

RULES = [f.name for f in dataclasses.fields(EngineeringRules)]


def _off(params: FollowerParams, *names: str) -> FollowerParams:
    return dataclasses.replace(params, rules=EngineeringRules(**{n: False for n in names}))


def test_every_rule_is_on_by_default_and_read_from_a_parameter_file() -> None:
    assert all(getattr(FollowerParams().rules, n) for n in RULES)
    p = from_dict({"rules": {"close_gaps": False}})
    assert not p.rules.close_gaps and p.rules.jump_loss
    with pytest.raises(Exception, match="close_gap"):
        from_dict({"rules": {"close_gap": False}})


# rule -> (packed column, its value with the rule switched off); None: the rule's flag column is 0
NEUTRAL = {
    "jump_loss": ("pf", L.P_LOSS_JUMP, math.inf),
    "drift_loss": ("pf", L.P_LOSS_DRIFT, math.inf),
    "nearer_loss": ("pf", L.P_LOSS_NEARER, math.inf),
    "grown_exit": ("pf", L.P_SUP_MARGIN, 0.0),
    "plain_zone": ("pf", L.P_SUP_PLAIN_AFTER, math.inf),
    "sustained_turn": ("pf", L.P_SUP_RETARGET_CRISP, FollowerParams().supervisor.retarget_rad),
    "stuck_switch": ("pf", L.P_SUP_STUCK, 0.0),
    "speed_governor": ("pi", L.Q_GOVERN, 0),
    "speed_schedule": ("pi", L.Q_SPEED, 0),
    "watchdog": ("pf", L.P_SCAN_TIMEOUT, math.inf),
    "close_gaps": ("pi", L.Q_CLOSE_GAPS, 0),
    "lone_returns": ("pi", L.Q_DROP_LONE, 0),
    "inside_footprint": ("pi", L.Q_INSIDE_FOOTPRINT, 0),
    "guard_persistence": ("pi", L.Q_GUARD_INSTANT, FollowerParams().guard.min_points),
    "loss_persistence": ("pi", L.Q_LOST_PERSIST, 0),
    "blind_hold": ("pi", L.Q_BLIND_HOLD, 0),
    "fill_perpendicular": ("pi", L.Q_FILL_D0, 0),
    "protective_stop": ("pi", L.Q_PROTECT, 0),
    "small_orbit": ("pi", L.Q_SMALL_ORBIT, 0),
    "contour_circle": ("pi", L.Q_CONTOUR_CIRCLE, 0),
}


@pytest.mark.parametrize("rule", RULES)
def test_a_rule_switched_off_packs_its_neutral_value_and_nothing_else_changes(rule: str) -> None:
    assert set(NEUTRAL) == set(RULES)
    # the speed schedule acts above the gains' design speed (0.3 m/s): there, its gains for the top speed go too
    base = FollowerParams(v_mps=0.5) if rule == "speed_schedule" else FollowerParams()
    on = L.pack_params(base)
    off = L.pack_params(_off(base, rule))
    row, col, value = NEUTRAL[rule]
    k = 0 if row == "pf" else 1
    assert on[k][col] != value and off[k][col] == value
    changed = {(r, c) for r, (a, b) in enumerate(zip(on, off, strict=True)) for c in np.flatnonzero(a != b)}
    # the watchdog has two neutral values; the governor may also shorten the guard zone (not at these defaults)
    extra = {(1, L.Q_FROZEN_COUNT)} if rule == "watchdog" else set()
    if rule == "speed_schedule":
        extra = {(0, L.P_WALL_K1), (0, L.P_WALL_KTH), (0, L.P_RATE_BOUND)}  # (and eq. 26's bound with them)
    assert changed == {(k, col)} | extra


def test_without_the_governor_the_guard_zone_is_the_papers() -> None:
    p = FollowerParams(d_des_m=0.4, v_mps=0.5, limits=dataclasses.replace(FollowerParams().limits, v_max_mps=1.0))
    assert guard_front_m(p) == pytest.approx(0.28 + 0.5 * 0.1 + 0.25 / 1.0)  # d_lat + v dt + v^2 / 2a
    assert guard_front_m(_off(p, "speed_governor")) == pytest.approx(0.4)  # d_front = d_des, within its bounds


def _post_wall_run(params: FollowerParams) -> object:
    """30 s beside a row of 0.04 m posts 0.3 m apart (faces on y = 0), a 270 deg scanner."""
    posts = [
        {"type": "polygon", "points": [[x - 0.02, -0.04], [x + 0.02, -0.04], [x + 0.02, 0.0], [x - 0.02, 0.0]]}
        for x in np.arange(-2.0, 14.0, 0.3)
    ]
    world = world_from_dict({"obstacles": posts}, "posts")
    lidar = LidarParams(n_beams=271, angle_min_rad=-0.75 * math.pi, angle_increment_rad=math.radians(1.0))
    return simulate(world, ContourFollower(params), Pose2D(0.0, 0.4, 0.0), duration_s=30.0, seed=2, lidar=lidar)


def test_without_gap_closing_a_row_of_posts_is_no_wall() -> None:
    params = FollowerParams(d_des_m=0.4, v_mps=0.3, side="right")
    on, off = _post_wall_run(params), _post_wall_run(_off(params, "close_gaps"))
    share = {k: float(np.mean(r.mode[r.t_s >= 5.0] == int(Mode.WALL_FOLLOWING))) for k, r in (("on", on), ("off", off))}
    # with the rule the posts are a wall followed all along; without it the line fit never finds a wall in them and
    # the robot drives on searching (measured: 1.0 and 0.0)
    assert share["on"] > 0.95 and share["off"] < 0.05, share


def test_without_the_watchdog_a_frozen_scanner_does_not_stop_the_robot() -> None:
    ranges = np.full(181, np.inf)
    ranges[:40] = 0.5 / np.cos(np.radians(np.arange(40)))
    for rules_off, stops in (((), True), (("watchdog",), False)):
        ctrl = ContourFollower(_off(FollowerParams(side="right"), *rules_off))
        modes = []
        for k in range(12):  # the same scan, the same stamp, twelve times
            _, st = ctrl.step(Scan(ranges, -np.pi / 2, np.pi / 180, 0.02, 8.0, 1.0), Pose2D(0.02 * k, 0, 0), 0.1 * k)
            modes.append(st.mode)
        assert (Mode.STOPPED in modes) is stops, modes
