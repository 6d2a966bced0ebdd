"""Property tests of the controller: whatever the scans and odometry, the command is finite and within the limits.

Scans are generated with any length (0..1500 beams), any finite angle_min / increment, ranges that mix valid
returns with inf, -inf, NaN, negatives, 0 and 1e300; some are scans of a real wall (closed form) with corrupted
beams, so that every behaviour (following, re-orientation, circle, watchdog stop) is exercised.
Bulk arrays are filled by a numpy Generator seeded by hypothesis (cheap, reproducible from the failing example).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers_wall import scan_of_lines, unicycle
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.geometry import wrap_angle
from contourfollow.controller.params import FollowerParams, preset
from contourfollow.errors import InputError
from contourfollow.types import Mode, Pose2D, Scan

# Sized so that the file runs in well under 30 s and one run feeds >= 10,000 scans to ContourFollower.step
# (measured: ~2,000 sequences x ~5.5 steps).
SEQUENCES = 2000
COMMON = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

SPECIALS = np.array([np.inf, -np.inf, np.nan, -1.0, -1e-9, 0.0, 1e300, -1e300, 5e-324])
FINITE = st.floats(allow_nan=False, allow_infinity=False)
MODERATE = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
INCREMENTS = st.one_of(
    st.sampled_from([math.pi / 180, math.pi / 360, -math.pi / 180, 0.33 * math.pi / 180, 2 * math.pi / 1500]),
    st.floats(-7.0, 7.0, allow_nan=False).map(lambda x: x if x != 0.0 else 1e-3),
    st.floats(1e-12, 1e-6),
)


REAL_LAYOUTS = [
    (181, -math.pi / 2, math.pi / 180, 0.02, 8.0),
    (720, 0.0, math.pi / 360, 0.05, 12.0),
    (360, -math.pi, math.pi / 180, 0.15, 6.0),
    (1081, -3 * math.pi / 4, math.pi / 720, 0.02, 30.0),
    (543, -1.75, 0.33 * math.pi / 180, 0.0, 4.0),
]


@st.composite
def layouts(draw: st.DrawFn) -> tuple[int, float, float, float, float]:
    """Scan metadata: beams, angle_min, increment, range_min, range_max (all valid, any finite values)."""
    if draw(st.booleans()):  # a real scanner layout, so that the wall is often seen and followed
        return draw(st.sampled_from(REAL_LAYOUTS))
    n = draw(st.one_of(st.integers(0, 4), st.integers(0, 1500), st.sampled_from([181, 360, 720, 1081, 1440])))
    angle_min = draw(st.one_of(st.sampled_from([-math.pi / 2, -math.pi, 0.0, -3 * math.pi / 4]), MODERATE))
    inc = draw(INCREMENTS)
    range_min = draw(st.floats(0.0, 1.0))
    range_max = range_min + draw(st.floats(1e-3, 1e3))
    return n, angle_min, inc, range_min, range_max


@st.composite
def scans(draw: st.DrawFn, layout: tuple[int, float, float, float, float], pose: Pose2D) -> Scan:
    n, angle_min, inc, range_min, range_max = layout
    stamp = draw(st.one_of(st.just(0.0), MODERATE))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["wall", "wall", "wall+front", "random", "constant"]))
    angles = angle_min + inc * np.arange(n)
    if kind.startswith("wall"):
        lines = [(0.0, 1.0, 0.0)]
        if kind == "wall+front":
            lines.append((1.0, 0.0, pose.x_m + rng.uniform(0.1, 3.0)))  # a wall ahead: guard zone, corner
        with np.errstate(all="ignore"):
            ranges = scan_of_lines(pose, lines, angles, range_max_m=range_max)
    elif kind == "constant":
        ranges = np.full(n, rng.choice([*SPECIALS.tolist(), 0.5, range_max]))
    else:
        ranges = rng.uniform(-1.0, 10.0, n) * rng.choice([1.0, 1e-3, 1e3])
    # corrupt a random share of the beams with special values
    share = rng.choice([0.0, 0.0, 0.01, 0.2, 0.9])
    bad = rng.random(n) < share
    ranges = np.where(bad, rng.choice(SPECIALS, n), ranges)
    return Scan(ranges, angle_min, inc, range_min, range_max, stamp)


PARAMS = [
    preset("default"),
    preset("default").with_overrides(side="right", v_mps=0.2),
    preset("default").with_overrides(side="left"),
    preset("paper-wf"),
    preset("paper-cf").with_overrides(side="right"),
]


def _check(cmd: object, status: object, p: FollowerParams) -> None:
    v, w = cmd.v_mps, cmd.omega_radps  # type: ignore[attr-defined]
    assert math.isfinite(v) and math.isfinite(w), (v, w)
    assert 0.0 <= v <= p.limits.v_max_mps, v
    assert abs(w) <= p.limits.omega_max_radps, w
    assert isinstance(status.mode, Mode)  # type: ignore[attr-defined]
    est = status.estimate  # type: ignore[attr-defined]
    if est is not None:
        assert math.isfinite(est.variance_rad2) and est.variance_rad2 > 0.0, est.variance_rad2
        assert -math.pi < est.theta_err_rad <= math.pi


@settings(COMMON, max_examples=SEQUENCES)
@given(data=st.data(), which=st.integers(0, len(PARAMS) - 1), steps=st.integers(1, 10))
def test_random_step_sequences_give_bounded_finite_commands(data: st.DataObject, which: int, steps: int) -> None:
    p = PARAMS[which]
    f = ContourFollower(p)
    pose = Pose2D(
        data.draw(MODERATE),
        data.draw(st.one_of(st.floats(0.3, 0.8), st.floats(-0.8, -0.3), st.floats(-3.0, 3.0))),
        data.draw(st.one_of(st.floats(-0.8, 0.8), st.floats(-0.8, 0.8).map(lambda a: a + math.pi), MODERATE)),
    )
    t = data.draw(MODERATE)
    layout = data.draw(layouts())
    for _ in range(steps):
        if data.draw(st.integers(0, 9)) == 0:
            layout = data.draw(layouts())  # the scanner changes layout mid-run
        scan = data.draw(scans(layout, pose))
        odom = pose if data.draw(st.integers(0, 4)) else Pose2D(data.draw(FINITE), data.draw(FINITE), data.draw(FINITE))
        cmd, status = f.step(scan, odom, t)
        _check(cmd, status, p)
        dt = data.draw(st.sampled_from([p.dt_s, p.dt_s, 0.0, -0.1, 1.0, 1e-3]))
        t += dt
        # let the robot move as commanded (so that sequences follow the loop, not only noise)
        if math.isfinite(pose.theta_rad) and abs(pose.theta_rad) < 1e6:
            pose = unicycle(pose, cmd.v_mps, cmd.omega_radps, max(dt, 0.0))


@settings(COMMON, max_examples=300)
@given(
    angle_min=st.floats(),
    inc=st.floats(),
    range_min=st.floats(),
    range_max=st.floats(),
    stamp=st.floats(),
    n=st.integers(0, 5),
)
def test_scan_metadata_is_validated(
    angle_min: float, inc: float, range_min: float, range_max: float, stamp: float, n: int
) -> None:
    """Scan() either builds or raises InputError (never another exception) for any metadata."""
    meta = (angle_min, inc, range_min, range_max, stamp)
    try:
        s = Scan(np.ones(n), *meta)
    except InputError:
        ok = all(math.isfinite(x) for x in meta) and 0.0 <= range_min < range_max and (n <= 1 or inc != 0.0)
        assert not ok, meta
        return
    assert all(math.isfinite(x) for x in meta) and 0.0 <= s.range_min_m < s.range_max_m


@settings(COMMON, max_examples=1000)
@given(a=FINITE)
def test_wrap_angle_is_idempotent_and_in_range(a: float) -> None:
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    assert wrap_angle(w) == w
    if abs(a) < 1e6:
        turns = (a - w) / (2.0 * math.pi)
        assert abs(turns - round(turns)) < 1e-9


@settings(COMMON, max_examples=200)
@given(a=st.lists(FINITE, min_size=0, max_size=50))
def test_wrap_angle_array_matches_scalar(a: list[float]) -> None:
    out = wrap_angle(np.array(a, dtype=float))
    assert out.shape == (len(a),)
    assert [wrap_angle(x) for x in a] == out.tolist()


@pytest.mark.parametrize("fill", [np.inf, -np.inf, np.nan, 0.0, -1.0, 1e300])
def test_degenerate_constant_scans_over_a_long_run(fill: float) -> None:
    p = preset("default")
    f = ContourFollower(p)
    for k in range(60):
        cmd, status = f.step(
            Scan(np.full(181, fill), -math.pi / 2, math.pi / 180, 0.02, 8.0, 0.1 * k),
            Pose2D(0.0, 0.0, 0.05 * k),
            0.1 * k,
        )
        _check(cmd, status, p)
