"""The controller's step: perception -> estimation -> supervisor -> law for one robot, on flat rows.

``step`` works on the rows of :mod:`contourfollow.controller.state`: parameters ``pf, pi``, state ``sf, si``
(updated in place), outputs ``of, oi`` and, when ``want_obs``, the observation's per-beam arrays in ``ob``.
``step_rows`` / ``step_rows_parallel`` step many robots from arrays (one bank row per robot).
:class:`~contourfollow.controller.follower.ContourFollower` is the class over it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from contourfollow.controller import estimation as kf
from contourfollow.controller import response as _kresponse
from contourfollow.controller.geometry import circular_mean, count_finite, pairwise_sum
from contourfollow.controller.geometry import norm_scalar as norm
from contourfollow.controller.geometry import wrap_angle_scalar as wrap_angle
from contourfollow.controller.laws import (
    circle_rate,
    circle_reference,
    curvature_speed,
    heading_regulator,
    lyapunov,
    orbit_rate,
    stopping_distance,
    stopping_speed,
    wall_following,
)
from contourfollow.controller.perception import (
    FOV_EDGE_RAD,
    arc_contacts,
    beam_directions,
    close_gaps,
    drop_inside_footprint,
    drop_lone_returns,
    free_along_arc,
    guard_invaded,
    guard_zone,
    is_valid,
    nearest_side_point,
    observe,
    scan_points,
    wall_ahead,
)
from contourfollow.controller.state import *  # noqa: F403 (the column names)
from contourfollow.controller.supervisor import initial_state, orbit_closed, track_orbit, track_progress, transition

#: a scanner repeating its scan while the odometry turned more than this is frozen (a robot standing still may
#: see the same scan twice; one turning by two beams' worth of a 1 degree scanner cannot)
FROZEN_TURN_RAD = math.radians(2.0)
#: the least of 1 + sign kappa_path d_des in the path-to-wall curvature transfer: the wall's curvature stays
#: bounded (at most 5 kappa_path) where the robot's path curves about as tightly as d_des (its centre near the wall)
MIN_CURVATURE_TRANSFER = 0.2
_HALF_PI = 0.5 * math.pi
#: the fastest an obstacle is taken to come towards the robot (m/s; faster: a jump in what the scan shows)
_MAX_CLOSING_MPS = 2.0
#: ... measured only between two commands whose arcs bend alike (curvatures within this, 1/m): at speed, a small
#: change of the turn rate swings the arc's far end across the walls beside the path, and its free length jumps
_SAME_ARC_PER_M = 0.2
#: the nearest point of :func:`approaching` is the third nearest (two strays cannot make it), and it comes nearer
#: by more than this beyond the robot's own motion (m/s; above the noise of a scan's nearest point)
_NEAR_K = 3
_APPROACH_MPS = 0.1
#: ... within this of the footprint's margin (m): farther on, the nearest point of a turning robot's scan jumps
#: from one face to the next as fast as anything that moves
_APPROACH_GAP_M = 0.15
#: how far (m) the nearest point in the guard zone may move from one scan to the next and still be the same
#: obstacle (a person walking at 1.5 m/s)
_GUARD_SAME_PLACE_M = 0.15
# estimate vector: theta_wall, theta_wall', d_wall, theta~, d~, P
E_THETA, E_RATE, E_D_WALL, E_THETA_ERR, E_D_ERR, E_VAR = range(6)


@njit(cache=True)
def count_returns(ranges: np.ndarray, range_min: float, range_max: float) -> tuple[int, bool]:
    """``(valid returns, usable)``: a scan is usable when some beam has a return or reads +inf (no return within
    range: free space); a scan of NaNs and out-of-range values says nothing (a blackout)."""
    n_valid = 0
    usable = False
    for k in range(ranges.size):
        if is_valid(ranges[k], range_min, range_max):
            n_valid += 1
            usable = True
        elif ranges[k] == math.inf:
            usable = True
    return n_valid, usable


@njit(cache=True)
def watchdog(
    pf: np.ndarray,
    pi: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    ranges: np.ndarray,
    range_min: float,
    range_max: float,
    stamp: float,
    ox: float,
    oy: float,
    oth: float,
    t: float,
) -> tuple[int, int]:
    """``(reason, argument)`` to stop (bad odometry, stale or frozen scans) or (0, 0)."""
    if not (math.isfinite(ox) and math.isfinite(oy) and math.isfinite(oth)):
        return W_ODOMETRY, 0
    nb = ranges.size
    n_valid, usable = count_returns(ranges, range_min, range_max)
    if not usable:
        if t - sf[S_LAST_VALID_S] > pf[P_SCAN_TIMEOUT]:
            return W_NO_SCAN, 0
        return W_NONE, 0
    if sf.size - S_LAST_RANGES < nb:
        raise ValueError("state row too short for this scan (the wrapper grows it)")
    same = si[T_HAS_LAST] == 1 and si[T_LAST_N] == nb and n_valid >= 3
    if same:
        for k in range(nb):
            a, c = sf[S_LAST_RANGES + k], ranges[k]
            if not (a == c or (math.isnan(a) and math.isnan(c))):
                same = False
                break
    same_stamp = stamp != 0.0 and sf[S_REPEATS_STAMP] == stamp
    si[T_REPEATS] = si[T_REPEATS] + 1 if same else 0
    si[T_STAMP_REPEATS] = si[T_STAMP_REPEATS] + 1 if same_stamp else 0
    if not same:
        sf[S_REPEAT_HEADING] = oth
    sf[S_REPEATS_STAMP] = stamp
    sf[S_LAST_RANGES : S_LAST_RANGES + nb] = ranges
    si[T_LAST_N] = nb
    si[T_HAS_LAST] = 1
    if si[T_STAMP_REPEATS] + 1 >= pi[Q_FROZEN_COUNT]:
        return W_FROZEN_STAMP, si[T_STAMP_REPEATS] + 1
    if si[T_REPEATS] + 1 >= pi[Q_FROZEN_COUNT]:
        if abs(wrap_angle(oth - sf[S_REPEAT_HEADING])) > FROZEN_TURN_RAD:
            return W_FROZEN_TURNING, si[T_REPEATS] + 1
    sf[S_LAST_VALID_S] = t
    return W_NONE, 0


@njit(cache=True)
def pause(sf: np.ndarray, si: np.ndarray, t: float, progress_held: bool) -> None:
    """The robot is held still from ``t`` (a watchdog or protective stop) with its behaviour kept; with
    ``progress_held`` (the watchdog) the time counts as no time without progress either."""
    if not si[T_PAUSED]:
        si[T_PAUSED] = 2 if progress_held else 1
        sf[S_PAUSE_T] = t


@njit(cache=True)
def resume(sf: np.ndarray, si: np.ndarray, t: float) -> None:
    """After a pause the behaviour goes on where it was: the time held still counts not as time in the behaviour
    (the circle's reference, dwell times), and after a watchdog stop not as time without progress either. Stops
    of the protective zone do count there: in a pocket where the robot keeps stopping for its walls the stuck
    rule must still see it make no progress (measured on a held-out map: 423 s in a pocket otherwise)."""
    if si[T_PAUSED]:
        held = t - sf[S_PAUSE_T]
        sf[S_SUP_ENTERED] += held
        sf[S_HELD] += held  # (the switch itself is reported when it happened)
        if si[T_PAUSED] == 2:
            sf[S_PROGRESS_T] += held
        si[T_PAUSED] = 0


@njit(cache=True)
def stopped_status(
    sf: np.ndarray, si: np.ndarray, reason: int, arg: int, t: float, of: np.ndarray, oi: np.ndarray
) -> None:
    """The robot stops: with odometry that is not finite the current behaviour ends (supervisor and filter
    forgotten: nothing it knew can be placed any more); for stale or frozen scans it is paused."""
    if reason == W_ODOMETRY:
        si[T_SUP_SET] = 0
        si[T_KF_INIT] = 0
        si[T_PAUSED] = 0
        sf[S_ORBIT_X] = math.nan
        sf[S_PROGRESS_X] = math.nan
    else:
        pause(sf, si, t, True)
    sf[S_V_CMD] = 0.0
    of[:] = math.nan
    of[O_V] = 0.0
    of[O_OMEGA] = 0.0
    of[O_LAST_SWITCH] = t
    oi[:] = 0
    oi[R_MODE] = STOPPED
    oi[R_SIDE] = si[T_SIDE] if si[T_SIDE] != 0 else RIGHT
    oi[R_REASON] = reason
    oi[R_REASON_ARG] = arg


@njit(cache=True)
def choose_side(
    pf: np.ndarray,
    pi: np.ndarray,
    n: int,
    xy: np.ndarray,
    b: np.ndarray,
    beam: np.ndarray,
    inc: float,
    n_beams: int,
    heading: float,
) -> int:
    """The forced side, or the nearer visible wall (right when neither is)."""
    forced: int = pi[Q_SIDE]
    if forced != 0:
        return forced
    nl = pi[Q_LAST_BEAM] + 1
    r, px, py, chord, ang = np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl)
    d = np.empty(2)
    for q, s in enumerate((RIGHT, LEFT)):
        d0, _, lost, _, _, _, _ = observe(
            n,
            xy,
            b,
            beam,
            inc,
            n_beams,
            heading,
            s,
            pf[P_D_DES],
            pf[P_D_DES],
            pf[P_GUARD_LAT],
            pi[Q_LAST_BEAM],
            pi[Q_LOST_WINDOW],
            pi[Q_MIN_VALID],
            pf[P_LOSS_HIGH],
            pf[P_LOSS_LOW],
            pf[P_LOSS_MAX_FACTOR],
            pi[Q_FILL_D0] != 0,
            r,
            px,
            py,
            chord,
            ang,
        )
        d[q] = d0 if (math.isfinite(d0) and not lost) else math.inf
    return LEFT if d[1] < d[0] else RIGHT


#: below this speed (m/s) theta_wall' / v says little of the curvature: it is read at this speed
_CURVATURE_MIN_MPS = 0.05
#: the least speed cap (m/s) before an obstacle ahead: the robot reaches the guard zone's nominal length
_CREEP_MPS = 0.1
#: a re-orientation starts its turn on the spot in full below this speed of the robot (m/s); faster, still coasting
#: to a stop, it turns at this share of the speed where that arc is freer than the full turn's, braking on about
#: the straight line the guard zone was sized for (at 0.5 m/s a full turn while coasting swept the robot's side
#: into a wall; braking straight, towards a wall met at a slant, ran into it)
_TURN_COAST_MPS = 0.15
#: the standard deviation (rad) of the fused wall angle up to which wall following keeps the top speed; above, the
#: speed falls in proportion (rules.speed_schedule)
_SPEED_ANGLE_STD_RAD = 0.1


@njit(cache=True)
def moving_speed(pf: np.ndarray, pi: np.ndarray, sf: np.ndarray) -> float:
    """The speed the robot drives at (m/s): the nominal v, or with rules.speed_schedule the last command's (at
    least ``_CURVATURE_MIN_MPS``)."""
    return max(sf[S_V_CMD], _CURVATURE_MIN_MPS) if pi[Q_SPEED] else pf[P_V]


@njit(cache=True)
def speed_cap(pf: np.ndarray, pi: np.ndarray, n: int, xy: np.ndarray) -> float:
    """The speed (m/s) every moving behaviour keeps below with rules.speed_schedule and a known deceleration
    (inf otherwise): the speed that stops by the guard zone's nominal length short of what lies straight ahead,
    so that the robot slows as it nears an obstacle and the zone, which reaches ``guard.d_lat_m`` beyond the
    stopping distance of this speed, is invaded at about its nominal length and not at the top speed's; never
    below ``_CREEP_MPS``, at which the zone is its nominal length."""
    if not (pi[Q_SPEED] and pi[Q_GOVERN]):
        return math.inf
    free = free_along_arc(n, xy, 1.0, 0.0, pf[P_GUARD_LAT])  # straight ahead, as the guard zone looks
    return max(stopping_speed(free - (pf[P_D_FRONT0] - pf[P_GUARD_LAT]), pf[P_ACCEL], pf[P_DT]), _CREEP_MPS)


@njit(cache=True)
def wall_speed(pf: np.ndarray, pi: np.ndarray, sf: np.ndarray, si: np.ndarray, est: np.ndarray, cap: float) -> float:
    """The wall-following speed (m/s): v, or with rules.speed_schedule the least of v, ``cap``, eq. 24's speed
    for the wall's curvature (laws.curvature_speed) and v scaled down where the wall angle's standard deviation
    exceeds ``_SPEED_ANGLE_STD_RAD``; never below the least of ``_CURVATURE_MIN_MPS``, v and the cap, so that v > 0
    while following."""
    v_top: float = pf[P_V]
    if not pi[Q_SPEED]:
        return v_top
    bent = curvature_speed(pf[P_OMEGA_MAX], pf[P_WALL_K], pf[P_WALL_K1], pf[P_WALL_DS], wall_curvature(pf, pi, sf, si))
    std = math.sqrt(est[E_VAR]) if est[E_VAR] > 0.0 else 0.0
    sure = v_top if std <= _SPEED_ANGLE_STD_RAD else v_top * _SPEED_ANGLE_STD_RAD / std
    return max(min(v_top, cap, bent, sure), min(_CURVATURE_MIN_MPS, v_top, cap))


@njit(cache=True)
def wall_curvature(pf: np.ndarray, pi: np.ndarray, sf: np.ndarray, si: np.ndarray) -> float:
    """Signed wall curvature from theta_wall'/v moved to the wall (1/m)."""
    if not pi[Q_CURVATURE] or not si[T_KF_INIT] or si[T_SIDE] == 0:
        return 0.0
    k_path: float = kf.clip_rate(sf[S_KF_RATE], pf[P_RATE_BOUND]) / moving_speed(pf, pi, sf)
    den = 1.0 + si[T_SIDE] * k_path * pf[P_D_DES]
    return k_path / (den if den > MIN_CURVATURE_TRANSFER else MIN_CURVATURE_TRANSFER)


