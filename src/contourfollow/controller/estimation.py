"""Decentralized Kalman filter of the wall angle (eqs. 4-11) with the fixes of NOTES.md item 4, and theta_wall'.

Each wall beam i (6..15 deg) gives a sequence of angle measurements z_i (eq. 3). A local filter per beam keeps the
running mean and variance R_i of its sequence (eqs. 5-6) and a filtered angle with variance P_i (eqs. 7-8); a
master filter fuses the local results (eqs. 9-10). As printed, the priors are the previous posteriors (eq. 11,
M = P): information only grows and the filter freezes. Here the prior adds process noise Q (M = P + Q; Q = 0 is the
paper's filter), innovations are wrapped to (-pi, pi], R_i has a floor, a measurement whose innovation exceeds a
gate is skipped, and :func:`reset` starts again on a new wall.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from contourfollow.controller.geometry import circular_mean, wrap_angle
from contourfollow.controller.params import FilterParams


@dataclass(frozen=True)
class FilterState:
    """State of the local filters (arrays over beams) and the master filter."""

    mean_rad: np.ndarray  # running mean of each sequence (eq. 5)
    r_rad2: np.ndarray  # running variance of each sequence (eq. 6)
    local_rad: np.ndarray  # theta_wall^{i,OPT} (eq. 8)
    local_p_rad2: np.ndarray  # P^i (eq. 7)
    theta_rad: float  # fused theta_wall (eq. 9)
    p_rad2: float  # P (eq. 10)
    rate_radps: float  # filtered theta_wall'
    initialised: bool
    rejected_steps: int = 0  # consecutive cycles in which the gate rejected every beam


def n_beams(params: FilterParams) -> int:
    """Number of local filters (beams first_beam_deg..last_beam_deg)."""
    return params.last_beam_deg - params.first_beam_deg + 1


def empty_state(params: FilterParams) -> FilterState:
    """A filter that has seen nothing yet."""
    n = n_beams(params)
    nan = np.full(n, np.nan)
    return FilterState(nan, np.full(n, params.r_init_rad2), nan, np.full(n, params.p_init_rad2), np.nan,
                       params.p_init_rad2, 0.0, False)


def reset(z_rad: np.ndarray, params: FilterParams) -> FilterState:
    """Start the filter on a new wall from one set of per-beam measurements (NaN = missing).

    The fused angle starts at the circular mean of the valid measurements; missing beams start there too.
    """
    z = np.asarray(z_rad, dtype=float)
    centre = circular_mean(z)
    if not np.isfinite(centre):
        return empty_state(params)
    start = np.where(np.isfinite(z), z, centre)
    n = z.size
    return FilterState(
        mean_rad=start.copy(),
        r_rad2=np.full(n, params.r_init_rad2),
        local_rad=start.copy(),
        local_p_rad2=np.full(n, params.p_init_rad2),
        theta_rad=centre,
        p_rad2=params.p_init_rad2 / max(1, int(np.isfinite(z).sum())),
        rate_radps=0.0,
        initialised=True,
    )


def update(state: FilterState, z_rad: np.ndarray, params: FilterParams, dt_s: float) -> FilterState:
    """One filter cycle with the per-beam measurements ``z_rad`` (NaN = missing); returns the new state.

    A beam is used when its measurement is finite and its wrapped innovation against the fused prior is within
    ``gate_rad``. With no usable beam the angle and rate are held and the variances grow by Q; after
    ``max_rejected_steps`` such cycles in a row the filter restarts from the measurements (gate lock-out).
    """
    z = np.asarray(z_rad, dtype=float)
    if not state.initialised:
        return reset(z, params)
    q = params.q_rad2
    # priors (eq. 11 with process noise; with predict_rate the wall keeps turning at its estimated rate)
    turn = state.rate_radps * dt_s if params.predict_rate else 0.0
    m_i, big_m_i = np.asarray(wrap_angle(state.local_rad + turn), dtype=float), state.local_p_rad2 + q
    m, big_m = float(wrap_angle(state.theta_rad + turn)), state.p_rad2 + q
    innov_master = wrap_angle(z - m)
    use = np.isfinite(z) & (np.abs(np.nan_to_num(innov_master, nan=np.inf)) <= params.gate_rad)
    if not use.any():
        # nothing agrees with the prior (e.g. the beams see past a corner): hold, do not extrapolate the turn;
        # after max_rejected_steps such cycles the prior is taken to be wrong and the filter restarts (no lock-out)
        if np.isfinite(z).any() and state.rejected_steps + 1 > params.max_rejected_steps:
            return reset(z, params)
        return replace(predict_only(state, params), rejected_steps=state.rejected_steps + 1)

    # running mean and variance of each sequence (eqs. 5-6), on wrapped innovations
    dev = np.where(use, wrap_angle(z - state.mean_rad), 0.0)
    mean = np.where(use, wrap_angle(state.mean_rad + params.mu * dev), state.mean_rad)
    r = np.where(use, state.r_rad2 + params.mu * (dev**2 - state.r_rad2), state.r_rad2)
    r = np.maximum(r, params.r_floor_rad2)

    # local filters (eqs. 7-8), innovation form
    p_i = np.where(use, 1.0 / (1.0 / big_m_i + 1.0 / r), big_m_i)
    innov_local = np.where(use, wrap_angle(z - m_i), 0.0)
    local = np.asarray(wrap_angle(m_i + p_i / r * innov_local), dtype=float)

    # master filter (eqs. 9-10): only beams that were updated add information
    info = np.where(use, 1.0 / p_i - 1.0 / big_m_i, 0.0)
    p = 1.0 / (1.0 / big_m + info.sum())
    d_post = np.asarray(wrap_angle(local - m), dtype=float)
    d_prior = np.asarray(wrap_angle(m_i - m), dtype=float)
    corr = np.where(use, d_post / p_i - d_prior / big_m_i, 0.0)
    theta = float(wrap_angle(m + p * corr.sum()))

    # theta_wall': Euler difference, first-order low pass
    raw_rate = float(wrap_angle(theta - state.theta_rad)) / dt_s
    a = dt_s / (params.rate_tau_s + dt_s)
    rate = (1.0 - a) * state.rate_radps + a * raw_rate
    return FilterState(mean, r, local, p_i, theta, float(p), float(rate), True)


def predict_only(state: FilterState, params: FilterParams) -> FilterState:
    """Advance one cycle without measurements: the variance grows by Q, the angle and rate are held."""
    if not state.initialised:
        return state
    return replace(state, p_rad2=state.p_rad2 + params.q_rad2,
                   local_p_rad2=state.local_p_rad2 + params.q_rad2)


def clip_rate(rate_radps: float, bound_radps: float) -> float:
    """theta_wall' clipped to the admissible bound of eq. 26 (0 when the bound is not positive)."""
    b = max(0.0, bound_radps)
    return float(np.clip(rate_radps, -b, b))
