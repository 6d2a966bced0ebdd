"""Comparing the compiled controller with the reference: step outputs field by field, and a recording wrapper."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from contourfollow.types import Command, Pose2D, Scan, Status

TOL = 1e-9
ANGLE_FIELDS = {"theta_wall_rad", "theta_err_rad", "impact_angle_rad", "beam_angles_rad"}


def _close(a: Any, b: Any, angle: bool) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return False
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    if not np.array_equal(nan_a, nan_b):
        return False
    x, y = a[~nan_a], b[~nan_b]
    same_inf = (x == y) | (np.isfinite(x) & np.isfinite(y))
    if not same_inf.all():
        return False
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    # beyond 1e250 (adversarial 1e300 ranges) the order of a sum decides where it overflows: no physical value is there
    huge = (np.abs(x) > 1e250) & (np.abs(y) > 1e250) & (np.sign(x) == np.sign(y))
    x, y = x[~huge], y[~huge]
    d = np.abs(x - y)
    if angle:  # -pi + eps and pi - eps are the same direction
        d = np.minimum(d, 2 * math.pi - d)
    return bool((d <= TOL * (1.0 + np.abs(y))).all())


def differences(fast: tuple[Command, Status], ref: tuple[Command, Status]) -> list[str]:
    """Fields in which two (Command, Status) pairs differ: discrete fields exactly, numbers within TOL."""
    out = []
    (cf, sf), (cr, sr) = fast, ref
    for name in ("v_mps", "omega_radps"):
        if not _close(getattr(cf, name), getattr(cr, name), False):
            out.append(f"command.{name}: {getattr(cf, name)!r} != {getattr(cr, name)!r}")
    for name in ("mode", "side", "switch_reason", "saturated", "notes"):
        if getattr(sf, name) != getattr(sr, name):
            out.append(f"{name}: {getattr(sf, name)!r} != {getattr(sr, name)!r}")
    for name in ("last_switch_s", "lyapunov"):
        if not _close(getattr(sf, name), getattr(sr, name), False):
            out.append(f"{name}: {getattr(sf, name)!r} != {getattr(sr, name)!r}")
    for part in ("estimate", "observation"):
        a, b = getattr(sf, part), getattr(sr, part)
        if (a is None) != (b is None):
            out.append(f"{part}: {a!r} != {b!r}")
            continue
        if a is None:
            continue
        for name in a.__dataclass_fields__:
            x, y = getattr(a, name), getattr(b, name)
            if isinstance(y, (bool, np.bool_)) or not isinstance(y, (float, int, np.ndarray, np.floating)):
                if x != y:
                    out.append(f"{part}.{name}: {x!r} != {y!r}")
            elif not _close(x, y, name in ANGLE_FIELDS):
                out.append(f"{part}.{name}: {x!r} != {y!r}")
    return out


class Recorder:
    """A controller wrapper that keeps every (scan, odometry, time) it was given and what it answered."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.params = inner.params
        self.log: list[tuple[Scan, Pose2D, float, tuple[Command, Status]]] = []

    def reset(self) -> None:
        self.inner.reset()
        self.log = []

    def step(self, scan: Scan, odom: Pose2D, t_s: float) -> tuple[Command, Status]:
        out = self.inner.step(scan, odom, t_s)
        self.log.append((scan, odom, t_s, out))
        return out


def replay_differences(fast: Any, log: list[tuple[Scan, Pose2D, float, tuple[Command, Status]]]) -> list[str]:
    """Feed ``fast`` the recorded inputs one by one; the first differing step's differences (empty: all equal)."""
    for k, (scan, odom, t, ref) in enumerate(log):
        diff = differences(fast.step(scan, odom, t), ref)
        if diff:
            return [f"step {k} (t = {t}): {d}" for d in diff]
    return []


# ---------------------------------------------------------------------------------------------------------------
# State transfer between the reference (its _Memory) and the compiled controller's state rows. The reference's
# filter is locally unstable in some circles (curvature correction feeds theta_wall' back into the measurements),
# so free-running replays drift apart from the last bit; loading the reference's state before each step compares
# the step function itself, and comparing the states after it checks what each step remembers.

def _layout():
    from contourfollow.controller.compiled import layout

    return layout


def _supervisor_reason_codes(params: Any) -> dict[str, tuple[int, int]]:
    L = _layout()
    codes = {}
    for code in (L.W_START_WALL, L.W_START_NO_WALL, L.W_GUARD_CLEAR, L.W_WALL_LOST, L.W_WALL_FOUND,
                 L.W_WALL_FOUND_AGAIN):
        codes[L.reason_text(code, 0, params)] = (code, 0)
    for mode in (L.WF, L.CIRCLE):
        codes[L.reason_text(L.W_GUARD_INVADED, mode, params)] = (L.W_GUARD_INVADED, mode)
    return codes