@njit(cache=True)
def wall_angles(
    pf: np.ndarray, pi: np.ndarray, sf: np.ndarray, si: np.ndarray, angles: np.ndarray, chord: np.ndarray, z: np.ndarray
) -> None:
    """Per-beam wall angles for the filter, curvature-corrected when enabled."""
    first = pi[Q_FIRST_BEAM]
    kappa = wall_curvature(pf, pi, sf, si)
    for k in range(z.size):
        if kappa == 0.0:
            z[k] = angles[first + k]
        else:
            z[k] = wrap_angle(angles[first + k] - 0.5 * kappa * chord[first + k])


@njit(cache=True)
def line_distance(
    pf: np.ndarray,
    pi: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    angles: np.ndarray,
    theta_wall: float,
    theta_err: float,
) -> float:
    """Distance to the line along theta_wall through the centroid of the
    end-points that agree with it (beams 0..lost_window always), corrected for curvature."""
    nl = px.size
    near = pi[Q_LOST_WINDOW] + 1
    xs, ys, x2 = np.empty(nl), np.empty(nl), np.empty(nl)
    m = 0
    first_ok = False
    for k in range(nl):
        agree = True
        if k >= near:
            agree = abs(wrap_angle(angles[k] - theta_wall)) <= pf[P_KF_GATE]  # NaN: not agreeing
        if agree and math.isfinite(px[k]):
            xs[m], ys[m], x2[m] = px[k], py[k], px[k] ** 2
            m += 1
            if k == 0:
                first_ok = True
    if m < 3 or not first_ok:
        return math.nan
    cx, cy = pairwise_sum(xs, m) / m, pairwise_sum(ys, m) / m
    d = abs(-cx * math.sin(theta_err) + cy * math.cos(theta_err))
    sign = si[T_SIDE] if si[T_SIDE] != 0 else 1
    return d + sign * 0.5 * wall_curvature(pf, pi, sf, si) * (pairwise_sum(x2, m) / m)


