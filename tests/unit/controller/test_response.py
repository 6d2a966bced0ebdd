"""The online turn-response fit (contourfollow.controller.response): what a crisp, a lagging and a rate-limited drive measure."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from contourfollow.controller import response
from contourfollow.controller.geometry import wrap_angle

DT = 0.1


def drive(tau_s: float = 0.0, alpha_radps2: float = math.inf, noise_frac: float = 0.05, steps: int = 600,
          seed: int = 0, heading0_rad: float = 0.0, step_sd_radps: float = 0.08) -> response.ResponseState:
    """Fit the response of a drive (first-order lag tau after an angular-acceleration limit, multiplicative
    odometry noise) to a random walk of turn commands within +-0.5 rad/s, as the controller does step by step."""
    rng = np.random.default_rng(seed)
    a = 1.0 if tau_s == 0.0 else -math.expm1(-DT / tau_s)
    state, heading, applied, limited, cmd = response.ResponseState(), heading0_rad, 0.0, 0.0, 0.0
    for k in range(steps):
        state = response.measure(state, float(wrap_angle(heading)), k * DT)
        cmd = float(np.clip(cmd + rng.normal(0.0, step_sd_radps), -0.5, 0.5))
        state = response.commanded(state, cmd)
        limited = limited + float(np.clip(cmd - limited, -alpha_radps2 * DT, alpha_radps2 * DT))
        applied = applied + a * (limited - applied)
        heading += applied * (1.0 + noise_frac * rng.normal()) * DT
    return state


@pytest.mark.parametrize("seed", range(3))
def test_a_crisp_drive_shows_the_whole_change_of_command(seed: int) -> None:
    assert response.fraction(drive(seed=seed)) == pytest.approx(1.0, abs=0.03)


@pytest.mark.parametrize("tau_s", [0.05, 0.1, 0.2])
def test_a_lagging_drive_shows_one_minus_exp_of_minus_dt_over_tau(tau_s: float) -> None:
    expected = -math.expm1(-DT / tau_s)  # 0.86, 0.63, 0.39
    assert response.fraction(drive(tau_s=tau_s, noise_frac=0.0)) == pytest.approx(expected, abs=1e-9)
    # odometry noise in the measured rate pulls the slope towards 1, by a few hundredths
    assert expected - 0.01 < response.fraction(drive(tau_s=tau_s)) < expected + 0.07


def test_an_acceleration_limit_below_the_fitted_steps_reads_as_a_slower_drive() -> None:
    # 2 rad/s^2 passes every fitted step (<= 0.2 rad/s in 0.1 s); 1 rad/s^2 clips the larger ones
    crisp, limited = (response.fraction(drive(alpha_radps2=a, step_sd_radps=0.15)) for a in (2.0, 1.0))
    assert crisp == pytest.approx(1.0, abs=0.03)
    assert limited < 0.9


def test_no_fraction_until_enough_steps_were_fitted() -> None:
    assert math.isnan(response.fraction(response.ResponseState()))
    assert math.isnan(response.fraction(drive(steps=5)))
    assert math.isfinite(response.fraction(drive(steps=200)))


def test_a_broken_heading_or_a_stalled_clock_gives_no_sample() -> None:
    s = response.commanded(response.measure(response.measure(response.ResponseState(), 0.0, 0.0), 0.0, 0.1), 0.1)
    for bad_heading, t in ((math.nan, 0.2), (0.01, 0.1)):  # odometry NaN; the same stamp again
        after = response.measure(s, bad_heading, t)
        assert (after.sxy, after.sxx) == (s.sxy, s.sxx)
        assert math.isnan(after.rate_radps)
        # nor the step after it (no rate over the broken step to compare with)
        nxt = response.measure(response.commanded(after, 0.2), 0.02, t + 0.1)
        assert (nxt.sxy, nxt.sxx) == (s.sxy, s.sxx)


@settings(max_examples=20, deadline=None)
@given(st.floats(-math.pi, math.pi))
def test_the_fit_does_not_depend_on_where_the_heading_wraps(heading0_rad: float) -> None:
    ref = response.fraction(drive(steps=300))
    assert response.fraction(drive(steps=300, heading0_rad=heading0_rad)) == pytest.approx(ref, abs=1e-9)


def test_compiled_fit_equals_the_reference() -> None:
    pytest.importorskip("numba")
    from contourfollow.controller.compiled import jitcache, layout

    jitcache.refresh()  # before the kernel module loads its cached machine code
    from contourfollow.controller.compiled import _kresponse as kr

    rng = np.random.default_rng(1)
    sf, _ = layout.fresh_state(0)
    state = response.ResponseState()
    heading = 0.0
    for k in range(300):
        t = k * DT
        state = response.measure(state, float(wrap_angle(heading)), t)
        kr.measure(sf, float(wrap_angle(heading)), t)
        cmd = float(rng.uniform(-1.0, 1.0)) if k % 7 else math.nan  # some steps without a command
        state = response.commanded(state, cmd)
        sf[layout.S_RESP_COMMAND] = cmd
        heading += (0.0 if math.isnan(cmd) else cmd) * DT * (1.0 + 0.05 * rng.normal())
    assert (sf[layout.S_RESP_SXY], sf[layout.S_RESP_SXX]) == pytest.approx((state.sxy, state.sxx), rel=1e-12)
    assert kr.fraction(sf) == pytest.approx(response.fraction(state), rel=1e-12)
