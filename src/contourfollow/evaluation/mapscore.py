"""The map of what a run followed, and how well it matches the true world.

:func:`map_of_run` lays a run's scans down at the robot's **odometry** poses with the project's mapper
(:func:`contourfollow.io.mapping.map_from_scans`). In the simulator the odometry starts at the true start pose, so
the odometry frame is the world frame at t = 0 and the map differs from the truth only by the odometry's drift.
On an occupancy-grid world the map is built on the true map's cells (same cell side, corners on the same lattice);
on other worlds at :class:`~contourfollow.io.mapping.MappingParams`' default cell side.

:func:`score_map` compares it with the truth (:func:`true_map`):

* the **followed walls** are the true wall cells (occupied cells with a free 4-neighbour: the surfaces a laser
  sees) whose centre lies within ``band_m`` of the robot's true path; ``walls_within_cell`` is the share of them
  with a mapped occupied cell in their 3 x 3 neighbourhood;
* a **false wall** is a mapped occupied cell with no true occupied cell in its 3 x 3 neighbourhood (anywhere on
  the map); ``false_wall_share`` is their share of the mapped occupied cells.

Examples
--------
>>> score = score_map(grid, true_map(env, grid), result.pose_true[:, :2], band_m=0.8)  # doctest: +SKIP
>>> score.walls_within_cell, score.false_walls                                         # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.io.mapping import OCCUPIED, GridMap, MappingParams, map_from_scans
from contourfollow.types import Pose2D, Scan


@dataclasses.dataclass(frozen=True, eq=False)
class TrueMap:
    """The true occupancy on a grid of cells.

    Attributes
    ----------
    occupied : (h, w) bool array
        True for obstacle cells; row 0 is the lowest y.
    resolution_m : float
        Cell side, m.
    origin_xy : (float, float)
        World position of the lower-left corner of cell (0, 0), m.
    outside_occupied : bool
        Whether the space outside the grid is an obstacle (a map world) or free (a rasterised geometric world).
    """

    occupied: np.ndarray
    resolution_m: float
    origin_xy: tuple[float, float]
    outside_occupied: bool


@dataclasses.dataclass(frozen=True)
class MapScore:
    """How a mapped grid matches the truth along the followed contour (see the module notes).

    Attributes
    ----------
    resolution_m : float
        Cell side of both grids, m.
    band_m : float
        Distance from the true path within which true walls count as followed, m.
    followed_wall_cells : int
        True wall cells within ``band_m`` of the path.
    walls_within_cell : float or None
        Share of them with a mapped occupied cell within one cell (None when there are none).
    occupied_cells : int
        Mapped occupied cells.
    false_walls : int
        Mapped occupied cells with no true occupied cell within one cell.
    false_wall_share : float or None
        ``false_walls / occupied_cells`` (None when nothing was mapped occupied).
    """

    resolution_m: float
    band_m: float
    followed_wall_cells: int
    walls_within_cell: float | None
    occupied_cells: int
    false_walls: int
    false_wall_share: float | None

    def to_metrics(self) -> dict[str, Any]:
        """The ``map_*`` keys of metrics.json (shares rounded to 4 places)."""
        return {
            "map_resolution_m": self.resolution_m,
            "map_band_m": round(self.band_m, 4),
            "map_followed_wall_cells": self.followed_wall_cells,
            "map_walls_within_cell": _rounded(self.walls_within_cell),
            "map_occupied_cells": self.occupied_cells,
            "map_false_walls": self.false_walls,
            "map_false_wall_share": _rounded(self.false_wall_share),
        }


def _rounded(share: float | None) -> float | None:
    return None if share is None else round(share, 4)


def _grid_env(env: Any) -> bool:
    """An occupancy-grid world in the world frame (not rotated)."""
    occ = getattr(env, "occupied", None)
    return isinstance(occ, np.ndarray) and occ.ndim == 2 and float(getattr(env, "origin_yaw_rad", 0.0)) == 0.0


def map_of_run(
    scans: Sequence[Scan],
    odom_poses: np.ndarray,
    laser_mount: Pose2D,
    env: Any,
    params: MappingParams | None = None,
) -> GridMap:
    """The map of a run's scans at its odometry poses.

    Parameters
    ----------
    scans : sequence of Scan
        The scans the controller saw, one per recorded step.
    odom_poses : (n, 3) array
        The odometry pose ``[x_m, y_m, theta_rad]`` of each scan.
    laser_mount : Pose2D
        Pose of the laser in the robot frame.
    env : Environment
        The run's world: on an occupancy grid the map takes its cell side and lattice (``params.resolution_m`` is
        replaced); elsewhere ``params`` as given.
    params : MappingParams, optional
        The mapper's settings (default :class:`~contourfollow.io.mapping.MappingParams`).
    """
    params = MappingParams() if params is None else params
    lattice = (0.0, 0.0)
    if _grid_env(env):
        params = dataclasses.replace(params, resolution_m=float(env.resolution_m))
        lattice = (float(env.origin_xy[0]), float(env.origin_xy[1]))
    return map_from_scans(scans, odom_poses, laser_mount, params, lattice_xy=lattice)


def true_map(env: Any, like: GridMap) -> TrueMap:
    """The true occupancy to score ``like`` against.

    An occupancy-grid world on ``like``'s cells is its own grid (the outside an obstacle, as in the simulator);
    any other world is rasterised on ``like``'s cells: a cell is occupied when its centre lies within half a cell
    of the geometry (:meth:`Environment.clearance`; a wall along the line between two cells occupies both), the
    outside free.
    """
    res = like.resolution_m
    if _grid_env(env) and math.isclose(float(env.resolution_m), res, rel_tol=1e-9):
        shift = (np.asarray(like.origin_xy) - np.asarray(env.origin_xy, dtype=float)) / res
        if np.allclose(shift, np.round(shift), atol=1e-6):
            return TrueMap(np.asarray(env.occupied, dtype=bool), res, tuple(env.origin_xy), True)
    h, w = like.shape
    jj, ii = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    centres = np.column_stack([like.origin_xy[0] + jj.ravel() * res, like.origin_xy[1] + ii.ravel() * res])
    # a wall on the line between two cells occupies both (the tolerance keeps rounding from choosing)
    occupied = np.asarray(env.clearance(centres), dtype=float).reshape(h, w) <= 0.5 * res * (1.0 + 1e-6)
    return TrueMap(occupied, res, like.origin_xy, False)


def _dilate3(mask: np.ndarray) -> np.ndarray:
    """True where a cell or one of its 8 neighbours is True."""
    p = np.pad(mask, 1)
    h, w = mask.shape
    out = np.zeros_like(mask)
    for di in range(3):
        for dj in range(3):
            out |= p[di : di + h, dj : dj + w]
    return out


def _near_path(shape: tuple[int, int], path_cells: np.ndarray, band_m: float, res: float) -> np.ndarray:
    """Cells whose centre is within ``band_m`` of the centre of a cell the path visits."""
    r = int(math.floor(band_m / res))
    di, dj = np.mgrid[-r : r + 1, -r : r + 1]
    disc = (di * di + dj * dj) * res * res <= band_m * band_m
    di, dj = di[disc], dj[disc]
    rows = (path_cells[:, 0, None] + di[None, :]).ravel()
    cols = (path_cells[:, 1, None] + dj[None, :]).ravel()
    ok = (rows >= 0) & (rows < shape[0]) & (cols >= 0) & (cols < shape[1])
    mask = np.zeros(shape, dtype=bool)
    mask[rows[ok], cols[ok]] = True
    return mask


def score_map(mapped: GridMap, truth: TrueMap, path_xy: np.ndarray, band_m: float) -> MapScore:
    """Score a mapped grid against the truth along the robot's true path (see the module notes).

    Parameters
    ----------
    mapped : GridMap
        The map (its :data:`~contourfollow.io.mapping.OCCUPIED` cells are the mapped walls).
    truth : TrueMap
        The true occupancy, with the same cell side and its cell corners on the same lattice.
    path_xy : (n, 2) array
        The robot's true positions, m, in order (non-finite rows are skipped).
    band_m : float
        True walls within this distance of the path are the followed walls, m, > 0.

    Raises
    ------
    InputError
        Different cell sides or lattices, or a band that is not a positive number.
    """
    res = float(mapped.resolution_m)
    if not math.isclose(res, truth.resolution_m, rel_tol=1e-9):
        raise InputError(f"the maps' cell sides differ: {res} m and {truth.resolution_m} m")
    if not (math.isfinite(band_m) and band_m > 0):
        raise InputError(f"band_m must be > 0; got {band_m}")
    shift = (np.asarray(mapped.origin_xy, dtype=float) - np.asarray(truth.origin_xy, dtype=float)) / res
    if not np.allclose(shift, np.round(shift), atol=1e-6):
        raise InputError(f"the maps' cells are not on one lattice (origins {mapped.origin_xy}, {truth.origin_xy})")
    dc, dr = (int(v) for v in np.round(shift))
    th, tw = truth.occupied.shape
    mh, mw = mapped.shape
    # one canvas holding both grids and a one-cell border of the truth's outside
    r0, c0 = min(0, dr) - 1, min(0, dc) - 1
    r1, c1 = max(th, dr + mh) + 1, max(tw, dc + mw) + 1
    occ_true = np.full((r1 - r0, c1 - c0), truth.outside_occupied, dtype=bool)
    occ_true[-r0 : -r0 + th, -c0 : -c0 + tw] = truth.occupied
    occ_map = np.zeros_like(occ_true)
    occ_map[dr - r0 : dr - r0 + mh, dc - c0 : dc - c0 + mw] = mapped.labels == OCCUPIED
    free = ~occ_true
    p = np.pad(free, 1)
    h, w = free.shape
    surface = occ_true & (p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:])
    xy = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if xy.shape[0] > 1:  # samples at most half a cell apart
        seg = np.hypot(*np.diff(xy, axis=0).T)
        s = np.concatenate(([0.0], np.cumsum(seg)))
        at = np.linspace(0.0, s[-1], max(2, int(math.ceil(s[-1] / (0.5 * res))) + 1))
        xy = np.column_stack([np.interp(at, s, xy[:, 0]), np.interp(at, s, xy[:, 1])])
    origin = np.asarray(truth.origin_xy, dtype=float) + np.array([c0, r0]) * res
    cells = np.unique(np.floor((xy - origin) / res).astype(np.int64)[:, ::-1], axis=0)
    followed = surface & _near_path((h, w), cells, band_m, res)
    n_followed = int(np.count_nonzero(followed))
    within = int(np.count_nonzero(followed & _dilate3(occ_map)))
    n_occ = int(np.count_nonzero(occ_map))
    false = int(np.count_nonzero(occ_map & ~_dilate3(occ_true)))
    return MapScore(
        resolution_m=res,
        band_m=float(band_m),
        followed_wall_cells=n_followed,
        walls_within_cell=within / n_followed if n_followed else None,
        occupied_cells=n_occ,
        false_walls=false,
        false_wall_share=false / n_occ if n_occ else None,
    )


#: the followed walls are the true walls within this many desired distances of the true path
BAND_PER_D_DES = 2.0


def map_and_score(
    scans: Sequence[Scan],
    odom_poses: np.ndarray,
    laser_mount: Pose2D,
    env: Any,
    path_xy: np.ndarray,
    d_des_m: float,
    params: MappingParams | None = None,
) -> tuple[GridMap, MapScore]:
    """:func:`map_of_run`, scored by :func:`score_map` against :func:`true_map` with the followed walls those
    within :data:`BAND_PER_D_DES` times ``d_des_m`` (m) of ``path_xy`` (the true path, m)."""
    grid = map_of_run(scans, odom_poses, laser_mount, env, params)
    return grid, score_map(grid, true_map(env, grid), path_xy, BAND_PER_D_DES * float(d_des_m))


def odom_drift_m(odom_poses: np.ndarray, true_poses: np.ndarray) -> dict[str, float | None]:
    """How far the odometry drifted from the truth (what misplaces the map's walls): ``{max, final}``, the
    largest and the last distance between the odometry and the true position, m (None without poses)."""
    odom = np.asarray(odom_poses, dtype=float).reshape(-1, 3)[:, :2]
    true = np.asarray(true_poses, dtype=float).reshape(-1, 3)[: odom.shape[0], :2]
    d = np.hypot(*(odom[: true.shape[0]] - true).T)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return {"max": None, "final": None}
    return {"max": round(float(d.max()), 4), "final": round(float(d[-1]), 4)}
