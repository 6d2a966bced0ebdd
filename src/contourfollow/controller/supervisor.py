"""The supervisor of Fig. 14 (erratum E10 of docs/theory.md).

- any behaviour -> re-orientation (sigma = 1) when the guard zone is invaded (a possible crash);
- re-orientation -> wall following (sigma = 0) when the guard zone, grown by a margin, is empty again and the
  robot has re-oriented for at least ``min_reorient_s`` (after half a turn, ``plain_zone_after_rad``, the zone
  without the margin);
- wall following -> circle (sigma = 2) when the wall is lost;
- circle -> wall following when the wall is found again (a consistent line over all wall beams) with d~ within
  ``reacquire_tol_m`` of d~_lost and the robot within ``reacquire_angle_rad`` of parallel to it, after at least
  ``min_dwell_s`` in the circle (round a convex corner the circle of radius d_des keeps the robot at d_des from
  the corner until it is parallel to the next face).
At start with no wall in sight the circle runs with an infinite radius (straight ahead) until a wall is found or the
guard zone is hit. The same search starts when the robot has gone once round an object too small to be a wall
or has gone round in a pocket of clutter (:func:`track_orbit`); a wall is then taken up only ``small_orbit_m`` away
from where the robot left it. When the robot has stayed within ``small_orbit_m`` of a point for ``stuck_s``
(:func:`track_progress`), it follows the other side from then on. Lost and found use different windows and
thresholds (hysteresis), so that a scan that sits on a threshold cannot make the supervisor chatter. Every switch
carries its reason.

Its state is held in the controller's state row (:mod:`contourfollow.controller.state`): ``si`` (set flag, mode,
reason code and argument, searching flag) and ``sf`` (entry time, d~_lost, theta_d, circle start heading, where a
small object was left), and the orbit tracker in ``sf`` (anchor, previous heading, net turn; NaN anchor = none).
``set_state`` enters a behaviour: fields not given take their defaults (NaN, not searching).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contourfollow.controller.geometry import norm_scalar as norm
from contourfollow.controller.geometry import wrap_angle_scalar as wrap_angle
from contourfollow.controller.state import (
    CIRCLE,
    P_SUP_ANGLE,
    P_SUP_DWELL,
    P_SUP_MIN_REORIENT,
    P_SUP_MIN_TURN,
    P_SUP_PLAIN_AFTER,
    P_SUP_RETARGET,
    P_SUP_RETARGET_CRISP,
    P_SUP_SMALL_ORBIT,
    P_SUP_TOL,
    REORIENT,
    S_ORBIT_HEADING,
    S_ORBIT_TURNED,
    S_ORBIT_X,
    S_ORBIT_Y,
    S_PROGRESS_T,
    S_PROGRESS_X,
    S_PROGRESS_Y,
    S_SUP_D_ERR_LOST,
    S_SUP_ENTERED,
    S_SUP_HEADING,
    S_SUP_LEFT_X,
    S_SUP_LEFT_Y,
    S_SUP_TARGET,
    S_SUP_THETA0,
    S_SUP_TURNED,
    T_SUP_MODE,
    T_SUP_REASON,
    T_SUP_REASON_ARG,
    T_SUP_SEARCHING,
    T_SUP_SET,
    W_GUARD_CLEAR,
    W_GUARD_INVADED,
    W_SMALL_OBJECT,
    W_START_NO_WALL,
    W_START_WALL,
    W_WALL_FOUND,
    W_WALL_FOUND_AGAIN,
    W_WALL_LOST,
    WF,
)

_NAN = math.nan


@njit(cache=True)
def set_state(
    sf: np.ndarray,
    si: np.ndarray,
    mode: int,
    entered_s: float,
    reason: int,
    reason_arg: int,
    d_err_lost: float,
    target: float,
    theta0: float,
    searching: bool,
) -> None:
    """Enter behaviour ``mode`` at ``entered_s`` for reason (``reason``, ``reason_arg``); the fields not
    given take their defaults."""
    si[T_SUP_SET] = 1
    si[T_SUP_MODE] = mode
    si[T_SUP_REASON] = reason
    si[T_SUP_REASON_ARG] = reason_arg
    si[T_SUP_SEARCHING] = 1 if searching else 0
    sf[S_SUP_ENTERED] = entered_s
    sf[S_SUP_D_ERR_LOST] = d_err_lost
    sf[S_SUP_TARGET] = target
    sf[S_SUP_THETA0] = theta0
    sf[S_SUP_LEFT_X] = _NAN
    sf[S_SUP_LEFT_Y] = _NAN
    sf[S_SUP_TURNED] = 0.0
    sf[S_SUP_HEADING] = _NAN


@njit(cache=True)
def track_orbit(sf: np.ndarray, x: float, y: float, heading: float, radius: float) -> None:
    """Accumulate the robot's net turn while it stays within ``radius_m`` of the anchor, in place."""
    if not math.isfinite(sf[S_ORBIT_X]) or norm(x - sf[S_ORBIT_X], y - sf[S_ORBIT_Y]) > radius:
        sf[S_ORBIT_X], sf[S_ORBIT_Y], sf[S_ORBIT_HEADING], sf[S_ORBIT_TURNED] = x, y, heading, 0.0
        return
    sf[S_ORBIT_TURNED] = sf[S_ORBIT_TURNED] + wrap_angle(heading - sf[S_ORBIT_HEADING])
    sf[S_ORBIT_HEADING] = heading