def reference_rows(ref: Any, capacity: int) -> tuple[np.ndarray, np.ndarray]:
    """The reference controller's memory as the compiled controller's state rows ``(sf, si)``."""
    L = _layout()
    mem = ref._mem
    sf, si = L.fresh_state(capacity)
    si[L.T_SIDE] = 0 if mem.side is None else mem.side.sign
    if mem.sup is not None:
        sup = mem.sup
        si[L.T_SUP_SET], si[L.T_SUP_MODE], si[L.T_SUP_SEARCHING] = 1, int(sup.mode), int(sup.searching)
        si[L.T_SUP_REASON], si[L.T_SUP_REASON_ARG] = _supervisor_reason_codes(ref.params)[sup.reason]
        sf[[L.S_SUP_ENTERED, L.S_SUP_D_ERR_LOST, L.S_SUP_TARGET, L.S_SUP_THETA0, L.S_SUP_LEFT_X, L.S_SUP_LEFT_Y,
            L.S_SUP_TURNED, L.S_SUP_HEADING]] = (
            sup.entered_s, sup.d_err_lost_m, sup.theta_target_rad, sup.circle_theta0_rad, sup.left_x_m, sup.left_y_m,
            sup.turned_rad, sup.heading_prev_rad)
    if mem.kf is not None:
        kf = mem.kf
        n = kf.mean_rad.size
        for col, arr in ((L.S_KF_MEAN, kf.mean_rad), (L.S_KF_R, kf.r_rad2), (L.S_KF_LOCAL, kf.local_rad),
                         (L.S_KF_LOCAL_P, kf.local_p_rad2)):
            sf[col:col + n] = arr
        sf[[L.S_KF_THETA, L.S_KF_P, L.S_KF_RATE]] = kf.theta_rad, kf.p_rad2, kf.rate_radps
        si[L.T_KF_INIT], si[L.T_KF_REJECTED] = int(kf.initialised), kf.rejected_steps
    sf[[L.S_LAST_D_ERR, L.S_LAST_D000, L.S_LAST_VALID_S, L.S_REPEATS_STAMP, L.S_REPEAT_HEADING, L.S_T_PREV,
        L.S_LAST_D_WALL]] = (mem.last_d_err_m, mem.last_d000_m, mem.last_valid_scan_s, mem.repeats_stamp_s,
                             mem.repeat_heading_rad, mem.t_prev_s, mem.last_d_wall_m)
    si[L.T_REPEATS], si[L.T_STAMP_REPEATS] = mem.repeats, mem.stamp_repeats
    r = mem.response
    sf[[L.S_RESP_T, L.S_RESP_HEADING, L.S_RESP_RATE, L.S_RESP_COMMAND, L.S_RESP_SXY, L.S_RESP_SXX]] = (
        r.t_s, r.heading_rad, r.rate_radps, r.command_radps, r.sxy, r.sxx)
    if mem.last_ranges is not None:
        n = mem.last_ranges.size
        si[L.T_HAS_LAST], si[L.T_LAST_N] = 1, n
        sf[L.S_LAST_RANGES:L.S_LAST_RANGES + n] = mem.last_ranges
    return sf, si


def load_reference_state(fast: Any, ref: Any) -> None:
    """Make ``fast`` remember exactly what ``ref`` remembers."""
    bank = fast._bank
    if ref._mem.last_ranges is not None:
        bank.ensure_capacity(ref._mem.last_ranges.size)
    bank.sf[fast._row], bank.si[fast._row] = reference_rows(ref, bank.capacity)


def state_differences(fast: Any, ref: Any) -> list[str]:
    """What the two controllers remember differently (filter arrays only while the filter is initialised)."""
    L = _layout()
    bank = fast._bank
    sf, si = bank.sf[fast._row], bank.si[fast._row]
    rf, ri = reference_rows(ref, bank.capacity)
    ints = [L.T_SIDE, L.T_SUP_SET, L.T_KF_INIT, L.T_HAS_LAST, L.T_LAST_N, L.T_REPEATS, L.T_STAMP_REPEATS]
    plain = [L.S_LAST_D_ERR, L.S_LAST_D000, L.S_LAST_VALID_S, L.S_REPEATS_STAMP, L.S_T_PREV, L.S_LAST_D_WALL,
             L.S_RESP_T, L.S_RESP_RATE, L.S_RESP_COMMAND, L.S_RESP_SXY, L.S_RESP_SXX]
    angles = [L.S_REPEAT_HEADING, L.S_RESP_HEADING]
    if ri[L.T_SUP_SET]:
        ints += [L.T_SUP_MODE, L.T_SUP_REASON, L.T_SUP_REASON_ARG, L.T_SUP_SEARCHING]
        plain += [L.S_SUP_ENTERED, L.S_SUP_D_ERR_LOST, L.S_SUP_LEFT_X, L.S_SUP_LEFT_Y, L.S_SUP_TURNED]
        angles += [L.S_SUP_TARGET, L.S_SUP_THETA0, L.S_SUP_HEADING]
    if ri[L.T_KF_INIT]:
        n = ref._mem.kf.mean_rad.size
        ints.append(L.T_KF_REJECTED)
        plain += [L.S_KF_P, L.S_KF_RATE, *range(L.S_KF_R, L.S_KF_R + n), *range(L.S_KF_LOCAL_P, L.S_KF_LOCAL_P + n)]
        angles += [L.S_KF_THETA, *range(L.S_KF_MEAN, L.S_KF_MEAN + n), *range(L.S_KF_LOCAL, L.S_KF_LOCAL + n)]
    if ri[L.T_HAS_LAST]:
        plain += list(range(L.S_LAST_RANGES, L.S_LAST_RANGES + int(ri[L.T_LAST_N])))
    out = [f"state int {c}: {si[c]} != {ri[c]}" for c in ints if si[c] != ri[c]]
    for cols, angle in ((plain, False), (angles, True)):
        if not _close(sf[cols], rf[cols], angle):
            out += [f"state float {c}: {sf[c]!r} != {rf[c]!r}" for c in cols if not _close(sf[c], rf[c], angle)]
    return out


def stepwise_differences(fast: Any, ref: Any, inputs: list[tuple[Scan, Pose2D, float]]) -> list[str]:
    """Step both on the same inputs, loading the reference's state into ``fast`` before each step; the first
    step whose outputs or resulting states differ (empty: none)."""
    for k, (scan, odom, t) in enumerate(inputs):
        load_reference_state(fast, ref)
        a, b = fast.step(scan, odom, t), ref.step(scan, odom, t)
        diff = differences(a, b) + state_differences(fast, ref)
        if diff:
            return [f"step {k} (t = {t}): {d}" for d in diff]
    return []
