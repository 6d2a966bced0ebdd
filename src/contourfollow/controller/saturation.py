"""Saturation bounds (eqs. 24, 26 with k_d made scale-free) and gain design from robot limits (theory.md E6)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from contourfollow.controller.laws import curvature_speed
from contourfollow.controller.params import FollowerParams, WallLawParams
from contourfollow.errors import InputError


@dataclass(frozen=True)
class BoundReport:
    """The bound analysis of a wall-law parameter set for a given omega_max and speed."""

    omega_max_radps: float
    v_max_mps: float
    heading_term_radps: float  # K_theta: the most the tanh term can ask
    distance_term_radps: float  # k1 d_s v_max: the most the k_d d~ v sin/theta term can ask
    admissible_wall_rate_radps: float  # eq. 26: |theta_wall'| the law admits without saturating
    saturation_free: bool  # eq. 24
    natural_frequency_radps: float  # linearisation: sqrt(k1) v
    damping_ratio: float  # K k / (2 sqrt(k1) v)
    min_wall_radius_m: float  # v / admissible rate: the tightest curvature followed without saturation


def distance_term_bound(p: WallLawParams, v_max_mps: float) -> float:
    """sup over d~, theta~ of |k_d(d~) d~ v sin(theta~)/theta~| = k1 d_s v_max (reached as |d~| -> inf)."""
    return p.k1_per_m2 * p.d_s_m * v_max_mps


def analyse(p: WallLawParams, omega_max_radps: float, v_max_mps: float) -> BoundReport:
    """Check eq. 24 (omega_max >= K + k1 d_s v_max) and give the wall-rate bound of eq. 26."""
    if not (omega_max_radps > 0 and math.isfinite(omega_max_radps)):
        raise InputError(f"omega_max must be > 0; got {omega_max_radps}")
    if not (v_max_mps > 0 and math.isfinite(v_max_mps)):
        raise InputError(f"v_max must be > 0; got {v_max_mps}")
    dist = distance_term_bound(p, v_max_mps)
    rate = omega_max_radps - p.K_theta_radps - dist
    wn = math.sqrt(p.k1_per_m2) * v_max_mps
    zeta = p.K_theta_radps * p.k_theta_per_rad / (2.0 * wn)
    return BoundReport(
        omega_max_radps=omega_max_radps,
        v_max_mps=v_max_mps,
        heading_term_radps=p.K_theta_radps,
        distance_term_radps=dist,
        admissible_wall_rate_radps=rate,
        saturation_free=rate >= 0.0,
        natural_frequency_radps=wn,
        damping_ratio=zeta,
        min_wall_radius_m=(v_max_mps / rate) if rate > 0 else math.inf,
    )


def design_gains(
    v_max_mps: float,
    omega_max_radps: float,
    damping_ratio: float = 0.9,
    settling_length_m: float = 0.5,
    heading_share: float = 0.35,
    distance_share: float = 0.25,
    v_design_mps: float | None = None,
) -> WallLawParams:
    """Gains that meet eq. 24 with room for theta_wall', from the linearisation s^2 + K k s + k1 v^2 = 0.

    The law may use ``heading_share`` of omega_max for the heading term (K), ``distance_share`` for the distance
    term (k1 d_s v_max) and keeps the rest for theta_wall'. k1 = 1/L^2 with L the settling length (the natural
    frequency is v/L), and k gives the requested damping at ``v_design_mps`` (default v_max; the damping scales
    as 1/v: more at lower speeds, less at higher).

    Examples
    --------
    >>> g = design_gains(0.5, 1.0)
    >>> r = analyse(g, 1.0, 0.5)
    >>> r.saturation_free, round(r.damping_ratio, 3), round(r.admissible_wall_rate_radps, 3)
    (True, 0.9, 0.4)
    """
    for name, value in (
        ("v_max", v_max_mps),
        ("omega_max", omega_max_radps),
        ("damping_ratio", damping_ratio),
        ("settling_length_m", settling_length_m),
    ):
        if not (value > 0 and math.isfinite(value)):
            raise InputError(f"{name} of design_gains must be > 0; got {value}")
    if not (0 < heading_share and 0 < distance_share and heading_share + distance_share <= 1.0):
        raise InputError(
            f"heading_share and distance_share must be > 0 with a sum <= 1; got {heading_share}, {distance_share}"
        )
    k1 = 1.0 / settling_length_m**2
    big_k = heading_share * omega_max_radps
    d_s = distance_share * omega_max_radps / (k1 * v_max_mps)
    v_design = v_max_mps if v_design_mps is None else v_design_mps
    if not (0 < v_design <= v_max_mps):
        raise InputError(f"v_design_mps of design_gains must be in (0, v_max]; got {v_design}")
    wn = math.sqrt(k1) * v_design
    k = 2.0 * damping_ratio * wn / big_k
    return WallLawParams(K_theta_radps=big_k, k_theta_per_rad=k, k1_per_m2=k1, d_s_m=d_s)


def gains_for_speed(p: WallLawParams, v_top_mps: float) -> WallLawParams:
    """The wall law's gains for a top speed other than the design speed ``p.v_design_mps``: k1 v_design / v, so
    that the distance term's bound k1 d_s v (eq. 24) stays what it was at the design speed, and
    k_theta sqrt(v / v_design), so that the linearisation's damping ratio K k / (2 sqrt(k1) v) stays too. The
    natural frequency sqrt(k1) v then goes as sqrt(v): the settling length goes as sqrt(v) too.

    Below the design speed this keeps the distance loop from going slow: with the gains of 0.3 m/s at 0.15 m/s the
    linearisation is overdamped (damping ratio 1.4, slowest time constant 4.8 s, and longer off the wall, where
    k_d(d~) falls); scheduled, the damping ratio stays 0.7 and the time constant is 2.0 s (docs/theory.md, the
    speed schedule).

    Examples
    --------
    >>> g = gains_for_speed(WallLawParams(), 1.2)
    >>> round(g.k1_per_m2 * g.d_s_m * 1.2, 3), round(WallLawParams().k1_per_m2 * 0.105 * 0.3, 3)
    (0.35, 0.35)
    >>> slow = gains_for_speed(WallLawParams(), 0.15)
    >>> round(slow.k1_per_m2, 2), round(slow.k_theta_per_rad, 3)
    (22.22, 2.828)
    >>> gains_for_speed(WallLawParams(), 0.3) == WallLawParams()
    True
    """
    if not (v_top_mps > 0 and math.isfinite(v_top_mps)):
        raise InputError(f"top speed must be > 0; got {v_top_mps}")
    ratio = v_top_mps / p.v_design_mps
    if ratio == 1.0:
        return p
    return dataclasses.replace(p, k1_per_m2=p.k1_per_m2 / ratio, k_theta_per_rad=p.k_theta_per_rad * math.sqrt(ratio))


def speed_for_radius(p: WallLawParams, omega_max_radps: float, radius_m: float) -> float:
    """The largest speed (m/s) at which a path of ``radius_m`` is followed with eq. 24 holding (``p``: the gains
    at that speed; :func:`~contourfollow.controller.laws.curvature_speed`)."""
    return float(curvature_speed(omega_max_radps, p.K_theta_radps, p.k1_per_m2, p.d_s_m, 1.0 / radius_m))


def scheduled_params(params: FollowerParams) -> FollowerParams:
    """The parameters the controller runs with: with ``rules.speed_schedule``, the wall law's
    :func:`gains_for_speed` for the top speed ``v_mps`` (``params`` itself at ``wall.v_design_mps``). (Scaling
    the wall-rate filter's time constant by v_design / v as well halved the settled error on the smooth wall at
    1 m/s, but made the office, the corridors and the door trap at 0.5 and 1 m/s switch 10-30 % more: not kept.)"""
    if not params.rules.speed_schedule:
        return params
    return dataclasses.replace(params, wall=gains_for_speed(params.wall, params.v_mps))


#: the path radii (m) ``check-gains`` lists the speed for
RADII_M = (0.5, 1.0, 2.0, 5.0, math.inf)


def speed_table(params: FollowerParams, omega_max_radps: float) -> list[tuple[float, float]]:
    """``(radius_m, speed_mps)``: for each of :data:`RADII_M`, the speed the controller can follow a path of that
    radius at (the least of the top speed ``params.v_mps`` and :func:`speed_for_radius` with the gains of
    :func:`scheduled_params`)."""
    wall = scheduled_params(params).wall
    return [(r, min(params.v_mps, speed_for_radius(wall, omega_max_radps, r))) for r in RADII_M]


def top_speed_warning(params: FollowerParams) -> str | None:
    """A sentence when the top speed ``params.v_mps`` cannot be held even on a straight wall (eq. 24 with the
    gains of :func:`scheduled_params` and ``limits.omega_max_radps``), else ``None``."""
    wall = scheduled_params(params).wall
    straight = speed_for_radius(wall, params.limits.omega_max_radps, math.inf)
    if straight >= params.v_mps:
        return None
    return (
        f"the top speed {params.v_mps:g} m/s cannot be held anywhere: with omega_max "
        f"{params.limits.omega_max_radps:g} rad/s and K = {wall.K_theta_radps:g} rad/s, eq. 24 admits at most "
        f"{straight:.3f} m/s even on a straight wall"
    )
