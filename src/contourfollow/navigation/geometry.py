"""Pure geometry of the navigation layer: the laser's free corridor along a bearing, the start-goal line, the side
that turns towards the goal. Robot frame: x forward, y left; angles in radians."""

from __future__ import annotations

import math

import numpy as np

from contourfollow.types import Pose2D, Scan


def wrap(angle_rad: float) -> float:
    """``angle_rad`` in [-pi, pi)."""
    return (float(angle_rad) + math.pi) % (2.0 * math.pi) - math.pi


def scan_points(scan: Scan, mount: Pose2D) -> tuple[np.ndarray, np.ndarray]:
    """Robot-frame end-points ``(n, 2)`` of the scan's returns, and the robot-frame angle of every beam.

    Examples
    --------
    >>> s = Scan(np.array([1.0, np.inf, 2.0]), -np.pi / 2, np.pi / 2, 0.02, 8.0)
    >>> pts, ang = scan_points(s, Pose2D(0.0, 0.0, 0.0))
    >>> np.round(pts, 6).tolist(), np.round(ang, 3).tolist()
    ([[0.0, -1.0], [0.0, 2.0]], [-1.571, 0.0, 1.571])
    """
    ang_laser = scan.angles_rad()
    ok = scan.valid_mask()
    a = ang_laser[ok] + mount.theta_rad
    r = scan.ranges_m[ok]
    pts = np.column_stack((mount.x_m + r * np.cos(a), mount.y_m + r * np.sin(a)))
    return pts, ang_laser + mount.theta_rad


def corridor_free_m(points_xy: np.ndarray, bearing_rad: float, half_width_m: float, range_m: float) -> float:
    """How far a disc of radius ``half_width_m`` can move from the origin along ``bearing_rad`` before it touches
    one of ``points_xy`` (robot frame), at most ``range_m``.

    Examples
    --------
    >>> corridor_free_m(np.array([[2.0, 0.1], [1.0, 3.0]]), 0.0, 0.3, 8.0)  # the disc touches (2, 0.1)
    1.717157
    """
    if points_xy.shape[0] == 0:
        return float(range_m)
    c, s = math.cos(bearing_rad), math.sin(bearing_rad)
    along = points_xy[:, 0] * c + points_xy[:, 1] * s
    across = -points_xy[:, 0] * s + points_xy[:, 1] * c
    inside = np.abs(across) < half_width_m
    if not inside.any():
        return float(range_m)
    # the disc's centre at distance t touches a point at (along, across) when (along - t)^2 + across^2 = r^2
    touch = along[inside] - np.sqrt(half_width_m**2 - across[inside] ** 2)
    ahead = touch[along[inside] > -half_width_m]
    if ahead.size == 0:
        return float(range_m)
    return round(float(min(range_m, max(0.0, ahead.min()))), 6)


def in_view(bearing_rad: float, beam_angles_rad: np.ndarray, margin_rad: float) -> bool:
    """Whether ``bearing_rad`` lies inside the scanner's field of view by ``margin_rad`` (the scan sees along it)."""
    lo, hi = float(np.min(beam_angles_rad)), float(np.max(beam_angles_rad))
    if hi - lo >= 2.0 * math.pi - 1e-6:
        return True
    b = lo + (float(bearing_rad) - lo) % (2.0 * math.pi)
    return lo + margin_rad <= b <= hi - margin_rad


def line_distance_m(p_xy: np.ndarray, a_xy: np.ndarray, b_xy: np.ndarray) -> float:
    """Distance from ``p_xy`` to the segment ``a_xy``-``b_xy`` (the Bug2 m-line).

    Examples
    --------
    >>> line_distance_m(np.array([1.0, 1.0]), np.array([0.0, 0.0]), np.array([4.0, 0.0]))
    1.0
    """
    ab = b_xy - a_xy
    n2 = float(ab @ ab)
    u = 0.0 if n2 == 0.0 else min(1.0, max(0.0, float((p_xy - a_xy) @ ab) / n2))
    return float(np.hypot(*(p_xy - a_xy - u * ab)))


def side_towards_goal(
    points_xy: np.ndarray, bearing_rad: float, half_width_m: float, clear_m: float, range_m: float
) -> str:
    """The side (``"right"`` or ``"left"``) on which to keep an obstacle met on the way to a goal at
    ``bearing_rad``: the free direction nearest the goal's decides the way round (free on the left: turn left, the
    obstacle on the right). A direction is free when the corridor along it is clear ``clear_m``; ties go right.

    Examples
    --------
    >>> wall = np.column_stack((np.full(41, 1.0), np.linspace(-1.0, 3.0, 41)))  # a wall ahead, open on the right
    >>> side_towards_goal(wall, 0.0, 0.3, 1.5, 8.0)
    'left'
    """
    for k in range(1, 181):
        delta = math.radians(k)
        left = corridor_free_m(points_xy, bearing_rad + delta, half_width_m, range_m) >= clear_m
        right = corridor_free_m(points_xy, bearing_rad - delta, half_width_m, range_m) >= clear_m
        if left and not right:
            return "right"
        if right and not left:
            return "left"
        if left and right:
            return "right"
    return "right"
