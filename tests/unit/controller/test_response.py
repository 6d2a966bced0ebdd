"""The online turn-response fit (contourfollow.controller.response): what a crisp, a lagging and a rate-limited
drive measure."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers_kernel import rows_equal
from hypothesis import given, settings
from hypothesis import strategies as st

from contourfollow.controller import response
from contourfollow.controller import state as L
from contourfollow.controller.geometry import wrap_angle

DT = 0.1


def fresh() -> np.ndarray:
    """A state row that has measured nothing yet."""
    return L.fresh_state(0)[0]


def drive(
    tau_s: float = 0.0,
    alpha_radps2: float = math.inf,
    noise_frac: float = 0.05,
    steps: int = 600,
    seed: int = 0,
    heading0_rad: float = 0.0,
    step_sd_radps: float = 0.08,
) -> np.ndarray:
    """Fit the response of a drive (first-order lag tau after an angular-acceleration limit, multiplicative
    odometry noise) to a random walk of turn commands within +-0.5 rad/s, as the controller does step by step;
    the state row after the run."""
    rng = np.random.default_rng(seed)
    a = 1.0 if tau_s == 0.0 else -math.expm1(-DT / tau_s)
    sf, heading, applied, limited, cmd = fresh(), heading0_rad, 0.0, 0.0, 0.0
    for k in range(steps):
        response.measure(sf, float(wrap_angle(heading)), k * DT)
        cmd = float(np.clip(cmd + rng.normal(0.0, step_sd_radps), -0.5, 0.5))
        response.commanded(sf, cmd)
        limited = limited + float(np.clip(cmd - limited, -alpha_radps2 * DT, alpha_radps2 * DT))
        applied = applied + a * (limited - applied)
        heading += applied * (1.0 + noise_frac * rng.normal()) * DT
    return sf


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
    assert math.isnan(response.fraction(fresh()))
    assert math.isnan(response.fraction(drive(steps=5)))
    assert math.isfinite(response.fraction(drive(steps=200)))


def test_a_broken_heading_or_a_stalled_clock_gives_no_sample() -> None:
    s = fresh()
    response.measure(s, 0.0, 0.0)
    response.measure(s, 0.0, 0.1)
    response.commanded(s, 0.1)
    sums = [L.S_RESP_SXY, L.S_RESP_SXX]
    for bad_heading, t in ((math.nan, 0.2), (0.01, 0.1)):  # odometry NaN; the same stamp again
        after = s.copy()
        response.measure(after, bad_heading, t)
        assert rows_equal(after[sums], s[sums])
        assert math.isnan(after[L.S_RESP_RATE])
        # nor the step after it (no rate over the broken step to compare with)
        response.commanded(after, 0.2)
        response.measure(after, 0.02, t + 0.1)
        assert rows_equal(after[sums], s[sums])
    # the control: an unbroken step with the same command does give a sample
    good = s.copy()
    response.measure(good, 0.01, 0.2)
    assert not rows_equal(good[sums], s[sums])


@settings(max_examples=20, deadline=None)
@given(st.floats(-math.pi, math.pi))
def test_the_fit_does_not_depend_on_where_the_heading_wraps(heading0_rad: float) -> None:
    ref = response.fraction(drive(steps=300))
    assert response.fraction(drive(steps=300, heading0_rad=heading0_rad)) == pytest.approx(ref, abs=1e-9)


def test_the_recursive_fit_is_the_forgetting_least_squares_slope_over_the_asked_for_steps() -> None:
    """Oracle (the module's definition, in batch form): with r_k the rate measured over step k and a_k = c_{k-1} -
    r_{k-1} the change asked for at it (c the command), the steps with STEP_MIN <= |a_k| <= STEP_MAX are the
    samples, and sxy = sum FORGET^(m - j) a_j (r_j - r_{j-1}), sxx = sum FORGET^(m - j) a_j^2 over samples j = 1..m.
    Random commands within +-1 rad/s (many outside the fitted band), some steps without a command."""
    rng = np.random.default_rng(1)
    sf = fresh()
    heading, headings, commands = 0.0, [], []
    for k in range(300):
        h = float(wrap_angle(heading))
        response.measure(sf, h, k * DT)
        cmd = float(rng.uniform(-1.0, 1.0)) if k % 7 else math.nan  # some steps without a command
        response.commanded(sf, cmd)  # NaN: no command at this step
        headings.append(h)
        commands.append(cmd)
        heading += (0.0 if math.isnan(cmd) else cmd) * DT * (1.0 + 0.05 * rng.normal())
    rate = np.array([math.nan] + [float(wrap_angle(b - a)) / DT for a, b in zip(headings, headings[1:], strict=False)])
    asked = np.full(rate.size, math.nan)
    asked[1:] = np.array(commands[:-1]) - rate[:-1]
    with np.errstate(invalid="ignore"):
        sample = (response.STEP_MIN_RADPS <= np.abs(asked)) & (np.abs(asked) <= response.STEP_MAX_RADPS)
    j = np.flatnonzero(sample)
    assert 30 < j.size < 250  # both samples and steps passed over (outside the band, or without a command)
    w = response.FORGET ** (j.size - 1 - np.arange(j.size))
    sxy = float(np.sum(w * asked[j] * (rate[j] - rate[j - 1])))
    sxx = float(np.sum(w * asked[j] ** 2))
    assert (sf[L.S_RESP_SXY], sf[L.S_RESP_SXX]) == pytest.approx((sxy, sxx), rel=1e-9)
    assert response.fraction(sf) == pytest.approx(sxy / sxx, rel=1e-9)
