"""Numba kernels behind :mod:`contourfollow.sim.gridcast`.

All kernels work in *padded grid units*: a map of ``h x w`` cells is stored as ``(h + 2) x (w + 2)`` with a ring of
occupied cells around it (the outside of the map is an obstacle), and a point ``(u, v)`` lies in cell
``(floor(v), floor(u))``. Lengths are in cells. The plain references live in :mod:`contourfollow.sim.gridcast`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# A jump of the ray marcher must be at least this long (cells); shorter safe radii use one exact DDA step instead.
JUMP_MIN_CELLS = 1.0
# Consecutive rays of one origin that march together before going on alone (measured on Willow scans: 8 is
# about 20 % faster than single rays; 4 and 16 are close to it).
PACKET_RAYS = 8


@njit(cache=True)
def feature_transform(occ: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact Euclidean feature transform (Felzenszwalb-Huttenlocher, two separable passes).

    Returns the squared distance (cells^2) from each cell centre to the nearest occupied cell centre and that
    cell's row and column; ``-1`` and ``inf`` where the grid has no occupied cell at all.
    """
    h, w = occ.shape
    big = np.inf
    g = np.full((h, w), big)  # pass 1: distance along the column to the nearest occupied row
    nr = np.full((h, w), -1, dtype=np.int32)
    for c in range(w):
        last = -1
        for r in range(h):
            if occ[r, c]:
                last = r
            if last >= 0:
                g[r, c] = r - last
                nr[r, c] = last
        last = -1
        for r in range(h - 1, -1, -1):
            if occ[r, c]:
                last = r
            if last >= 0 and last - r < g[r, c]:
                g[r, c] = last - r
                nr[r, c] = last
    d2 = np.full((h, w), big)
    fr = np.full((h, w), -1, dtype=np.int32)
    fc = np.full((h, w), -1, dtype=np.int32)
    v = np.empty(w, dtype=np.int64)  # pass 2: lower envelope of parabolas along each row
    z = np.empty(w + 1)
    for r in range(h):
        k = -1
        for q in range(w):
            if g[r, q] == big:
                continue
            fq = g[r, q] * g[r, q]
            if k < 0:
                k = 0
                v[0] = q
                z[0] = -big
                z[1] = big
                continue
            while True:
                p = v[k]
                fp = g[r, p] * g[r, p]
                s = ((fq + q * q) - (fp + p * p)) / (2.0 * (q - p))
                if s <= z[k] and k > 0:
                    k -= 1
                else:
                    break
            if s <= z[k]:  # k == 0 and the new parabola hides the only one
                v[0] = q
                z[0] = -big
                z[1] = big
                continue
            k += 1
            v[k] = q
            z[k] = s
            z[k + 1] = big
        if k < 0:
            continue
        j = 0
        for q in range(w):
            while z[j + 1] < q:
                j += 1
            p = v[j]
            d2[r, q] = (q - p) * (q - p) + g[r, p] * g[r, p]
            fr[r, q] = nr[r, p]
            fc[r, q] = p
    return d2, fr, fc


@njit(cache=True, inline="always")
def _cast_from(safe: np.ndarray, u0: float, v0: float, dx: float, dy: float, tmax: float, t: float) -> float:
    """Range (cells) of one ray: distance to the entry of the first occupied cell; inf beyond ``tmax``.

    The march starts at parameter ``t``: the ray is known to be free up to there (0, or where a packet of rays
    stopped marching together). The origin must be inside the grid.
    """
    ix = int(math.floor(u0 + t * dx))
    iy = int(math.floor(v0 + t * dy))
    b = safe[iy, ix]
    if b < 0.0:
        return t
    sx = 1 if dx > 0.0 else -1
    sy = 1 if dy > 0.0 else -1
    bx = 1 if dx > 0.0 else 0
    by = 1 if dy > 0.0 else 0
    invdx = 1.0 / dx if dx != 0.0 else 0.0
    invdy = 1.0 / dy if dy != 0.0 else 0.0
    while True:
        if b >= JUMP_MIN_CELLS:
            t += b
            if t > tmax:
                return np.inf
            ix = int(math.floor(u0 + t * dx))
            iy = int(math.floor(v0 + t * dy))
            b = safe[iy, ix]
            if b < 0.0:  # cannot happen with a safe radius; kept so that a rounding slip never walks into a wall
                return t
            continue
        txn = ((ix + bx) - u0) * invdx if dx != 0.0 else np.inf
        tyn = ((iy + by) - v0) * invdy if dy != 0.0 else np.inf
        # t never goes back: a jump that lands by rounding on the wrong side of a cell edge the ray runs along
        # (an origin on the edge, a direction off the axis by 1e-16) gives a crossing behind the current point;
        # the step into the neighbour then happens where the ray is (taking the crossing looped for ever).
        if txn <= tyn:
            t = max(t, txn)
            ix += sx
        else:
            t = max(t, tyn)
            iy += sy
        if t > tmax:
            return np.inf
        b = safe[iy, ix]
        if b < 0.0:
            return t


