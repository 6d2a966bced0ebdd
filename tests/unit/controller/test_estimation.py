"""Decentralized Kalman filter of the wall angle (eqs. 4-11 with the fixes of erratum E4, docs/theory.md)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers_kernel import Filter

from contourfollow.controller import estimation
from contourfollow.controller import state as L
from contourfollow.controller.geometry import wrap_angle
from contourfollow.controller.params import FilterParams

DT = 0.1
DEFAULT = FilterParams()
# the paper's filter: no process noise and no rate prediction (FilterParams docstring)
LITERAL = dataclasses.replace(DEFAULT, q_rad2=0.0, predict_rate=False)
N = DEFAULT.last_beam_deg - DEFAULT.first_beam_deg + 1  # nk: one local filter per wall beam


@pytest.mark.parametrize(
    "params, nk", [(DEFAULT, N), (FilterParams(first_beam_deg=6, last_beam_deg=15), 10)], ids=["default", "paper-6..15"]
)  # the paper's 6..15 deg: ten local filters
def test_one_local_filter_per_wall_beam(params: FilterParams, nk: int) -> None:
    f = Filter(params)
    assert f.nk == nk <= L.NK_MAX  # the state row holds at most NK_MAX local filters
    f.reset(np.full(nk, 0.3))
    locals_ = f.sf[L.S_KF_LOCAL : L.S_KF_LOCAL + L.NK_MAX]
    assert np.isfinite(locals_[:nk]).all()  # the filter started nk local filters on the row ...
    assert np.isnan(locals_[nk:]).all()  # ... and touched none beyond them
    assert f.p_rad2 == pytest.approx(params.p_init_rad2 / nk)  # the fused prior counts nk measurements


@pytest.mark.parametrize("params", [DEFAULT, LITERAL], ids=["default-Q", "Q=0"])
@pytest.mark.parametrize("value", [0.3, -2.0, 3.1])
def test_constant_measurements_converge_to_them(params: FilterParams, value: float) -> None:
    # start off by 60 % of the innovation gate (a larger jump is a new wall: reset), then feed a constant value
    offset = 0.6 * params.gate_rad
    state = Filter(params).reset(np.full(N, value - offset))
    for _ in range(300):
        state.update(np.full(N, value), DT)
    assert abs(wrap_angle(state.theta_rad - value)) < 1e-3
    np.testing.assert_allclose(wrap_angle(state.local_rad - value), 0.0, atol=1e-3)
    assert state.p_rad2 > 0.0


def test_constant_measurements_exact_start_stays_exact() -> None:
    state = Filter(DEFAULT).reset(np.full(N, 0.7))
    assert state.theta_rad == pytest.approx(0.7)
    for _ in range(50):
        state.update(np.full(N, 0.7), DT)
    assert state.theta_rad == pytest.approx(0.7, abs=1e-12)
    assert state.rate_radps == pytest.approx(0.0, abs=1e-12)


def test_q_zero_variance_decreases_monotonically() -> None:
    rng = np.random.default_rng(3)
    state = Filter(LITERAL).reset(np.full(N, 0.2))
    p = [state.p_rad2]
    for _ in range(200):
        state.update(0.2 + 0.01 * rng.standard_normal(N), DT)
        p.append(state.p_rad2)
    p_arr = np.array(p)
    assert (np.diff(p_arr) < 0).all(), "with Q = 0 the information only grows: P must fall on every update"
    assert p_arr[-1] < 1e-3 * p_arr[0]


def test_default_q_variance_settles_to_a_positive_floor() -> None:
    state = Filter(DEFAULT).reset(np.full(N, 0.2))
    for _ in range(300):
        state.update(np.full(N, 0.2), DT)
    p_end = state.p_rad2
    state.update(np.full(N, 0.2), DT)
    assert 1e-6 < p_end < DEFAULT.p_init_rad2
    assert state.p_rad2 == pytest.approx(p_end, rel=1e-6)  # steady state, not frozen at 0


@pytest.mark.parametrize("params", [DEFAULT, LITERAL], ids=["default-Q", "Q=0"])
def test_innovation_is_wrapped_near_pi(params: FilterParams) -> None:
    """Measurements alternating pi - 0.01 and -pi + 0.01 average to ~pi, not to 0."""
    z_a = np.full(N, math.pi - 0.01)
    z_b = np.full(N, -math.pi + 0.01)
    state = Filter(params).reset(np.where(np.arange(N) % 2 == 0, z_a, z_b))
    assert abs(wrap_angle(state.theta_rad - math.pi)) < 0.011  # the circular mean at reset
    for k in range(100):
        state.update(z_a if k % 2 == 0 else z_b, DT)
        assert abs(wrap_angle(state.theta_rad - math.pi)) < 0.011
        assert np.all(np.abs(wrap_angle(state.local_rad - math.pi)) < 0.011)
    assert abs(state.rate_radps) < 0.2  # no spurious 2 pi jumps in theta_wall'


def test_a_wall_crossing_pi_is_tracked_without_a_jump() -> None:
    state = Filter(DEFAULT).reset(np.full(N, 3.0))
    true = 3.0
    for _ in range(100):
        true = float(wrap_angle(true + 0.01))  # crosses +pi -> -pi
        state.update(np.full(N, true), DT)
        assert abs(wrap_angle(state.theta_rad - true)) < 0.02
    assert true < 0  # the test did cross the cut


def test_missing_beams_and_gate() -> None:
    state = Filter(DEFAULT).reset(np.full(N, 0.0))
    z = np.full(N, np.nan)
    z[0] = 0.05
    z[1] = 2.0  # innovation 2.0 rad > gate: skipped
    assert DEFAULT.gate_rad < 2.0
    new = state.copy().update(z, DT)
    assert 0.0 < new.theta_rad < 0.05
    assert new.local_rad[1] == pytest.approx(0.0)  # the gated beam kept its prior
    z_missing = z.copy()
    z_missing[1] = np.nan
    same = state.copy().update(z_missing, DT)
    assert new.theta_rad == same.theta_rad  # a gated beam counts exactly as a missing one
    assert new.p_rad2 == same.p_rad2


def test_predict_only_grows_variance_by_q() -> None:
    state = Filter(DEFAULT).reset(np.full(N, 0.1))
    new = state.copy().predict_only()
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
    state = Filter(params).reset(np.zeros(N))
    errs = []
    for k in range(1, int(round(duration_s / DT)) + 1):
        true = rate * k * DT
        state.update(np.full(N, true), DT)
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
    state = Filter(DEFAULT).reset(np.zeros(N))
    for k in range(1, 201):
        state.update(np.full(N, rate * k * DT), DT)
    assert state.rate_radps == pytest.approx(rate, rel=0.02)
