"""Small pure geometric helpers (angles in radians)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from contourfollow.types import Pose2D


def wrap_angle(angle_rad: ArrayLike) -> np.ndarray | float:
    """Wrap an angle (or array of angles) to the interval (-pi, pi].

    Examples
    --------
    >>> round(float(wrap_angle(3 * np.pi / 2)), 6)
    -1.570796
    """
    a = np.asarray(angle_rad, dtype=float)
    inside = (a > -np.pi) & (a <= np.pi)  # returned as they are (the formula could move them by an ulp)
    w = np.where(inside, a, np.pi - np.mod(np.pi - a, 2.0 * np.pi))
    if w.ndim == 0:
        return float(w)
    return w


def norm(x: ArrayLike, y: ArrayLike) -> np.ndarray | float:
    """Length of ``(x, y)``: ``sqrt(x^2 + y^2)``, and ``hypot`` only where the squares would overflow or underflow.

    Within two ulps of ``hypot`` and several times cheaper than glibc's correctly rounded one (6 % of a
    simulated robot-step); the compiled controller computes the same bits, so the two break ties between equal
    distances alike.

    Examples
    --------
    >>> norm(3.0, 4.0), float(norm(1e300, 1e300)) > 1e300
    (5.0, True)
    """
    if isinstance(x, float) and isinstance(y, float):
        s = x * x + y * y
        return math.sqrt(s) if 1e-290 < s < 1e290 else math.hypot(x, y)
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        s = x * x + y * y
        return np.where((s > 1e-290) & (s < 1e290), np.sqrt(s), np.hypot(x, y))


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


def circular_mean(angles_rad: np.ndarray) -> float:
    """Mean direction of a set of angles (NaNs ignored); NaN when none is finite."""
    a = np.asarray(angles_rad, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return float("nan")
    return float(np.arctan2(np.sin(a).sum(), np.cos(a).sum()))
