"""Decentralized Kalman filter of the wall angle (eqs. 4-11) with the fixes of theory.md E4, and theta_wall'.

Each wall beam i (6..15 deg) gives a sequence of angle measurements z_i (eq. 3). A local filter per beam keeps the
running mean and variance R_i of its sequence (eqs. 5-6) and a filtered angle with variance P_i (eqs. 7-8); a
master filter fuses the local results (eqs. 9-10). As printed, the priors are the previous posteriors (eq. 11,
M = P): information only grows and the filter freezes. Here the prior adds process noise Q (M = P + Q; Q = 0 is the
paper's filter), innovations are wrapped to (-pi, pi], R_i has a floor, a measurement whose innovation exceeds a
gate is skipped, and :func:`reset` starts again on a new wall.

The filter's state lives in the controller's state row (:mod:`contourfollow.controller.state`: ``sf`` the fused
angle, variance, rate and the four per-beam arrays; ``si`` the initialised flag and the gate lock-out counter); each
function updates it in place. ``z`` holds the ``nk`` per-beam measurements (NaN = missing).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contourfollow.controller.geometry import circular_mean, count_finite, pairwise_sum
from contourfollow.controller.geometry import wrap_angle_scalar as wrap_angle
from contourfollow.controller.state import (
    P_KF_GATE,
    P_KF_MU,
    P_KF_P_INIT,
    P_KF_Q,
    P_KF_R_FLOOR,
    P_KF_R_INIT,
    P_KF_TAU,
    Q_MAX_REJECTED,
    Q_PREDICT_RATE,
    S_KF_LOCAL,
    S_KF_LOCAL_P,
    S_KF_MEAN,
    S_KF_P,
    S_KF_R,
    S_KF_RATE,
    S_KF_THETA,
    T_KF_INIT,
    T_KF_REJECTED,
)


@njit(cache=True)
def empty_state(pf: np.ndarray, sf: np.ndarray, si: np.ndarray, nk: int) -> None:
    """A filter that has seen nothing yet."""
    for k in range(nk):
        sf[S_KF_MEAN + k] = math.nan
        sf[S_KF_R + k] = pf[P_KF_R_INIT]
        sf[S_KF_LOCAL + k] = math.nan
        sf[S_KF_LOCAL_P + k] = pf[P_KF_P_INIT]
    sf[S_KF_THETA] = math.nan
    sf[S_KF_P] = pf[P_KF_P_INIT]
    sf[S_KF_RATE] = 0.0
    si[T_KF_INIT] = 0
    si[T_KF_REJECTED] = 0


@njit(cache=True)
def reset(pf: np.ndarray, sf: np.ndarray, si: np.ndarray, z: np.ndarray, nk: int) -> None:
    """Start on a new wall at the circular mean of the valid measurements."""
    centre = circular_mean(z, nk)
    if not math.isfinite(centre):
        empty_state(pf, sf, si, nk)
        return
    for k in range(nk):
        start = z[k] if math.isfinite(z[k]) else centre
        sf[S_KF_MEAN + k] = start
        sf[S_KF_R + k] = pf[P_KF_R_INIT]
        sf[S_KF_LOCAL + k] = start
        sf[S_KF_LOCAL_P + k] = pf[P_KF_P_INIT]
    sf[S_KF_THETA] = centre
    sf[S_KF_P] = pf[P_KF_P_INIT] / max(1, count_finite(z, nk))
    sf[S_KF_RATE] = 0.0
    si[T_KF_INIT] = 1
    si[T_KF_REJECTED] = 0


@njit(cache=True)
def predict_only(pf: np.ndarray, sf: np.ndarray, si: np.ndarray, nk: int) -> None:
    """The variances grow by Q, the angle and rate are held."""
    if not si[T_KF_INIT]:
        return
    q = pf[P_KF_Q]
    sf[S_KF_P] = sf[S_KF_P] + q
    for k in range(nk):
        sf[S_KF_LOCAL_P + k] = sf[S_KF_LOCAL_P + k] + q


@njit(cache=True)
def update(pf: np.ndarray, pi: np.ndarray, sf: np.ndarray, si: np.ndarray, z: np.ndarray, nk: int, dt: float) -> None:
    """One filter cycle (priors with process noise and rate prediction, gate, local filters,
    master fusion, theta_wall' low pass); gate lock-out restarts after max_rejected_steps empty cycles."""
    if not si[T_KF_INIT]:
        reset(pf, sf, si, z, nk)
        return
    q, gate, mu = pf[P_KF_Q], pf[P_KF_GATE], pf[P_KF_MU]
    turn = sf[S_KF_RATE] * dt if pi[Q_PREDICT_RATE] else 0.0
    theta_old = sf[S_KF_THETA]
    m = wrap_angle(theta_old + turn)
    big_m = sf[S_KF_P] + q
    use = np.empty(nk, np.bool_)
    any_use = False
    for k in range(nk):
        use[k] = math.isfinite(z[k]) and abs(wrap_angle(z[k] - m)) <= gate
        any_use = any_use or use[k]
    if not any_use:
        if count_finite(z, nk) > 0 and si[T_KF_REJECTED] + 1 > pi[Q_MAX_REJECTED]:
            reset(pf, sf, si, z, nk)
            return
        rejected = si[T_KF_REJECTED] + 1
        predict_only(pf, sf, si, nk)
        si[T_KF_REJECTED] = rejected
        return

    m_i = np.empty(nk)
    big_m_i = np.empty(nk)
    p_i = np.empty(nk)
    info = np.empty(nk)
    corr = np.empty(nk)
    for k in range(nk):
        m_i[k] = wrap_angle(sf[S_KF_LOCAL + k] + turn)
        big_m_i[k] = sf[S_KF_LOCAL_P + k] + q
        # running mean and variance of each sequence (eqs. 5-6), on wrapped innovations
        mean, r = sf[S_KF_MEAN + k], sf[S_KF_R + k]
        if use[k]:
            dev = wrap_angle(z[k] - mean)
            mean = wrap_angle(mean + mu * dev)
            r = r + mu * (dev * dev - r)
        if r < pf[P_KF_R_FLOOR]:  # np.maximum (NaN would stay NaN)
            r = pf[P_KF_R_FLOOR]
        sf[S_KF_MEAN + k] = mean
        sf[S_KF_R + k] = r
        # local filters (eqs. 7-8), innovation form
        p_i[k] = 1.0 / (1.0 / big_m_i[k] + 1.0 / r) if use[k] else big_m_i[k]
        innov_local = wrap_angle(z[k] - m_i[k]) if use[k] else 0.0
        sf[S_KF_LOCAL + k] = wrap_angle(m_i[k] + p_i[k] / r * innov_local)
        sf[S_KF_LOCAL_P + k] = p_i[k]
        info[k] = 1.0 / p_i[k] - 1.0 / big_m_i[k] if use[k] else 0.0
    # master filter (eqs. 9-10): only beams that were updated add information
    p = 1.0 / (1.0 / big_m + pairwise_sum(info, nk))
    for k in range(nk):
        d_post = wrap_angle(sf[S_KF_LOCAL + k] - m)
        d_prior = wrap_angle(m_i[k] - m)
        corr[k] = d_post / p_i[k] - d_prior / big_m_i[k] if use[k] else 0.0
    theta = wrap_angle(m + p * pairwise_sum(corr, nk))
    # theta_wall': Euler difference, first-order low pass
    raw_rate = wrap_angle(theta - theta_old) / dt
    a = dt / (pf[P_KF_TAU] + dt)
    sf[S_KF_RATE] = (1.0 - a) * sf[S_KF_RATE] + a * raw_rate
    sf[S_KF_THETA] = theta
    sf[S_KF_P] = p
    si[T_KF_REJECTED] = 0


@njit(cache=True)
def clip_rate(rate: float, bound: float) -> float:
    """theta_wall' clipped to +-bound (NaN stays NaN, as with np.clip)."""
    b = bound if bound > 0.0 else 0.0
    if rate < -b:
        return -b
    if rate > b:
        return b
    return rate