@njit(cache=True, inline="always")
def _packet_march(
    safe: np.ndarray, u0: float, v0: float, dx: np.ndarray, dy: np.ndarray, j0: int, j1: int, tmax: float
) -> float:
    """How far rays ``j0 .. j1 - 1`` of one origin can march together: the largest ``t`` reached by safe jumps
    along their mean direction ``c`` shrunk by ``t * spread`` (``spread`` = max |d_j - c|, so every ray's point
    at ``t`` lies within ``t * spread`` of the centre point, and a disk of the centre's safe radius minus that
    is free around it). 0 when the rays point every way."""
    cx, cy = 0.0, 0.0
    for j in range(j0, j1):
        cx += dx[j]
        cy += dy[j]
    norm = math.sqrt(cx * cx + cy * cy)
    if norm <= 1e-9:
        return 0.0
    cx, cy = cx / norm, cy / norm
    spread2 = 0.0
    for j in range(j0, j1):
        spread2 = max(spread2, (dx[j] - cx) * (dx[j] - cx) + (dy[j] - cy) * (dy[j] - cy))
    spread = math.sqrt(spread2) * (1.0 + 1e-12)  # rounding can only make the bound larger
    t = 0.0
    while True:  # the centre point stays inside the last free disk, so inside the grid
        step = safe[int(math.floor(v0 + t * cy)), int(math.floor(u0 + t * cx))] - t * spread
        if step < JUMP_MIN_CELLS or t + step > tmax:
            return t
        t += step


@njit(cache=True)
def cast_scan(
    safe: np.ndarray, u0: float, v0: float, dx: np.ndarray, dy: np.ndarray, tmax: float, out: np.ndarray
) -> None:
    """Ranges (cells) of the rays ``(dx, dy)[j]`` from one origin into ``out[j]`` (see :func:`_cast_from`).

    Consecutive rays (packets of ``PACKET_RAYS``, neighbours in a scan) first march together with
    :func:`_packet_march`, then each ray goes on alone: the jumps in open space are shared. Every jump is
    safe, so the result is the one-ray march's, which is the DDA reference's.
    """
    h, w = safe.shape
    inside = 0.0 <= u0 < w and 0.0 <= v0 < h
    if not inside or safe[int(math.floor(v0)), int(math.floor(u0))] < 0.0:
        out[:] = 0.0
        return
    k = dx.size
    for j0 in range(0, k, PACKET_RAYS):
        j1 = min(k, j0 + PACKET_RAYS)
        t = _packet_march(safe, u0, v0, dx, dy, j0, j1, tmax)
        for j in range(j0, j1):
            out[j] = _cast_from(safe, u0, v0, dx[j], dy[j], tmax, t)


@njit(cache=True)
def cast_batch(
    safe: np.ndarray, u0: np.ndarray, v0: np.ndarray, dx: np.ndarray, dy: np.ndarray, tmax: float, out: np.ndarray
) -> None:
    """Fill ``out[i, j]`` with the range (cells) of the ray from ``(u0[i], v0[i])`` along ``(dx, dy)[i, j]``."""
    for i in range(dx.shape[0]):
        cast_scan(safe, u0[i], v0[i], dx[i], dy[i], tmax, out[i])


@njit(cache=True, parallel=True)
def cast_batch_parallel(
    safe: np.ndarray, u0: np.ndarray, v0: np.ndarray, dx: np.ndarray, dy: np.ndarray, tmax: float, out: np.ndarray
) -> None:
    """:func:`cast_batch` with the origins spread over threads (``prange``)."""
    for i in prange(dx.shape[0]):
        cast_scan(safe, u0[i], v0[i], dx[i], dy[i], tmax, out[i])


@njit(cache=True)
def label_components(mask: np.ndarray) -> tuple[np.ndarray, int]:
    """4-connected components of ``mask`` (flood fill); labels 1..count, 0 outside the mask."""
    h, w = mask.shape
    labels = np.zeros((h, w), dtype=np.int32)
    stack = np.empty(h * w, dtype=np.int64)
    count = 0
    for r0 in range(h):
        for c0 in range(w):
            if not mask[r0, c0] or labels[r0, c0] != 0:
                continue
            count += 1
            labels[r0, c0] = count
            top = 0
            stack[0] = r0 * w + c0
            top = 1
            while top > 0:
                top -= 1
                cell = stack[top]
                r = cell // w
                c = cell - r * w
                for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    rr = r + dr
                    cc = c + dc
                    if 0 <= rr < h and 0 <= cc < w and mask[rr, cc] and labels[rr, cc] == 0:
                        labels[rr, cc] = count
                        stack[top] = rr * w + cc
                        top += 1
    return labels, count


