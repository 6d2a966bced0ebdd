"""The controller's one state record: the flat rows the compiled step reads and writes (no numba here).

The step works on four rows per robot: float parameters ``pf`` and integer parameters ``pi`` (packed once from a
:class:`~contourfollow.controller.params.FollowerParams` by :func:`pack_params`), and the float state ``sf`` and
integer state ``si`` (everything the controller remembers between steps; :func:`fresh_state` is a controller that
has seen nothing). It writes one row of float outputs ``of`` and one of integer outputs ``oi`` per robot, and
optionally the observation's arrays.
The names below are column indices; numba reads them as compile-time constants.

Switch reasons are integer codes with one integer argument; :func:`reason_text` turns them into the
strings of ``Status.switch_reason``.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from contourfollow.controller.laws import circle_speed
from contourfollow.controller.params import EngineeringRules, FollowerParams
from contourfollow.controller.perception import front_distance, guard_front_m
from contourfollow.controller.saturation import analyse, scheduled_params
from contourfollow.types import Mode

# sizes: the filter has at most 45 beams (first_beam_deg >= 1, last_beam_deg <= 45), the observation 46
NK_MAX = 45
NL_MAX = 46

# ---------------------------------------------------------------------------------------------- float parameters
(
    P_D_DES,
    P_V,
    P_DT,
    P_SCAN_TIMEOUT,
    P_MOUNT_X,
    P_MOUNT_Y,
    P_MOUNT_TH,
    P_WALL_K,
    P_WALL_KTH,
    P_WALL_K1,
    P_WALL_DS,
    P_TURN_K,
    P_TURN_KTH,
    P_KF_MU,
    P_KF_Q,
    P_KF_R_FLOOR,
    P_KF_R_INIT,
    P_KF_P_INIT,
    P_KF_GATE,
    P_KF_TAU,
    P_GUARD_LAT,
    P_GUARD_FRONT_MIN,
    P_GUARD_FRONT_MAX,
    P_LOSS_HIGH,
    P_LOSS_LOW,
    P_LOSS_JUMP,
    P_LOSS_MAX_FACTOR,
    P_SUP_DWELL,
    P_SUP_TOL,
    P_SUP_ANGLE,
    P_SUP_MARGIN,
    P_SUP_MIN_REORIENT,
    P_SUP_MIN_TURN,
    P_SUP_SMALL_ORBIT,
    P_V_MAX,
    P_OMEGA_MAX,
    P_RADIUS,
    P_RATE_BOUND,
    P_D_FRONT,
    P_V_CIRCLE,
    P_ACCEL,
    P_SUP_STUCK,
    P_LOSS_DRIFT,
    P_LOSS_NEARER,
    P_SUP_RETARGET,
    P_SUP_RETARGET_CRISP,
    P_SUP_CRISP,
    P_SUP_PLAIN_AFTER,
    P_FOOTPRINT,
    P_PROTECT_MARGIN,
    P_PROTECT_MIN_V,
    P_D_FRONT0,
    N_PF,
) = range(53)

# -------------------------------------------------------------------------------------------- integer parameters
(
    Q_FIRST_BEAM,
    Q_LAST_BEAM,
    Q_LOST_WINDOW,
    Q_MIN_VALID,
    Q_MAX_REJECTED,
    Q_FROZEN_COUNT,
    Q_SIDE,
    Q_LINE_ESTIMATOR,
    Q_CURVATURE,
    Q_PREDICT_RATE,
    Q_GUARD_MIN_POINTS,
    Q_GOVERN,
    Q_CLOSE_GAPS,
    Q_SMALL_ORBIT,
    Q_CONTOUR_CIRCLE,
    Q_DROP_LONE,
    Q_GUARD_INSTANT,
    Q_LOST_PERSIST,
    Q_BLIND_HOLD,
    Q_FILL_D0,
    Q_PROTECT,
    Q_INSIDE_FOOTPRINT,
    Q_SPEED,
    N_PI,
) = range(24)

# ------------------------------------------------------------------------------------------------- float state
(
    S_SUP_ENTERED,
    S_SUP_D_ERR_LOST,
    S_SUP_TARGET,
    S_SUP_THETA0,
    S_SUP_LEFT_X,
    S_SUP_LEFT_Y,
    S_KF_THETA,
    S_KF_P,
    S_KF_RATE,
    S_LAST_D_ERR,
    S_LAST_D000,
    S_LAST_VALID_S,
    S_REPEATS_STAMP,
    S_REPEAT_HEADING,
    S_T_PREV,
    S_LAST_D_WALL,
    S_ORBIT_X,
    S_ORBIT_Y,
    S_ORBIT_HEADING,
    S_ORBIT_TURNED,
    S_PROGRESS_X,
    S_PROGRESS_Y,
    S_PROGRESS_T,
    S_SUP_TURNED,
    S_SUP_HEADING,
    S_RESP_T,
    S_RESP_HEADING,
    S_RESP_RATE,
    S_RESP_COMMAND,
    S_RESP_SXY,
    S_RESP_SXX,
    S_LOSS_T,
    S_LOSS_HEADING,
    S_PAUSE_T,
    S_PROTECT_FREE,
    S_PROTECT_V,
    S_PROTECT_T,
    S_NEAR,
    S_NEAR_CLOSING,
    S_HELD,
    S_GUARD_X,
    S_GUARD_Y,
    S_V_CMD,
    S_ODOM_X,
    S_ODOM_Y,
    S_ODOM_T,
    S_KF_MEAN,
) = range(47)
S_KF_R = S_KF_MEAN + NK_MAX
S_KF_LOCAL = S_KF_R + NK_MAX
S_KF_LOCAL_P = S_KF_LOCAL + NK_MAX
S_LAST_RANGES = S_KF_LOCAL_P + NK_MAX  # the last scan's ranges, up to the row's capacity

# ----------------------------------------------------------------------------------------------- integer state
(
    T_SIDE,
    T_SUP_SET,
    T_SUP_MODE,
    T_SUP_REASON,
    T_SUP_REASON_ARG,
    T_SUP_SEARCHING,
    T_KF_INIT,
    T_KF_REJECTED,
    T_HAS_LAST,
    T_LAST_N,
    T_REPEATS,
    T_STAMP_REPEATS,
    T_GUARD_PREV,
    T_LOST_PREV,
    T_PROTECT_PREV,
    T_PAUSED,
    T_THIN_PREV,
    T_APPROACH,
    N_SI,
) = range(19)

# ----------------------------------------------------------------------------------------------- float outputs
(
    O_V,
    O_OMEGA,
    O_THETA_WALL,
    O_RATE,
    O_D_WALL,
    O_THETA_ERR,
    O_D_ERR,
    O_VARIANCE,
    O_LYAP,
    O_LAST_SWITCH,
    O_D000,
    O_LOSS_STAT,
    O_IMPACT_ANGLE,
    O_IMPACT_RANGE,
    O_PROTECT_FREE,
    N_OF,
) = range(16)

# --------------------------------------------------------------------------------------------- integer outputs
(
    R_MODE,
    R_SIDE,
    R_SATURATED,
    R_HAS_EST,
    R_HAS_OBS,
    R_REASON,
    R_REASON_ARG,
    R_WALL_LOST,
    R_WALL_FOUND,
    R_GUARD_HIT,
    R_PROTECT,
    N_OI,
) = range(12)

# what the protective zone did to the command (R_PROTECT)
PROTECT_NONE, PROTECT_SLOW, PROTECT_STOP = range(3)

# rows of the observation buffer (NL_MAX columns each)
B_PX, B_PY, B_CHORD, B_ANGLE, N_OB = range(5)

# modes (the values of types.Mode) and sides
WF, REORIENT, CIRCLE, STOPPED = int(Mode.WALL_FOLLOWING), int(Mode.REORIENTATION), int(Mode.CIRCLE), int(Mode.STOPPED)
RIGHT, LEFT = 1, -1

# ----------------------------------------------------------------------------------------------- switch reasons
(
    W_NONE,
    W_START_WALL,
    W_START_NO_WALL,
    W_GUARD_CLEAR,
    W_GUARD_INVADED,
    W_WALL_LOST,
    W_WALL_FOUND,
    W_WALL_FOUND_AGAIN,
    W_ODOMETRY,
    W_NO_SCAN,
    W_FROZEN_STAMP,
    W_FROZEN_TURNING,
    W_SMALL_OBJECT,
    W_STUCK,
    W_PROTECT_STOP,
) = range(15)

_REASONS = {
    W_NONE: "",
    W_START_WALL: "start: wall in sight",
    W_START_NO_WALL: "start: no wall in sight, driving straight to find one",
    W_GUARD_CLEAR: "guard zone clear: following the wall",
    W_GUARD_INVADED: "guard zone invaded from {mode}: possible crash",  # arg: the mode left
    W_WALL_LOST: "wall lost: performing the circle",
    W_WALL_FOUND: "wall found: following it",
    W_WALL_FOUND_AGAIN: "wall found again with d~ close to d~_lost",
    W_ODOMETRY: "odometry is not finite",
    W_NO_SCAN: "no usable scan for more than {timeout} s",
    W_FROZEN_STAMP: "scanner frozen: {count} scans with the same stamp",  # arg: the count
    W_FROZEN_TURNING: "scanner frozen: {count} identical scans while turning",  # arg: the count
    W_SMALL_OBJECT: "went once round within {orbit:g} m: a contour too small to follow, driving on",
    W_STUCK: "no progress: within {orbit:g} m for {stuck:g} s, following the {side} side",  # arg: the new side
    W_PROTECT_STOP: "protective stop: an obstacle {mm} mm along the path",  # arg: the free length, mm
}


def reason_text(code: int, arg: int, params: FollowerParams) -> str:
    """The switch reason (``Status.switch_reason``) of a (code, argument) pair written by the step."""
    return _reason_text(
        int(code), int(arg), params.scan_timeout_s, params.supervisor.small_orbit_m, params.supervisor.stuck_s
    )


@functools.lru_cache(maxsize=1024)  # a batch asks for the same few texts thousands of times
def _reason_text(code: int, arg: int, timeout_s: float, orbit_m: float, stuck_s: float) -> str:
    return _REASONS[code].format(
        mode=Mode(arg).name.lower() if code == W_GUARD_INVADED else "",
        timeout=timeout_s,
        count=arg,
        orbit=orbit_m,
        stuck=stuck_s,
        side="right" if arg == RIGHT else "left",
        mm=arg,
    )


# -------------------------------------------------------------------------------------------------- packing
# every leaf of FollowerParams and where it goes; tests check that no field is left out
_FLOAT_FIELDS: dict[str, int] = {
    "d_des_m": P_D_DES,
    "v_mps": P_V,
    "dt_s": P_DT,
    "scan_timeout_s": P_SCAN_TIMEOUT,
    "laser_mount.x_m": P_MOUNT_X,
    "laser_mount.y_m": P_MOUNT_Y,
    "laser_mount.theta_rad": P_MOUNT_TH,
    "wall.K_theta_radps": P_WALL_K,
    "wall.k_theta_per_rad": P_WALL_KTH,
    "wall.k1_per_m2": P_WALL_K1,
    "wall.d_s_m": P_WALL_DS,
    "turn.K_theta_radps": P_TURN_K,
    "turn.k_theta_per_rad": P_TURN_KTH,
    "kalman.mu": P_KF_MU,
    "kalman.q_rad2": P_KF_Q,
    "kalman.r_floor_rad2": P_KF_R_FLOOR,
    "kalman.r_init_rad2": P_KF_R_INIT,
    "kalman.p_init_rad2": P_KF_P_INIT,
    "kalman.gate_rad": P_KF_GATE,
    "kalman.rate_tau_s": P_KF_TAU,
    "guard.d_lat_m": P_GUARD_LAT,
    "guard.d_front_min_m": P_GUARD_FRONT_MIN,
    "guard.d_front_max_m": P_GUARD_FRONT_MAX,
    "loss.threshold_high": P_LOSS_HIGH,
    "loss.threshold_low": P_LOSS_LOW,
    "loss.jump_m": P_LOSS_JUMP,
    "loss.nearer_m": P_LOSS_NEARER,
    "loss.max_distance_factor": P_LOSS_MAX_FACTOR,
    "loss.drift_factor": P_LOSS_DRIFT,
    "supervisor.min_dwell_s": P_SUP_DWELL,
    "supervisor.reacquire_tol_m": P_SUP_TOL,
    "supervisor.reacquire_angle_rad": P_SUP_ANGLE,
    "supervisor.guard_exit_margin_m": P_SUP_MARGIN,
    "supervisor.min_reorient_s": P_SUP_MIN_REORIENT,
    "supervisor.min_turn_rad": P_SUP_MIN_TURN,
    "supervisor.small_orbit_m": P_SUP_SMALL_ORBIT,
    "supervisor.stuck_s": P_SUP_STUCK,
    "supervisor.retarget_rad": P_SUP_RETARGET,
    "supervisor.retarget_crisp_rad": P_SUP_RETARGET_CRISP,
    "supervisor.crisp_response": P_SUP_CRISP,
    "supervisor.plain_zone_after_rad": P_SUP_PLAIN_AFTER,
    "limits.v_max_mps": P_V_MAX,
    "limits.omega_max_radps": P_OMEGA_MAX,
    "protect.footprint_radius_m": P_FOOTPRINT,
    "protect.margin_m": P_PROTECT_MARGIN,
    "protect.min_speed_mps": P_PROTECT_MIN_V,
}
_INT_FIELDS: dict[str, int] = {
    "kalman.first_beam_deg": Q_FIRST_BEAM,
    "kalman.last_beam_deg": Q_LAST_BEAM,
    "loss.lost_window_deg": Q_LOST_WINDOW,
    "loss.min_valid_beams": Q_MIN_VALID,
    "kalman.max_rejected_steps": Q_MAX_REJECTED,
    "frozen_scan_count": Q_FROZEN_COUNT,
    "kalman.predict_rate": Q_PREDICT_RATE,
    "curvature_correction": Q_CURVATURE,
    "guard.min_points": Q_GUARD_MIN_POINTS,
    "guard.instant_points": Q_GUARD_INSTANT,
}
# leaves encoded by hand below
_ENCODED = (
    "side",
    "distance_estimator",
    "circle_radius_m",
    "limits.accel_max_mps2",
    "wall.v_design_mps",  # read by saturation.scheduled_params
    *(f"rules.{f.name}" for f in dataclasses.fields(EngineeringRules)),
)
#: a frozen-scan count no scanner reaches: the watchdog switched off
_NEVER = 2**62


def leaf_names(params: FollowerParams) -> list[str]:
    """Dotted names of every scalar field of ``params`` (nested dataclasses and the mount pose flattened)."""
    out: list[str] = []

    def walk(obj: object, prefix: str) -> None:
        for f in dataclasses.fields(obj):  # type: ignore[arg-type]
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                walk(value, f"{prefix}{f.name}.")
            else:
                out.append(prefix + f.name)

    walk(params, "")
    return out


def packed_names() -> set[str]:
    """The leaves :func:`pack_params` reads."""
    return set(_FLOAT_FIELDS) | set(_INT_FIELDS) | set(_ENCODED)


def _get(params: FollowerParams, dotted: str) -> object:
    obj: object = params
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def pack_params(params: FollowerParams) -> tuple[np.ndarray, np.ndarray]:
    """``(pf, pi)``: the float and integer parameter rows of ``params`` for the kernel (new arrays).

    The parameters are :func:`~contourfollow.controller.saturation.scheduled_params` of ``params``. Besides the
    fields themselves: the circle radius R (``radius_m``), the guard zone's d_front and the circle's
    speed (``perception.guard_front_m``, ``laws.circle_speed``), whether the speed governor is on (a deceleration
    is set), the admissible theta_wall' bound of eq. 26
    (eq. 26, once per parameter set), the forced side (+1 right, -1 left, 0 auto) and the distance
    estimator (1 = line).
    """
    pf, pi = _packed(scheduled_params(params))
    return pf.copy(), pi.copy()


@functools.lru_cache(maxsize=64)
def _packed(params: FollowerParams) -> tuple[np.ndarray, np.ndarray]:
    """pack_params, once per parameter set (a batch of controllers usually shares one)."""
    pf = np.full(N_PF, np.nan)
    pi = np.zeros(N_PI, np.int64)
    for name, col in _FLOAT_FIELDS.items():
        pf[col] = float(_get(params, name))  # type: ignore[arg-type]
    for name, col in _INT_FIELDS.items():
        pi[col] = int(_get(params, name))  # type: ignore[call-overload]
    pf[P_RADIUS] = params.radius_m
    report = analyse(params.wall, params.limits.omega_max_radps, params.v_mps)
    pf[P_RATE_BOUND] = max(0.0, report.admissible_wall_rate_radps)
    pi[Q_SIDE] = {"auto": 0, "right": RIGHT, "left": LEFT}[params.side]
    pi[Q_LINE_ESTIMATOR] = int(params.distance_estimator == "line")
    pf[P_D_FRONT] = guard_front_m(params)
    pf[P_D_FRONT0] = front_distance(params.d_des_m, params.guard)
    pf[P_V_CIRCLE] = circle_speed(params.v_mps, params.radius_m, params.limits.omega_max_radps)
    accel = params.limits.accel_max_mps2
    pi[Q_GOVERN] = int(accel is not None)
    pf[P_ACCEL] = 1.0 if accel is None else accel  # the protective zone's deceleration when none is known
    # the speed caps act above the speed the gains were designed for; up to it, the paper's constant speed (the
    # gains follow the top speed on both sides of it: saturation.scheduled_params)
    pi[Q_SPEED] = int(params.v_mps > params.wall.v_design_mps)
    _switch_off(params.rules, pf, pi)
    if np.isnan(pf).any():  # every column is set; a NaN here is a packing bug
        raise AssertionError(f"unpacked parameter columns: {np.flatnonzero(np.isnan(pf)).tolist()}")
    return pf, pi


def _switch_off(rules: EngineeringRules, pf: np.ndarray, pi: np.ndarray) -> None:
    """The rules switched off: their flags, or their parameters' neutral values (one place for each rule)."""
    pi[Q_DROP_LONE] = int(rules.lone_returns)
    pi[Q_INSIDE_FOOTPRINT] = int(rules.inside_footprint)
    if not rules.speed_schedule:
        pi[Q_SPEED] = 0
    pi[Q_LOST_PERSIST] = int(rules.loss_persistence)
    pi[Q_BLIND_HOLD] = int(rules.blind_hold)
    pi[Q_FILL_D0] = int(rules.fill_perpendicular)
    pi[Q_PROTECT] = int(rules.protective_stop)
    pi[Q_CLOSE_GAPS] = int(rules.close_gaps)
    pi[Q_SMALL_ORBIT] = int(rules.small_orbit)
    pi[Q_CONTOUR_CIRCLE] = int(rules.contour_circle)
    if not rules.guard_persistence:
        pi[Q_GUARD_INSTANT] = pi[Q_GUARD_MIN_POINTS]
    if not rules.jump_loss:
        pf[P_LOSS_JUMP] = math.inf
    if not rules.drift_loss:
        pf[P_LOSS_DRIFT] = math.inf
    if not rules.nearer_loss:
        pf[P_LOSS_NEARER] = math.inf
    if not rules.grown_exit:
        pf[P_SUP_MARGIN] = 0.0
    if not rules.plain_zone:
        pf[P_SUP_PLAIN_AFTER] = math.inf
    if not rules.sustained_turn:
        pf[P_SUP_RETARGET_CRISP] = pf[P_SUP_RETARGET]
    if not rules.stuck_switch:
        pf[P_SUP_STUCK] = 0.0
    if not rules.speed_governor:
        pi[Q_GOVERN] = 0
    if not rules.watchdog:
        pf[P_SCAN_TIMEOUT] = math.inf
        pi[Q_FROZEN_COUNT] = _NEVER


def fresh_state(capacity: int) -> tuple[np.ndarray, np.ndarray]:
    """``(sf, si)`` of a controller that has seen nothing (as after ``reset()``), holding scans of up to
    ``capacity`` beams for the frozen-scan check."""
    sf = np.full(S_LAST_RANGES + capacity, math.nan)
    sf[S_LAST_VALID_S] = -math.inf
    sf[S_T_PREV] = -math.inf
    sf[S_REPEAT_HEADING] = 0.0
    sf[S_RESP_SXY] = sf[S_RESP_SXX] = 0.0
    sf[S_HELD] = 0.0
    sf[S_V_CMD] = 0.0
    si = np.zeros(N_SI, np.int64)
    return sf, si
