"""Geometry kernels for segment worlds: ray casting, clearance and half-plane distance.

Two implementations of each query:

* a plain numpy *reference* that tests every query against every segment (vectorised, chunked to bound memory),
  the oracle of the tests and the bench's baseline, and used for a world without segments;
* a *fast* kernel compiled with numba (in :mod:`contourfollow.sim._numba_kernels`) that walks a uniform grid
  (:class:`GridIndex`) so the cost of a ray does not grow with the number of segments.

The fast kernels return the same numbers as the reference (same intersection formulas); the tests check agreement
to 1e-9 m. numba is imported lazily on the first fast call; if it is missing the numpy reference is used silently.

Conventions: segments are rows ``[x0, y0, x1, y1]`` in metres, angles in radians (world frame), ``inf`` means no hit
within range.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

# Rays (or points) x segments handled per chunk by the numpy reference; bounds temporary memory to a few 10 MB.
_CHUNK_PAIRS = 1 << 20
# Grid cells are grown by this fraction of a cell when segments are registered, so that a hit exactly on a cell
# boundary (or grid corner) is found whichever neighbouring cell the traversal visits.
_CELL_EPS = 1e-7


@dataclass(frozen=True, eq=False)
class GridIndex:
    """Uniform-grid spatial index over segments, in compressed-row form.

    Cell ``(ix, iy)`` has flat index ``ix * ny + iy``; its segments are ``items[start[c]:start[c + 1]]``.
    """

    x0_m: float
    y0_m: float
    cell_m: float
    nx: int
    ny: int
    start: np.ndarray
    items: np.ndarray


def build_grid_index(segments: np.ndarray, cell_m: float | None = None) -> GridIndex:
    """Build a :class:`GridIndex` for ``(n, 4)`` segments.

    Parameters
    ----------
    segments : (n, 4) array
        ``[x0, y0, x1, y1]`` rows, metres.
    cell_m : float, optional
        Cell side. By default about two cells per segment over the bounding box (clipped to [0.05, 2] m and to at
        most ~4 million cells), which keeps a few segments per cell.

    Each segment is registered in every cell whose (slightly grown) box it crosses, by an exact separating-axis
    test, not just the cells of its bounding box.
    """
    segs = np.asarray(segments, dtype=float).reshape(-1, 4)
    n = segs.shape[0]
    if n == 0:
        return GridIndex(0.0, 0.0, 1.0, 1, 1, np.zeros(2, np.int64), np.zeros(0, np.int64))
    xmin = float(min(segs[:, 0].min(), segs[:, 2].min()))
    xmax = float(max(segs[:, 0].max(), segs[:, 2].max()))
    ymin = float(min(segs[:, 1].min(), segs[:, 3].min()))
    ymax = float(max(segs[:, 1].max(), segs[:, 3].max()))
    w, h = max(xmax - xmin, 1e-3), max(ymax - ymin, 1e-3)
    if cell_m is None:
        cell_m = float(np.clip(np.sqrt(w * h / (2.0 * n)), 0.05, 2.0))
        cell_m = max(cell_m, np.sqrt(w * h / 4.0e6))
    pad = 1e-6 + 1e-3 * cell_m
    x0, y0 = xmin - pad, ymin - pad
    nx = max(1, int(np.ceil((w + 2 * pad) / cell_m)))
    ny = max(1, int(np.ceil((h + 2 * pad) / cell_m)))
    eps = _CELL_EPS * cell_m
    cells: list[np.ndarray] = []
    owners: list[np.ndarray] = []
    for k in range(n):
        ax, ay, bx, by = segs[k]
        ix0 = int(np.clip(np.floor((min(ax, bx) - x0) / cell_m - _CELL_EPS), 0, nx - 1))
        ix1 = int(np.clip(np.floor((max(ax, bx) - x0) / cell_m + _CELL_EPS), 0, nx - 1))
        iy0 = int(np.clip(np.floor((min(ay, by) - y0) / cell_m - _CELL_EPS), 0, ny - 1))
        iy1 = int(np.clip(np.floor((max(ay, by) - y0) / cell_m + _CELL_EPS), 0, ny - 1))
        gx, gy = np.meshgrid(np.arange(ix0, ix1 + 1), np.arange(iy0, iy1 + 1), indexing="ij")
        ix, iy = gx.ravel(), gy.ravel()
        if ix.size > 1:
            # Separating axis: the segment's line must not leave all four (grown) corners on one side.
            cx0 = x0 + ix * cell_m - eps
            cy0 = y0 + iy * cell_m - eps
            cx1, cy1 = cx0 + cell_m + 2 * eps, cy0 + cell_m + 2 * eps
            ex, ey = bx - ax, by - ay
            s = [ex * (cy - ay) - ey * (cx - ax) for cx, cy in ((cx0, cy0), (cx1, cy0), (cx0, cy1), (cx1, cy1))]
            smin = np.minimum.reduce(s)
            smax = np.maximum.reduce(s)
            keep = (smin <= 0.0) & (smax >= 0.0)
            ix, iy = ix[keep], iy[keep]
        cells.append(ix * ny + iy)
        owners.append(np.full(ix.size, k, np.int64))
    flat = np.concatenate(cells)
    own = np.concatenate(owners)
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat, minlength=nx * ny)
    start = np.zeros(nx * ny + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    items = own[order].astype(np.int64)
    start.setflags(write=False)
    items.setflags(write=False)
    return GridIndex(x0, y0, float(cell_m), nx, ny, start, items)


# ----------------------------------------------------------------------------------------------- numpy reference


def cast_reference(
    segments: np.ndarray, origins_xy: np.ndarray, angles_rad: np.ndarray, range_max_m: float
) -> np.ndarray:
    """Ranges of rays against all segments (numpy reference).

    Parameters
    ----------
    segments : (m, 4) array
    origins_xy : (n, 2) array
        One origin per row of ``angles_rad``.
    angles_rad : (n, k) array
        World-frame ray directions.
    range_max_m : float

    Returns
    -------
    (n, k) array
        Distance to the first hit, ``inf`` where there is none within ``range_max_m``. A ray parallel to a segment
        (even collinear) does not hit it; an origin lying on a segment gives 0.
    """
    o = np.asarray(origins_xy, dtype=float).reshape(-1, 2)
    ang = np.asarray(angles_rad, dtype=float).reshape(o.shape[0], -1)
    n, k = ang.shape
    out = np.full(n * k, np.inf)
    segs = np.asarray(segments, dtype=float).reshape(-1, 4)
    if segs.shape[0] == 0 or out.size == 0:
        return out.reshape(n, k)
    ox = np.repeat(o[:, 0], k)
    oy = np.repeat(o[:, 1], k)
    dx, dy = np.cos(ang).ravel(), np.sin(ang).ravel()
    ax, ay, bx, by = (segs[:, i][None, :] for i in range(4))
    ex, ey = bx - ax, by - ay
    step = max(1, _CHUNK_PAIRS // segs.shape[0])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # near-parallel rays: rejected below
        for lo in range(0, n * k, step):
            sl = slice(lo, lo + step)
            rx = ax - ox[sl, None]
            ry = ay - oy[sl, None]
            ddx, ddy = dx[sl, None], dy[sl, None]
            denom = ddx * ey - ddy * ex
            t = (rx * ey - ry * ex) / denom
            u = (rx * ddy - ry * ddx) / denom
            ok = (denom != 0.0) & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
            t = np.where(ok, t, np.inf)
            out[sl] = t.min(axis=1)
    out[out > range_max_m] = np.inf
    return out.reshape(n, k)


def _point_segment_sq(px: np.ndarray, py: np.ndarray, segs: np.ndarray) -> np.ndarray:
    ax, ay, bx, by = (segs[:, i][None, :] for i in range(4))
    ex, ey = bx - ax, by - ay
    ee = ex * ex + ey * ey
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # near-parallel rays: rejected below
        u = np.where(ee > 0.0, ((px - ax) * ex + (py - ay) * ey) / ee, 0.0)
    u = np.clip(u, 0.0, 1.0)
    qx, qy = ax + u * ex - px, ay + u * ey - py
    return qx * qx + qy * qy


def clearance_reference(segments: np.ndarray, points_xy: np.ndarray) -> np.ndarray:
    """Exact distance from each of ``(n, 2)`` points to the nearest segment (``inf`` for an empty world)."""
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    segs = np.asarray(segments, dtype=float).reshape(-1, 4)
    out = np.full(p.shape[0], np.inf)
    if segs.shape[0] == 0:
        return out
    step = max(1, _CHUNK_PAIRS // segs.shape[0])
    for lo in range(0, p.shape[0], step):
        sl = slice(lo, lo + step)
        d2 = _point_segment_sq(p[sl, 0:1], p[sl, 1:2], segs)
        out[sl] = np.sqrt(d2.min(axis=1))
    return out


def side_distance_reference(
    segments: np.ndarray, pose_xyt: np.ndarray, side_sign: np.ndarray, max_m: float
) -> np.ndarray:
    """Distance from each robot centre to the nearest segment point in its right (+1) or left (-1) half-plane.

    The half-plane is robot-frame ``y <= 0`` for ``side_sign = +1`` and ``y >= 0`` for ``-1`` (boundary included).
    Each segment is clipped to the half-plane and the distance to the clipped piece is exact. ``inf`` where nothing
    lies within ``max_m``.
    """
    pose = np.asarray(pose_xyt, dtype=float).reshape(-1, 3)
    sgn = np.broadcast_to(np.asarray(side_sign, dtype=float), (pose.shape[0],))
    segs = np.asarray(segments, dtype=float).reshape(-1, 4)
    out = np.full(pose.shape[0], np.inf)
    if segs.shape[0] == 0:
        return out
    ax, ay, bx, by = (segs[:, i][None, :] for i in range(4))
    ex, ey = bx - ax, by - ay
    ee = ex * ex + ey * ey
    step = max(1, _CHUNK_PAIRS // segs.shape[0])
    for lo in range(0, pose.shape[0], step):
        sl = slice(lo, lo + step)
        px, py, th = pose[sl, 0:1], pose[sl, 1:2], pose[sl, 2:3]
        s = sgn[sl, None]
        c, sn = np.cos(th), np.sin(th)
        ga = s * (-sn * (ax - px) + c * (ay - py))
        gb = s * (-sn * (bx - px) + c * (by - py))
        with np.errstate(divide="ignore", invalid="ignore"):
            tc = np.where(ga != gb, ga / (ga - gb), 0.0)
            u = np.where(ee > 0.0, ((px - ax) * ex + (py - ay) * ey) / ee, 0.0)
        lo_t = np.where(ga <= 0.0, 0.0, tc)
        hi_t = np.where(gb <= 0.0, 1.0, tc)
        empty = (ga > 0.0) & (gb > 0.0)
        u = np.minimum(np.maximum(u, lo_t), hi_t)
        qx, qy = ax + u * ex - px, ay + u * ey - py
        d = np.sqrt(qx * qx + qy * qy)
        d = np.where(empty, np.inf, d)
        out[sl] = d.min(axis=1)
    out[out > max_m] = np.inf
    return out


# ---------------------------------------------------------------------------------------------------- dispatch


def _numba_kernels() -> Any:
    """The compiled kernels module (imported on first use)."""
    from contourfollow.sim import _numba_kernels as nk

    return nk


def cast_fast(
    segments: np.ndarray,
    index: GridIndex,
    origins_xy: np.ndarray,
    angles_rad: np.ndarray,
    range_max_m: float,
    parallel: bool = False,
) -> np.ndarray:
    """Same as :func:`cast_reference`, by grid traversal with numba (the reference for a world without segments).

    ``parallel=True`` uses numba threads over rays (worth it for batches of many robots).
    """
    o = np.ascontiguousarray(np.asarray(origins_xy, dtype=float).reshape(-1, 2))
    ang = np.ascontiguousarray(np.asarray(angles_rad, dtype=float).reshape(o.shape[0], -1))
    nk = _numba_kernels()
    if segments.shape[0] == 0:
        return cast_reference(segments, o, ang, range_max_m)
    fn = nk.cast_grid_parallel if parallel else nk.cast_grid
    return fn(
        segments,
        index.start,
        index.items,
        index.x0_m,
        index.y0_m,
        index.cell_m,
        index.nx,
        index.ny,
        o,
        ang,
        float(range_max_m),
    )


def clearance_fast(segments: np.ndarray, index: GridIndex, points_xy: np.ndarray) -> np.ndarray:
    """Same as :func:`clearance_reference`, by a ring search over the grid (numba; the reference for a world
    without segments)."""
    p = np.ascontiguousarray(np.asarray(points_xy, dtype=float).reshape(-1, 2))
    nk = _numba_kernels()
    if segments.shape[0] == 0:
        return clearance_reference(segments, p)
    pose = np.zeros((p.shape[0], 3))
    pose[:, :2] = p
    return nk.nearest_grid(
        segments,
        index.start,
        index.items,
        index.x0_m,
        index.y0_m,
        index.cell_m,
        index.nx,
        index.ny,
        pose,
        np.zeros(p.shape[0]),
        np.inf,
    )


def side_distance_fast(
    segments: np.ndarray, index: GridIndex, pose_xyt: np.ndarray, side_sign: np.ndarray, max_m: float
) -> np.ndarray:
    """Same as :func:`side_distance_reference`, by a ring search over the grid (numba; the reference for a
    world without segments)."""
    pose = np.ascontiguousarray(np.asarray(pose_xyt, dtype=float).reshape(-1, 3))
    sgn = np.ascontiguousarray(np.broadcast_to(np.asarray(side_sign, dtype=float), (pose.shape[0],)))
    nk = _numba_kernels()
    if segments.shape[0] == 0:
        return side_distance_reference(segments, pose, sgn, max_m)
    return nk.nearest_grid(
        segments,
        index.start,
        index.items,
        index.x0_m,
        index.y0_m,
        index.cell_m,
        index.nx,
        index.ny,
        pose,
        sgn,
        float(max_m),
    )
