"""Worlds made of line segments: shapes, the :class:`SegmentWorld` with its spatial index, and YAML building.

Shapes (:class:`Segment`, :class:`Polyline`, :class:`Polygon`, :class:`Circle`, :class:`Arc`) are turned into
segments; circles and arcs become inscribed chords whose sagitta is at most ``chord_tol_m`` (default 2 mm). A
closed shape marked ``solid`` also makes its inside occupied for :meth:`SegmentWorld.is_free` (walls of a room are
not solid; a pillar is).

Examples
--------
>>> w = build_world([Segment((2.0, -1.0), (2.0, 1.0))])
>>> float(w.cast(np.zeros((1, 2)), np.zeros((1, 1)), 8.0)[0, 0])
2.0
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from contourfollow.errors import InputError
from contourfollow.io.inputs import check_keys, did_you_mean
from contourfollow.sim import raycast
from contourfollow.sim.raycast import GridIndex

DEFAULT_CHORD_TOL_M = 0.002


def _pt(value: Any, what: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a point [x_m, y_m]; got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"{what} must be finite; got {value!r}")
    return x, y


def _pts(values: Any, what: str, least: int) -> tuple[tuple[float, float], ...]:
    if isinstance(values, np.ndarray):
        values = values.tolist()
    if not isinstance(values, Sequence) or isinstance(values, str) or len(values) < least:
        raise InputError(f"{what} must be a list of at least {least} points [x_m, y_m]; got {values!r}")
    return tuple(_pt(v, f"{what}[{i}]") for i, v in enumerate(values))


def _chain(points: Sequence[tuple[float, float]], closed: bool) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    q = np.roll(p, -1, axis=0) if closed else p[1:]
    a = p if closed else p[:-1]
    return np.column_stack((a, q))


def _arc_points(cx: float, cy: float, r: float, a0: float, a1: float, tol: float) -> np.ndarray:
    """Vertices on a circle from angle a0 to a1 (rad) with chord sagitta <= tol."""
    span = a1 - a0
    step = 2.0 * math.acos(max(-1.0, 1.0 - tol / r)) if tol < r else math.pi
    n = max(1, math.ceil(abs(span) / max(step, 1e-9)))
    a = a0 + span * np.arange(n + 1) / n
    return np.column_stack((cx + r * np.cos(a), cy + r * np.sin(a)))


@dataclass(frozen=True)
class Segment:
    """A line segment from ``p0`` to ``p1`` (metres)."""

    p0: tuple[float, float]
    p1: tuple[float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "p0", _pt(self.p0, "p0 of Segment"))
        object.__setattr__(self, "p1", _pt(self.p1, "p1 of Segment"))

    solid = False

    def to_segments(self, chord_tol_m: float = DEFAULT_CHORD_TOL_M) -> np.ndarray:
        """``(1, 4)`` array."""
        return np.array([[*self.p0, *self.p1]], dtype=float)


@dataclass(frozen=True)
class Polyline:
    """An open (or, with ``closed=True``, closed) chain of segments through ``points``."""

    points: tuple[tuple[float, float], ...]
    closed: bool = False
    solid: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", _pts(self.points, "points of Polyline", 2))
        if self.solid and not self.closed:
            raise InputError("solid of Polyline must be False for an open polyline; got True")

    def to_segments(self, chord_tol_m: float = DEFAULT_CHORD_TOL_M) -> np.ndarray:
        """``(m, 4)`` array, one row per edge."""
        return _chain(self.points, self.closed)


@dataclass(frozen=True)
class Polygon:
    """A closed polygon through ``points`` (the last edge joins the last point to the first)."""

    points: tuple[tuple[float, float], ...]
    solid: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", _pts(self.points, "points of Polygon", 3))

    def to_segments(self, chord_tol_m: float = DEFAULT_CHORD_TOL_M) -> np.ndarray:
        """``(m, 4)`` array, one row per edge."""
        return _chain(self.points, True)

    def loop(self, chord_tol_m: float = DEFAULT_CHORD_TOL_M) -> np.ndarray:
        """Vertices ``(m, 2)`` of the boundary."""
        return np.asarray(self.points, dtype=float)


@dataclass(frozen=True)
class Circle:
    """A circle of ``radius_m`` about ``center``, discretised into an inscribed polygon."""

    center: tuple[float, float]
    radius_m: float
    solid: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pt(self.center, "center of Circle"))
        if not (isinstance(self.radius_m, (int, float)) and math.isfinite(self.radius_m) and self.radius_m > 0):
            raise InputError(f"radius_m of Circle must be > 0; got {self.radius_m!r}")

    def loop(self, chord_tol_m: float = DEFAULT_CHORD_TOL_M) -> np.ndarray:
        """Vertices ``(m, 2)`` of the inscribed polygon (at least 8)."""
        p = _arc_points(*self.center, float(self.radius_m), 0.0, 2.0 * math.pi, chord_tol_m)[:-1]
        if p.shape[0] < 8:
            a = np.arange(8) * (2.0 * math.pi / 8)
            p = np.column_stack(
                (self.center[0] + self.radius_m * np.cos(a), self.center[1] + self.radius_m * np.sin(a))
            )
        return p

    def to_segments(self, chord_tol_m: float = DEFAULT_CHORD_TOL_M) -> np.ndarray:
        """``(m, 4)`` chords."""
        return _chain([tuple(v) for v in self.loop(chord_tol_m)], True)


@dataclass(frozen=True)
class Arc:
    """A circular arc about ``center`` going counter-clockwise from ``start_rad`` to ``end_rad`` (> start_rad)."""

    center: tuple[float, float]
    radius_m: float
    start_rad: float
    end_rad: float

    solid = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pt(self.center, "center of Arc"))
        if not (isinstance(self.radius_m, (int, float)) and math.isfinite(self.radius_m) and self.radius_m > 0):
            raise InputError(f"radius_m of Arc must be > 0; got {self.radius_m!r}")
        span = self.end_rad - self.start_rad
        if not (math.isfinite(span) and 0.0 < span <= 2.0 * math.pi + 1e-12):
            raise InputError(f"end_rad of Arc must be in (start_rad, start_rad + 2 pi]; got {self.end_rad!r}")

    def to_segments(self, chord_tol_m: float = DEFAULT_CHORD_TOL_M) -> np.ndarray:
        """``(m, 4)`` chords."""
        p = _arc_points(*self.center, float(self.radius_m), float(self.start_rad), float(self.end_rad), chord_tol_m)
        return _chain([tuple(v) for v in p], False)


Shape = Segment | Polyline | Polygon | Circle | Arc


def rectangle(center: Sequence[float], size: Sequence[float], yaw_rad: float = 0.0, solid: bool = False) -> Polygon:
    """A rectangle ``size = (width_m, height_m)`` centred on ``center``, rotated by ``yaw_rad``, as a
    :class:`Polygon`."""
    cx, cy = _pt(center, "center of rectangle")
    w, h = _pt(size, "size of rectangle")
    if w <= 0 or h <= 0:
        raise InputError(f"size of rectangle must be > 0; got {list(size)!r}")
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    corners = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
    return Polygon(tuple((cx + c * x - s * y, cy + s * x + c * y) for x, y in corners), solid=solid)


@dataclass(frozen=True, eq=False)
class SegmentWorld:
    """A world of line segments with a uniform-grid index (built once, on construction).

    Implements :class:`~contourfollow.sim.environment.Environment`.

    Parameters
    ----------
    segments : (n, 4) array
        ``[x0, y0, x1, y1]`` rows, metres.
    obstacle_id : (n,) int array, optional
        Which shape each segment came from (default: all 0).
    solid_loops : tuple of (m, 2) arrays
        Closed boundaries whose inside counts as occupied in :meth:`is_free`.
    cell_m : float, optional
        Grid cell size (default chosen from the segment density).
    name : str
    glass : (n,) bool array, optional
        Segments the laser sees through (glass); they still count for collisions and clearance.
    """

    segments: np.ndarray
    obstacle_id: np.ndarray | None = None
    solid_loops: tuple[np.ndarray, ...] = ()
    cell_m: float | None = None
    name: str = "world"
    glass: np.ndarray | None = None
    index: GridIndex = field(init=False, repr=False)

    def __post_init__(self) -> None:
        segs = np.array(self.segments, dtype=float).reshape(-1, 4)
        if not np.all(np.isfinite(segs)):
            raise InputError("segments of SegmentWorld must be finite; got non-finite coordinates")
        ids = np.zeros(segs.shape[0], np.int64) if self.obstacle_id is None else np.array(self.obstacle_id, np.int64)
        if ids.shape != (segs.shape[0],):
            raise InputError(f"obstacle_id of SegmentWorld must have shape ({segs.shape[0]},); got {ids.shape}")
        if self.cell_m is not None and not (math.isfinite(self.cell_m) and self.cell_m > 0):
            raise InputError(f"cell_m of SegmentWorld must be > 0; got {self.cell_m!r}")
        if self.glass is not None:
            glass = np.array(self.glass, bool).reshape(-1)
            if glass.shape != (segs.shape[0],):
                raise InputError(f"glass of SegmentWorld must have shape ({segs.shape[0]},); got {glass.shape}")
            glass.setflags(write=False)
            object.__setattr__(self, "glass", glass)
        segs = np.ascontiguousarray(segs)
        segs.setflags(write=False)
        ids.setflags(write=False)
        object.__setattr__(self, "segments", segs)
        object.__setattr__(self, "obstacle_id", ids)
        object.__setattr__(
            self, "solid_loops", tuple(np.asarray(p, dtype=float).reshape(-1, 2) for p in self.solid_loops)
        )
        object.__setattr__(self, "index", raycast.build_grid_index(segs, self.cell_m))

    @property
    def n_segments(self) -> int:
        """Number of segments."""
        return int(self.segments.shape[0])

    def cast(
        self, origins_xy: np.ndarray, angles_rad: np.ndarray, range_max_m: float, parallel: bool = False
    ) -> np.ndarray:
        """Ranges ``(n, k)`` of rays from ``origins_xy (n, 2)`` at world angles ``angles_rad (n, k)``; ``inf``: no
        hit."""
        return raycast.cast_fast(self.segments, self.index, origins_xy, angles_rad, range_max_m, parallel)

    def clearance(self, points_xy: np.ndarray) -> np.ndarray:
        """Exact distance ``(n,)`` from each point to the nearest segment (``inf`` in an empty world)."""
        return raycast.clearance_fast(self.segments, self.index, points_xy)

    def side_distance(self, pose_xyt: np.ndarray, side_sign: np.ndarray, max_m: float) -> np.ndarray:
        """Distance from the robot centre to the nearest geometry on its right (+1) or left (-1); ``inf`` beyond
        max_m."""
        return raycast.side_distance_fast(self.segments, self.index, pose_xyt, side_sign, max_m)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of all segments (zeros for an empty world)."""
        if self.n_segments == 0:
            return (0.0, 0.0, 0.0, 0.0)
        s = self.segments
        xs, ys = np.concatenate((s[:, 0], s[:, 2])), np.concatenate((s[:, 1], s[:, 3]))
        return (float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max()))

    def is_free(self, points_xy: np.ndarray, radius_m: float) -> np.ndarray:
        """True where a disc of ``radius_m`` at the point touches no segment and lies outside every solid shape."""
        p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        free = self.clearance(p) >= radius_m
        for loop in self.solid_loops:
            free &= ~_inside(p, loop)
        return free


