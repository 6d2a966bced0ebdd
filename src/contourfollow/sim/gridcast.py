"""Ray casting and distance queries in an occupancy grid, in padded grid units.

The grid is the ``safe`` array built by :func:`safe_radius_cells`: shape ``(h + 2, w + 2)`` (a ring of occupied
cells around the map, so that rays stop at the map border), ``-1`` in occupied cells and elsewhere a radius (cells)
around the cell within which no occupied cell lies, whatever the point of the cell. A point ``(u, v)`` (cells) lies
in cell ``(floor(v), floor(u))``; row 0 is the lowest y.

Two ray casters, both returning the distance from the origin to the *entry point of the first occupied cell*
(0 when the origin is in an occupied cell or outside the grid, ``inf`` when that entry is beyond ``tmax``):

* :func:`cast_exact_cells` — the plain reference: an Amanatides-Woo cell walk (DDA), vectorised over rays in numpy;
* :func:`cast_fast_cells` — numba: sphere tracing on a distance transform (jumps by the cell's safe radius,
  which can never step over an occupied cell) and the same exact DDA as soon as the safe radius is under one cell;
  neighbouring rays of a scan first jump together, by the radius less their spread around their mean ray. Because
  a jump never passes an occupied cell, the first occupied cell found is the reference's, and the entry distance
  is computed by the same formula from the origin: the two agree to floating-point rounding (about 1e-12 cells),
  not merely to a cell.

Without numba, :func:`cast_fast_cells` and :func:`feature_transform` fall back to the references.
"""

from __future__ import annotations

import math

import numpy as np

from contourfollow.sim import _gridjit

_SQRT2 = math.sqrt(2.0)


