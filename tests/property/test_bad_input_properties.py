"""Bad input, generated: the controller's command stays finite and within its limits, and invalid inputs raise
InputError (never another exception).

Each step sequence mixes scans that are all NaN, all +inf, all -inf, empty, negative, huge (1e300), zero, random
junk, a real wall with corrupted beams, and scans whose length changes from step to step, with odometry that is
non-finite, jumps (teleports, heading flips) or stands still. One run of this file steps the controller with more
than 10,000 such scans (counted, and checked by the last test).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from helpers_wall import scan_of_lines, unicycle
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import preset
from contourfollow.errors import InputError
from contourfollow.io.rosmsg import msg_to_scan
from contourfollow.types import Pose2D, Scan

COMMON = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
EXAMPLES, STEPS = 1300, 8  # >= 10,000 scans in one run (~1300 x 8)
KINDS = ("nan", "inf", "-inf", "empty", "negative", "huge", "zero", "junk", "wall", "wall", "wrong_length")
ODOM = ("same", "same", "moved", "nan", "inf", "jump", "flip")
PARAMS = [preset("default"), preset("default").with_overrides(side="left"), preset("paper-cf")]
COUNT = {"scans": 0, "kinds": set()}
ANG = -math.pi / 2 + math.pi / 180 * np.arange(181)


def _ranges(kind: str, pose: Pose2D, rng: np.random.Generator) -> np.ndarray:
    n = 181
    if kind == "nan":
        return np.full(n, np.nan)
    if kind == "inf":
        return np.full(n, np.inf)
    if kind == "-inf":
        return np.full(n, -np.inf)
    if kind == "empty":
        return np.zeros(0)
    if kind == "negative":
        return -rng.uniform(0.0, 10.0, n)
    if kind == "huge":
        return np.full(n, 1e300) * rng.choice([1.0, -1.0], n)
    if kind == "zero":
        return np.zeros(n)
    if kind == "junk":
        return rng.choice([np.nan, np.inf, -np.inf, -1.0, 0.0, 1e300, 5e-324, 0.5, 3.0], n)
    if kind == "wrong_length":  # a scanner whose layout changes: 1..1500 beams over the same angles
        m = int(rng.integers(1, 1500))
        return rng.uniform(0.0, 5.0, m)
    with np.errstate(all="ignore"):
        r = scan_of_lines(pose, [(0.0, 1.0, 0.0)], ANG) if math.isfinite(pose.theta_rad) else np.full(n, np.inf)
    bad = rng.random(n) < rng.choice([0.0, 0.1, 0.5])
    return np.where(bad, rng.choice([np.nan, np.inf, -1.0, 1e300], n), r)


def _odom(kind: str, pose: Pose2D, rng: np.random.Generator) -> Pose2D:
    if kind == "nan":
        return Pose2D(math.nan, pose.y_m, pose.theta_rad)
    if kind == "inf":
        return Pose2D(pose.x_m, math.inf, -math.inf)
    if kind == "jump":
        return Pose2D(*(rng.uniform(-1e6, 1e6, 2)), float(rng.uniform(-1e3, 1e3)))
    if kind == "flip":
        return Pose2D(pose.x_m, pose.y_m, pose.theta_rad + math.pi)
    if kind == "moved":
        return Pose2D(pose.x_m + 0.05, pose.y_m, pose.theta_rad)
    return pose


@settings(COMMON, max_examples=EXAMPLES)
@given(
    which=st.integers(0, len(PARAMS) - 1),
    seed=st.integers(0, 2**32 - 1),
    kinds=st.lists(st.sampled_from(KINDS), min_size=STEPS, max_size=STEPS),
    odoms=st.lists(st.sampled_from(ODOM), min_size=STEPS, max_size=STEPS),
    y0=st.floats(0.3, 0.9),
    dts=st.sampled_from([0.1, 0.0, -0.1, 1e-3, 5.0]),
)
def test_bad_scans_and_odometry_never_give_a_bad_command(
    which: int, seed: int, kinds: list[str], odoms: list[str], y0: float, dts: float
) -> None:
    p = PARAMS[which]
    lim = p.limits
    f = ContourFollower(p)
    rng = np.random.default_rng(seed)
    pose, t = Pose2D(0.0, y0, 0.0), 0.0
    for kind, ok in zip(kinds, odoms, strict=False):
        r = _ranges(kind, pose, rng)
        scan = Scan(r, -math.pi / 2, math.pi / max(1, r.size - 1), 0.02, 8.0, t)
        cmd, status = f.step(scan, _odom(ok, pose, rng), t)
        COUNT["scans"] += 1
        COUNT["kinds"].add(kind)
        assert math.isfinite(cmd.v_mps) and math.isfinite(cmd.omega_radps), (kind, ok, cmd)
        assert 0.0 <= cmd.v_mps <= lim.v_max_mps and abs(cmd.omega_radps) <= lim.omega_max_radps, (kind, ok, cmd)
        if ok in ("nan", "inf"):  # non-finite odometry: the watchdog stops the robot and says why
            assert (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0) and "odometry" in status.switch_reason
        pose = unicycle(pose, cmd.v_mps, cmd.omega_radps, 0.1)
        t += dts if dts > 0 else 0.1 * (dts == 0.0)


JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=3),
    st.floats(),
    st.integers(-(10**30), 10**30),
    st.complex_numbers(max_magnitude=10),
    st.lists(st.floats(), max_size=3),
)


@settings(COMMON, max_examples=400)
@given(
    ranges=st.one_of(JUNK, st.lists(st.one_of(st.floats(), st.text(max_size=1)), max_size=4)),
    a0=JUNK,
    inc=JUNK,
    rmin=JUNK,
    rmax=JUNK,
    stamp=JUNK,
)
def test_scan_of_anything_builds_or_raises_input_error(
    ranges: object, a0: object, inc: object, rmin: object, rmax: object, stamp: object
) -> None:
    try:
        s = Scan(ranges, a0, inc, rmin, rmax, stamp)  # type: ignore[arg-type]
    except InputError as exc:
        assert str(exc).startswith("Scan") and "\n" not in str(exc)
        return
    assert s.ranges_m.ndim == 1 and s.ranges_m.dtype == float
    assert all(math.isfinite(v) for v in (s.angle_min_rad, s.angle_increment_rad, s.range_min_m, s.range_max_m))


@settings(COMMON, max_examples=300)
@given(x=JUNK, y=JUNK, th=JUNK)
def test_pose_of_anything_builds_or_raises_input_error(x: object, y: object, th: object) -> None:
    try:
        p = Pose2D(x, y, th)  # type: ignore[arg-type]
    except InputError as exc:
        assert str(exc).startswith("Pose2D.")
        return
    assert all(isinstance(v, float) for v in (p.x_m, p.y_m, p.theta_rad))
    cmd, _ = ContourFollower(PARAMS[0]).step(Scan(np.full(181, 1.0), -math.pi / 2, math.pi / 180, 0.02, 8.0), p, 0.0)
    assert math.isfinite(cmd.v_mps) and math.isfinite(cmd.omega_radps)


@settings(COMMON, max_examples=300)
@given(n=st.integers(0, 400), a0=st.floats(-4.0, 4.0), span=st.floats(0.1, 6.3), beams=st.integers(2, 400))
def test_laser_scan_message_with_ranges_not_matching_its_angles_is_refused(
    n: int, a0: float, span: float, beams: int
) -> None:
    inc = span / (beams - 1)
    msg = SimpleNamespace(
        ranges=np.full(n, 1.0), angle_min=a0, angle_max=a0 + span, angle_increment=inc, range_min=0.02, range_max=8.0
    )
    try:
        scan = msg_to_scan(msg, stamp_s=0.0)
    except InputError as exc:
        assert f"LaserScan has {n} ranges but its angles make" in str(exc)
        assert n > 1 and abs(n - beams) > 1
        return
    assert scan.n_beams == n and (n <= 1 or abs(n - beams) <= 1)


@settings(COMMON, max_examples=200)
@given(t=st.sampled_from([math.nan, math.inf, -math.inf]))
def test_non_finite_time_raises_input_error(t: float) -> None:
    f = ContourFollower(PARAMS[0])
    try:
        f.step(Scan(np.ones(181), -math.pi / 2, math.pi / 180, 0.02, 8.0), Pose2D(0.0, 0.5, 0.0), t)
    except InputError as exc:
        assert "t_s must be a finite number" in str(exc)
    else:
        raise AssertionError("a non-finite time was accepted")


def test_zz_at_least_10000_bad_scans_were_generated() -> None:
    """Runs last in this file; counts the scans the first test fed to the controller in this session."""
    if COUNT["scans"] == 0:
        import pytest

        pytest.skip("the generating test did not run in this session (selected alone)")
    assert COUNT["scans"] >= 10_000, COUNT["scans"]
    assert COUNT["kinds"] == set(KINDS)
