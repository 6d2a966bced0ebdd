"""Property tests of the simulator kernels (hypothesis)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from contourfollow.sim import raycast as rc
from contourfollow.sim.robot import RobotParams, integrate_unicycle, limit_command
from contourfollow.sim.world import SegmentWorld

coord = st.floats(-10.0, 10.0, allow_nan=False)
segment = st.tuples(coord, coord, coord, coord)


@settings(max_examples=60, deadline=None)
@given(
    segs=st.lists(segment, min_size=1, max_size=40),
    seed=st.integers(0, 2**31 - 1),
    cell=st.sampled_from([None, 0.3, 1.0, 5.0]),
)
def test_fast_cast_equals_reference(segs: list[tuple[float, ...]], seed: int, cell: float | None) -> None:
    w = SegmentWorld(np.array(segs), cell_m=cell)
    rng = np.random.default_rng(seed)
    o = rng.uniform(-12, 12, (6, 2))
    ang = rng.uniform(-np.pi, np.pi, (6, 64))
    fast = w.cast(o, ang, 9.0)
    ref = rc.cast_reference(w.segments, o, ang, 9.0)
    assert np.array_equal(np.isinf(fast), np.isinf(ref))
    fin = np.isfinite(ref)
    assert np.all(np.abs(fast[fin] - ref[fin]) <= 1e-9)
    assert np.all(ref[fin] >= 0.0)
    c = w.clearance(o)
    np.testing.assert_allclose(c, rc.clearance_reference(w.segments, o), atol=1e-12)
    # nothing can be hit closer than the clearance
    assert np.all(np.nan_to_num(ref, posinf=1e9).min(axis=1) >= c - 1e-9)


@settings(max_examples=100, deadline=None)
@given(v=st.floats(-1.2, 1.2), w=st.floats(-5.2, 5.2), dt=st.floats(0.001, 1.0), th=st.floats(-3.14, 3.14))
def test_two_half_steps_equal_one_step(v: float, w: float, dt: float, th: float) -> None:
    p0 = np.array([[0.1, -0.2, th]])
    one = integrate_unicycle(p0, np.array([v]), np.array([w]), dt)
    two = integrate_unicycle(
        integrate_unicycle(p0, np.array([v]), np.array([w]), dt / 2), np.array([v]), np.array([w]), dt / 2
    )
    assert np.abs(one[0, :2] - two[0, :2]).max() < 1e-12
    assert abs(np.angle(np.exp(1j * (one[0, 2] - two[0, 2])))) < 1e-12


@settings(max_examples=100, deadline=None)
@given(
    req=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    prev=st.tuples(st.floats(-1.2, 1.2), st.floats(-5.2, 5.2)),
    dt=st.floats(0.01, 0.5),
)
def test_limited_command_respects_all_bounds(req: tuple[float, float], prev: tuple[float, float], dt: float) -> None:
    rp = RobotParams()
    v, w = limit_command(np.array([req[0]]), np.array([req[1]]), np.array([prev[0]]), np.array([prev[1]]), dt, rp)
    assert abs(v[0]) <= rp.v_max_mps and abs(w[0]) <= rp.omega_max_radps
    assert abs(v[0] - prev[0]) <= rp.accel_max_mps2 * dt + 1e-12
    assert abs(w[0] - prev[1]) <= rp.alpha_max_radps2 * dt + 1e-12
