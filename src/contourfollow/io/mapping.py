"""Occupancy-grid maps from laser scans taken at known poses (a SLAM-corrected log), as ROS map_server files.

The map is a *counting* model: every beam walks the cells it crosses from the laser to its end (an exact cell walk,
:func:`ray_cells`); each cell it passes through gets a **miss**, and the cell of a return within ``max_range_m``
gets a **hit**. A return farther than ``max_range_m`` marks free space only, up to ``max_range_m`` (or the scan's
own ``range_max_m`` when that is shorter); a reading with no return at all (``inf``, or at the scan's
``range_max_m``) clears only ``no_return_m`` of free space (:class:`MappingParams`). ``NaN`` readings and readings
below the scan's ``range_min_m`` are skipped. A cell seen at least ``min_visits`` times is occupied when
``hits / (hits + misses) >= occupied_ratio``, free when the ratio is below ``free_ratio``, unknown otherwise; a cell
never seen is unknown. Moving people leave a few hits that later beams through the same cells outvote.

:func:`map_pgm` and :func:`map_yaml` give the ROS ``map_server`` files (trinary: free 254, occupied 0, unknown 205,
``occupied_thresh 0.65``, ``free_thresh 0.196``, as ``map_saver`` writes them), which
:func:`contourfollow.sim.grid.load_map` reads back; the simulator treats unknown like occupied.

Examples
--------
>>> from contourfollow.io.carmen import read_carmen                      # doctest: +SKIP
>>> m = map_from_recording(read_carmen("intel-corrected.log.gz"))         # doctest: +SKIP
>>> m.shape, m.counts()                                                  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from contourfollow.controller.geometry import compose
from contourfollow.controller.params import _check, _positive, _typed
from contourfollow.errors import InputError
from contourfollow.io.files import atomic_path
from contourfollow.types import Pose2D, Scan

if TYPE_CHECKING:
    from contourfollow.io.recording import Recording

FREE, OCCUPIED, UNKNOWN = 0, 1, 2
#: Grey values that ``map_saver`` writes (trinary), by label.
PGM_VALUES = {FREE: 254, OCCUPIED: 0, UNKNOWN: 205}
_MAX_CELLS = 100_000_000
_CHUNK_CELLS = 2_000_000  # cell visits walked per numpy batch


@dataclass(frozen=True)
class MappingParams:
    """How scans become an occupancy grid.

    Parameters
    ----------
    resolution_m : float
        Cell side, m, in (0, 10].
    max_range_m : float
        Returns farther than this mark free space only (up to this range), m, > 0. Long beams carry the angular
        error of the pose the farthest.
    no_return_m : float
        Free space a beam with no return clears, m, >= 0 (at most ``max_range_m``). A laser reports no return for
        open space but also for glass, black or shiny surfaces and at grazing incidence, often with a wall a few
        metres away: cleared to ``max_range_m`` such beams cut through the walls behind them (on the Intel log, 2.5 %
        of the readings, they carved fans of "free" space outside the building). Default 3 m (Cartographer's 2D
        configurations set the same thing, ``missing_data_ray_length``, to 1-5 m); 0 ignores such beams.
    occupied_ratio : float
        A seen cell is occupied when hits / visits >= this, in (0, 1].
    free_ratio : float
        A seen cell is free when hits / visits < this, in [0, occupied_ratio]; between the two it is unknown.
    min_visits : int
        Cells crossed or hit fewer times stay unknown, >= 1.
    margin_m : float
        Unknown border added around everything the scans saw, m, >= 0.
    """

    resolution_m: float = 0.05
    max_range_m: float = 20.0
    no_return_m: float = 3.0
    occupied_ratio: float = 0.25
    free_ratio: float = 0.25
    min_visits: int = 1
    margin_m: float = 0.5

    def __post_init__(self) -> None:
        _typed(self)
        _positive(self, "resolution_m", "max_range_m")
        _check(self, "resolution_m", self.resolution_m <= 10.0, "in (0, 10]")
        _check(self, "occupied_ratio", 0.0 < self.occupied_ratio <= 1.0, "in (0, 1]")
        _check(
            self,
            "free_ratio",
            0.0 <= self.free_ratio <= self.occupied_ratio,
            f"in [0, occupied_ratio = {self.occupied_ratio}]",
        )
        _check(self, "min_visits", self.min_visits >= 1, ">= 1")
        _check(self, "no_return_m", math.isfinite(self.no_return_m) and self.no_return_m >= 0.0, ">= 0")
        _check(self, "margin_m", math.isfinite(self.margin_m) and self.margin_m >= 0.0, ">= 0")


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid built from scans: per-cell hit and miss counts and the labels they give.

    Attributes
    ----------
    hits, misses : (h, w) int arrays
        Counts per cell; **row 0 is the lowest y** (as :class:`contourfollow.sim.grid.OccupancyGrid`).
    labels : (h, w) uint8 array
        :data:`FREE`, :data:`OCCUPIED` or :data:`UNKNOWN`.
    resolution_m : float
        Cell side, m.
    origin_xy : (float, float)
        World position of the lower-left corner of cell (0, 0), m.
    scans_used, scans_skipped : int
        Scans that went into the map, and scans without a finite pose.
    """

    hits: np.ndarray
    misses: np.ndarray
    labels: np.ndarray
    resolution_m: float
    origin_xy: tuple[float, float]
    scans_used: int
    scans_skipped: int

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, columns)``."""
        return self.labels.shape

    def counts(self) -> dict[str, int]:
        """Number of free, occupied and unknown cells."""
        return {
            name: int(np.count_nonzero(self.labels == code))
            for name, code in (("free", FREE), ("occupied", OCCUPIED), ("unknown", UNKNOWN))
        }


def ray_cells(start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every cell each segment crosses, in order from its start: an exact cell walk, vectorised over segments.

    Parameters
    ----------
    start, end : (n, 2) arrays
        Segment ends in cell units (cell ``(i, j)`` covers ``x in [j, j + 1)``, ``y in [i, i + 1)``).

    Returns
    -------
    ray, row, col : 1-D int arrays
        For each crossed cell, the segment it belongs to and the cell; sorted by segment, then along it. A cell
        that a segment only touches at a corner or an edge is not crossed.

    Examples
    --------
    >>> ray, row, col = ray_cells(np.array([[0.5, 0.5]]), np.array([[2.5, 1.5]]))
    >>> list(zip(row.tolist(), col.tolist()))
    [(0, 0), (0, 1), (1, 1), (1, 2)]
    """
    p0 = np.asarray(start, dtype=float).reshape(-1, 2)
    d = np.asarray(end, dtype=float).reshape(-1, 2) - p0
    n = p0.shape[0]
    ids, ts = [np.arange(n), np.arange(n)], [np.zeros(n), np.ones(n)]
    for axis in (0, 1):
        c0 = np.floor(p0[:, axis])
        c1 = np.floor(p0[:, axis] + d[:, axis])
        k = np.abs(c1 - c0).astype(np.int64)
        ray = np.repeat(np.arange(n), k)
        j = np.arange(ray.size) - np.repeat(np.cumsum(k) - k, k)  # 0..k-1 within each segment
        step = np.sign(d[ray, axis])
        line = c0[ray] + (step > 0) + step * j  # the grid line crossed
        ids.append(ray)
        ts.append((line - p0[ray, axis]) / d[ray, axis])
    ray_all, t_all = np.concatenate(ids), np.concatenate(ts)
    order = np.lexsort((t_all, ray_all))
    ray_all, t_all = ray_all[order], t_all[order]
    seg = (ray_all[1:] == ray_all[:-1]) & (t_all[1:] > t_all[:-1])
    ray = ray_all[:-1][seg]
    mid = 0.5 * (t_all[:-1][seg] + t_all[1:][seg])
    col = np.floor(p0[ray, 0] + mid * d[ray, 0]).astype(np.int64)
    row = np.floor(p0[ray, 1] + mid * d[ray, 1]).astype(np.int64)
    return ray, row, col


