"""From a laser scan to what it says about the followed wall (paper section 3.1-3.2, 4; NOTES.md items 7-9).

Any scanner layout is mapped onto the paper's beam angles alpha (0 deg = robot's right, 90 deg = ahead, 180 deg =
left), measured from the robot centre: every valid return is turned into an end-point in the robot frame (through
the laser mount), and the range at a paper angle is where the ray from the robot centre at that angle crosses the
chord between the two neighbouring end-points. On a straight wall this is exact for any beam spacing and mount.
A beam with no return, or one that falls in a depth jump, is "no return" (NaN), never a number — except inside a
gap narrower than the guard zone, which :func:`close_gaps` (the controller's first step) closes with the chord
between its edges: such a gap is wall for a robot that cannot drive through it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from contourfollow.controller.geometry import norm, wrap_angle
from contourfollow.controller.laws import stopping_distance
from contourfollow.controller.params import FollowerParams, GuardZoneParams, LossParams
from contourfollow.types import Pose2D, Scan, Side, WallObservation

_DEG = np.pi / 180.0
_MAX_EXTRAP_RAD = 20.0 * _DEG
#: a depth jump between adjacent returns: farther apart than 0.05 m + 5 range increments (:func:`sample_ranges`)
_JUMP_M = 0.05
_JUMP_PER_RAD = 5.0
#: how near an end of the scan the nearest side point may not lie (:func:`nearest_side_point`)
FOV_EDGE_RAD = 5.0 * _DEG


@dataclass(frozen=True)
class ScanPoints:
    """Valid returns of one scan as end-points in the robot frame, sorted by bearing from the robot centre."""

    xy_m: np.ndarray  # (n, 2) robot frame
    bearing_rad: np.ndarray  # (n,) sorted ascending
    beam_index: np.ndarray  # (n,) index of the beam in the scan
    increment_rad: float
    n_beams: int = 0  # beams in the scan, valid or not


def scan_points(scan: Scan, mount: Pose2D) -> ScanPoints:
    """End-points of the valid beams of ``scan`` in the robot frame (laser at ``mount``).

    Examples
    --------
    >>> s = Scan(np.array([1.0, np.inf, 2.0]), -np.pi / 2, np.pi / 2, 0.02, 8.0)
    >>> scan_points(s, Pose2D(0, 0, 0)).xy_m.round(6).tolist()
    [[0.0, -1.0], [0.0, 2.0]]
    """
    valid = scan.valid_mask()
    idx = np.flatnonzero(valid)
    r = scan.ranges_m[idx]
    a = mount.theta_rad + scan.angle_min_rad + scan.angle_increment_rad * idx
    xy = np.column_stack((mount.x_m + r * np.cos(a), mount.y_m + r * np.sin(a)))
    bearing = np.arctan2(xy[:, 1], xy[:, 0])
    order = np.argsort(bearing, kind="stable")
    return ScanPoints(xy[order], bearing[order], idx[order], abs(scan.angle_increment_rad), scan.n_beams)


def close_gaps(scan: Scan, mount: Pose2D, width_m: float) -> Scan:
    """``scan`` with every gap narrower than ``width_m`` between two returns closed by the chord between them.

    The robot cannot drive through a gap narrower than its guard zone (``2 d_lat``) without invading it: for the
    controller it is part of the wall. A gap starts where the next beam has no return or reads farther by a depth
    jump (as in :func:`sample_ranges`); its far edge is the first later return within ``width_m`` of the gap's
    near end-point. The beams between read where they cross the chord, unless they read nearer. On real maps
    this turns a dotted glass wall, a row of chair legs or the specks of SLAM noise into the contour round them.
    Both edges must be supported, i.e. have a neighbouring return within the depth-jump distance: a lone return
    is a false echo (a spike), and closing from it would widen one false point into a false wall.

    Examples
    --------
    >>> ranges = np.array([1.0, 1.0, 9.0, 9.0, 1.0, 1.0])  # a 0.05 m slit in a wall
    >>> inc = 0.0175
    >>> s = Scan(ranges, -2.5 * inc, inc, 0.02, 10.0)
    >>> close_gaps(s, Pose2D(0, 0, 0), 0.56).ranges_m.round(3).tolist()
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    >>> ranges[1] = 0.5  # a lone false echo at the slit's edge: the slit stays open
    >>> s = Scan(ranges, -2.5 * inc, inc, 0.02, 10.0)
    >>> close_gaps(s, Pose2D(0, 0, 0), 0.56).ranges_m.round(3).tolist()
    [1.0, 0.5, 9.0, 9.0, 1.0, 1.0]
    """
    r = scan.ranges_m
    nb = r.size
    valid = scan.valid_mask()
    if nb < 3 or not valid.any():
        return scan
    inc = abs(scan.angle_increment_rad)
    a = mount.theta_rad + scan.angle_min_rad + scan.angle_increment_rad * np.arange(nb)
    ux, uy = np.cos(a), np.sin(a)
    with np.errstate(invalid="ignore"):  # beams without a return give NaN or inf, never used
        qx, qy = r * ux, r * uy
        farther = r[1:] > r[:-1]
    pair = _near_pairs(qx, qy, r, valid[1:] & valid[:-1], inc)
    supported = _either_side(pair)
    # the next beam has no return or reads farther by a depth jump; a lone return (a false echo) is no edge
    opens = valid[:-1] & supported[:-1] & ~pair & (~valid[1:] | farther)
    if not opens.any():
        return scan
    out = r.astype(float, copy=True)
    resume = 0
    for j in np.flatnonzero(opens):
        if j < resume:
            continue
        # beams more than asin(width / r_j) from beam j pass farther than width from its end-point
        limit = math.asin(width_m / r[j]) if r[j] >= width_m else math.inf
        k = np.arange(j + 2, nb)
        k = k[(k - j) * inc < limit]
        ex, ey = qx[k] - qx[j], qy[k] - qy[j]
        near = supported[k] & (ex * ex + ey * ey < width_m * width_m)
        if not near.any():
            continue
        far = int(k[int(np.argmax(near))])
        dx, dy = qx[far] - qx[j], qy[far] - qy[j]
        i = np.arange(j + 1, far)
        den = ux[i] * dy - uy[i] * dx
        ok = np.abs(den) > 1e-12
        t = np.full(i.size, np.nan)
        t[ok] = (qx[j] * dy - qy[j] * dx) / den[ok]
        with np.errstate(invalid="ignore"):
            fill = ok & (t >= scan.range_min_m) & ~(t >= out[i])
        out[i[fill]] = t[fill]
        resume = far
    return dataclasses.replace(scan, ranges_m=out)


def _near_pairs(x: np.ndarray, y: np.ndarray, r: np.ndarray, adjacent: np.ndarray, inc: float) -> np.ndarray:
    """Which consecutive end-points (in scan order) are ``adjacent`` (a mask over the pairs) and within the
    depth-jump distance of each other."""
    with np.errstate(invalid="ignore"):  # beams without a return give NaN or inf, never adjacent
        d2 = (x[1:] - x[:-1]) ** 2 + (y[1:] - y[:-1]) ** 2
        jump = _JUMP_M + _JUMP_PER_RAD * np.maximum(r[1:], r[:-1]) * inc
        return adjacent & (d2 <= jump * jump)


def _either_side(pair: np.ndarray) -> np.ndarray:
    """End-points in a near pair (:func:`_near_pairs`) on either side; the rest are lone returns, which on a real
    surface of any size (two beams 1 deg apart span 0.014 m at 0.4 m) are false echoes."""
    out = np.zeros(pair.size + 1, dtype=bool)
    out[1:] |= pair
    out[:-1] |= pair
    return out


def supported_points(points: ScanPoints) -> np.ndarray:
    """Mask of the end-points of ``points`` that a neighbouring beam's end-point supports (see
    :func:`close_gaps`): adjacent in the scan and within the depth-jump distance of each other."""
    xy = points.xy_m
    if xy.shape[0] < 2:
        return np.zeros(xy.shape[0], dtype=bool)
    adjacent = np.abs(np.diff(points.beam_index)) == 1
    return _either_side(_near_pairs(xy[:, 0], xy[:, 1], norm(xy[:, 0], xy[:, 1]), adjacent,
                                    points.increment_rad))


def sample_ranges(points: ScanPoints, alpha_rad: np.ndarray) -> np.ndarray:
    """Ranges from the robot centre at the paper angles ``alpha_rad`` (NaN where there is no return).

    The ray at ``alpha - 90 deg`` is intersected with the chord between the two end-points on either side of it;
    the two must come from adjacent beams, be at most three increments apart in bearing, and not straddle a depth
    jump (chord longer than ``0.05 m + 5 * range * increment``).
    """
    phi = np.asarray(alpha_rad, dtype=float) - np.pi / 2
    out = np.full(phi.shape, np.nan)
    n = points.bearing_rad.size
    if n == 0:
        return out
    b, xy = points.bearing_rad, points.xy_m
    j = np.clip(np.searchsorted(b, phi), 1, max(n - 1, 1))
    i = j - 1
    if n == 1:
        i = j = np.zeros_like(j)
    pa, pb = xy[i], xy[j]
    ra, rb = norm(pa[:, 0], pa[:, 1]), norm(pb[:, 0], pb[:, 1])
    # a paper beam on a scanner beam: within 1e-6 rad (ROS stores angle_min in float32, 4e-8 rad off -pi/2)
    tol = 1e-6
    exact_a, exact_b = np.abs(b[i] - phi) <= tol, np.abs(b[j] - phi) <= tol
    # between two returns; or, within 20 deg beyond the scanner's first or last beam (a scanner mounted ahead of
    # the centre does not see the point beside it), on the line through the two outermost returns
    edge = (0, points.n_beams - 1)  # only past the scanner's first or last beam, never over missing returns
    extrap = ((phi < b[0]) & (b[0] - phi <= _MAX_EXTRAP_RAD) & np.isin(points.beam_index[0], edge)) | (
        (phi > b[-1]) & (phi - b[-1] <= _MAX_EXTRAP_RAD) & np.isin(points.beam_index[-1], edge))
    inside = ((b[i] < phi) & (phi < b[j])) | extrap
    d = pb - pa
    adjacent = np.abs(points.beam_index[j] - points.beam_index[i]) == 1
    close = (b[j] - b[i]) <= 3.0 * points.increment_rad + tol
    no_jump = norm(d[:, 0], d[:, 1]) <= _JUMP_M + _JUMP_PER_RAD * np.maximum(ra, rb) * points.increment_rad
    ux, uy = np.cos(phi), np.sin(phi)
    den = ux * d[:, 1] - uy * d[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (pa[:, 0] * d[:, 1] - pa[:, 1] * d[:, 0]) / den
    chord = inside & adjacent & close & no_jump & (np.abs(den) > 1e-12) & (t > 0)
    out[chord] = t[chord]
    out[exact_b] = rb[exact_b]
    out[exact_a] = ra[exact_a]
    return out


def side_alphas_rad(side: Side, last_beam_deg: int) -> np.ndarray:
    """Paper angles of the side beams 0..last (right) or 180..180-last (left), the perpendicular beam first."""
    deg = np.arange(last_beam_deg + 1, dtype=float)
    return (deg if side is Side.RIGHT else 180.0 - deg) * _DEG


def beam_wall_angles(ranges_m: np.ndarray, alphas_rad: np.ndarray, heading_rad: float) -> np.ndarray:
    """Per-beam wall angles of eqs. 2-3 in the world frame: direction from the end-point of beam 0 (or 180) to beam i.

    ``ranges_m[0]`` is the perpendicular beam. The direction points along the robot's travel for either side.
    Returns NaN where either range is missing; entry 0 is NaN.
    """
    phi = alphas_rad - np.pi / 2
    px, py = ranges_m * np.cos(phi), ranges_m * np.sin(phi)
    dx, dy = px - px[0], py - py[0]
    ang = np.arctan2(dy, dx) + heading_rad
    ang[0] = np.nan
    ang[~np.isfinite(ranges_m) | ~np.isfinite(ranges_m[0])] = np.nan
    return np.asarray(wrap_angle(ang), dtype=float)


def line_residual(ranges_m: np.ndarray, alphas_rad: np.ndarray) -> tuple[float, int]:
    """RMS perpendicular residual (m) of the valid end-points about their total-least-squares line, and their count."""
    ok = np.isfinite(ranges_m)
    count = int(ok.sum())
    if count < 3:
        return float("inf"), count
    phi = alphas_rad[ok] - np.pi / 2
    p = np.column_stack((ranges_m[ok] * np.cos(phi), ranges_m[ok] * np.sin(phi)))
    p -= p.mean(axis=0)
    s = np.linalg.svd(p, compute_uv=False)
    return float(s[-1] / np.sqrt(count)), count


def loss_statistic(ranges_m: np.ndarray, alphas_rad: np.ndarray, window_deg: int) -> float:
    """Normalised loss-of-wall statistic over beams 0..window: line residual / d_000 (inf when not computable)."""
    d0 = ranges_m[0]
    if not np.isfinite(d0) or d0 <= 0:
        return float("inf")
    res, count = line_residual(ranges_m[: window_deg + 1], alphas_rad[: window_deg + 1])
    if count < min(3, window_deg + 1):
        return float("inf")
    with np.errstate(over="ignore"):
        return res / d0  # inf for a denormal d_000: a lost wall


def _chords(ranges_m: np.ndarray, alphas_rad: np.ndarray) -> np.ndarray:
    """Length of the chord from the perpendicular beam's end-point to each beam's end-point (NaN if missing)."""
    phi = alphas_rad - np.pi / 2
    px, py = ranges_m * np.cos(phi), ranges_m * np.sin(phi)
    return norm(px - px[0], py - py[0])


def guard_zone(
    points: ScanPoints, d_front_m: float, d_lat_m: float, min_points: int = 1
) -> tuple[bool, float, float]:
    """Whether at least ``min_points`` end-points lie in the rectangle ``0 < x <= d_front``, ``|y| <= d_lat``
    (robot frame).

    Returns (hit, bearing of the nearest point in the zone in the robot frame, its range); NaNs when not hit.
    """
    xy = points.xy_m
    inside = (xy[:, 0] > 0.0) & (xy[:, 0] <= d_front_m) & (np.abs(xy[:, 1]) <= d_lat_m)
    if np.count_nonzero(inside) < max(1, min_points):
        return False, float("nan"), float("nan")
    pts = xy[inside]
    r = norm(pts[:, 0], pts[:, 1])
    j = int(np.argmin(r))
    return True, float(np.arctan2(pts[j, 1], pts[j, 0])), float(r[j])


def nearest_side_point(points: ScanPoints, side_sign: int, max_range_m: float,
                       edge_rad: float = FOV_EDGE_RAD) -> tuple[float, float]:
    """Range and bearing (robot frame) of the nearest end-point on the followed side (``side_sign * y < 0``)
    within ``max_range_m``; NaNs when there is none, or when it lies within ``edge_rad`` of either end of the
    scan: the nearest point of the contour may then lie outside the field of view, and the visible one is not
    where the contour's tangent is perpendicular to the beam (``edge_rad = 0`` takes the nearest point
    wherever it is). Lone returns (false echoes, :func:`supported_points`) are not candidates."""
    xy = points.xy_m
    r = norm(xy[:, 0], xy[:, 1])
    ok = (side_sign * xy[:, 1] < 0.0) & (r <= max_range_m) & supported_points(points)
    if not ok.any():
        return math.nan, math.nan
    j = int(np.flatnonzero(ok)[np.argmin(r[ok])])
    edge = edge_rad / points.increment_rad
    beam = int(points.beam_index[j])
    if beam < edge or points.n_beams - 1 - beam < edge:
        return math.nan, math.nan
    return float(r[j]), float(math.atan2(xy[j, 1], xy[j, 0]))


def front_distance(d_wall_m: float, guard: GuardZoneParams) -> float:
    """d_front of the guard zone for a wall distance, clipped to its bounds.

    The follower passes d_des: the paper's choice, the current d_wall, makes the zone change size from one step
    and one behaviour to the next, and was measured to make wall following and re-orientation chatter.
    """
    if not np.isfinite(d_wall_m):
        return guard.d_front_min_m
    return float(np.clip(d_wall_m, guard.d_front_min_m, guard.d_front_max_m))


def guard_front_m(params: FollowerParams) -> float:
    """d_front of the guard zone: :func:`front_distance` of d_des, and, when the robot's deceleration is known, at
    least ``d_lat`` plus the stopping distance from the nominal speed (an obstacle entering the zone can then
    still be stopped for)."""
    d_front = front_distance(params.d_des_m, params.guard)
    accel = params.limits.accel_max_mps2
    if accel is None:
        return d_front
    return max(d_front, params.guard.d_lat_m + stopping_distance(params.v_mps, accel, params.dt_s))


def free_along_arc(xy_m: np.ndarray, v_mps: float, omega_radps: float, half_width_m: float) -> float:
    """Free length of the path the command ``(v, omega)`` drives: the least arc length, minus ``half_width_m``,
    to an end-point within ``half_width_m`` of the path ahead (robot frame; at most half a turn ahead); inf when
    none is.

    The path is the line ``y = 0`` (``|omega / v| < 1e-3`` per m) or the circle of radius R = v/omega centred at
    (0, R).
    """
    if not v_mps > 0.0 or xy_m.shape[0] == 0:
        return math.inf
    x, y = xy_m[:, 0], xy_m[:, 1]
    curvature = omega_radps / v_mps
    if abs(curvature) < 1e-3:
        band = (x > 0.0) & (np.abs(y) <= half_width_m)
        return float(x[band].min() - half_width_m) if band.any() else math.inf
    radius = 1.0 / curvature
    band = np.abs(norm(x, y - radius) - abs(radius)) <= half_width_m
    # angle swept round the centre from the robot (at -pi/2 from it for a left turn, +pi/2 for a right turn)
    swept = np.mod((np.arctan2(y - radius, x) + math.copysign(math.pi / 2, radius)) * math.copysign(1.0, radius),
                   2.0 * math.pi)
    ahead = band & (swept < math.pi)
    return float((abs(radius) * swept[ahead]).min() - half_width_m) if ahead.any() else math.inf


def observe(
    points: ScanPoints,
    heading_rad: float,
    side: Side,
    params: FollowerParams,
    d_front_m: float,
    lat_margin_m: float = 0.0,
) -> WallObservation:
    """Everything one scan says about the wall on ``side`` (heading from odometry, for world-frame angles)."""
    loss: LossParams = params.loss
    last = params.kalman.last_beam_deg
    alphas = side_alphas_rad(side, last)
    ranges = sample_ranges(points, alphas)
    angles = beam_wall_angles(ranges, alphas, heading_rad)
    stat_near = loss_statistic(ranges, alphas, loss.lost_window_deg)
    stat_full = loss_statistic(ranges, alphas, last)
    d0 = float(ranges[0])
    too_far = (not np.isfinite(d0)) or d0 > loss.max_distance_factor * params.d_des_m
    valid = int(np.isfinite(ranges).sum())
    lost = too_far or stat_near > loss.threshold_high
    found = (not too_far) and valid >= loss.min_valid_beams and stat_full < loss.threshold_low
    hit, bearing, rng = guard_zone(points, d_front_m + lat_margin_m, params.guard.d_lat_m + lat_margin_m,
                                   params.guard.min_points)
    phi = alphas - np.pi / 2
    points = np.column_stack((ranges * np.cos(phi), ranges * np.sin(phi)))
    return WallObservation(
        side=side,
        d000_m=d0,
        points_xy_m=points,
        chord_m=_chords(ranges, alphas),
        beam_angles_rad=angles,
        loss_statistic=float(stat_near),
        wall_lost=bool(lost),
        wall_found=bool(found),
        guard_hit=hit,
        impact_angle_rad=float(wrap_angle(bearing + heading_rad)) if hit else float("nan"),
        impact_range_m=rng,
    )
