"""Small pure geometric helpers (angles in radians)."""

from __future__ import annotations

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
    w = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    if w.ndim == 0:
        return float(w)
    return w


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