def _inside(p: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test of ``(n, 2)`` points against a closed ``(m, 2)`` loop."""
    ax, ay = loop[:, 0][None, :], loop[:, 1][None, :]
    bx, by = np.roll(loop[:, 0], -1)[None, :], np.roll(loop[:, 1], -1)[None, :]
    px, py = p[:, 0:1], p[:, 1:2]
    crosses = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = ax + (py - ay) * (bx - ax) / (by - ay)
    return (np.sum(crosses & (px < xint), axis=1) % 2) == 1


def build_world(
    shapes: Iterable[Shape],
    chord_tol_m: float = DEFAULT_CHORD_TOL_M,
    cell_m: float | None = None,
    name: str = "world",
    glass_shapes: Iterable[int] = (),
) -> SegmentWorld:
    """Turn shapes into a :class:`SegmentWorld`; ``obstacle_id`` is the index of each segment's shape.

    The segments of the shapes whose indices are in ``glass_shapes`` are glass (seen through by the laser).
    """
    if not (math.isfinite(chord_tol_m) and chord_tol_m > 0):
        raise InputError(f"chord_tol_m of build_world must be > 0; got {chord_tol_m!r}")
    parts, ids, solids = [], [], []
    for i, shp in enumerate(shapes):
        if not isinstance(shp, (Segment, Polyline, Polygon, Circle, Arc)):
            raise InputError(
                f"shapes[{i}] of build_world must be a Segment, Polyline, Polygon, Circle or Arc; "
                f"got {type(shp).__name__}"
            )
        s = shp.to_segments(chord_tol_m)
        parts.append(s)
        ids.append(np.full(s.shape[0], i, np.int64))
        if shp.solid:
            pts = shp.loop(chord_tol_m) if hasattr(shp, "loop") else cast(Any, shp).points
            solids.append(np.asarray(pts, dtype=float))
    segs = np.concatenate(parts) if parts else np.zeros((0, 4))
    oid = np.concatenate(ids) if ids else np.zeros(0, np.int64)
    glass_ids = sorted(set(glass_shapes))
    glass = np.isin(oid, glass_ids) if glass_ids else None
    return SegmentWorld(segs, oid, tuple(solids), cell_m, name, glass)


_OBSTACLE_KEYS: dict[str, tuple[set[str], set[str]]] = {  # type -> (required, optional)
    "segment": ({"points"}, set()),
    "polyline": ({"points"}, {"closed", "solid"}),
    "polygon": ({"points"}, {"solid"}),
    "circle": ({"center", "radius"}, {"solid"}),
    "arc": ({"center", "radius", "start_deg", "end_deg"}, set()),
    "rectangle": ({"center", "size"}, {"yaw_deg", "solid"}),
}
_TOP_KEYS = ("obstacles", "name", "description", "chord_tolerance_m", "cell_m")


def _num(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{what} must be a finite number; got {value!r}")
    return float(value)


def _flag(value: Any, what: str) -> bool:
    if not isinstance(value, bool):
        raise InputError(f"{what} must be true or false; got {value!r}")
    return value


def shape_from_dict(item: Mapping[str, Any], where: str) -> Shape:
    """One obstacle mapping (``{"type": "circle", "center": [x, y], "radius": r}`` ...) -> a shape."""
    if not isinstance(item, Mapping):
        raise InputError(f"{where} must be a mapping; got {type(item).__name__}")
    if "type" not in item:
        raise InputError(f"{where} needs a 'type' ({', '.join(_OBSTACLE_KEYS)})")
    kind = item["type"]
    if kind not in _OBSTACLE_KEYS:
        raise InputError(f"unknown obstacle type {kind!r} in {where}{did_you_mean(kind, _OBSTACLE_KEYS)}")
    required, optional = _OBSTACLE_KEYS[kind]
    for key in item:
        if key != "type" and key not in required | optional:
            known = sorted(required | optional | {"type", "glass"})
            raise InputError(f"unknown key {key!r} in {where} ({kind}){did_you_mean(key, known)}")
    missing = sorted(required - set(item))
    if missing:
        raise InputError(f"{where} ({kind}) is missing {', '.join(repr(m) for m in missing)}")
    solid = _flag(item.get("solid", False), f"{where}.solid")
    if kind == "segment":
        pts = _pts(item["points"], f"{where}.points", 2)
        if len(pts) != 2:
            raise InputError(f"{where}.points must hold exactly 2 points for a segment; got {len(pts)}")
        return Segment(pts[0], pts[1])
    if kind == "polyline":
        return Polyline(
            _pts(item["points"], f"{where}.points", 2), _flag(item.get("closed", False), f"{where}.closed"), solid
        )
    if kind == "polygon":
        return Polygon(_pts(item["points"], f"{where}.points", 3), solid)
    if kind == "circle":
        return Circle(_pt(item["center"], f"{where}.center"), _num(item["radius"], f"{where}.radius"), solid)
    if kind == "arc":
        a0 = _num(item["start_deg"], f"{where}.start_deg")
        a1 = _num(item["end_deg"], f"{where}.end_deg")
        if not 0.0 < a1 - a0 <= 360.0:
            raise InputError(f"{where}.end_deg must be in (start_deg, start_deg + 360]; got {a1!r}")
        return Arc(
            _pt(item["center"], f"{where}.center"),
            _num(item["radius"], f"{where}.radius"),
            math.radians(a0),
            math.radians(a1),
        )
    yaw = math.radians(_num(item.get("yaw_deg", 0.0), f"{where}.yaw_deg"))
    return rectangle(_pt(item["center"], f"{where}.center"), _pt(item["size"], f"{where}.size"), yaw, solid)


def world_from_dict(data: Mapping[str, Any], source: str = "world") -> SegmentWorld:
    """Build a :class:`SegmentWorld` from a mapping (as read from YAML).

    Keys: ``obstacles`` (list of obstacle mappings, see :func:`shape_from_dict`; each may also say ``glass: true``:
    the laser sees through it), optional ``name``, ``description``, ``chord_tolerance_m`` and ``cell_m``. Unknown
    keys and types raise
    :class:`~contourfollow.errors.InputError` naming ``source`` and the key, with a suggestion.

    Examples
    --------
    >>> w = world_from_dict({"obstacles": [{"type": "circle", "center": [0, 0], "radius": 1.0}]}, "demo.yaml")
    >>> round(float(w.clearance(np.zeros((1, 2)))[0]), 3)
    0.998
    """
    if not isinstance(data, Mapping):
        raise InputError(f"{source} must be a mapping; got {type(data).__name__}")
    check_keys(data, _TOP_KEYS, source)
    obstacles = data.get("obstacles", [])
    if not isinstance(obstacles, Sequence) or isinstance(obstacles, str):
        raise InputError(f"obstacles in {source} must be a list; got {type(obstacles).__name__}")
    shapes, glass = [], []
    for i, o in enumerate(obstacles):
        where = f"{source}: obstacles[{i}]"
        if isinstance(o, Mapping) and "glass" in o:
            if _flag(o["glass"], f"{where}.glass"):
                glass.append(i)
            o = {k: v for k, v in o.items() if k != "glass"}
        shapes.append(shape_from_dict(o, where))
    tol = _num(data.get("chord_tolerance_m", DEFAULT_CHORD_TOL_M), f"chord_tolerance_m in {source}")
    cell = data.get("cell_m")
    cell_m = None if cell is None else _num(cell, f"cell_m in {source}")
    return build_world(shapes, tol, cell_m, str(data.get("name", source)), glass)
