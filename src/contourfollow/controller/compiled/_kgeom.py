"""Compiled counterparts of :mod:`contourfollow.controller.geometry` and numpy's summation (imports numba at the top).

``pairwise_sum`` reproduces numpy's float64 sum of a contiguous array (eight accumulators for up to 128 values,
which is all the controller ever sums), so that means and filter sums round as the reference's do.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def wrap_angle(a: float) -> float:
    """geometry.wrap_angle: an angle in (-pi, pi] as it is, else pi - mod(pi - a, 2 pi) with numpy's
    floating-point mod (sign of the divisor)."""
    if -_PI < a <= _PI:
        return a
    m = np.fmod(_PI - a, _TWO_PI)
    if m != 0.0:
        if m < 0.0:
            m += _TWO_PI
    else:
        m = 0.0
    return _PI - m


@njit(cache=True, inline="always")
def norm(x: float, y: float) -> float:
    """geometry.norm of two floats."""
    s = x * x + y * y
    if 1e-290 < s < 1e290:
        return math.sqrt(s)
    return math.hypot(x, y)


@njit(cache=True)
def pairwise_sum(a: np.ndarray, n: int) -> float:
    """numpy's sum of ``a[:n]`` for n <= 128 (the same additions in the same order)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res
    r0, r1, r2, r3, r4, r5, r6, r7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    i = 8
    stop = n - n % 8
    while i < stop:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[i]
        i += 1
    return res


@njit(cache=True)
def circular_mean(angles: np.ndarray, n: int) -> float:
    """geometry.circular_mean of ``angles[:n]`` (NaNs ignored); NaN when none is finite."""
    s = np.empty(n)
    c = np.empty(n)
    m = 0
    for i in range(n):
        if math.isfinite(angles[i]):
            s[m] = math.sin(angles[i])
            c[m] = math.cos(angles[i])
            m += 1
    if m == 0:
        return math.nan
    return math.atan2(pairwise_sum(s, m), pairwise_sum(c, m))


@njit(cache=True)
def count_finite(a: np.ndarray, n: int) -> int:
    """Number of finite entries of ``a[:n]``."""
    k = 0
    for i in range(n):
        if math.isfinite(a[i]):
            k += 1
    return k