@njit(cache=True)
def estimate_from_state(
    pf: np.ndarray,
    pi: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    angles: np.ndarray,
    d000: float,
    heading: float,
    est: np.ndarray,
) -> bool:
    """The estimate from the filter's state, into ``est``; False when the filter has none yet."""
    if not si[T_KF_INIT]:
        return False
    theta = sf[S_KF_THETA]
    theta_err = wrap_angle(theta - heading)
    d_wall = math.nan
    if pi[Q_LINE_ESTIMATOR]:
        d_wall = line_distance(pf, pi, sf, si, px, py, angles, theta, theta_err)
    if not math.isfinite(d_wall):
        d_wall = d000 * math.cos(theta_err) if math.isfinite(d000) else math.nan
    est[E_THETA] = theta
    est[E_RATE] = kf.clip_rate(sf[S_KF_RATE], pf[P_RATE_BOUND])
    est[E_D_WALL] = d_wall
    est[E_THETA_ERR] = theta_err
    est[E_D_ERR] = pf[P_D_DES] - d_wall
    est[E_VAR] = sf[S_KF_P]
    return True


@njit(cache=True)
def estimate(
    pf: np.ndarray,
    pi: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    z: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    angles: np.ndarray,
    d000: float,
    heading: float,
    t: float,
    est: np.ndarray,
) -> bool:
    """One filter cycle (update, or predict only when no beam has an angle)."""
    t_prev = sf[S_T_PREV]
    dt = pf[P_DT] if not math.isfinite(t_prev) or t <= t_prev else t - t_prev
    if count_finite(z, z.size) > 0:
        kf.update(pf, pi, sf, si, z, z.size, dt)
    else:
        kf.predict_only(pf, sf, si, z.size)
    return estimate_from_state(pf, pi, sf, si, px, py, angles, d000, heading, est)