def ray_cells_reference(start: tuple[float, float], end: tuple[float, float]) -> list[tuple[int, int]]:
    """Cells ``(row, col)`` one segment crosses, by a plain step-by-step cell walk (the reference of
    :func:`ray_cells`; same cell units)."""
    x, y = start
    dx, dy = end[0] - x, end[1] - y
    col, row = math.floor(x), math.floor(y)
    last = (math.floor(end[1]), math.floor(end[0]))
    step_x, step_y = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
    t_x = ((col + (dx > 0)) - x) / dx if dx != 0 else math.inf
    t_y = ((row + (dy > 0)) - y) / dy if dy != 0 else math.inf
    dt_x = abs(1.0 / dx) if dx != 0 else math.inf
    dt_y = abs(1.0 / dy) if dy != 0 else math.inf
    cells = [(row, col)]
    while (row, col) != last and min(t_x, t_y) < 1.0:
        if t_x < t_y:
            col, t_x = col + step_x, t_x + dt_x
        else:
            row, t_y = row + step_y, t_y + dt_y
        cells.append((row, col))
    return cells


def _beams(scan: Scan, laser: Pose2D, params: MappingParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World start (2,), end points (k, 2) and hit flags (k,) of the usable beams of one scan."""
    r = np.asarray(scan.ranges_m, dtype=float)
    has_max = scan.range_max_m > 0.0
    reach = min(params.max_range_m, scan.range_max_m) if has_max else params.max_range_m
    with np.errstate(invalid="ignore"):
        no_return = np.isposinf(r) | (has_max & (r >= scan.range_max_m))
        usable = ~np.isnan(r) & (r >= scan.range_min_m) & (r > 0.0) & (~no_return | (params.no_return_m > 0.0))
        hit = usable & (r <= reach) & ~no_return
    length = np.where(hit, r, np.where(no_return, min(params.no_return_m, reach), reach))[usable]
    ang = laser.theta_rad + scan.angles_rad()[usable]
    ends = np.column_stack([laser.x_m + length * np.cos(ang), laser.y_m + length * np.sin(ang)])
    return np.array([laser.x_m, laser.y_m]), ends, hit[usable]


def map_from_scans(
    scans: Sequence[Scan],
    poses: np.ndarray,
    laser_mount: Pose2D = Pose2D(0.0, 0.0, 0.0),
    params: MappingParams | None = None,
    progress: Callable[[float], None] | None = None,
    lattice_xy: tuple[float, float] = (0.0, 0.0),
) -> GridMap:
    """Build a :class:`GridMap` from scans taken at known robot poses.

    Parameters
    ----------
    scans : sequence of Scan
        The scans.
    poses : (n, 3) array
        Robot pose ``[x_m, y_m, theta_rad]`` at each scan; scans whose pose is not finite are skipped.
    laser_mount : Pose2D
        Pose of the laser in the robot frame.
    params : MappingParams, optional
        Resolution, range and thresholds (defaults: :class:`MappingParams`).
    progress : callable, optional
        Called with the fraction of scans done (0..1).
    lattice_xy : (float, float)
        A point the cell corners fall on, m: the grid's origin is this point plus whole cells (to lay the map on
        another map's cells, pass that map's origin). Default ``(0, 0)``: the origin is a multiple of the cell side.

    Raises
    ------
    InputError
        No scans, poses of the wrong shape, no scan with a finite pose and a usable beam, or a map too large.
    """
    params = MappingParams() if params is None else params
    if not isinstance(params, MappingParams):
        raise InputError(f"params must be a MappingParams; got {type(params).__name__}")
    poses = np.asarray(poses, dtype=float)
    if len(scans) == 0:
        raise InputError("no scans to build a map from")
    if poses.shape != (len(scans), 3):
        raise InputError(f"poses must have shape ({len(scans)}, 3); got {poses.shape}")
    good = np.all(np.isfinite(poses), axis=1)
    beams = [
        _beams(s, compose(Pose2D(*p), laser_mount), params) for s, p, ok in zip(scans, poses, good, strict=False) if ok
    ]
    beams = [b for b in beams if b[1].shape[0]]
    if not beams:
        raise InputError(f"none of the {len(scans)} scans has a finite pose and a usable beam")
    res = params.resolution_m
    pts = np.concatenate([np.vstack([b[0][None, :], b[1]]) for b in beams])
    anchor = np.asarray(lattice_xy, dtype=float).reshape(2)
    if not np.all(np.isfinite(anchor)):
        raise InputError(f"lattice_xy must be two finite numbers; got {tuple(lattice_xy)}")
    anchor = anchor - np.floor(anchor / res) * res  # the same lattice, the corner nearest (0, 0)
    # the anchor plus whole cells, printed short
    lo = np.round(anchor + np.floor((pts.min(axis=0) - params.margin_m - anchor) / res) * res, 9)
    w, h = (int(v) for v in np.ceil((pts.max(axis=0) + params.margin_m - lo) / res) + 1)
    if w * h > _MAX_CELLS:
        raise InputError(
            f"the map would be {w} x {h} cells (more than {_MAX_CELLS:.0e}); "
            f"raise resolution_m (got {res}) or lower max_range_m (got {params.max_range_m})"
        )
    hits: np.ndarray = np.zeros(h * w, dtype=np.int64)
    misses: np.ndarray = np.zeros(h * w, dtype=np.int64)
    batch: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    pending = 0.0
    for i, b in enumerate(beams):
        batch.append(b)
        pending += float(np.abs(b[1] - b[0]).sum()) / res
        if pending >= _CHUNK_CELLS or i == len(beams) - 1:
            _accumulate(batch, lo, res, w, hits, misses)
            batch, pending = [], 0.0
            if progress is not None:
                progress((i + 1) / len(beams))
    hits, misses = hits.reshape(h, w), misses.reshape(h, w)
    return GridMap(
        hits,
        misses,
        classify(hits, misses, params),
        res,
        (float(lo[0]), float(lo[1])),
        len(beams),
        int(np.count_nonzero(~good)),
    )


def _accumulate(
    batch: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
    lo: np.ndarray,
    res: float,
    w: int,
    hits: np.ndarray,
    misses: np.ndarray,
) -> None:
    """Add the hits and misses of a batch of scans to the flat count arrays (in place)."""
    ends = np.concatenate([b[1] for b in batch])
    starts = np.concatenate([np.broadcast_to(b[0], b[1].shape) for b in batch])
    is_hit = np.concatenate([b[2] for b in batch])
    s, e = (starts - lo) / res, (ends - lo) / res
    ray, row, col = ray_cells(s, e)
    flat = row * w + col
    end_flat = np.floor(e[:, 1]).astype(np.int64) * w + np.floor(e[:, 0]).astype(np.int64)
    passed = ~(is_hit[ray] & (flat == end_flat[ray]))  # a hit ray's end cell is a hit, not a miss
    misses += np.bincount(flat[passed], minlength=misses.size)
    hits += np.bincount(end_flat[is_hit], minlength=hits.size)


def classify(hits: np.ndarray, misses: np.ndarray, params: MappingParams) -> np.ndarray:
    """Labels (:data:`FREE`, :data:`OCCUPIED`, :data:`UNKNOWN`) from hit and miss counts (see the module notes)."""
    visits = hits + misses
    seen = visits >= params.min_visits
    ratio = np.divide(hits, visits, out=np.zeros(visits.shape), where=visits > 0)
    labels = np.full(visits.shape, UNKNOWN, dtype=np.uint8)
    labels[seen & (ratio < params.free_ratio)] = FREE
    labels[seen & (ratio >= params.occupied_ratio)] = OCCUPIED
    return labels


def map_from_recording(
    recording: Recording, params: MappingParams | None = None, progress: Callable[[float], None] | None = None
) -> GridMap:
    """:func:`map_from_scans` of a :class:`contourfollow.io.recording.Recording` (its scans, poses and mount)."""
    return map_from_scans(recording.scans, recording.poses, recording.laser_mount, params, progress)


def map_pgm(grid: GridMap) -> bytes:
    """The map as a binary PGM (P5), image row 0 at the top (largest y), ``map_saver``'s trinary grey values."""
    lut = np.zeros(3, dtype=np.uint8)
    for code, value in PGM_VALUES.items():
        lut[code] = value
    image = lut[grid.labels[::-1]]
    h, w = image.shape
    return f"P5\n{w} {h}\n255\n".encode() + image.tobytes()


def map_yaml(grid: GridMap, image_name: str) -> str:
    """The map_server YAML that goes with :func:`map_pgm` written as ``image_name`` (beside the YAML)."""
    ox, oy = grid.origin_xy
    return (
        f"image: {image_name}\nresolution: {grid.resolution_m!r}\norigin: [{ox!r}, {oy!r}, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n"
    )


def write_map(grid: GridMap, directory: str | Path, name: str) -> tuple[Path, Path]:
    """Write ``directory/<name>.pgm`` (:func:`map_pgm`) and then ``directory/<name>.yaml`` (:func:`map_yaml`),
    each atomically, so that a YAML never names a missing or half-written image; returns the YAML and PGM paths.

    Examples
    --------
    >>> write_map(map_from_recording(recording), "out", "intel")  # doctest: +SKIP
    (PosixPath('out/intel.yaml'), PosixPath('out/intel.pgm'))
    """
    image, meta = Path(directory) / f"{name}.pgm", Path(directory) / f"{name}.yaml"
    with atomic_path(image) as tmp:
        tmp.write_bytes(map_pgm(grid))
    with atomic_path(meta) as tmp:
        tmp.write_text(map_yaml(grid, image.name))
    return meta, image
