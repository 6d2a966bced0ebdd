"""From a laser scan to what it says about the followed wall (paper section 3.1-3.2, 4; errata E7-E9 of docs/theory.md).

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
from numba import njit

from contourfollow.controller.geometry import count_finite
from contourfollow.controller.geometry import norm_scalar as norm
from contourfollow.controller.geometry import wrap_angle_scalar as wrap_angle
from contourfollow.controller.laws import stopping_distance
from contourfollow.controller.params import FollowerParams, GuardZoneParams
from contourfollow.types import Pose2D, Scan, Side, WallObservation

_DEG = np.pi / 180.0
_HALF_PI = np.pi / 2
#: how far beyond the scanner's first or last beam a paper beam may be extrapolated (:func:`sample_range`)
_MAX_EXTRAP_RAD = 20.0 * _DEG
#: missing beams a sampled range may bridge: between two returns (a chord across them), or beyond the first or
#: last return of the scan (extrapolated)
_EDGE_MISSING_BEAMS = 2
#: a depth jump between adjacent returns: farther apart than 0.05 m + 5 range increments (:func:`sample_range`)
_JUMP_M = 0.05
_JUMP_PER_RAD = 5.0
#: the returns in a row an edge of a closed gap needs (:func:`close_gaps`): two neighbouring false echoes may
#: agree, and a chord from them would be a false wall
_EDGE_RUN = 3
#: how near an end of the scan the nearest side point may not lie (:func:`nearest_side_point`)
FOV_EDGE_RAD = 5.0 * _DEG


@njit(cache=True)
def is_valid(r: float, range_min: float, range_max: float) -> bool:
    """Scan.valid_mask for one beam."""
    return math.isfinite(r) and r >= range_min and r <= range_max


@njit(cache=True)
def beam_directions(n_beams: int, angle_min: float, inc: float, mount_th: float) -> np.ndarray:
    """``(3, n_beams)``: cos, sin and bearing (atan2 of the two) of each beam's angle in the robot frame, as
    :func:`scan_points` computes them (a layout's table, computed once, gives the same numbers)."""
    out = np.empty((3, n_beams))
    a0 = mount_th + angle_min
    for k in range(n_beams):
        a = a0 + inc * k
        out[0, k], out[1, k] = math.cos(a), math.sin(a)
        out[2, k] = math.atan2(out[1, k], out[0, k])
    return out


@njit(cache=True)
def _near(ranges: np.ndarray, a: int, b: int, inc: float, directions: np.ndarray) -> bool:
    """End-points of beams ``a`` and ``b`` (both valid) within the depth-jump distance of each other (for beams
    ``|a - b|`` increments apart)."""
    ra: float = ranges[a]
    rb: float = ranges[b]
    dx: float = rb * directions[0, b] - ra * directions[0, a]
    dy: float = rb * directions[1, b] - ra * directions[1, a]
    jump = _JUMP_M + _JUMP_PER_RAD * max(ra, rb) * inc * abs(a - b)
    return dx * dx + dy * dy <= jump * jump


@njit(cache=True)
def _next_return(ranges: np.ndarray, k: int, step: int, range_min: float, range_max: float) -> int:
    """The next beam from ``k`` in direction ``step`` (+1 or -1) with a valid return, across at most
    ``_EDGE_MISSING_BEAMS`` beams without one; -1 when there is none."""
    for g in range(1, _EDGE_MISSING_BEAMS + 2):
        q = k + step * g
        if q < 0 or q >= ranges.size:
            return -1
        if is_valid(ranges[q], range_min, range_max):
            return q
    return -1


@njit(cache=True)
def supported(
    ranges: np.ndarray,
    k: int,
    range_min: float,
    range_max: float,
    inc: float,
    directions: np.ndarray,
    run: int,
) -> bool:
    """Whether beam ``k`` is a valid return in a run of at least ``run`` returns, each within the depth-jump
    distance of the next (``run`` 2: a neighbour near it); beams without a return in between (up to
    ``_EDGE_MISSING_BEAMS`` in a row) are passed over: missing is not free space."""
    if not is_valid(ranges[k], range_min, range_max):
        return False
    length = 1
    for step in (-1, 1):
        a = k
        while length < run:
            q = _next_return(ranges, a, step, range_min, range_max)
            if q < 0 or not _near(ranges, a, q, inc, directions):
                break
            a = q
            length += 1
    return length >= run


#: a return this far (m) inside the footprint's edge is inside the robot (rules.inside_footprint)
_INSIDE_FOOTPRINT_M = 0.02


@njit(cache=True)
def drop_inside_footprint(
    ranges: np.ndarray,
    range_min: float,
    range_max: float,
    directions: np.ndarray,
    mount_x: float,
    mount_y: float,
    footprint_radius: float,
) -> np.ndarray:
    """``ranges`` with every valid return whose end-point lies inside the robot's footprint (a disc of
    ``footprint_radius`` round the robot centre, less ``_INSIDE_FOOTPRINT_M``) made missing (NaN); ``directions``:
    the scan's beam_directions table, ``mount_x``, ``mount_y``: the laser's position on the robot."""
    out = ranges.copy()
    inner = max(footprint_radius - _INSIDE_FOOTPRINT_M, 0.0)
    for k in range(ranges.size):
        rk = ranges[k]
        if is_valid(rk, range_min, range_max):
            x, y = mount_x + rk * directions[0, k], mount_y + rk * directions[1, k]
            if x * x + y * y < inner * inner:
                out[k] = math.nan
    return out


@njit(cache=True)
def drop_lone_returns(
    ranges: np.ndarray, range_min: float, range_max: float, inc: float, directions: np.ndarray
) -> np.ndarray:
    """``ranges`` with every valid return that no neighbouring beam supports (:func:`supported`) made missing
    (NaN): a false echo (a spike: dust, a reflection) lands away from both neighbours' end-points, while a real
    surface seen by the scanner gives at least two neighbouring returns that agree."""
    out = ranges.copy()
    for k in range(ranges.size):
        if is_valid(ranges[k], range_min, range_max) and not supported(
            ranges, k, range_min, range_max, inc, directions, 2
        ):
            out[k] = math.nan
    return out


@njit(cache=True)
def close_gaps(
    ranges: np.ndarray, range_min: float, range_max: float, inc: float, directions: np.ndarray, width: float
) -> np.ndarray:
    """``ranges`` with every gap narrower than ``width`` between two returns filled by
    the chord between them (``directions``: the scan's beam_directions table)."""
    nb = ranges.size
    out = ranges.copy()
    w2 = width * width
    j = 0
    while j < nb - 1:
        rj = ranges[j]
        if not is_valid(rj, range_min, range_max):
            j += 1
            continue
        xj, yj = rj * directions[0, j], rj * directions[1, j]
        r1 = ranges[j + 1]
        if is_valid(r1, range_min, range_max):
            if r1 <= rj:
                j += 1
                continue
            dx, dy = r1 * directions[0, j + 1] - xj, r1 * directions[1, j + 1] - yj
            jump = _JUMP_M + _JUMP_PER_RAD * r1 * inc
            if dx * dx + dy * dy <= jump * jump:
                j += 1
                continue
        if not supported(ranges, j, range_min, range_max, inc, directions, _EDGE_RUN):  # no edge
            j += 1
            continue
        # beams more than asin(width / r_j) from beam j pass farther than width from its end-point
        limit = math.asin(width / rj) if rj >= width else math.inf
        far = -1
        for k in range(j + 2, nb):
            if (k - j) * inc >= limit:
                break
            rk = ranges[k]
            if is_valid(rk, range_min, range_max):
                dx, dy = rk * directions[0, k] - xj, rk * directions[1, k] - yj
                if dx * dx + dy * dy < w2 and supported(ranges, k, range_min, range_max, inc, directions, _EDGE_RUN):
                    far = k
                    break
        if far < 0:
            j += 1
            continue
        dx, dy = ranges[far] * directions[0, far] - xj, ranges[far] * directions[1, far] - yj
        for i in range(j + 1, far):
            ux, uy = directions[0, i], directions[1, i]
            den = ux * dy - uy * dx
            if abs(den) > 1e-12:
                t = (xj * dy - yj * dx) / den
                if t >= range_min and not (t >= out[i]):  # nearer than the return, or no return
                    out[i] = t
        j = far
    return out


@njit(cache=True)
def scan_points(
    ranges: np.ndarray,
    angle_min: float,
    inc: float,
    range_min: float,
    range_max: float,
    mount_x: float,
    mount_y: float,
    mount_th: float,
    directions: np.ndarray,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """``(n, xy, bearing, beam)`` of the valid returns, sorted (stably) by bearing.

    ``directions`` is the layout's :func:`beam_directions` table, or an empty array (computed here). With the
    laser at the robot centre the bearing of a return is its beam's (the table's atan2, equal to the point's to
    the last bit or two; ``perception.scan_points`` takes the point's): an atan2 a beam was a quarter of the
    controller's step."""
    nb = ranges.size
    if directions.shape[1] != nb:
        directions = beam_directions(nb, angle_min, inc, mount_th)
    n = 0
    for k in range(nb):
        if is_valid(ranges[k], range_min, range_max):
            n += 1
    xy = np.empty((n, 2))
    bearing = np.empty(n)
    beam = np.empty(n, np.int64)
    q = 0
    in_order = True
    # the table's bearings where rounding cannot change the order of the points (beams at least 1e-6 rad apart,
    # the controllers' beam tolerance) and r cos, r sin cannot underflow
    centred = mount_x == 0.0 and mount_y == 0.0 and abs(inc) >= 1e-6
    for k in range(nb):
        r = ranges[k]
        if not is_valid(r, range_min, range_max):
            continue
        x = mount_x + r * directions[0, k]
        y = mount_y + r * directions[1, k]
        xy[q, 0] = x
        xy[q, 1] = y
        bearing[q] = directions[2, k] if centred and r >= 1e-200 else math.atan2(y, x)
        beam[q] = k
        if q > 0 and bearing[q] < bearing[q - 1]:
            in_order = False
        q += 1
    if in_order:  # a stable sort of a sorted array is the identity
        return n, xy, bearing, beam
    order = np.argsort(bearing, kind="mergesort")
    return n, xy[order], bearing[order], beam[order]


@njit(cache=True)
def searchsorted_left(b: np.ndarray, n: int, x: float) -> int:
    """np.searchsorted(b[:n], x): the first index with b[i] >= x."""
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) >> 1
        if b[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def sample_range(
    n: int,
    xy: np.ndarray,
    b: np.ndarray,
    beam: np.ndarray,
    inc: float,
    n_beams: int,
    phi: float,
    cos_phi: float,
    sin_phi: float,
) -> float:
    """The range at one ray angle ``phi`` (robot frame): where the ray from the robot centre crosses
    the chord between the neighbouring end-points (exact on a return; NaN when there is no usable chord);
    ``cos_phi, sin_phi``: the cosine and sine of ``phi``."""
    if n == 0:
        return math.nan
    j = min(max(searchsorted_left(b, n, phi), 1), max(n - 1, 1))
    i = j - 1
    if n == 1:
        i = j = 0
    pax, pay, pbx, pby = xy[i, 0], xy[i, 1], xy[j, 0], xy[j, 1]
    ra: float = norm(pax, pay)
    rb: float = norm(pbx, pby)
    tol = 1e-6  # a paper beam on a scanner beam (float32 angle_min of ROS data is 4e-8 rad off)
    if abs(b[i] - phi) <= tol:  # exact_a wins over exact_b, which wins over the chord
        return ra
    if abs(b[j] - phi) <= tol:
        return rb
    # beyond the first (last) point in bearing only where that point is the scanner's own first (last) return in
    # bearing: near the end of the field of view on that side, not a wall's end elsewhere in the scan
    last = n_beams - 1
    e = _EDGE_MISSING_BEAMS
    rising = beam[n - 1] > beam[0]  # beam order runs with bearing (a positive angle_increment)
    low_edge = beam[0] <= e if rising else last - beam[0] <= e
    high_edge = last - beam[n - 1] <= e if rising else beam[n - 1] <= e
    extrap = (phi < b[0] and b[0] - phi <= _MAX_EXTRAP_RAD and low_edge) or (
        phi > b[n - 1] and phi - b[n - 1] <= _MAX_EXTRAP_RAD and high_edge
    )
    inside = (b[i] < phi and phi < b[j]) or extrap
    dx, dy = pbx - pax, pby - pay
    gap = abs(beam[j] - beam[i])  # two missing beams between them at most: missing is not free space
    adjacent = 1 <= gap <= _EDGE_MISSING_BEAMS + 1
    close = (b[j] - b[i]) <= (_EDGE_MISSING_BEAMS + 1) * inc + tol
    no_jump = norm(dx, dy) <= _JUMP_M + _JUMP_PER_RAD * max(ra, rb) * inc * gap
    den = cos_phi * dy - sin_phi * dx
    if not (inside and adjacent and close and no_jump and abs(den) > 1e-12):
        return math.nan
    t = (pax * dy - pay * dx) / den
    return t if t > 0 else math.nan


def _side_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ray angles (paper angle minus 90 deg) of the side beams, with their cosines and sines: row 0 beams 0..45 of
    the right side, row 1 of beams 180..135 of the left (last_beam_deg is at most 45). Computed once: numba
    compiles module arrays in as constants, and the trigonometry of these angles was a tenth of a step."""
    phi = np.empty((2, 46))
    for k in range(46):
        phi[0, k] = (k * 1.0) * _DEG - _HALF_PI
        phi[1, k] = (180.0 - k) * _DEG - _HALF_PI
    return phi, np.cos(phi), np.sin(phi)


_PHI, _PHI_COS, _PHI_SIN = _side_tables()


@njit(cache=True)
def beam_wall_angles(r: np.ndarray, px: np.ndarray, py: np.ndarray, heading: float, out: np.ndarray) -> None:
    """Per-beam wall angles of eqs. 2-3 in the world frame, into ``out``: the direction from the end-point of
    beam 0 (or 180) to beam i, from the end-points ``px, py`` of ranges ``r``; entry 0 and missing are NaN."""
    m = r.size
    for k in range(m):
        if k == 0 or not math.isfinite(r[k]) or not math.isfinite(r[0]):
            out[k] = math.nan
        else:
            out[k] = wrap_angle(math.atan2(py[k] - py[0], px[k] - px[0]) + heading)


@njit(cache=True)
def fit_line(r: np.ndarray, px: np.ndarray, py: np.ndarray, m: int) -> tuple[float, float, float, float, int]:
    """``(cx, cy, angle, rms, count)``: the total-least-squares line of the valid end-points of beams 0..m-1 (its
    centroid and direction), their RMS perpendicular residual (m) about it and their number (``rms`` inf with
    fewer than three). The smallest singular value of the centred points is their spread along the normal of the
    principal axis (one Jacobi rotation diagonalises the 2 x 2 scatter exactly)."""
    count = 0
    sx = sy = 0.0
    for k in range(m):
        if math.isfinite(r[k]):
            count += 1
            sx += px[k]
            sy += py[k]
    if count < 3:
        return math.nan, math.nan, math.nan, math.inf, count
    cx, cy = sx / count, sy / count
    sxx = syy = sxy = 0.0
    for k in range(m):
        if math.isfinite(r[k]):
            dx, dy = px[k] - cx, py[k] - cy
            sxx += dx * dx
            syy += dy * dy
            sxy += dx * dy
    th = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    nx, ny = -math.sin(th), math.cos(th)
    ss = 0.0
    for k in range(m):
        if math.isfinite(r[k]):
            e = (px[k] - cx) * nx + (py[k] - cy) * ny
            ss += e * e
    return cx, cy, th, math.sqrt(ss) / math.sqrt(count), count


@njit(cache=True)
def line_residual(r: np.ndarray, px: np.ndarray, py: np.ndarray, m: int) -> tuple[float, int]:
    """RMS perpendicular residual (m) of the valid end-points of beams 0..m-1 about their total-least-squares
    line (:func:`fit_line`) and the number of returns."""
    rms, count = fit_line(r, px, py, m)[3:]
    return rms, count


@njit(cache=True)
def fill_perpendicular(r: np.ndarray, px: np.ndarray, py: np.ndarray, side: int, window: int, th_low: float) -> None:
    """A missing perpendicular range ``r[0]`` read on the line of the other returns of beams 0..``window`` (all the
    wall beams: three neighbouring returns span too little wall to extrapolate from), when at least three lie on
    a line (residual / range below ``th_low``, the 'found' threshold): a dropped beam is missing information, not
    a corner (in place). It stays missing when none of the three beams ahead of it has a return either: there the
    wall ends (an open corner passes the beams ahead first), and a line through the beams behind would hide it."""
    if math.isfinite(r[0]) or count_finite(r[1:], min(3, window)) == 0:
        return
    cx, cy, th, rms, _ = fit_line(r, px, py, window + 1)
    row = 0 if side == 1 else 1
    c0, s0 = _PHI_COS[row, 0], _PHI_SIN[row, 0]
    den = c0 * math.sin(th) - s0 * math.cos(th)
    if not math.isfinite(rms) or abs(den) < 1e-9:
        return
    t = (cx * math.sin(th) - cy * math.cos(th)) / den
    if t > 0.0 and rms < th_low * t:
        r[0], px[0], py[0] = t, t * c0, t * s0


@njit(cache=True)
def loss_statistic(r: np.ndarray, px: np.ndarray, py: np.ndarray, window: int) -> float:
    """Normalised loss-of-wall statistic over beams 0..window: line residual / d_000 (inf when not computable)."""
    d0: float = r[0]
    if not math.isfinite(d0) or d0 <= 0:
        return math.inf
    res, count = line_residual(r, px, py, min(window + 1, r.size))
    if count < min(3, window + 1):
        return math.inf
    return res / d0


@njit(cache=True)
def guard_zone(n: int, xy: np.ndarray, d_front: float, d_lat: float) -> tuple[int, float, float]:
    """(count, bearing, range): how many end-points lie in ``0 < x <= d_front, |y| <= d_lat``, and the bearing
    and range of the nearest of them (NaN when none does)."""
    best = math.inf
    bx = by = 0.0
    inside = 0
    for q in range(n):
        x, y = xy[q, 0], xy[q, 1]
        if x > 0.0 and x <= d_front and abs(y) <= d_lat:
            rq = norm(x, y)
            if inside == 0 or rq < best:
                best, bx, by = rq, x, y
            inside += 1
    if inside == 0:
        return 0, math.nan, math.nan
    return inside, math.atan2(by, bx), best


@njit(cache=True)
def guard_invaded(count: int, count_before: int, min_points: int, instant_points: int) -> bool:
    """The guard zone's verdict from the points in it now and in the scan before (GuardZoneParams): at least
    ``instant_points`` now, or at least ``min_points`` now and before."""
    return count >= instant_points or (count >= min_points and count_before >= min_points)


@njit(cache=True)
def _points_linked(xy: np.ndarray, beam: np.ndarray, inc: float, a: int, b: int) -> bool:
    """End-points ``a`` and ``b`` of beams at most ``_EDGE_MISSING_BEAMS`` missing ones apart, within the depth-jump
    distance of each other (as :func:`supported`)."""
    gap = abs(beam[a] - beam[b])
    if not 1 <= gap <= _EDGE_MISSING_BEAMS + 1:
        return False
    ra, rb = norm(xy[a, 0], xy[a, 1]), norm(xy[b, 0], xy[b, 1])
    jump: float = _JUMP_M + _JUMP_PER_RAD * max(ra, rb) * inc * gap
    dx: float = xy[a, 0] - xy[b, 0]
    dy: float = xy[a, 1] - xy[b, 1]
    return dx * dx + dy * dy <= jump * jump


@njit(cache=True)
def _point_supported(n: int, xy: np.ndarray, beam: np.ndarray, inc: float, q: int) -> bool:
    """:func:`supported` for end-point ``q`` of the sorted points: a neighbouring beam's end-point lies within the
    depth-jump distance of it."""
    return (q > 0 and _points_linked(xy, beam, inc, q - 1, q)) or (
        q + 1 < n and _points_linked(xy, beam, inc, q, q + 1)
    )


@njit(cache=True)
def nearest_side_point(
    n: int, xy: np.ndarray, beam: np.ndarray, inc: float, n_beams: int, sign: int, max_range: float, edge_rad: float
) -> tuple[float, float]:
    """(range, bearing) of the nearest supported end-point with ``sign * y < 0``
    within ``max_range``; NaNs when there is none or when its beam lies within ``edge_rad`` of an end of the scan."""
    best = math.inf
    bx = by = 0.0
    bbeam = 0
    for q in range(n):
        x, y = xy[q, 0], xy[q, 1]
        if sign * y < 0.0:  # the followed side only (and its ranges only)
            rq = norm(x, y)
            if rq <= max_range and rq < best and _point_supported(n, xy, beam, inc, q):
                best, bx, by, bbeam = rq, x, y, beam[q]
    edge = edge_rad / inc
    if math.isinf(best) or bbeam < edge or n_beams - 1 - bbeam < edge:
        return math.nan, math.nan
    return best, math.atan2(by, bx)


@njit(cache=True)
def arc_contacts(n: int, xy: np.ndarray, v: float, omega: float, half_width: float, within: float) -> tuple[float, int]:
    """``(free, count)``: the free length of the path the command ``(v, omega)`` drives -- the least arc length the
    robot centre drives before a disc of ``half_width`` round it touches one of the first ``n`` end-points (robot
    frame; at most half a turn ahead; inf when none is touched) -- and how many end-points it touches within
    ``within`` of that start. A point beside a tight arc is touched where the disc first reaches it, not where the
    centre passes it: a robot turning nearly on the spot sweeps little new ground."""
    if not v > 0.0 or n == 0:
        return math.inf, 0
    curvature = omega / v
    best = math.inf
    count = 0
    w2 = half_width * half_width
    if abs(curvature) < 1e-3:  # 1/m: a radius over 1 km is a straight line
        for i in range(n):
            x, y = xy[i, 0], xy[i, 1]
            if x > 0.0 and abs(y) <= half_width:
                s = max(x - math.sqrt(w2 - y * y), 0.0)
                best = min(best, s)
                count += s <= within
        return best, count
    radius = 1.0 / curvature
    r_abs = abs(radius)
    turn = math.copysign(1.0, radius)
    for i in range(n):
        x, y = xy[i, 0], xy[i, 1]
        rho = norm(x, y - radius)  # from the arc's centre
        if abs(rho - r_abs) <= half_width:
            swept = ((math.atan2(y - radius, x) + math.copysign(_HALF_PI, radius)) * turn) % (2.0 * math.pi)
            # the disc reaches the point that much before the centre passes it (law of cosines)
            c = (rho * rho + r_abs * r_abs - w2) / (2.0 * rho * r_abs) if rho > 0.0 else -1.0
            early = math.acos(min(max(c, -1.0), 1.0))
            if swept - early < math.pi:
                s = r_abs * max(swept - early, 0.0)
                best = min(best, s)
                count += s <= within
    return best, count


#: how far (m) an end-point may lie from the followed wall's line and still be that wall (:func:`wall_ahead`)
_ON_LINE_M = 0.1
#: the side sector :func:`wall_ahead` looks along: from the perpendicular to this far from straight ahead (rad)
_AHEAD_EDGE_RAD = 5.0 * _DEG


@njit(cache=True)
def wall_ahead(n: int, xy: np.ndarray, b: np.ndarray, side: int, theta_err: float, d_wall: float) -> float:
    """How far ahead (m, along the wall) the scan shows the followed wall going on: the farthest end-point on its
    line (within ``_ON_LINE_M`` of the line at ``d_wall`` whose direction is ``theta_err`` in the robot frame)
    reached from the perpendicular, beam by beam towards the front on the wall's ``side`` (+1 right), before two
    end-points off the line; 0 when none is on it. Beams without a return say nothing (a wall that ends with
    nothing behind it ends where its last point is)."""
    ux, uy = math.cos(theta_err), math.sin(theta_err)
    nx, ny = side * uy, -side * ux  # the normal towards the wall
    best = 0.0
    off = 0
    for j in range(n):
        q = j if side == 1 else n - 1 - j  # from the perpendicular of the wall's side towards the front
        bearing = side * b[q]  # -90 deg at the perpendicular, -5 deg near the front
        if bearing < -_HALF_PI - 1e-9 or bearing > -_AHEAD_EDGE_RAD:
            continue
        x, y = xy[q, 0], xy[q, 1]
        if abs(x * nx + y * ny - d_wall) <= _ON_LINE_M:
            best = max(best, x * ux + y * uy)
            off = 0
        else:
            off += 1
            if off >= 2:
                break
    return best


@njit(cache=True)
def free_along_arc(n: int, xy: np.ndarray, v: float, omega: float, half_width: float) -> float:
    """The free length of :func:`arc_contacts`."""
    return arc_contacts(n, xy, v, omega, half_width, 0.0)[0]


@njit(cache=True)
def sample_side(
    n: int,
    xy: np.ndarray,
    b: np.ndarray,
    beam: np.ndarray,
    inc: float,
    n_beams: int,
    side: int,
    r: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
) -> None:
    """The sampled ranges ``r`` of one side (``r.size`` beams from 0) and their robot-frame end-points ``px, py``
    (NaN where missing)."""
    row = 0 if side == 1 else 1
    for k in range(r.size):
        c, s = _PHI_COS[row, k], _PHI_SIN[row, k]
        r[k] = sample_range(n, xy, b, beam, inc, n_beams, _PHI[row, k], c, s)
        px[k] = r[k] * c
        py[k] = r[k] * s


@njit(cache=True)
def observe(
    n: int,
    xy: np.ndarray,
    b: np.ndarray,
    beam: np.ndarray,
    inc: float,
    n_beams: int,
    heading: float,
    side: int,
    d_des: float,
    d_front: float,
    d_lat: float,
    last_beam: int,
    lost_window: int,
    min_valid: int,
    th_high: float,
    th_low: float,
    max_factor: float,
    fill_d0: bool,
    r: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    chord: np.ndarray,
    angles: np.ndarray,
) -> tuple[float, float, bool, bool, int, float, float]:
    """Fills the per-beam arrays (ranges, end-points, chords, wall angles) and returns
    ``(d000, loss_statistic, wall_lost, wall_found, guard_count, impact_angle, impact_range)`` (the guard zone's
    :func:`guard_zone`: the points in it and the bearing, world frame, and range of the nearest)."""
    sample_side(n, xy, b, beam, inc, n_beams, side, r, px, py)
    if fill_d0:
        fill_perpendicular(r, px, py, side, last_beam, th_low)
    beam_wall_angles(r, px, py, heading, angles)
    stat_near = loss_statistic(r, px, py, lost_window)
    stat_full = loss_statistic(r, px, py, last_beam)
    d0 = r[0]
    too_far = (not math.isfinite(d0)) or d0 > max_factor * d_des
    valid = 0
    for k in range(last_beam + 1):
        if math.isfinite(r[k]):
            valid += 1
        chord[k] = norm(px[k] - px[0], py[k] - py[0])
    lost = too_far or stat_near > th_high
    found = (not too_far) and valid >= min_valid and stat_full < th_low
    count, bearing, rng = guard_zone(n, xy, d_front, d_lat)
    impact = wrap_angle(bearing + heading) if count > 0 else math.nan
    return d0, stat_near, lost, found, count, impact, rng


# ------------------------------------------------------------------------------------------------------------------
# The same functions on the package's types, for code outside the controller's step (baselines, replay, tests).


@dataclass(frozen=True)
class ScanPoints:
    """Valid returns of one scan as end-points in the robot frame, sorted by bearing from the robot centre."""

    xy_m: np.ndarray  # (n, 2) robot frame
    bearing_rad: np.ndarray  # (n,) sorted ascending
    beam_index: np.ndarray  # (n,) index of the beam in the scan
    increment_rad: float
    n_beams: int = 0  # beams in the scan, valid or not


def points_of(scan: Scan, mount: Pose2D) -> ScanPoints:
    """The valid returns of ``scan`` as end-points in the robot frame (laser at ``mount``), sorted by bearing
    (:func:`scan_points`)."""
    n, xy, bearing, beam = scan_points(
        scan.ranges_m,
        scan.angle_min_rad,
        scan.angle_increment_rad,
        scan.range_min_m,
        scan.range_max_m,
        float(mount.x_m),
        float(mount.y_m),
        float(mount.theta_rad),
        np.empty((3, 0)),
    )
    return ScanPoints(xy, bearing, beam, abs(scan.angle_increment_rad), scan.n_beams)


def close_gaps_of(scan: Scan, mount: Pose2D, width_m: float) -> Scan:
    """``scan`` with every gap narrower than ``width_m`` between two returns closed by the chord between them.

    The robot cannot drive through a gap narrower than its guard zone (``2 d_lat``) without invading it: for the
    controller it is part of the wall. A gap starts where the next beam has no return or reads farther by a depth
    jump (as in :func:`sample_ranges`); its far edge is the first later return within ``width_m`` of the gap's
    near end-point. The beams between read where they cross the chord, unless they read nearer. On real maps
    this turns a dotted glass wall, a row of chair legs or the specks of SLAM noise into the contour round them.
    Both edges must lie in a row of three returns, each within the depth-jump distance of the next: a lone
    return is a false echo (a spike), two neighbouring false echoes may agree, and closing from them would widen
    false points into a false wall. A thin post is an edge where it spans three beams (0.04 m at 1 degree: out
    to about 1.1 m, or 35 degrees off the perpendicular of a dotted wall 0.4 m away).

    Examples
    --------
    >>> ranges = np.array([1.0, 1.0, 1.0, 9.0, 9.0, 1.0, 1.0, 1.0])  # a 0.05 m slit in a wall
    >>> inc = 0.0175
    >>> s = Scan(ranges, -3.5 * inc, inc, 0.02, 10.0)
    >>> close_gaps_of(s, Pose2D(0, 0, 0), 0.56).ranges_m.round(3).tolist()
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    >>> ranges[2] = 0.5  # a false echo at the slit's edge: the slit stays open
    >>> s = Scan(ranges, -3.5 * inc, inc, 0.02, 10.0)
    >>> close_gaps_of(s, Pose2D(0, 0, 0), 0.56).ranges_m.round(3).tolist()
    [1.0, 1.0, 0.5, 9.0, 9.0, 1.0, 1.0, 1.0]
    >>> ranges[1:3] = [0.52, 0.5]  # two that agree: no edge either
    >>> s = Scan(ranges, -3.5 * inc, inc, 0.02, 10.0)
    >>> close_gaps_of(s, Pose2D(0, 0, 0), 0.56).ranges_m.round(3).tolist()
    [1.0, 0.52, 0.5, 9.0, 9.0, 1.0, 1.0, 1.0]
    """
    inc = scan.angle_increment_rad
    directions = beam_directions(scan.n_beams, scan.angle_min_rad, inc, float(mount.theta_rad))
    out = close_gaps(scan.ranges_m, scan.range_min_m, scan.range_max_m, abs(inc), directions, float(width_m))
    return dataclasses.replace(scan, ranges_m=out)


def sample_ranges_of(points: ScanPoints, alpha_rad: np.ndarray) -> np.ndarray:
    """Ranges from the robot centre at the paper angles ``alpha_rad`` (NaN where there is no return;
    :func:`sample_range`)."""
    phi = np.asarray(alpha_rad, dtype=float) - _HALF_PI
    n = points.bearing_rad.size
    return np.array(
        [
            sample_range(
                n,
                points.xy_m,
                points.bearing_rad,
                points.beam_index,
                points.increment_rad,
                points.n_beams,
                f,
                math.cos(f),
                math.sin(f),
            )
            for f in phi.ravel()
        ]
    ).reshape(phi.shape)


def side_alphas_rad(side: Side, last_beam_deg: int) -> np.ndarray:
    """Paper angles of the side beams 0..last (right) or 180..180-last (left), the perpendicular beam first."""
    deg = np.arange(last_beam_deg + 1, dtype=float)
    return (deg if side is Side.RIGHT else 180.0 - deg) * _DEG


def observe_of(
    points: ScanPoints,
    heading_rad: float,
    side: Side,
    params: FollowerParams,
    d_front_m: float,
    lat_margin_m: float = 0.0,
) -> WallObservation:
    """Everything one scan says about the wall on ``side`` (:func:`observe`; heading from odometry, for
    world-frame angles), the guard zone grown by ``lat_margin_m`` (invaded on this scan alone: at least
    ``guard.min_points`` in it)."""
    nl = params.kalman.last_beam_deg + 1
    r, px, py, chord, angles = (np.empty(nl) for _ in range(5))
    d0, stat, lost, found, count, impact, impact_r = observe(
        points.bearing_rad.size,
        points.xy_m,
        points.bearing_rad,
        points.beam_index,
        points.increment_rad,
        points.n_beams,
        float(heading_rad),
        side.sign,
        params.d_des_m,
        d_front_m + lat_margin_m,
        params.guard.d_lat_m + lat_margin_m,
        params.kalman.last_beam_deg,
        params.loss.lost_window_deg,
        params.loss.min_valid_beams,
        params.loss.threshold_high,
        params.loss.threshold_low,
        params.loss.max_distance_factor,
        params.rules.fill_perpendicular,
        r,
        px,
        py,
        chord,
        angles,
    )
    return WallObservation(
        side=side,
        d000_m=float(d0),
        points_xy_m=np.column_stack((px, py)),
        chord_m=chord,
        beam_angles_rad=angles,
        loss_statistic=float(stat),
        wall_lost=bool(lost),
        wall_found=bool(found),
        guard_hit=bool(count >= params.guard.min_points),
        impact_angle_rad=float(impact) if count >= params.guard.min_points else math.nan,
        impact_range_m=float(impact_r) if count >= params.guard.min_points else math.nan,
    )


def front_distance(d_wall_m: float, guard: GuardZoneParams) -> float:
    """D_front of the guard zone for a wall distance, clipped to its bounds.

    The follower passes d_des: the paper's choice, the current d_wall, makes the zone change size from one step
    and one behaviour to the next, and was measured to make wall following and re-orientation chatter.
    """
    if not np.isfinite(d_wall_m):
        return guard.d_front_min_m
    return float(np.clip(d_wall_m, guard.d_front_min_m, guard.d_front_max_m))


def guard_front_m(params: FollowerParams) -> float:
    """D_front of the guard zone: :func:`front_distance` of d_des, and, when the robot's deceleration is known, at
    least ``d_lat`` plus the stopping distance from the nominal speed (an obstacle entering the zone can then
    still be stopped for)."""
    d_front = front_distance(params.d_des_m, params.guard)
    accel = params.limits.accel_max_mps2
    if accel is None or not params.rules.speed_governor:
        return d_front
    return max(d_front, params.guard.d_lat_m + float(stopping_distance(params.v_mps, accel, params.dt_s)))