@njit(cache=True)
def law(
    pf: np.ndarray,
    pi: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    has_est: bool,
    est: np.ndarray,
    heading: float,
    t: float,
    sign: int,
    n: int,
    xy: np.ndarray,
    beam: np.ndarray,
    inc: float,
    n_beams: int,
    cap: float,
) -> tuple[float, float]:
    """The command of the current behaviour, ``(v, omega)`` before clipping; no behaviour drives faster than
    ``cap`` (:func:`speed_cap`)."""
    mode = si[T_SUP_MODE]
    if mode == REORIENT:
        return 0.0, heading_regulator(wrap_angle(sf[S_SUP_TARGET] - heading), pf[P_TURN_K], pf[P_TURN_KTH])
    v = min(pf[P_V], cap)
    if mode == CIRCLE:
        radius = math.inf if si[T_SUP_SEARCHING] else pf[P_RADIUS]
        if not si[T_SUP_SEARCHING]:
            v = min(pf[P_V_CIRCLE], cap)
            # the wall law about the tangent at the nearest point of the contour (rules.contour_circle)
            rho = beta = math.nan
            if pi[Q_CONTOUR_CIRCLE]:
                rho, beta = nearest_side_point(
                    n, xy, beam, inc, n_beams, sign, pf[P_LOSS_MAX_FACTOR] * pf[P_D_DES], FOV_EDGE_RAD
                )
            if math.isfinite(rho):
                theta_err = wrap_angle(beta + sign * _HALF_PI)
                return wall_following(
                    theta_err,
                    radius - rho,
                    orbit_rate(theta_err, rho, v, sign),
                    v,
                    sign,
                    pf[P_WALL_K],
                    pf[P_WALL_KTH],
                    pf[P_WALL_K1],
                    pf[P_WALL_DS],
                )
        ref = circle_reference(sf[S_SUP_THETA0], sf[S_SUP_ENTERED], t, v, radius, sign)
        return v, circle_rate(v, radius, sign) + heading_regulator(
            wrap_angle(ref - heading), pf[P_TURN_K], pf[P_TURN_KTH]
        )
    if not has_est:
        return v, 0.0
    if not math.isfinite(est[E_D_ERR]):  # following, no wall in this scan: hold the last estimate's heading
        return v, heading_regulator(est[E_THETA_ERR], pf[P_TURN_K], pf[P_TURN_KTH])
    v = wall_speed(pf, pi, sf, si, est, cap)
    return wall_following(
        est[E_THETA_ERR], est[E_D_ERR], est[E_RATE], v, sign, pf[P_WALL_K], pf[P_WALL_KTH], pf[P_WALL_K1], pf[P_WALL_DS]
    )


@njit(cache=True)
def clip(pf: np.ndarray, v: float, omega: float) -> tuple[float, float, bool]:
    """Finite, within the limits; saturated when |omega| was beyond or not finite."""
    w_max = pf[P_OMEGA_MAX]
    w = omega if math.isfinite(omega) else 0.0
    vv = v if math.isfinite(v) else 0.0
    saturated = abs(w) > w_max or not math.isfinite(omega)
    return min(max(vv, 0.0), pf[P_V_MAX]), min(max(w, -w_max), w_max), saturated


@njit(cache=True)
def nearest_points(n: int, xy: np.ndarray, beam: np.ndarray, inc: float, n_beams: int, k: int) -> tuple[float, float]:
    """(range, bearing) of the ``k``-th nearest end-point (robot frame; inf and NaN with fewer): the nearest
    but for ``k - 1`` strays, and none within FOV_EDGE_RAD of an end of the scan (turning brings nearer points
    into the field of view there: they do not come nearer)."""
    best = np.full(k, math.inf)
    bearing = np.full(k, math.nan)
    edge = FOV_EDGE_RAD / inc
    for q in range(n):
        if beam[q] < edge or n_beams - 1 - beam[q] < edge:
            continue
        r: float = norm(xy[q, 0], xy[q, 1])
        if r < best[k - 1]:
            j = k - 1
            while j > 0 and best[j - 1] > r:
                best[j], bearing[j] = best[j - 1], bearing[j - 1]
                j -= 1
            best[j], bearing[j] = r, math.atan2(xy[q, 1], xy[q, 0])
    return best[k - 1], bearing[k - 1]


