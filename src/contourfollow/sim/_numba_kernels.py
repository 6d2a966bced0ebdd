"""numba-compiled grid kernels behind :mod:`contourfollow.sim.raycast`.

The intersection and distance formulas are the same as the numpy references in ``raycast.py`` so that results agree
to rounding; see that module for conventions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _ray_segment(ox, oy, dx, dy, segs, j):
    ax = segs[j, 0]
    ay = segs[j, 1]
    ex = segs[j, 2] - ax
    ey = segs[j, 3] - ay
    denom = dx * ey - dy * ex
    if denom == 0.0:
        return math.inf
    rx = ax - ox
    ry = ay - oy
    t = (rx * ey - ry * ex) / denom
    u = (rx * dy - ry * dx) / denom
    if t >= 0.0 and u >= 0.0 and u <= 1.0:
        return t
    return math.inf


@njit(cache=True)
def _cast_one(segs, start, items, gx0, gy0, cell, nx, ny, ox, oy, ang, rmax):
    dx = math.cos(ang)
    dy = math.sin(ang)
    gx1 = gx0 + nx * cell
    gy1 = gy0 + ny * cell
    # Slab clip of the ray against the grid box.
    t0 = 0.0
    t1 = rmax
    if dx != 0.0:
        ta = (gx0 - ox) / dx
        tb = (gx1 - ox) / dx
        t0 = max(t0, min(ta, tb))
        t1 = min(t1, max(ta, tb))
    elif ox < gx0 or ox > gx1:
        return math.inf
    if dy != 0.0:
        ta = (gy0 - oy) / dy
        tb = (gy1 - oy) / dy
        t0 = max(t0, min(ta, tb))
        t1 = min(t1, max(ta, tb))
    elif oy < gy0 or oy > gy1:
        return math.inf
    if t0 > t1:
        return math.inf
    px = ox + t0 * dx
    py = oy + t0 * dy
    ix = min(max(int(math.floor((px - gx0) / cell)), 0), nx - 1)
    iy = min(max(int(math.floor((py - gy0) / cell)), 0), ny - 1)
    if dx > 0.0:
        sx = 1
        tmx = (gx0 + (ix + 1) * cell - ox) / dx
        tdx = cell / dx
    elif dx < 0.0:
        sx = -1
        tmx = (gx0 + ix * cell - ox) / dx
        tdx = -cell / dx
    else:
        sx = 0
        tmx = math.inf
        tdx = math.inf
    if dy > 0.0:
        sy = 1
        tmy = (gy0 + (iy + 1) * cell - oy) / dy
        tdy = cell / dy
    elif dy < 0.0:
        sy = -1
        tmy = (gy0 + iy * cell - oy) / dy
        tdy = -cell / dy
    else:
        sy = 0
        tmy = math.inf
        tdy = math.inf
    best = math.inf
    while True:
        c = ix * ny + iy
        for q in range(start[c], start[c + 1]):
            t = _ray_segment(ox, oy, dx, dy, segs, items[q])
            if t < best:
                best = t
        t_exit = min(tmx, tmy)
        if best <= t_exit or t_exit > rmax:
            break
        if tmx < tmy:
            ix += sx
            tmx += tdx
            if ix < 0 or ix >= nx:
                break
        else:
            iy += sy
            tmy += tdy
            if iy < 0 or iy >= ny:
                break
    if best > rmax:
        return math.inf
    return best


@njit(cache=True)
def cast_grid(segs, start, items, gx0, gy0, cell, nx, ny, origins, angles, rmax):
    """Ranges ``(n, k)`` of rays from ``origins (n, 2)`` at ``angles (n, k)`` (serial)."""
    n, k = angles.shape
    out = np.empty((n, k))
    for i in range(n):
        for j in range(k):
            out[i, j] = _cast_one(
                segs, start, items, gx0, gy0, cell, nx, ny, origins[i, 0], origins[i, 1], angles[i, j], rmax
            )
    return out


@njit(cache=True, parallel=True)
def cast_grid_parallel(segs, start, items, gx0, gy0, cell, nx, ny, origins, angles, rmax):
    """As :func:`cast_grid`, threaded over robots."""
    n, k = angles.shape
    out = np.empty((n, k))
    for i in prange(n):
        for j in range(k):
            out[i, j] = _cast_one(
                segs, start, items, gx0, gy0, cell, nx, ny, origins[i, 0], origins[i, 1], angles[i, j], rmax
            )
    return out


@njit(cache=True, inline="always")
def _dist(px, py, c, s, sgn, segs, j):
    ax = segs[j, 0]
    ay = segs[j, 1]
    bx = segs[j, 2]
    by = segs[j, 3]
    ex = bx - ax
    ey = by - ay
    ee = ex * ex + ey * ey
    u = ((px - ax) * ex + (py - ay) * ey) / ee if ee > 0.0 else 0.0
    if sgn == 0.0:
        u = min(max(u, 0.0), 1.0)
    else:
        ga = sgn * (-s * (ax - px) + c * (ay - py))
        gb = sgn * (-s * (bx - px) + c * (by - py))
        if ga > 0.0 and gb > 0.0:
            return math.inf
        tc = ga / (ga - gb) if ga != gb else 0.0
        lo = 0.0 if ga <= 0.0 else tc
        hi = 1.0 if gb <= 0.0 else tc
        u = min(max(u, lo), hi)
    qx = ax + u * ex - px
    qy = ay + u * ey - py
    return math.sqrt(qx * qx + qy * qy)


@njit(cache=True)
def nearest_one(segs, start, items, gx0, gy0, cell, nx, ny, px, py, th, g, dmax):
    """Distance from ``(px, py)`` to the nearest segment point, restricted to the half-plane of ``g`` (0: none)
    of heading ``th``; ``inf`` beyond ``dmax``.

    Ring search: after the cells at Chebyshev index distance ``r`` are seen, every unseen cell is at least
    ``r * cell`` away, so the search stops once the best distance is below that (or beyond ``dmax``).
    """
    c = math.cos(th)
    s = math.sin(th)
    cx = min(max(int(math.floor((px - gx0) / cell)), 0), nx - 1)
    cy = min(max(int(math.floor((py - gy0) / cell)), 0), ny - 1)
    rlim = max(max(cx, nx - 1 - cx), max(cy, ny - 1 - cy))
    best = math.inf
    r = 0
    while r <= rlim:
        for ix in range(max(cx - r, 0), min(cx + r, nx - 1) + 1):
            edge_x = ix == cx - r or ix == cx + r
            iy = cy - r
            while iy <= cy + r:
                if 0 <= iy < ny:
                    cc = ix * ny + iy
                    for q in range(start[cc], start[cc + 1]):
                        d = _dist(px, py, c, s, g, segs, items[q])
                        if d < best:
                            best = d
                if edge_x or r == 0:
                    iy += 1
                else:
                    iy += 2 * r
        if best <= r * cell or r * cell > dmax:
            break
        r += 1
    return best if best <= dmax else math.inf


@njit(cache=True)
def nearest_grid(segs, start, items, gx0, gy0, cell, nx, ny, pose, sgn, dmax):
    """:func:`nearest_one` of every row of ``pose`` with side ``sgn``."""
    out = np.empty(pose.shape[0])
    for i in range(pose.shape[0]):
        out[i] = nearest_one(
            segs, start, items, gx0, gy0, cell, nx, ny, pose[i, 0], pose[i, 1], pose[i, 2], sgn[i], dmax
        )
    return out
