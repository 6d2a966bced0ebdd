"""The control laws (eqs. 29/44b, 35, 38), the Lyapunov function (eqs. 15, 20), the speed governor's braking and
the speed eq. 24 admits on a curved wall.

Pure functions of scalars, compiled with numba and callable from Python; commands are ``(v_mps, omega_radps)``.
The wall-following law carries the sign correction of docs/theory.md (the right-wall law's distance term) and the
gains are in SI units (theory.md, the errata).

Conventions: d~ = d_des - d_wall, theta~ = theta_wall - theta, ``sign`` = +1 for a wall on the right and -1 on the
left. The error dynamics are d~' = sign * v sin(theta~), theta~' = theta_wall' - omega.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def k_d(d_err: float, k1: float, d_s: float) -> float:
    """The distance gain k_d(d~) = k1 / (1 + |d~|/d_s) of eq. 16 (1/m^2)."""
    return k1 / (1.0 + abs(d_err) / d_s)


@njit(cache=True)
def sinc(x: float) -> float:
    """sin(x)/x, and 1 at 0."""
    return 1.0 if abs(x) < 1e-9 else math.sin(x) / x


@njit(cache=True)
def wall_following(
    theta_err: float, d_err: float, rate: float, v: float, sign: int, big_k: float, k: float, k1: float, d_s: float
) -> tuple[float, float]:
    """The wall-following law (eqs. 29/44b, sign corrected): omega = theta_wall' + K tanh(k theta~)
    + sign k_d(d~) d~ v sinc(theta~), at speed v; returns ``(v, omega)``."""
    omega = rate + big_k * math.tanh(k * theta_err) + sign * k_d(d_err, k1, d_s) * d_err * v * sinc(theta_err)
    return v, omega


@njit(cache=True)
def heading_regulator(theta_err: float, big_k: float, k: float) -> float:
    """The heading regulator of re-orientation (eq. 38) and the circle (eq. 35): K tanh(k theta~)."""
    return big_k * math.tanh(k * theta_err)


@njit(cache=True)
def circle_rate(v: float, radius: float, sign: int) -> float:
    """The circle's own turn rate theta_circ' = -sign v / R (0 for an infinite radius: straight ahead)."""
    return 0.0 if math.isinf(radius) else -sign * v / radius


@njit(cache=True)
def circle_reference(theta_start: float, t_start: float, t: float, v: float, radius: float, sign: int) -> float:
    """The circle's reference heading theta_circ(t) = theta(t_start) - sign (v/R)(t - t_start) (eq. 31 started at the
    switching instant)."""
    return theta_start + circle_rate(v, radius, sign) * (t - t_start)


@njit(cache=True)
def orbit_rate(theta_err: float, rng: float, v: float, sign: int) -> float:
    """theta_wall' of the tangent at a fixed point seen at ``rng`` with heading error theta~ to that tangent:
    -sign v cos(theta~) / range. With it the errors about the point obey the straight wall's dynamics, so
    :func:`wall_following` keeps its Lyapunov function round a corner (docs/theory.md, the circle performer)."""
    return -sign * v * math.cos(theta_err) / rng


@njit(cache=True)
def lyapunov(theta_err: float, d_err: float, k1: float, d_s: float) -> float:
    """The Lyapunov function of eq. 15: V = theta~^2/2 + k1 d_s^2 (|d~|/d_s - ln(1 + |d~|/d_s))."""
    u = abs(d_err) / d_s
    return 0.5 * theta_err**2 + k1 * d_s**2 * (u - math.log1p(u))


@njit(cache=True)
def stopping_distance(v: float, accel: float, dt: float) -> float:
    """Distance (m) to stop from ``v`` (m/s): one control period ``dt`` (s) at ``v``, then braking at ``accel``
    (m/s^2): v dt + v^2 / 2a."""
    return v * dt + v * v / (2.0 * accel)


@njit(cache=True)
def stopping_speed(free: float, accel: float, dt: float) -> float:
    """The largest speed whose :func:`stopping_distance` is ``free``: v dt + v^2 / 2a = free (0 when nothing is free,
    inf for inf)."""
    if free <= 0.0:
        return 0.0
    if math.isinf(free):
        return math.inf
    a_dt = accel * dt
    return -a_dt + math.sqrt(a_dt * a_dt + 2.0 * accel * free)


@njit(cache=True)
def lyapunov_rate(theta_err: float, big_k: float, k: float) -> float:
    """V' = -K theta~ tanh(k theta~) under the wall-following law (eq. 20), <= 0."""
    return -big_k * theta_err * math.tanh(k * theta_err)


# the share of omega_max the circle's own turn rate v/R may take; the rest is the heading regulator's
CIRCLE_RATE_SHARE = 0.9


def circle_speed(v_mps: float, radius_m: float, omega_max_radps: float) -> float:
    """Forward speed of the circle performer: ``v``, lowered so that v/R <= 0.9 omega_max.

    Faster, the robot cannot turn round the corner at radius R: the heading lags the reference until the
    command saturates, and the robot swings wide and then into what it circles (measured at 0.5 m/s, R = 0.4 m).
    """
    if math.isinf(radius_m):
        return v_mps
    return min(v_mps, CIRCLE_RATE_SHARE * omega_max_radps * radius_m)


@njit(cache=True)
def curvature_speed(omega_max: float, big_k: float, k1: float, d_s: float, kappa: float) -> float:
    """The largest v for which eq. 24 holds on a wall the robot's path follows with curvature ``kappa`` (1/m):
    omega_max >= K + k1 d_s v + |theta_wall'| with theta_wall' = kappa v, so v = (omega_max - K) / (k1 d_s + |kappa|)
    (0 when K alone takes omega_max; inf on a straight wall with k1 d_s = 0)."""
    room = omega_max - big_k
    if room <= 0.0:
        return 0.0
    den = k1 * d_s + abs(kappa)
    return room / den if den > 0.0 else math.inf