@njit(cache=True)
def approaching(
    pf: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    n: int,
    xy: np.ndarray,
    beam: np.ndarray,
    inc: float,
    n_beams: int,
    v: float,
    t: float,
) -> bool:
    """Whether something comes towards the robot faster than the robot's own motion explains, in two scans
    running (the evidence of the guard zone), and would reach the footprint's margin before the robot can
    stop: a person or a cart that a zone along the robot's own path sees too late."""
    near, bearing = nearest_points(n, xy, beam, inc, n_beams, _NEAR_K)
    near_before, t_before, v_before = sf[S_NEAR], sf[S_PROTECT_T], sf[S_PROTECT_V]
    sf[S_NEAR] = near
    if not (math.isfinite(near) and math.isfinite(near_before) and t > t_before):
        si[T_APPROACH] = 0
        return False
    own = max(v_before, 0.0) * max(math.cos(bearing), 0.0)  # the part the robot's own motion explains
    closing = (near_before - near) / (t - t_before) - own
    before: float = sf[S_NEAR_CLOSING]
    sf[S_NEAR_CLOSING] = closing
    # once acted on, it holds while the point still comes nearer at all: near the robot a point's closing speed
    # dips below the entry threshold while the obstacle keeps coming (a disc passing obliquely)
    threshold = 0.0 if si[T_APPROACH] >= 2 else _APPROACH_MPS
    si[T_APPROACH] = si[T_APPROACH] + 1 if closing > threshold else 0
    if si[T_APPROACH] < 2:
        return False
    gap: float = near - pf[P_FOOTPRINT] - pf[P_PROTECT_MARGIN]
    return gap < min(_APPROACH_GAP_M, (min(closing, before) + own) * (2.0 * pf[P_DT] + v / pf[P_ACCEL]))


@njit(cache=True)
def protective_zone(
    pf: np.ndarray,
    pi: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    n: int,
    xy: np.ndarray,
    beam: np.ndarray,
    inc: float,
    n_beams: int,
    v: float,
    w: float,
    t: float,
) -> tuple[int, float]:
    """``(what, free)``: the length (m) the footprint can drive along the command's arc and still stop the
    margin short of what it would touch, and whether the command may keep its speed (PROTECT_NONE), must slow to
    what stops within it (PROTECT_SLOW) or must stop (PROTECT_STOP: below ``protect.min_speed_mps``). The points
    in the zone are evidence as the guard zone's are (guard.instant_points at once, guard.min_points in two
    scans running). An obstacle that comes nearer faster than the robot drives (the free length shrinking from
    one scan to the next by more than the robot's own speed) is moving towards it: the length it covers while
    the robot stops is not free."""
    free_before, v_before, t_before = sf[S_PROTECT_FREE], sf[S_PROTECT_V], sf[S_PROTECT_T]
    incoming = pi[Q_PROTECT] != 0 and approaching(pf, sf, si, n, xy, beam, inc, n_beams, v, t)
    sf[S_PROTECT_T], sf[S_PROTECT_V], sf[S_PROTECT_FREE] = t, v, math.inf
    if not pi[Q_PROTECT] or not v > 0.0:
        si[T_PROTECT_PREV] = 0
        return PROTECT_NONE, math.inf
    if incoming:
        return PROTECT_STOP, sf[S_NEAR] - pf[P_FOOTPRINT]
    accel, dt = pf[P_ACCEL], pf[P_DT]
    reach = stopping_distance(v, accel, dt)
    free, count = arc_contacts(n, xy, v, w, pf[P_FOOTPRINT], 2.0 * reach + pf[P_PROTECT_MARGIN])
    free -= pf[P_PROTECT_MARGIN]
    sf[S_PROTECT_FREE] = free
    closing = 0.0
    w_before = sf[S_RESP_COMMAND]
    same_arc = v_before > 0.0 and abs(w / v - w_before / v_before) <= _SAME_ARC_PER_M  # False with a NaN
    if same_arc and math.isfinite(free) and math.isfinite(free_before) and t > t_before:
        closing = min(max((free_before - free) / (t - t_before) - v_before, 0.0), _MAX_CLOSING_MPS)
    free -= closing * (dt + v / accel)
    seen = guard_invaded(count, si[T_PROTECT_PREV], pi[Q_GUARD_MIN_POINTS], pi[Q_GUARD_INSTANT])
    si[T_PROTECT_PREV] = count
    allowed = stopping_speed(free, accel, dt)
    if not seen or allowed >= v:
        return PROTECT_NONE, free
    return (PROTECT_STOP if allowed < pf[P_PROTECT_MIN_V] else PROTECT_SLOW), free


