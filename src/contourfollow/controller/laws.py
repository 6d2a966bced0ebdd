"""The three control laws of the paper with the corrected signs (NOTES.md items 1-3, 9) and the Lyapunov function.

Conventions: d~ = d_des - d_wall, theta~ = theta_wall - theta, ``side_sign`` = +1 for a wall on the right and -1
on the left. The error dynamics are d~' = side_sign * v sin(theta~), theta~' = theta_wall' - omega.
"""

from __future__ import annotations

import math

import numpy as np

from contourfollow.controller.params import TurnLawParams, WallLawParams
from contourfollow.types import Command


def k_d(d_err_m: float, p: WallLawParams) -> float:
    """Distance gain k_d(d~) = k1 / (1 + |d~|/d_s) (eq. 16 made scale-free), in 1/m^2."""
    return p.k1_per_m2 / (1.0 + abs(d_err_m) / p.d_s_m)


def sinc(x: float) -> float:
    """sin(x)/x, equal to 1 at 0."""
    return 1.0 if abs(x) < 1e-9 else math.sin(x) / x


def wall_following(
    theta_err_rad: float, d_err_m: float, theta_wall_rate_radps: float, v_mps: float, side_sign: int,
    p: WallLawParams,
) -> Command:
    """Wall-following law (eqs. 19/29/44 corrected): v = v_max,
    omega = theta_wall' + K tanh(k theta~) + side_sign k_d(d~) d~ v sin(theta~)/theta~.

    Examples
    --------
    >>> c = wall_following(0.0, 0.1, 0.0, 0.2, +1, WallLawParams(0.3, 3.0, 4.0, 0.2))
    >>> round(c.omega_radps, 6)   # too close to a right wall: turn left
    0.053333
    """
    omega = (
        theta_wall_rate_radps
        + p.K_theta_radps * math.tanh(p.k_theta_per_rad * theta_err_rad)
        + side_sign * k_d(d_err_m, p) * d_err_m * v_mps * sinc(theta_err_rad)
    )
    return Command(v_mps, omega)


def heading_regulator(theta_err_rad: float, p: TurnLawParams) -> float:
    """omega = K tanh(k theta~): the feedback part of eqs. 35b and 38b."""
    return p.K_theta_radps * math.tanh(p.k_theta_per_rad * theta_err_rad)


def reorientation(theta_err_rad: float, p: TurnLawParams) -> Command:
    """Re-orientation (eq. 38): turn on the spot towards theta_d; theta~ = theta_d - theta."""
    return Command(0.0, heading_regulator(theta_err_rad, p))


def circle(theta_err_rad: float, v_mps: float, radius_m: float, side_sign: int, p: TurnLawParams) -> Command:
    """Circle performer (eq. 35): v = v_max, omega = theta_circ' + K tanh(k theta~), theta_circ' = -side_sign v/R.

    It turns towards the followed side (clockwise for a right wall). ``radius_m = inf`` drives straight.
    """
    rate = 0.0 if math.isinf(radius_m) else -side_sign * v_mps / radius_m
    return Command(v_mps, rate + heading_regulator(theta_err_rad, p))


def orbit_rate(theta_err_rad: float, range_m: float, v_mps: float, side_sign: int) -> float:
    """theta_wall' of the tangent at a fixed point seen at ``range_m`` with heading error theta~ to that tangent:
    -side_sign v cos(theta~) / range. With it the errors about the point obey the straight wall's dynamics
    (d~' = side_sign v sin theta~, theta~' = theta_wall' - omega), so :func:`wall_following` keeps its Lyapunov
    function round a corner (docs/theory.md section 8, circle performer)."""
    return -side_sign * v_mps * math.cos(theta_err_rad) / range_m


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


def stopping_distance(v_mps: float, accel_mps2: float, dt_s: float) -> float:
    """Distance to stop from ``v``: one control period at ``v``, then braking at ``accel`` (v dt + v^2 / 2a)."""
    return v_mps * dt_s + v_mps * v_mps / (2.0 * accel_mps2)


def stopping_speed(free_m: float, accel_mps2: float, dt_s: float) -> float:
    """The largest speed whose :func:`stopping_distance` is ``free_m`` (0 when nothing is free; inf for inf)."""
    if free_m <= 0.0:
        return 0.0
    if math.isinf(free_m):
        return math.inf
    a_dt = accel_mps2 * dt_s
    return -a_dt + math.sqrt(a_dt * a_dt + 2.0 * accel_mps2 * free_m)


def circle_reference(theta_start_rad: float, t_start_s: float, t_s: float, v_mps: float, radius_m: float,
                     side_sign: int) -> float:
    """theta_circ(t) = theta(t_s) - side_sign (v/R)(t - t_s) (eq. 31 started at the switching instant)."""
    rate = 0.0 if math.isinf(radius_m) else -side_sign * v_mps / radius_m
    return theta_start_rad + rate * (t_s - t_start_s)


def lyapunov(theta_err_rad: float, d_err_m: float, p: WallLawParams) -> float:
    """V = theta~^2/2 + int_0^d~ k_d(x) x dx = theta~^2/2 + k1 d_s^2 (|d~|/d_s - ln(1 + |d~|/d_s)) (eq. 15)."""
    u = abs(d_err_m) / p.d_s_m
    return 0.5 * theta_err_rad**2 + p.k1_per_m2 * p.d_s_m**2 * (u - math.log1p(u))


def lyapunov_rate(theta_err_rad: float, p: WallLawParams) -> float:
    """V' = -K theta~ tanh(k theta~) under the wall-following law (eq. 20), <= 0."""
    return -p.K_theta_radps * theta_err_rad * float(np.tanh(p.k_theta_per_rad * theta_err_rad))
