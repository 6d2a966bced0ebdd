"""Numba kernels of the simulator's per-step work (imported lazily: this module imports numba at the top).

The plain numpy versions are :func:`contourfollow.sim.robot.integrate_unicycle_reference`,
:func:`~contourfollow.sim.robot.limit_command_reference` and the REP-117 coding in
:func:`contourfollow.sim.lidar.simulate_scans`; the tests check these kernels against them. They exist because a
step of a few robots is dozens of tiny numpy calls whose overhead, not their arithmetic, dominated the loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contourfollow.controller.geometry import wrap_angle


@njit(cache=True, inline="always")
def _integrate(p: np.ndarray, v: float, w: float, dt: float) -> None:
    """Exact unicycle arc over ``dt`` in place (the chord form of ``integrate_unicycle``)."""
    half = 0.5 * w * dt
    chord = v * dt * np.sinc(half / math.pi)
    mid = p[2] + half
    p[0] = p[0] + chord * math.cos(mid)
    p[1] = p[1] + chord * math.sin(mid)
    p[2] = wrap_angle(p[2] + 2.0 * half)


@njit(cache=True)
def integrate(pose: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float, out: np.ndarray) -> None:
    """:func:`contourfollow.sim.robot.integrate_unicycle` into ``out``."""
    for i in range(pose.shape[0]):
        for c in range(3):
            out[i, c] = pose[i, c]
        _integrate(out[i], v[i], w[i], dt)


@njit(cache=True, inline="always")
def _limit(req: float, prev: float, vmax: float, rate: float) -> float:
    """Saturate magnitude, then rate (``rate < 0``: none), then magnitude again; non-finite requests are 0."""
    x = req if math.isfinite(req) else 0.0
    x = min(max(x, -vmax), vmax)
    if rate >= 0.0:
        x = min(max(x, prev - rate), prev + rate)
        x = min(max(x, -vmax), vmax)
    return x


@njit(cache=True)
def limit(v: np.ndarray, w: np.ndarray, v_prev: np.ndarray, w_prev: np.ndarray, v_max: float, w_max: float,
          dv: float, dw: float, v_out: np.ndarray, w_out: np.ndarray) -> None:
    """:func:`contourfollow.sim.robot.limit_command`; ``dv``/``dw`` are the rate limits times dt (< 0: none)."""
    for i in range(v.size):
        v_out[i] = _limit(v[i], v_prev[i], v_max, dv)
        w_out[i] = _limit(w[i], w_prev[i], w_max, dw)


@njit(cache=True)
def finish_scan(r: np.ndarray, z: np.ndarray, sigma: float, range_min: float, range_max: float) -> None:
    """Add range noise and code REP-117 in place: beyond ``range_max`` -> inf, below ``range_min`` -> -inf."""
    n, k = r.shape
    for i in range(n):
        for j in range(k):
            close = r[i, j] < range_min
            x = r[i, j] + sigma * z[i, j] if sigma > 0.0 else r[i, j]
            if x > range_max:
                x = np.inf
            if close or x < range_min:
                x = -np.inf
            r[i, j] = x