@njit(cache=True)
def step(
    pf: np.ndarray,
    pi: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    ranges: np.ndarray,
    angle_min: float,
    inc: float,
    range_min: float,
    range_max: float,
    stamp: float,
    ox: float,
    oy: float,
    oth: float,
    t: float,
    of: np.ndarray,
    oi: np.ndarray,
    ob: np.ndarray,
    want_obs: bool,
    directions: np.ndarray,
) -> None:
    """Perception -> estimation -> supervisor -> law for one robot (``directions``: the
    scan layout's beam_directions table, or an empty (3, 0) array)."""
    _kresponse.measure(sf, oth, t)
    reason, arg = watchdog(pf, pi, sf, si, ranges, range_min, range_max, stamp, ox, oy, oth, t)
    if reason != W_NONE:
        stopped_status(sf, si, reason, arg, t, of, oi)
        _kresponse.commanded(sf, 0.0)
        return
    resume(sf, si, t)
    # the robot's own speed over the last step: the larger of the command's and the odometry's (a robot still
    # slowing down drives faster than it was told), for the protective zone's closing speeds
    odom_dt = t - sf[S_ODOM_T]
    if odom_dt > 0.0:  # False with a NaN
        odom_v = norm(ox - sf[S_ODOM_X], oy - sf[S_ODOM_Y]) / odom_dt
        sf[S_PROTECT_V] = max(sf[S_PROTECT_V], odom_v)  # (NaN before the first command stays NaN)
    sf[S_ODOM_X], sf[S_ODOM_Y], sf[S_ODOM_T] = ox, oy, t
    n_beams, inc_abs = ranges.size, abs(inc)
    if directions.shape[1] != n_beams:
        directions = beam_directions(n_beams, angle_min, inc, pf[P_MOUNT_TH])
    if pi[Q_INSIDE_FOOTPRINT]:
        ranges = drop_inside_footprint(
            ranges, range_min, range_max, directions, pf[P_MOUNT_X], pf[P_MOUNT_Y], pf[P_FOOTPRINT]
        )
    if pi[Q_DROP_LONE]:
        ranges = drop_lone_returns(ranges, range_min, range_max, inc_abs, directions)
    if pi[Q_CLOSE_GAPS]:
        ranges = close_gaps(ranges, range_min, range_max, inc_abs, directions, 2.0 * pf[P_GUARD_LAT])
    n, xy, b, beam = scan_points(
        ranges, angle_min, inc, range_min, range_max, pf[P_MOUNT_X], pf[P_MOUNT_Y], pf[P_MOUNT_TH], directions
    )
    heading = oth
    if si[T_SIDE] == 0:
        si[T_SIDE] = choose_side(pf, pi, n, xy, b, beam, inc_abs, n_beams, heading)
    stuck = track_progress(sf, ox, oy, t, pf[P_SUP_SMALL_ORBIT], pf[P_SUP_STUCK] if pi[Q_SIDE] == 0 else 0.0)
    if stuck:  # the other side, from scratch (rules.stuck_switch)
        si[T_SIDE] = -si[T_SIDE]
        si[T_SUP_SET] = 0
        si[T_KF_INIT] = 0
        sf[S_ORBIT_X] = math.nan
        sf[S_LAST_D_ERR] = sf[S_LAST_D000] = sf[S_LAST_D_WALL] = math.nan
    sign = si[T_SIDE]
    mode_now = si[T_SUP_MODE] if si[T_SUP_SET] else WF
    d_front = pf[P_D_FRONT]
    cap = speed_cap(pf, pi, n, xy)
    if pi[Q_SPEED] and pi[Q_GOVERN]:  # the stopping distance from the speed of the moment (rules.speed_schedule)
        v_now = min(sf[S_V_CMD], cap)
        d_front = max(pf[P_D_FRONT0], pf[P_GUARD_LAT] + stopping_distance(v_now, pf[P_ACCEL], pf[P_DT]))
    nl = pi[Q_LAST_BEAM] + 1
    r, px, py, chord, angles = np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nl)
    d0, stat, lost, found, count, impact, impact_r = observe(
        n,
        xy,
        b,
        beam,
        inc_abs,
        n_beams,
        heading,
        sign,
        pf[P_D_DES],
        d_front,
        pf[P_GUARD_LAT],
        pi[Q_LAST_BEAM],
        pi[Q_LOST_WINDOW],
        pi[Q_MIN_VALID],
        pf[P_LOSS_HIGH],
        pf[P_LOSS_LOW],
        pf[P_LOSS_MAX_FACTOR],
        pi[Q_FILL_D0] != 0,
        r,
        px,
        py,
        chord,
        angles,
    )
    min_points = pi[Q_GUARD_MIN_POINTS]
    # the scan before counts only where its nearest point in the zone was where this one's is (world frame, by
    # odometry): false echoes in two scans running land in different places
    gx, gy = ox + impact_r * math.cos(impact), oy + impact_r * math.sin(impact)
    same_place = norm(gx - sf[S_GUARD_X], gy - sf[S_GUARD_Y]) <= _GUARD_SAME_PLACE_M  # False with a NaN
    hit = guard_invaded(count, si[T_GUARD_PREV] if same_place else 0, min_points, pi[Q_GUARD_INSTANT])
    si[T_GUARD_PREV] = count
    sf[S_GUARD_X], sf[S_GUARD_Y] = gx, gy
    if count < min_points:
        impact = impact_r = math.nan
    grown = hit
    if mode_now == REORIENT:  # leaving it wants the grown zone clear of even a scan's weak evidence
        margin = pf[P_SUP_MARGIN]
        grown = guard_zone(n, xy, d_front + margin, pf[P_GUARD_LAT] + margin)[0] >= min_points
    # a scan without a return or a +inf says nothing (a blackout): the behaviour goes on from what the controller
    # knew, slowing to a stop at scan_timeout_s, when the watchdog stops the robot (rules.blind_hold)
    blind = pi[Q_BLIND_HOLD] != 0 and si[T_SUP_SET] != 0 and not count_returns(ranges, range_min, range_max)[1]
    if blind:
        lost = found = hit = grown = False
        impact = impact_r = math.nan

    last_d000 = sf[S_LAST_D000]
    jumped = math.isfinite(last_d000) and math.isfinite(d0) and abs(d0 - last_d000) > pf[P_LOSS_JUMP]
    # evidence a single beam can give (a missing d_000, a jump, a nearer point) waits for a second scan, and the
    # circle then starts from where the first was seen; a line that breaks up, a d_000 beyond the loss distance,
    # a fused distance drifting out, or a missing d_000 after a scan whose loss window was already half without
    # returns (an open corner passes the beams ahead first) does not wait (rules.loss_persistence)
    window = pi[Q_LOST_WINDOW] + 1
    thin = 2 * count_finite(r, window) <= window  # half the loss window without a return, as an open corner gives
    # (a statistic that cannot be computed, fewer than three returns in the window, is missing information)
    beyond = math.isfinite(d0) and (d0 > pf[P_LOSS_MAX_FACTOR] * pf[P_D_DES] or math.isfinite(stat))
    strong = lost and (beyond or (thin and si[T_THIN_PREV] == 1))
    si[T_THIN_PREV] = thin
    if jumped and not lost:
        lost, found = True, False
    z = np.empty(pi[Q_LAST_BEAM] - pi[Q_FIRST_BEAM] + 1)
    wall_angles(pf, pi, sf, si, angles, chord, z)
    if not si[T_SUP_SET]:
        visible = not lost
        initial_state(sf, si, t, visible, heading)
        sf[S_HELD] = 0.0
        if stuck:
            si[T_SUP_REASON], si[T_SUP_REASON_ARG] = W_STUCK, sign
        if visible:
            kf.reset(pf, sf, si, z, z.size)
        else:
            kf.empty_state(pf, sf, si, z.size)

    est = np.full(6, math.nan)
    has_est = estimate(pf, pi, sf, si, z, px, py, angles, d0, heading, t, est)
    d_wall = est[E_D_WALL] if has_est else math.nan
    last_d_wall = sf[S_LAST_D_WALL]
    if mode_now == WF and math.isfinite(last_d_wall) and math.isfinite(d_wall) and not lost:
        drifted = last_d_wall <= pf[P_LOSS_DRIFT] * pf[P_D_DES] < d_wall  # a smooth drift: no need to wait
        if drifted or abs(d_wall - last_d_wall) > pf[P_LOSS_JUMP]:
            lost, found, strong = True, False, drifted  # the fused distance jumped or drifted out
    if mode_now == WF and math.isfinite(d_wall) and not lost:  # a side point nearer than the wall line
        rho = nearest_side_point(n, xy, beam, inc_abs, n_beams, sign, pf[P_LOSS_MAX_FACTOR] * pf[P_D_DES], 0.0)[0]
        if rho < d_wall - pf[P_LOSS_NEARER]:
            lost, found = True, False
    # after a first scan of weak evidence, d_000 and the fused distance keep the values they are compared with
    # (a false echo then leaves no trace)
    lost_now = lost
    lost = lost_now and (strong or mode_now != WF or si[T_LOST_PREV] == 1 or not pi[Q_LOST_PERSIST])
    if not blind and not (mode_now == WF and lost_now and not lost):
        sf[S_LAST_D000] = d0
        sf[S_LAST_D_WALL] = d_wall
    if not si[T_LOST_PREV]:
        sf[S_LOSS_T], sf[S_LOSS_HEADING] = t, heading
    si[T_LOST_PREV] = lost_now and mode_now == WF
    radius = pf[P_SUP_SMALL_ORBIT]
    if si[T_SUP_SEARCHING]:
        sf[S_ORBIT_X] = math.nan
    else:
        track_orbit(sf, ox, oy, heading, radius)
    small = pi[Q_SMALL_ORBIT] != 0 and orbit_closed(sf, radius)
    raw = wrap_angle(circular_mean(z, z.size) - heading) if count_finite(z, z.size) > 0 else math.nan
    switched = not blind and transition(
        pf,
        sf,
        si,
        t,
        heading,
        hit,
        grown,
        impact,
        lost,
        found,
        est[E_D_ERR] if has_est else math.nan,
        raw,
        sign,
        sf[S_LAST_D_ERR],
        ox,
        oy,
        small,
        _kresponse.fraction(sf) >= pf[P_SUP_CRISP],
    )
    if switched:
        sf[S_HELD] = 0.0
    if switched and si[T_SUP_REASON] == W_WALL_LOST:  # the circle from the loss's first evidence
        sf[S_SUP_ENTERED], sf[S_SUP_THETA0] = sf[S_LOSS_T], sf[S_LOSS_HEADING]
    if switched and si[T_SUP_MODE] == WF:
        for k in range(z.size):  # a new wall: the angles without the curvature correction
            z[k] = angles[pi[Q_FIRST_BEAM] + k]
        kf.reset(pf, sf, si, z, z.size)
        est[:] = math.nan
        has_est = estimate_from_state(pf, pi, sf, si, px, py, angles, d0, heading, est)
    if pi[Q_SPEED] and pi[Q_GOVERN] and si[T_SUP_MODE] == WF and has_est and math.isfinite(est[E_D_WALL]):
        # slow in time to the circle's speed where the scan shows the followed wall ending (rules.speed_schedule)
        ahead = wall_ahead(n, xy, b, sign, est[E_THETA_ERR], est[E_D_WALL]) - sf[S_V_CMD] * pf[P_DT]
        cap = min(cap, math.sqrt(pf[P_V_CIRCLE] ** 2 + 2.0 * pf[P_ACCEL] * max(ahead, 0.0)))
    v_raw, w_raw = law(pf, pi, sf, si, has_est, est, heading, t, sign, n, xy, beam, inc_abs, n_beams, cap)
    v, w, saturated = clip(pf, v_raw, w_raw)
    own = sf[S_PROTECT_V]  # the robot's own speed over the last step (the command's or the odometry's)
    if pi[Q_SPEED] and si[T_SUP_MODE] == REORIENT and own > _TURN_COAST_MPS:  # False with a NaN
        # still coasting from speed: of the full turn and a turn braking nearly straight (as the guard zone
        # assumed), the one whose arc leaves the footprint the longer free length
        w_coast = w * _TURN_COAST_MPS / own
        foot = pf[P_FOOTPRINT]
        if free_along_arc(n, xy, own, w_coast, foot) > free_along_arc(n, xy, own, w, foot):
            w = w_coast
    if blind:
        v *= max(0.0, 1.0 - (t - sf[S_LAST_VALID_S]) / pf[P_SCAN_TIMEOUT])
    if pi[Q_GOVERN] and si[T_SUP_MODE] == CIRCLE and v > 0.0:  # the speed governor (rules.speed_governor)
        v = min(v, stopping_speed(free_along_arc(n, xy, v, w, pf[P_GUARD_LAT]), pf[P_ACCEL], pf[P_DT]))
    protect, free = protective_zone(pf, pi, sf, si, n, xy, beam, inc_abs, n_beams, v, w, t)
    if protect == PROTECT_STOP:
        v = w = 0.0
        pause(sf, si, t, False)
    elif protect == PROTECT_SLOW:
        w *= stopping_speed(free, pf[P_ACCEL], pf[P_DT]) / v
        v = stopping_speed(free, pf[P_ACCEL], pf[P_DT])
    if has_est and si[T_SUP_MODE] == WF and not lost_now:
        sf[S_LAST_D_ERR] = est[E_D_ERR]
    sf[S_T_PREV] = t
    sf[S_V_CMD] = v
    _kresponse.commanded(sf, w)

    of[O_V], of[O_OMEGA] = v, w
    of[O_THETA_WALL], of[O_RATE], of[O_D_WALL] = est[E_THETA], est[E_RATE], est[E_D_WALL]
    of[O_THETA_ERR], of[O_D_ERR], of[O_VARIANCE] = est[E_THETA_ERR], est[E_D_ERR], est[E_VAR]
    of[O_LYAP] = lyapunov(est[E_THETA_ERR], est[E_D_ERR], pf[P_WALL_K1], pf[P_WALL_DS]) if has_est else math.nan
    of[O_LAST_SWITCH] = sf[S_SUP_ENTERED] - sf[S_HELD]
    of[O_D000], of[O_LOSS_STAT], of[O_IMPACT_ANGLE], of[O_IMPACT_RANGE] = d0, stat, impact, impact_r
    oi[R_MODE], oi[R_SIDE], oi[R_SATURATED] = si[T_SUP_MODE], sign, saturated
    oi[R_HAS_EST], oi[R_HAS_OBS] = has_est, 1
    oi[R_REASON], oi[R_REASON_ARG] = si[T_SUP_REASON], si[T_SUP_REASON_ARG]
    oi[R_WALL_LOST], oi[R_WALL_FOUND], oi[R_GUARD_HIT] = lost, found, hit
    oi[R_PROTECT], of[O_PROTECT_FREE] = protect, free
    if protect == PROTECT_STOP:  # the behaviour is kept for when the zone is clear again
        oi[R_MODE], oi[R_REASON], oi[R_REASON_ARG] = STOPPED, W_PROTECT_STOP, int(round(1000.0 * max(free, 0.0)))
    if want_obs:
        ob[B_PX, :nl], ob[B_PY, :nl], ob[B_CHORD, :nl], ob[B_ANGLE, :nl] = px, py, chord, angles


