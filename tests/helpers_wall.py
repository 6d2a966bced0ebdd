"""Ideal geometry for controller tests: scans of straight walls and arcs computed in closed form (no simulator)."""

from __future__ import annotations

import math

import numpy as np

from contourfollow.types import Pose2D, Scan


def scan_of_lines(
    pose: Pose2D,
    lines: list[tuple[float, float, float]],
    angles_rad: np.ndarray,
    range_max_m: float = 8.0,
    mount: Pose2D = Pose2D(0.0, 0.0, 0.0),
) -> np.ndarray:
    """Ranges from a laser at ``mount`` on a robot at ``pose`` to infinite lines ``a x + b y = c`` (|(a, b)| = 1)."""
    c0, s0 = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    ox = pose.x_m + c0 * mount.x_m - s0 * mount.y_m
    oy = pose.y_m + s0 * mount.x_m + c0 * mount.y_m
    phi = pose.theta_rad + mount.theta_rad + angles_rad
    ux, uy = np.cos(phi), np.sin(phi)
    best = np.full(angles_rad.shape, np.inf)
    for a, b, c in lines:
        den = a * ux + b * uy
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (c - a * ox - b * oy) / den
        t = np.where((t > 0) & np.isfinite(t), t, np.inf)
        best = np.minimum(best, t)
    best[best > range_max_m] = np.inf
    return best


def scan_of_circle(
    pose: Pose2D,
    centre: tuple[float, float],
    radius_m: float,
    angles_rad: np.ndarray,
    inside: bool,
    range_max_m: float = 8.0,
) -> np.ndarray:
    """Ranges to a circle, from inside it (the robot follows its interior) or from outside."""
    phi = pose.theta_rad + angles_rad
    ux, uy = np.cos(phi), np.sin(phi)
    fx, fy = pose.x_m - centre[0], pose.y_m - centre[1]
    bq = fx * ux + fy * uy
    cq = fx * fx + fy * fy - radius_m**2
    disc = bq * bq - cq
    with np.errstate(invalid="ignore"):
        sq = np.sqrt(disc)
    t = (-bq + sq) if inside else (-bq - sq)
    t = np.where((disc >= 0) & (t > 0), t, np.inf)
    t[t > range_max_m] = np.inf
    return t


def make_scan(ranges: np.ndarray, angle_min_rad: float, inc_rad: float, stamp_s: float = 0.0) -> Scan:
    return Scan(ranges, angle_min_rad, inc_rad, 0.02, 8.0, stamp_s)


def unicycle(pose: Pose2D, v: float, w: float, dt: float) -> Pose2D:
    """Exact unicycle step."""
    if abs(w) < 1e-12:
        return Pose2D(
            pose.x_m + v * dt * math.cos(pose.theta_rad), pose.y_m + v * dt * math.sin(pose.theta_rad), pose.theta_rad
        )
    th = pose.theta_rad + w * dt
    return Pose2D(
        pose.x_m + v / w * (math.sin(th) - math.sin(pose.theta_rad)),
        pose.y_m - v / w * (math.cos(th) - math.cos(pose.theta_rad)),
        th,
    )
