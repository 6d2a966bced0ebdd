"""Small pure geometric helpers (angles in radians), compiled with numba and callable from Python alike.

``pairwise_sum`` reproduces numpy's float64 sum of a contiguous array (eight accumulators for up to 128 values,
which is all the controller ever sums), so that means and filter sums round as numpy's do.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, vectorize
from numpy.typing import ArrayLike

from contourfollow.types import Pose2D

_PI = math.pi
_TWO_PI = 2.0 * math.pi


def _wrap_angle(a: float) -> float:
    """An angle (or an array of angles) wrapped to (-pi, pi]: as it is when inside, else pi - mod(pi - a, 2 pi)
    with numpy's floating-point mod (the sign of the divisor).

    Examples
    --------
    >>> round(float(wrap_angle(3 * np.pi / 2)), 6)
    -1.570796
    """
    if -_PI < a <= _PI:
        return a
    m: float = np.fmod(_PI - a, _TWO_PI)
    if m != 0.0:
        if m < 0.0:
            m += _TWO_PI
    else:
        m = 0.0
    return _PI - m


def _norm(x: float, y: float) -> float:
    """Length of ``(x, y)``: ``sqrt(x^2 + y^2)``, and ``hypot`` only where the squares would overflow or underflow
    (within two ulps of ``hypot`` and several times cheaper than glibc's correctly rounded one).

    Examples
    --------
    >>> float(norm(3.0, 4.0)), float(norm(1e300, 1e300)) > 1e300
    (5.0, True)
    """
    if abs(x) < 1e140 and abs(y) < 1e140:  # the squares cannot overflow (NaN goes to hypot)
        s = x * x + y * y
        if s > 1e-290:
            return math.sqrt(s)
    return math.hypot(x, y)


# one source each, compiled twice: scalar functions the kernels inline, and ufuncs for Python (scalars or arrays)
wrap_angle_scalar = njit(cache=True, inline="always")(_wrap_angle)
norm_scalar = njit(cache=True, inline="always")(_norm)
wrap_angle = vectorize(["float64(float64)"], cache=True)(_wrap_angle)
norm = vectorize(["float64(float64, float64)"], cache=True)(_norm)
wrap_angle.__doc__, norm.__doc__ = _wrap_angle.__doc__, _norm.__doc__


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
    total: float = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += a[i]
        i += 1
    return total


@njit(cache=True)
def circular_mean(angles: np.ndarray, n: int) -> float:
    """Mean direction of ``angles[:n]`` (NaNs ignored); NaN when none is finite."""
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


def fan_directions(headings_rad: ArrayLike, offsets_rad: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors ``(cos, sin)``, each ``(n, k)``, of the rays at angles ``headings[i] + offsets[j]``.

    Each offset's unit vector is rotated by the heading (two trigonometric calls a heading, not two a ray); the
    result is within an ulp or two of ``cos``/``sin`` of the sum. The simulated laser casts along these vectors and
    the compiled loop computes the same products in the same order, so both see the same rays.

    Examples
    --------
    >>> c, s = fan_directions([0.5], [0.0, np.pi / 2])
    >>> bool(np.allclose(c, np.cos([[0.5, 0.5 + np.pi / 2]])) and np.allclose(s, np.sin([[0.5, 0.5 + np.pi / 2]])))
    True
    """
    h = np.asarray(headings_rad, dtype=float).reshape(-1, 1)
    off = np.asarray(offsets_rad, dtype=float).reshape(1, -1)
    ch, sh, co, so = np.cos(h), np.sin(h), np.cos(off), np.sin(off)
    return ch * co - sh * so, sh * co + ch * so


def compose(a: Pose2D, b: Pose2D) -> Pose2D:
    """Pose ``b`` expressed in the frame of ``a``, returned in the frame ``a`` is expressed in (a (+) b)."""
    c, s = np.cos(a.theta_rad), np.sin(a.theta_rad)
    return Pose2D(
        a.x_m + c * b.x_m - s * b.y_m,
        a.y_m + s * b.x_m + c * b.y_m,
        float(wrap_angle(a.theta_rad + b.theta_rad)),
    )


def inverse(a: Pose2D) -> Pose2D:
    """Inverse of a pose: ``compose(a, inverse(a))`` is the identity."""
    c, s = np.cos(a.theta_rad), np.sin(a.theta_rad)
    return Pose2D(-c * a.x_m - s * a.y_m, s * a.x_m - c * a.y_m, float(wrap_angle(-a.theta_rad)))


def to_world(pose: Pose2D, points_xy: np.ndarray) -> np.ndarray:
    """Transform an ``(n, 2)`` array of points from the frame of ``pose`` to the world frame."""
    c, s = np.cos(pose.theta_rad), np.sin(pose.theta_rad)
    p = np.asarray(points_xy, dtype=float)
    return np.column_stack((pose.x_m + c * p[:, 0] - s * p[:, 1], pose.y_m + s * p[:, 0] + c * p[:, 1]))