@njit(cache=True)
def shared_directions(pf: np.ndarray, rows: np.ndarray, n_beams: int, angle_min: float, inc: float) -> np.ndarray:
    """The beam_directions table of a batch when every robot has the same mount angle, else an empty table."""
    if rows.size == 0:
        return np.empty((3, 0))
    for q in range(rows.size):
        if pf[rows[q], P_MOUNT_TH] != pf[rows[0], P_MOUNT_TH]:
            return np.empty((3, 0))
    return beam_directions(n_beams, angle_min, inc, pf[rows[0], P_MOUNT_TH])


@njit(cache=True)
def step_rows(
    pf: np.ndarray,
    pi: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    rows: np.ndarray,
    ranges: np.ndarray,
    odom: np.ndarray,
    angle_min: float,
    inc: float,
    range_min: float,
    range_max: float,
    stamp: float,
    t: float,
    of: np.ndarray,
    oi: np.ndarray,
) -> None:
    """Step bank rows ``rows[q]`` with scan ``ranges[q]`` and odometry ``odom[q]``, outputs in row q."""
    ob = np.empty((N_OB, 1))
    directions = shared_directions(pf, rows, ranges.shape[1], angle_min, inc)
    for q in range(rows.size):
        j = rows[q]
        step(
            pf[j],
            pi[j],
            sf[j],
            si[j],
            ranges[q],
            angle_min,
            inc,
            range_min,
            range_max,
            stamp,
            odom[q, 0],
            odom[q, 1],
            odom[q, 2],
            t,
            of[q],
            oi[q],
            ob,
            False,
            directions,
        )


@njit(cache=True, parallel=True)
def step_rows_parallel(
    pf: np.ndarray,
    pi: np.ndarray,
    sf: np.ndarray,
    si: np.ndarray,
    rows: np.ndarray,
    ranges: np.ndarray,
    odom: np.ndarray,
    angle_min: float,
    inc: float,
    range_min: float,
    range_max: float,
    stamp: float,
    t: float,
    of: np.ndarray,
    oi: np.ndarray,
) -> None:
    """:func:`step_rows` spread over numba's threads (robots are independent)."""
    ob = np.empty((N_OB, 1))
    directions = shared_directions(pf, rows, ranges.shape[1], angle_min, inc)
    for q in prange(rows.size):
        j = rows[q]
        step(
            pf[j],
            pi[j],
            sf[j],
            si[j],
            ranges[q],
            angle_min,
            inc,
            range_min,
            range_max,
            stamp,
            odom[q, 0],
            odom[q, 1],
            odom[q, 2],
            t,
            of[q],
            oi[q],
            ob,
            False,
            directions,
        )