@njit(cache=True)
def orbit_closed(sf: np.ndarray, radius: float) -> bool:
    """Whether the robot has turned once round (a net 2 pi either way) within ``radius`` of the anchor of
    :func:`track_orbit`: it is going round an object too small to be a wall (``radius`` 0: never)."""
    return radius > 0.0 and abs(sf[S_ORBIT_TURNED]) >= 2.0 * math.pi


@njit(cache=True)
def track_progress(sf: np.ndarray, x: float, y: float, t_s: float, radius: float, stuck_s: float) -> bool:
    """The progress anchor after this step, and whether the robot has stayed within ``radius_m`` of it for ``stuck_s``
    (the anchor then moves to the current position, so that the next verdict takes as long again); in place."""
    if stuck_s <= 0.0:
        return False
    if not math.isfinite(sf[S_PROGRESS_X]) or norm(x - sf[S_PROGRESS_X], y - sf[S_PROGRESS_Y]) > radius:
        sf[S_PROGRESS_X], sf[S_PROGRESS_Y], sf[S_PROGRESS_T] = x, y, t_s
        return False
    if t_s - sf[S_PROGRESS_T] >= stuck_s:
        sf[S_PROGRESS_X], sf[S_PROGRESS_Y], sf[S_PROGRESS_T] = x, y, t_s
        return True
    return False


@njit(cache=True)
def initial_state(sf: np.ndarray, si: np.ndarray, t_s: float, wall_visible: bool, heading: float) -> None:
    """Wall following when a wall is seen, else a circle of infinite radius."""
    if wall_visible:
        set_state(sf, si, WF, t_s, W_START_WALL, 0, _NAN, _NAN, _NAN, False)
    else:
        set_state(sf, si, CIRCLE, t_s, W_START_NO_WALL, 0, _NAN, _NAN, heading, True)


@njit(cache=True)
def reorientation_target(impact: float, sign: int, heading: float, min_turn: float) -> float:
    """theta_d = theta_impact + 90 deg for a right wall (a left turn), - 90 deg for a left wall (the corrected
    sign of docs/theory.md), and at least ``min_turn`` away from the heading."""
    target: float = wrap_angle(impact + sign * math.pi / 2)
    if sign * wrap_angle(target - heading) < min_turn:
        target = wrap_angle(heading + sign * min_turn)
    return target


@njit(cache=True)
def transition(
    pf: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    t_s: float,
    heading: float,
    guard_hit: bool,
    guard_hit_grown: bool,
    impact: float,
    wall_lost: bool,
    wall_found: bool,
    d_err: float,
    theta_err_raw: float,
    sign: int,
    last_d_err: float,
    x: float,
    y: float,
    small_object: bool,
    crisp: bool,
) -> bool:
    """One step of the switching logic in place; returns whether the mode changed."""
    mode = si[T_SUP_MODE]
    dwell = t_s - sf[S_SUP_ENTERED]
    if mode == REORIENT:
        if math.isfinite(sf[S_SUP_HEADING]):
            sf[S_SUP_TURNED] += abs(wrap_angle(heading - sf[S_SUP_HEADING]))
        sf[S_SUP_HEADING] = heading
        # after plain_zone_after_rad turned with the grown zone never empty, the zone without the margin decides
        occupied = guard_hit_grown if sf[S_SUP_TURNED] < pf[P_SUP_PLAIN_AFTER] else guard_hit
        if not occupied and dwell >= pf[P_SUP_MIN_REORIENT]:
            set_state(sf, si, WF, t_s, W_GUARD_CLEAR, 0, _NAN, _NAN, _NAN, False)
            return True
        retarget = pf[P_SUP_RETARGET_CRISP] if crisp else pf[P_SUP_RETARGET]
        if occupied and abs(wrap_angle(sf[S_SUP_TARGET] - heading)) < retarget:
            at = impact if math.isfinite(impact) else heading
            sf[S_SUP_TARGET] = reorientation_target(at, sign, heading, pf[P_SUP_MIN_TURN])
        return False
    if guard_hit:
        target = reorientation_target(impact, sign, heading, pf[P_SUP_MIN_TURN])
        set_state(sf, si, REORIENT, t_s, W_GUARD_INVADED, mode, _NAN, target, _NAN, False)
        return True
    if small_object and not si[T_SUP_SEARCHING]:
        set_state(sf, si, CIRCLE, t_s, W_SMALL_OBJECT, 0, _NAN, _NAN, heading, True)
        sf[S_SUP_LEFT_X], sf[S_SUP_LEFT_Y] = x, y
        return True
    if mode == WF:
        if wall_lost:
            lost = last_d_err if math.isfinite(last_d_err) else 0.0
            set_state(sf, si, CIRCLE, t_s, W_WALL_LOST, 0, lost, _NAN, heading, False)
            return True
        return False
    aligned = math.isfinite(theta_err_raw) and abs(theta_err_raw) <= pf[P_SUP_ANGLE]
    if mode == CIRCLE and wall_found and aligned and dwell >= pf[P_SUP_DWELL]:
        if si[T_SUP_SEARCHING]:
            left_x, left_y = sf[S_SUP_LEFT_X], sf[S_SUP_LEFT_Y]
            if not math.isfinite(left_x) or norm(x - left_x, y - left_y) >= pf[P_SUP_SMALL_ORBIT]:
                set_state(sf, si, WF, t_s, W_WALL_FOUND, 0, _NAN, _NAN, _NAN, False)
                return True
            return False
        if math.isfinite(d_err) and abs(d_err - sf[S_SUP_D_ERR_LOST]) <= pf[P_SUP_TOL]:
            set_state(sf, si, WF, t_s, W_WALL_FOUND_AGAIN, 0, _NAN, _NAN, _NAN, False)
            return True
    return False