@njit(cache=True)
def clearance_one(safe: np.ndarray, feat_r: np.ndarray, feat_c: np.ndarray, uu: float, vv: float) -> float:
    """gridcast.clearance_cells of one point: distance (cells) to the nearest of the occupied cells nearest (by
    centre) to the point's cell and its 8 neighbours; 0 inside an obstacle or off the padded grid."""
    h, w = safe.shape
    if not (uu >= 1.0 and uu < w - 1 and vv >= 1.0 and vv < h - 1):
        return 0.0
    cx, cy = int(math.floor(uu)), int(math.floor(vv))
    if safe[cy, cx] < 0.0:
        return 0.0
    best = np.inf
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            col, row = feat_c[cy + dr, cx + dc], feat_r[cy + dr, cx + dc]
            ex = max(max(col - uu, uu - (col + 1)), 0.0)
            ey = max(max(row - vv, vv - (row + 1)), 0.0)
            best = min(best, math.hypot(ex, ey))
    return best


@njit(cache=True)
def clearance_batch(
    safe: np.ndarray, feat_r: np.ndarray, feat_c: np.ndarray, u: np.ndarray, v: np.ndarray, out: np.ndarray
) -> None:
    """:func:`clearance_one` of every point."""
    for i in range(u.size):
        out[i] = clearance_one(safe, feat_r, feat_c, u[i], v[i])


@njit(cache=True, inline="always")
def _side_square(u: float, v: float, ex: float, ey: float, nx: float, ny: float, row: int, col: int) -> float:
    """Distance from (u, v) to the part of square (row, col) on the side of normal (nx, ny); inf if none."""
    qx = min(max(u, col), col + 1.0)
    qy = min(max(v, row), row + 1.0)
    if (qx - u) * nx + (qy - v) * ny >= 0.0:
        return math.hypot(qx - u, qy - v)
    reach = False
    for ox in (0.0, 1.0):
        for oy in (0.0, 1.0):
            reach = reach or (col + ox - u) * nx + (row + oy - v) * ny >= 0.0
    if not reach:
        return np.inf
    # the nearest point on that side lies on the dividing line: where the line crosses the square
    lo, hi = -np.inf, np.inf
    for e, p, edge in ((ex, u, float(col)), (ey, v, float(row))):
        if abs(e) > 1e-12:
            s_a, s_b = (edge - p) / e, (edge + 1.0 - p) / e
            lo, hi = max(lo, min(s_a, s_b)), min(hi, max(s_a, s_b))
        elif p < edge or p > edge + 1.0:
            lo, hi = np.inf, -np.inf
    if lo > hi:
        return np.inf
    if lo <= 0.0 and hi >= 0.0:
        return 0.0
    return min(abs(lo), abs(hi))


@njit(cache=True)
def side_distance_one(safe: np.ndarray, u: float, v: float, theta: float, side_sign: float, max_cells: float) -> float:
    """gridcast.side_distance_cells, searched in square rings around the point's cell: a ring k cells out is at
    least k - 1 cells away, so the search stops once the best distance found is below that."""
    h, w = safe.shape
    reach = int(math.ceil(max_cells)) + 1
    cu, cv = int(math.floor(u)), int(math.floor(v))
    r0, r1 = max(cv - reach, 0), min(cv + reach + 1, h)
    c0, c1 = max(cu - reach, 0), min(cu + reach + 1, w)
    if r0 >= r1 or c0 >= c1:
        return np.inf
    ex, ey = math.cos(theta), math.sin(theta)
    nx, ny = side_sign * ey, -side_sign * ex
    best = np.inf
    for k in range(reach + 1):
        if best <= k - 1:
            break
        for row in range(max(cv - k, r0), min(cv + k + 1, r1)):
            step = 1 if row == cv - k or row == cv + k else 2 * k  # the ring's first/last row, or its two ends
            col = cu - k
            while col <= cu + k:
                if c0 <= col < c1 and safe[row, col] < 0.0:
                    best = min(best, _side_square(u, v, ex, ey, nx, ny, row, col))
                col += step
    return best if best <= max_cells else np.inf


@njit(cache=True)
def side_distance_batch(
    safe: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    theta: np.ndarray,
    side_sign: np.ndarray,
    max_cells: float,
    out: np.ndarray,
) -> None:
    """:func:`side_distance_one` for each point."""
    for i in range(u.size):
        out[i] = side_distance_one(safe, u[i], v[i], theta[i], side_sign[i], max_cells)
