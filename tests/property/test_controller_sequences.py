"""Property tests: on any scans and odometry the controller's commands are finite and within the limits, and
two controllers given the same sequence answer the same (nothing but the inputs decides an answer).

About 1,000 sequences (some 6,000 steps) of up to 12 steps mix real-wall scans of several layouts with
adversarial ones: empty, all-NaN, all-inf, negative, huge and denormal ranges, layouts that change mid-run,
repeated scans and stamps (the watchdog), time that stalls or goes back, and odometry that is non-finite or jumps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers_controller import differences
from helpers_wall import scan_of_lines, unicycle
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams, preset
from contourfollow.types import Pose2D, Scan

COMMON = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
SPECIALS = np.array([np.inf, -np.inf, np.nan, -1.0, -1e-9, 0.0, 1e300, -1e300, 5e-324, 1e-300])
MODERATE = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
LAYOUTS = [
    (181, -math.pi / 2, math.pi / 180, 0.02, 8.0),
    (720, 0.0, math.pi / 360, 0.05, 12.0),
    (360, -math.pi, math.pi / 180, 0.15, 6.0),
    (1081, -3 * math.pi / 4, math.pi / 720, 0.02, 30.0),
    (181, math.pi / 2, -math.pi / 180, 0.02, 8.0),  # clockwise scanner
    (0, -math.pi / 2, math.pi / 180, 0.02, 8.0),
    (1, 0.0, 1.0, 0.02, 8.0),
    (3, -1.0, 1.0, 0.0, 1e3),
]
PARAMS = [
    preset("default"),
    preset("default").with_overrides(side="left", distance_estimator="eq12", curvature_correction=False),
    preset("paper-cf").with_overrides(side="right"),
    preset("default").with_overrides(laser_mount=Pose2D(0.12, -0.03, 0.1), scan_timeout_s=0.25, frozen_scan_count=2),
]


@st.composite
def layouts(draw: st.DrawFn) -> tuple[int, float, float, float, float]:
    if draw(st.integers(0, 3)):
        return draw(st.sampled_from(LAYOUTS))
    n = draw(st.integers(0, 1500))
    inc = draw(st.one_of(st.floats(-7.0, 7.0, allow_nan=False).filter(lambda x: x != 0.0), st.floats(1e-12, 1e-6)))
    range_min = draw(st.floats(0.0, 1.0))
    return n, draw(MODERATE), inc, range_min, range_min + draw(st.floats(1e-3, 1e3))


@st.composite
def scans(draw: st.DrawFn, layout: tuple[int, float, float, float, float], pose: Pose2D, stamp: float) -> Scan:
    n, angle_min, inc, range_min, range_max = layout
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["wall", "wall", "corner", "random", "constant"]))
    angles = angle_min + inc * np.arange(n)
    if kind in ("wall", "corner"):
        lines = [(0.0, 1.0, 0.0)]
        if kind == "corner":
            lines.append((1.0, 0.0, pose.x_m + rng.uniform(0.1, 3.0)))
        with np.errstate(all="ignore"):
            ranges = scan_of_lines(pose, lines, angles, range_max_m=range_max)
        ranges = ranges + rng.normal(0.0, rng.choice([0.0, 0.01]), n)
    elif kind == "constant":
        ranges = np.full(n, rng.choice([*SPECIALS.tolist(), 0.5, range_max]))
    else:
        ranges = rng.uniform(-1.0, 10.0, n) * rng.choice([1.0, 1e-3, 1e3])
    bad = rng.random(n) < rng.choice([0.0, 0.0, 0.01, 0.3, 0.9])
    ranges = np.where(bad, rng.choice(SPECIALS, n), ranges)
    return Scan(ranges, angle_min, inc, range_min, range_max, stamp)


def _check_command(cmd: object, p: FollowerParams) -> None:
    v, w = cmd.v_mps, cmd.omega_radps  # type: ignore[attr-defined]
    assert math.isfinite(v) and math.isfinite(w), (v, w)
    assert 0.0 <= v <= p.limits.v_max_mps and abs(w) <= p.limits.omega_max_radps, (v, w)


@settings(COMMON, max_examples=1000)
@given(data=st.data(), which=st.integers(0, len(PARAMS) - 1), steps=st.integers(1, 12))
def test_adversarial_sequences_give_bounded_commands_and_the_same_answers_twice(
    data: st.DataObject, which: int, steps: int
) -> None:
    p = PARAMS[which]
    fast, ref = ContourFollower(p), ContourFollower(p)
    pose = Pose2D(
        data.draw(MODERATE),
        data.draw(st.one_of(st.floats(0.3, 0.8), st.floats(-0.8, -0.3))),
        data.draw(st.one_of(st.floats(-0.8, 0.8), st.floats(2.3, 4.0), MODERATE)),
    )
    t = data.draw(MODERATE)
    stamp = data.draw(st.sampled_from([0.0, 1.0]))
    layout = data.draw(layouts())
    scan = None
    for k in range(steps):
        if data.draw(st.integers(0, 7)) == 0:
            layout = data.draw(layouts())
        if scan is None or data.draw(st.integers(0, 3)):  # else: the same scan again (frozen scanner)
            scan = data.draw(scans(layout, pose, stamp if data.draw(st.booleans()) else stamp + k))
        odom = pose
        if data.draw(st.integers(0, 5)) == 0:
            odom = Pose2D(data.draw(st.floats()), data.draw(st.floats()), data.draw(st.floats()))
        a, b = fast.step(scan, odom, t), ref.step(scan, odom, t)
        assert differences(a, b) == [], (k, scan, odom, t)
        assert fast.side == ref.side
        _check_command(a[0], p)
        t += data.draw(st.sampled_from([p.dt_s, p.dt_s, p.dt_s, 0.0, -0.1, 1.0, 1e-3]))
        if math.isfinite(pose.theta_rad):
            pose = unicycle(pose, a[0].v_mps, a[0].omega_radps, p.dt_s)


def test_reset_forgets_everything() -> None:
    p = preset("default")
    fast, ref = ContourFollower(p), ContourFollower(p)
    angles = -math.pi / 2 + np.arange(181) * math.pi / 180
    for f in (fast,):  # only one of the two has seen anything before the reset
        for k in range(30):  # a left wall: the side chosen is left, the run goes on
            pose = Pose2D(0.02 * k, -0.5, 0.0)
            f.step(
                Scan(scan_of_lines(pose, [(0.0, 1.0, 0.0)], angles), -math.pi / 2, math.pi / 180, 0.02, 8.0, 0.1 * k),
                pose,
                0.1 * k,
            )
        f.reset()
    assert fast.side is None and ref.side is None
    pose = Pose2D(0.0, 0.5, 0.0)
    scan = Scan(scan_of_lines(pose, [(0.0, 1.0, 0.0)], angles), -math.pi / 2, math.pi / 180, 0.02, 8.0, 0.1)
    assert differences(fast.step(scan, pose, 0.0), ref.step(scan, pose, 0.0)) == []
    assert fast.side == ref.side and fast.side is not None and fast.side.name == "RIGHT"


def test_bad_input_raises_one_line_errors_naming_the_argument() -> None:
    from contourfollow.errors import InputError

    fast = ContourFollower(preset("default"))
    scan = Scan(np.ones(5), 0.0, 0.1, 0.02, 8.0)
    for args, name in (
        ((np.ones(5), Pose2D(0, 0, 0), 0.0), "scan"),
        ((scan, (0, 0, 0), 0.0), "odom_pose"),
        ((scan, Pose2D(0, 0, 0), math.nan), "t_s"),
    ):
        with pytest.raises(InputError) as err:
            fast.step(*args)  # type: ignore[arg-type]
        assert str(err.value).startswith(name) and "\n" not in str(err.value)
