"""Compiled counterpart of :mod:`contourfollow.controller.laws` (imports numba at the top); commands are ``(v, omega)``."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def k_d(d_err: float, k1: float, d_s: float) -> float:
    """laws.k_d: k1 / (1 + |d~|/d_s)."""
    return k1 / (1.0 + abs(d_err) / d_s)


@njit(cache=True)
def sinc(x: float) -> float:
    """laws.sinc: sin(x)/x, 1 at 0."""
    return 1.0 if abs(x) < 1e-9 else math.sin(x) / x


@njit(cache=True)
def wall_following(theta_err: float, d_err: float, rate: float, v: float, sign: int, big_k: float, k: float,
                   k1: float, d_s: float) -> tuple[float, float]:
    """laws.wall_following: omega = theta_wall' + K tanh(k theta~) + sign k_d(d~) d~ v sinc(theta~)."""
    omega = rate + big_k * math.tanh(k * theta_err) + sign * k_d(d_err, k1, d_s) * d_err * v * sinc(theta_err)
    return v, omega


@njit(cache=True)
def heading_regulator(theta_err: float, big_k: float, k: float) -> float:
    """laws.heading_regulator: K tanh(k theta~)."""
    return big_k * math.tanh(k * theta_err)


@njit(cache=True)
def circle_rate(v: float, radius: float, sign: int) -> float:
    """theta_circ' = -sign v / R (0 for an infinite radius), as in laws.circle and laws.circle_reference."""
    return 0.0 if math.isinf(radius) else -sign * v / radius


@njit(cache=True)
def orbit_rate(theta_err: float, rng: float, v: float, sign: int) -> float:
    """laws.orbit_rate: -sign v cos(theta~) / range."""
    return -sign * v * math.cos(theta_err) / rng


@njit(cache=True)
def lyapunov(theta_err: float, d_err: float, k1: float, d_s: float) -> float:
    """laws.lyapunov: theta~^2/2 + k1 d_s^2 (|d~|/d_s - ln(1 + |d~|/d_s))."""
    u = abs(d_err) / d_s
    return 0.5 * theta_err**2 + k1 * d_s**2 * (u - math.log1p(u))


@njit(cache=True)
def stopping_speed(free: float, accel: float, dt: float) -> float:
    """laws.stopping_speed: the largest v with v dt + v^2 / 2a = free (0 when nothing is free, inf for inf)."""
    if free <= 0.0:
        return 0.0
    if math.isinf(free):
        return math.inf
    a_dt = accel * dt
    return -a_dt + math.sqrt(a_dt * a_dt + 2.0 * accel * free)