def feature_transform_reference(occ: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact Euclidean feature transform by brute force over rows (the plain reference; O(h w^2)).

    Parameters
    ----------
    occ : (h, w) bool array
        Occupied cells.

    Returns
    -------
    d2_cells2, row, col : (h, w) arrays
        Squared distance (cells^2) from each cell centre to the nearest occupied cell centre, and that cell's
        row and column (ties broken towards the lower column, then whichever row pass 1 found); ``inf``/``-1``
        when there is no occupied cell.
    """
    occ = np.asarray(occ, dtype=bool)
    h, w = occ.shape
    rows = np.arange(h)
    g = np.full((h, w), np.inf)
    nr = np.full((h, w), -1, dtype=np.int64)
    for c in range(w):  # pass 1: nearest occupied row in each column
        occ_rows = np.flatnonzero(occ[:, c])
        if occ_rows.size == 0:
            continue
        pos = np.clip(np.searchsorted(occ_rows, rows), 1, occ_rows.size) - 1
        lower = occ_rows[pos]
        upper = occ_rows[np.minimum(pos + 1, occ_rows.size - 1)]
        take_upper = np.abs(upper - rows) < np.abs(lower - rows)
        nr[:, c] = np.where(take_upper, upper, lower)
        g[:, c] = np.abs(nr[:, c] - rows)
    cols = np.arange(w)
    d2 = np.full((h, w), np.inf)
    fr = np.full((h, w), -1, dtype=np.int64)
    fc = np.full((h, w), -1, dtype=np.int64)
    for r in range(h):  # pass 2: min over columns p of (q - p)^2 + g(p)^2
        cost = (cols[:, None] - cols[None, :]) ** 2 + g[r][None, :] ** 2
        best = np.argmin(cost, axis=1)
        d2[r] = cost[cols, best]
        ok = np.isfinite(d2[r])
        fc[r, ok] = best[ok]
        fr[r, ok] = nr[r, best[ok]]
    return d2, fr, fc


def feature_transform(occ: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact Euclidean feature transform (numba Felzenszwalb-Huttenlocher; the reference without numba).

    Same outputs as :func:`feature_transform_reference`; the distances are identical, the chosen nearest cell may
    differ between equidistant cells.
    """
    return _gridjit.feature_transform(np.ascontiguousarray(occ, dtype=np.bool_))


def safe_radius_cells(occ_padded: np.ndarray) -> np.ndarray:
    """The ``safe`` array of the casters: ``-1`` where occupied, else the least distance (cells) between the
    cell's square and any occupied square.

    That distance is the centre-to-centre EDT of the occupied set dilated by one cell (3 x 3): an occupied cell at
    offset ``(di, dj)`` is ``hypot(max(|di| - 1, 0), max(|dj| - 1, 0))`` away square to square, which is the offset
    of the nearest cell of its dilation. No occupied square lies within it of any point of the cell, so a ray may
    jump that far. A small margin keeps a jump from landing exactly on a wall face.
    """
    occ = np.asarray(occ_padded, dtype=bool)
    dil = occ.copy()
    dil[1:, :] |= occ[:-1, :]
    dil[:-1, :] |= occ[1:, :]
    grown = dil.copy()
    grown[:, 1:] |= dil[:, :-1]
    grown[:, :-1] |= dil[:, 1:]
    d2, _, _ = feature_transform(grown)
    safe = np.maximum(np.sqrt(d2) - 1e-6, 0.0)
    safe[occ] = -1.0
    return np.ascontiguousarray(safe, dtype=np.float64)


def cast_exact_dirs(
    safe: np.ndarray, u0: np.ndarray, v0: np.ndarray, dx: np.ndarray, dy: np.ndarray, tmax: float
) -> np.ndarray:
    """:func:`cast_exact_cells` along the unit vectors ``(dx, dy)`` (n, k) instead of angles."""
    dx, dy = np.asarray(dx, dtype=float), np.asarray(dy, dtype=float)
    n, k = dx.shape
    H, W = safe.shape
    u = np.repeat(np.asarray(u0, dtype=float), k)
    v = np.repeat(np.asarray(v0, dtype=float), k)
    dx, dy = dx.ravel(), dy.ravel()
    out = np.full(n * k, np.inf)
    inside = (u >= 0.0) & (u < W) & (v >= 0.0) & (v < H)
    ix = np.where(inside, np.floor(np.where(inside, u, 0.0)), 0).astype(np.int64)
    iy = np.where(inside, np.floor(np.where(inside, v, 0.0)), 0).astype(np.int64)
    blocked = ~inside | (safe[iy, ix] < 0.0)
    out[blocked] = 0.0
    live = np.flatnonzero(~blocked)
    u, v, dx, dy, ix, iy = u[live], v[live], dx[live], dy[live], ix[live], iy[live]
    sx = np.where(dx > 0.0, 1, -1)
    sy = np.where(dy > 0.0, 1, -1)
    bx = (dx > 0.0).astype(np.int64)
    by = (dy > 0.0).astype(np.int64)
    with np.errstate(divide="ignore"):
        invdx = np.where(dx != 0.0, 1.0 / np.where(dx != 0.0, dx, 1.0), 0.0)
        invdy = np.where(dy != 0.0, 1.0 / np.where(dy != 0.0, dy, 1.0), 0.0)
    while live.size:
        txn = np.where(dx != 0.0, ((ix + bx) - u) * invdx, np.inf)
        tyn = np.where(dy != 0.0, ((iy + by) - v) * invdy, np.inf)
        step_x = txn <= tyn
        t = np.where(step_x, txn, tyn)
        ix = np.where(step_x, ix + sx, ix)
        iy = np.where(step_x, iy, iy + sy)
        far = t > tmax
        hit = ~far & (safe[np.clip(iy, 0, H - 1), np.clip(ix, 0, W - 1)] < 0.0)
        out[live[hit]] = t[hit]
        keep = ~(far | hit)
        live, u, v, ix, iy = live[keep], u[keep], v[keep], ix[keep], iy[keep]
        dx, dy, sx, sy, bx, by = dx[keep], dy[keep], sx[keep], sy[keep], bx[keep], by[keep]
        invdx, invdy = invdx[keep], invdy[keep]
    return out.reshape(n, k)


def cast_exact_cells(safe: np.ndarray, u0: np.ndarray, v0: np.ndarray, ang: np.ndarray, tmax: float) -> np.ndarray:
    """Reference ray caster: Amanatides-Woo DDA, one cell per iteration for all live rays at once.

    Parameters
    ----------
    safe : (H, W) float array
        Padded grid, negative where occupied (see the module docstring).
    u0, v0 : (n,) float arrays
        Ray origins in padded grid units (cells).
    ang : (n, k) float array
        Ray directions (rad, counter-clockwise from the grid's +u axis).
    tmax : float
        Maximum range (cells).

    Returns
    -------
    (n, k) float array
        Range (cells) to the entry of the first occupied cell; ``inf`` beyond ``tmax``; 0 from inside one.
    """
    ang = np.asarray(ang, dtype=float)
    return cast_exact_dirs(safe, u0, v0, np.cos(ang), np.sin(ang), tmax)


def cast_fast_cells(
    safe: np.ndarray, u0: np.ndarray, v0: np.ndarray, ang: np.ndarray, tmax: float, parallel: bool = False
) -> np.ndarray:
    """Fast ray caster (numba sphere tracing + exact DDA finish); same contract as :func:`cast_exact_cells`.

    ``parallel=True`` spreads the origins over numba's threads (worth it for batches of hundreds of scans).
    """
    ang = np.asarray(ang, dtype=float)
    return cast_fast_dirs(safe, u0, v0, np.cos(ang), np.sin(ang), tmax, parallel)


def cast_fast_dirs(
    safe: np.ndarray,
    u0: np.ndarray,
    v0: np.ndarray,
    dx: np.ndarray,
    dy: np.ndarray,
    tmax: float,
    parallel: bool = False,
) -> np.ndarray:
    """:func:`cast_fast_cells` along the unit vectors ``(dx, dy)`` (n, k) instead of angles."""
    dx, dy = np.ascontiguousarray(dx, dtype=np.float64), np.ascontiguousarray(dy, dtype=np.float64)
    out = np.empty(dx.shape)
    kernel = _gridjit.cast_batch_parallel if parallel else _gridjit.cast_batch
    kernel(
        safe,
        np.ascontiguousarray(u0, dtype=np.float64),
        np.ascontiguousarray(v0, dtype=np.float64),
        dx,
        dy,
        float(tmax),
        out,
    )
    return out


def square_distance_cells(u: np.ndarray, v: np.ndarray, col: np.ndarray, row: np.ndarray) -> np.ndarray:
    """Distance (cells) from points ``(u, v)`` to the squares of cells ``(row, col)`` (0 inside), broadcast."""
    ex = np.maximum(np.maximum(col - u, u - (col + 1)), 0.0)
    ey = np.maximum(np.maximum(row - v, v - (row + 1)), 0.0)
    return np.hypot(ex, ey)


def clearance_cells(
    safe: np.ndarray, feat_r: np.ndarray, feat_c: np.ndarray, u: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """Distance (cells) from points to the nearest occupied square: 0 inside one or outside the padded grid.

    The candidates are the nearest occupied cells (by centre) of the point's cell and its 8 neighbours, so the
    result is exact for a straight wall and within a few hundredths of a cell elsewhere.
    """
    H, W = safe.shape
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    out = np.zeros(u.shape)
    inside = (u >= 1.0) & (u < W - 1) & (v >= 1.0) & (v < H - 1)
    ix = np.floor(np.where(inside, u, 1.0)).astype(np.int64)
    iy = np.floor(np.where(inside, v, 1.0)).astype(np.int64)
    ok = inside & (safe[iy, ix] >= 0.0)
    if not ok.any():
        return out
    uu, vv, cx, cy = u[ok], v[ok], ix[ok], iy[ok]
    best = np.full(uu.shape, np.inf)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            r, c = cy + dr, cx + dc
            best = np.minimum(best, square_distance_cells(uu, vv, feat_c[r, c], feat_r[r, c]))
    out[ok] = best
    return out


def side_distance_cells(
    safe: np.ndarray, u: float, v: float, theta: float, side_sign: float, max_cells: float
) -> float:
    """Distance (cells) from ``(u, v)`` to the nearest occupied square within the closed half-plane on one side.

    The half-plane is bounded by the line through the point along heading ``theta``; ``side_sign`` +1 takes the
    right (robot-frame y <= 0), -1 the left. Exact (a square cut by the line counts with its part on that side);
    ``inf`` when nothing lies within ``max_cells``.
    """
    H, W = safe.shape
    reach = int(math.ceil(max_cells)) + 1
    r0, r1 = max(int(math.floor(v)) - reach, 0), min(int(math.floor(v)) + reach + 1, H)
    c0, c1 = max(int(math.floor(u)) - reach, 0), min(int(math.floor(u)) + reach + 1, W)
    if r0 >= r1 or c0 >= c1:
        return math.inf
    rr, cc = np.nonzero(safe[r0:r1, c0:c1] < 0.0)
    if rr.size == 0:
        return math.inf
    row = (rr + r0).astype(float)
    col = (cc + c0).astype(float)
    ex, ey = math.cos(theta), math.sin(theta)
    nx, ny = side_sign * ey, -side_sign * ex  # unit normal pointing into the requested side
    qx = np.clip(u, col, col + 1.0)
    qy = np.clip(v, row, row + 1.0)
    dist = np.hypot(qx - u, qy - v)
    on_side = (qx - u) * nx + (qy - v) * ny >= 0.0
    # Squares whose nearest point is on the other side: the answer is on the dividing line, if they reach this side.
    reach_side = np.zeros(row.shape, dtype=bool)
    for ox in (0.0, 1.0):
        for oy in (0.0, 1.0):
            reach_side |= (col + ox - u) * nx + (row + oy - v) * ny >= 0.0
    cut = ~on_side & reach_side
    if cut.any():
        lo = np.full(int(cut.sum()), -np.inf)
        hi = np.full(int(cut.sum()), np.inf)
        for e, p, lo_edge in ((ex, u, col[cut]), (ey, v, row[cut])):
            if abs(e) > 1e-12:
                s_a, s_b = (lo_edge - p) / e, (lo_edge + 1.0 - p) / e
                lo, hi = np.maximum(lo, np.minimum(s_a, s_b)), np.minimum(hi, np.maximum(s_a, s_b))
            else:
                outside = (p < lo_edge) | (p > lo_edge + 1.0)
                lo, hi = np.where(outside, np.inf, lo), np.where(outside, -np.inf, hi)
        line_d = np.where(lo > hi, np.inf, np.where((lo <= 0.0) & (hi >= 0.0), 0.0, np.minimum(np.abs(lo), np.abs(hi))))
        dist[cut] = line_d
    dist[~on_side & ~reach_side] = np.inf
    best = float(dist.min())
    return best if best <= max_cells else math.inf


def clearance_fast(
    safe: np.ndarray, feat_r: np.ndarray, feat_c: np.ndarray, u: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """:func:`clearance_cells` compiled (the same candidates and formula: equal results); the reference without
    numba."""
    u = np.ascontiguousarray(u, dtype=np.float64).reshape(-1)
    v = np.ascontiguousarray(v, dtype=np.float64).reshape(-1)
    out = np.empty(u.size)
    _gridjit.clearance_batch(safe, feat_r, feat_c, u, v, out)
    return out


def side_distance_fast(
    safe: np.ndarray, u: np.ndarray, v: np.ndarray, theta: np.ndarray, side_sign: np.ndarray, max_cells: float
) -> np.ndarray:
    """:func:`side_distance_cells` for arrays of points, compiled: the occupied squares are visited in rings
    around the point and the search stops when no nearer one can remain (equal results)."""
    u = np.ascontiguousarray(u, dtype=np.float64).reshape(-1)
    v = np.ascontiguousarray(v, dtype=np.float64).reshape(-1)
    theta = np.ascontiguousarray(np.broadcast_to(theta, u.shape), dtype=np.float64)
    side_sign = np.ascontiguousarray(np.broadcast_to(side_sign, u.shape), dtype=np.float64)
    out = np.empty(u.size)
    _gridjit.side_distance_batch(safe, u, v, theta, side_sign, float(max_cells), out)
    return out
