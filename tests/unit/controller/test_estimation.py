"""Decentralized Kalman filter of the wall angle (eqs. 4-11 with the fixes of NOTES.md item 4)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from contourfollow.controller import estimation
from contourfollow.controller.geometry import wrap_angle
from contourfollow.controller.params import FilterParams

DT = 0.1
DEFAULT = FilterParams()
# the paper's filter: no process noise and no rate prediction (FilterParams docstring)
LITERAL = dataclasses.replace(DEFAULT, q_rad2=0.0, predict_rate=False)
N = estimation.n_beams(DEFAULT)


def test_n_beams_counts_the_wall_beams() -> None:
    assert N == DEFAULT.last_beam_deg - DEFAULT.first_beam_deg + 1
    assert estimation.n_beams(FilterParams(first_beam_deg=6, last_beam_deg=15)) == 10  # the paper's 6..15 deg


@pytest.mark.parametrize("params", [DEFAULT, LITERAL], ids=["default-Q", "Q=0"])
@pytest.mark.parametrize("value", [0.3, -2.0, 3.1])
def test_constant_measurements_converge_to_them(params: FilterParams, value: float) -> None:
    # start off by 60 % of the innovation gate (a larger jump is a new wall: reset), then feed a constant value
    offset = 0.6 * params.gate_rad
    state = estimation.reset(np.full(N, value - offset), params)
    for _ in range(300):
        state = estimation.update(state, np.full(N, value), params, DT)
    assert abs(wrap_angle(state.theta_rad - value)) < 1e-3
    np.testing.assert_allclose(wrap_angle(state.local_rad - value), 0.0, atol=1e-3)
    assert state.p_rad2 > 0.0


def test_constant_measurements_exact_start_stays_exact() -> None:
    state = estimation.reset(np.full(N, 0.7), DEFAULT)
    assert state.theta_rad == pytest.approx(0.7)
    for _ in range(50):
        state = estimation.update(state, np.full(N, 0.7), DEFAULT, DT)
    assert state.theta_rad == pytest.approx(0.7, abs=1e-12)
    assert state.rate_radps == pytest.approx(0.0, abs=1e-12)


def test_q_zero_variance_decreases_monotonically() -> None:
    rng = np.random.default_rng(3)
    state = estimation.reset(np.full(N, 0.2), LITERAL)
    p = [state.p_rad2]
    for _ in range(200):
        state = estimation.update(state, 0.2 + 0.01 * rng.standard_normal(N), LITERAL, DT)
        p.append(state.p_rad2)
    p_arr = np.array(p)
    assert (np.diff(p_arr) < 0).all(), "with Q = 0 the information only grows: P must fall on every update"
    assert p_arr[-1] < 1e-3 * p_arr[0]


def test_default_q_variance_settles_to_a_positive_floor() -> None:
    state = estimation.reset(np.full(N, 0.2), DEFAULT)
    for _ in range(300):
        state = estimation.update(state, np.full(N, 0.2), DEFAULT, DT)
    p_end = state.p_rad2
    state = estimation.update(state, np.full(N, 0.2), DEFAULT, DT)
    assert 1e-6 < p_end < DEFAULT.p_init_rad2
    assert state.p_rad2 == pytest.approx(p_end, rel=1e-6)  # steady state, not frozen at 0


@pytest.mark.parametrize("params", [DEFAULT, LITERAL], ids=["default-Q", "Q=0"])
def test_innovation_is_wrapped_near_pi(params: FilterParams) -> None:
    """Measurements alternating pi - 0.01 and -pi + 0.01 average to ~pi, not to 0."""
    z_a = np.full(N, math.pi - 0.01)
    z_b = np.full(N, -math.pi + 0.01)
    state = estimation.reset(np.where(np.arange(N) % 2 == 0, z_a, z_b), params)
    assert abs(wrap_angle(state.theta_rad - math.pi)) < 0.011  # the circular mean at reset
    for k in range(100):
        state = estimation.update(state, z_a if k % 2 == 0 else z_b, params, DT)
        assert abs(wrap_angle(state.theta_rad - math.pi)) < 0.011
        assert np.all(np.abs(wrap_angle(state.local_rad - math.pi)) < 0.011)
    assert abs(state.rate_radps) < 0.2  # no spurious 2 pi jumps in theta_wall'


def test_a_wall_crossing_pi_is_tracked_without_a_jump() -> None:
    state = estimation.reset(np.full(N, 3.0), DEFAULT)
    true = 3.0
    for _ in range(100):
        true = float(wrap_angle(true + 0.01))  # crosses +pi -> -pi
        state = estimation.update(state, np.full(N, true), DEFAULT, DT)
        assert abs(wrap_angle(state.theta_rad - true)) < 0.02
    assert true < 0  # the test did cross the cut


def test_missing_beams_and_gate() -> None:
    state = estimation.reset(np.full(N, 0.0), DEFAULT)
    z = np.full(N, np.nan)
    z[0] = 0.05
    z[1] = 2.0  # innovation 2.0 rad > gate: skipped
    assert DEFAULT.gate_rad < 2.0
    new = estimation.update(state, z, DEFAULT, DT)
    assert 0.0 < new.theta_rad < 0.05
    assert new.local_rad[1] == pytest.approx(0.0)  # the gated beam kept its prior
    z_missing = z.copy()
    z_missing[1] = np.nan
    same = estimation.update(state, z_missing, DEFAULT, DT)
    assert new.theta_rad == same.theta_rad  # a gated beam counts exactly as a missing one
    assert new.p_rad2 == same.p_rad2


def test_predict_only_grows_variance_by_q() -> None:
    state = estimation.reset(np.full(N, 0.1), DEFAULT)
    new = estimation.predict_only(state, DEFAULT)
    assert new.p_rad2 == pytest.approx(state.p_rad2 + DEFAULT.q_rad2)
    assert new.theta_rad == state.theta_rad


def test_clip_rate() -> None:
    assert estimation.clip_rate(0.9, 0.4) == 0.4
    assert estimation.clip_rate(-0.9, 0.4) == -0.4
    assert estimation.clip_rate(0.1, 0.4) == 0.1
    assert estimation.clip_rate(0.1, -0.2) == 0.0  # a negative bound admits no rate


# --------------------------------------------------------------------------- lag on a smoothly turning wall
def _track(params: FilterParams, total_rad: float = math.pi / 2, duration_s: float = 20.0) -> np.ndarray:
    """|fused theta - true wall direction| on every step for a wall turning at a constant rate (noise-free)."""
    rate = total_rad / duration_s
    state = estimation.reset(np.zeros(N), params)
    errs = []
    for k in range(1, int(round(duration_s / DT)) + 1):
        true = rate * k * DT
        state = estimation.update(state, np.full(N, true), params, DT)
        errs.append(abs(float(wrap_angle(state.theta_rad - true))))
    return np.degrees(np.array(errs))


def test_literal_filter_lags_a_turning_wall() -> None:
    err = _track(LITERAL)
    assert err.max() > 10.0, f"the Q = 0 filter should freeze; max lag only {err.max():.2f} deg"


def test_fixed_filter_tracks_a_turning_wall_within_2_deg() -> None:
    err = _track(DEFAULT)
    assert err.max() < 2.0, f"default Q = {DEFAULT.q_rad2}: max lag {err.max():.2f} deg"


def test_fixed_filter_rate_estimates_the_turn_rate() -> None:
    rate = (math.pi / 2) / 20.0
    state = estimation.reset(np.zeros(N), DEFAULT)
    for k in range(1, 201):
        state = estimation.update(state, np.full(N, rate * k * DT), DEFAULT, DT)
    assert state.rate_radps == pytest.approx(rate, rel=0.02)
