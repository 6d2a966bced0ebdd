"""The faults of :mod:`contourfollow.sim.faults` inside the compiled loop: scan faults, episodes, latency, slip, lag,
the moving disc.

The fault parameters of a run are one float array ``fp`` (columns ``F_*``; a negative probability or a zero flag:
the fault is absent), made by :meth:`contourfollow.sim.fault_runtime.FaultRuntime.fault_params`. Robot ``j``
draws from its own Generator ``gf[j]``, in the order of the faults' definitions: per step the mixed pixels (``u``
then ``w``, one per neighbour pair), the dropouts (hit then kind, one per beam), the spikes (hit then ``u``) and,
when it moves, the slip. numba's ``random()`` gives numpy's numbers and advances the Generator itself, one draw
at a time as numpy's vectorised draws do.

The latency needs the true pose of a past instant: each robot keeps its last moves ``(t, pose, v, omega)`` in a
ring of ``H`` rows (``hist_t, hist_p, hist_v`` with ``hist_n = [first, count]``), dropping the old ones as soon as
the next-but-one is older than ``latency + 2 dt``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contourfollow.sim._kstep import unicycle

(
    F_MIXED_P,
    F_MIXED_JUMP,
    F_DROP_P,
    F_DROP_VALUE,
    F_SPIKE_P,
    F_BLACK_ON,
    F_BLACK_DUR,
    F_BLACK_EVERY,
    F_FROZEN_ON,
    F_FROZEN_DUR,
    F_FROZEN_EVERY,
    F_RESTAMP,
    F_LATENCY,
    F_LAG,
    F_SLIP_P,
    F_SLIP_FRAC,
    F_DISC_ON,
    F_DISC_R,
    F_DISC_V,
    F_DISC_T0,
    F_DISC_X0,
    F_DISC_Y0,
    F_DISC_X1,
    F_DISC_Y1,
) = range(24)
N_FP = 24
DROP_INF, DROP_NAN, DROP_MIXED = 0, 1, 2


@njit(cache=True)
def disc_at(fp: np.ndarray, t: float) -> tuple[float, float, float, float]:
    """The moving disc at ``t``: ``(on, cx, cy, radius)``, back and forth on its path from the first end."""
    if fp[F_DISC_ON] == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    x0, y0, x1, y1 = fp[F_DISC_X0], fp[F_DISC_Y0], fp[F_DISC_X1], fp[F_DISC_Y1]
    length = math.hypot(x1 - x0, y1 - y0)
    s = (fp[F_DISC_V] * max(t - fp[F_DISC_T0], 0.0)) % (2.0 * length)
    u = (s if s <= length else 2.0 * length - s) / length
    return 1.0, x0 + u * (x1 - x0), y0 + u * (y1 - y0), fp[F_DISC_R]


@njit(cache=True)
def episode_active(start: float, duration: float, every: float, t: float) -> bool:
    """Whether an episode of ``duration`` every ``every`` (NaN: once) from ``start`` covers ``t``."""
    if t < start - 1e-9:
        return False
    since = t - start
    if not math.isnan(every):
        since = np.fmod(since + 1e-9, every) - 1e-9
    return since < duration - 1e-9


@njit(cache=True)
def mixed_pixels(r, prob, jump, range_max, g, u, w, bg):
    """At each range edge, with ``prob``, the far beam reads between the two surfaces (+inf counts as
    ``range_max``); ``u, w, bg`` are scratch rows."""
    k = r.size
    if k < 2:
        return
    for b in range(k - 1):
        u[b] = g.random()
    for b in range(k - 1):
        w[b] = g.random()
    for b in range(k):
        bg[b] = range_max if r[b] == np.inf else r[b]
    for b in range(k - 1):
        a, c = bg[b], bg[b + 1]
        if math.isfinite(a) and math.isfinite(c) and abs(c - a) > jump and u[b] < prob:
            near, far = min(a, c), max(a, c)
            r[b + 1 if c > a else b] = near + w[b] * (far - near)


@njit(cache=True)
def scan_faults(j, r, t, t_scan, stamp, fp, g, ep, last_r, last_stamp, has_last, u, w, bg, range_min, range_max):
    """The faults of the scan ``r`` of robot ``j`` at step time ``t`` (in place); returns its stamp.

    Mixed pixels, dropouts, spikes, a blackout, a frozen scanner (``ep[j] = (frozen start, blackout start)``);
    the delivered scan is remembered in ``last_r[j]``, ``last_stamp[j]``."""
    k = r.size
    if fp[F_MIXED_P] >= 0.0:
        mixed_pixels(r, fp[F_MIXED_P], fp[F_MIXED_JUMP], range_max, g, u, w, bg)
    if fp[F_DROP_P] >= 0.0:
        for b in range(k):
            u[b] = g.random()
        for b in range(k):
            w[b] = g.random()
        for b in range(k):
            if u[b] < fp[F_DROP_P]:
                nan = fp[F_DROP_VALUE] == DROP_NAN or (fp[F_DROP_VALUE] == DROP_MIXED and w[b] < 0.5)
                r[b] = np.nan if nan else np.inf
    if fp[F_SPIKE_P] >= 0.0:
        for b in range(k):
            u[b] = g.random()
        for b in range(k):
            w[b] = g.random()
        for b in range(k):
            if u[b] < fp[F_SPIKE_P]:
                hi = min(r[b], range_max) if (math.isfinite(r[b]) and r[b] > range_min) else range_max
                r[b] = range_min + w[b] * (hi - range_min)
    if fp[F_BLACK_ON] != 0.0 and episode_active(ep[j, 1], fp[F_BLACK_DUR], fp[F_BLACK_EVERY], t):
        r[:] = np.nan
    if fp[F_FROZEN_ON] != 0.0 and has_last[j] and episode_active(ep[j, 0], fp[F_FROZEN_DUR], fp[F_FROZEN_EVERY], t):
        r[:] = last_r[j]
        stamp = t_scan if fp[F_RESTAMP] != 0.0 else last_stamp[j]
    if fp[F_FROZEN_ON] != 0.0:
        last_r[j, :] = r
        last_stamp[j] = stamp
        has_last[j] = True
    return stamp


@njit(cache=True)
def pose_at(j, t, dt, start, hist_t, hist_p, hist_v, hist_n):
    """The true pose of robot ``j`` at a past time ``t`` (its start pose before its first move)."""
    first, count = hist_n[j, 0], hist_n[j, 1]
    size = hist_t.shape[1]
    if count == 0:
        return start[j, 0], start[j, 1], start[j, 2]
    if t < hist_t[j, first % size]:
        h = first % size
        return hist_p[j, h, 0], hist_p[j, h, 1], hist_p[j, h, 2]
    h = first % size
    for e in range(first, first + count):  # the last move started by t
        if hist_t[j, e % size] <= t + 1e-12:
            h = e % size
    tau = min(max(t - hist_t[j, h], 0.0), dt)
    return unicycle(hist_p[j, h, 0], hist_p[j, h, 1], hist_p[j, h, 2], hist_v[j, h, 0], hist_v[j, h, 1], tau)


@njit(cache=True)
def remember(j, t, x, y, th, v, w, latency, dt, hist_t, hist_p, hist_v, hist_n):
    """Add the move ``(t, pose, v, w)`` of robot ``j``; drop the moves no later scan can need."""
    size = hist_t.shape[1]
    first, count = hist_n[j, 0], hist_n[j, 1]
    h = (first + count) % size
    hist_t[j, h] = t
    hist_p[j, h, 0], hist_p[j, h, 1], hist_p[j, h, 2] = x, y, th
    hist_v[j, h, 0], hist_v[j, h, 1] = v, w
    count += 1
    horizon = t - latency - 2.0 * dt
    while count > 2 and hist_t[j, (first + 1) % size] <= horizon:
        first += 1
        count -= 1
    hist_n[j, 0], hist_n[j, 1] = first, count


@njit(cache=True)
def slip_keep(fp, g):
    """The share of the command the wheels deliver this step (one draw when the slip fault is on)."""
    if fp[F_SLIP_P] < 0.0:
        return 1.0
    return 1.0 - fp[F_SLIP_FRAC] if g.random() < fp[F_SLIP_P] else 1.0


@njit(cache=True, inline="always")
def lag(v, v_prev, a):
    """First-order actuator lag with gain ``a`` per step (NaN: none)."""
    return v if math.isnan(a) else v_prev + a * (v - v_prev)
