"""ROS ``map_server`` occupancy-grid maps as a simulation environment.

A map is a YAML file (``image``, ``resolution``, ``origin: [x, y, yaw]``, ``negate``, ``occupied_thresh``,
``free_thresh``, optional ``mode: trinary|scale|raw``) next to a PGM (P5 or P2) or PNG image. Pixel values follow
``map_server``: ``p = (255 - value) / 255`` (``value / 255`` with ``negate``), occupied if ``p > occupied_thresh``,
free if ``p < free_thresh``, unknown otherwise; in ``raw`` mode the pixel is the occupancy in percent (0..100, other
values unknown) and free means ``value / 100 < free_thresh``. For a follower **every cell that is not free, unknown
included, is an obstacle**: real SLAM maps draw walls in soft gray and leave unknown space behind doors. The outside
of the map is an obstacle too.

Image row 0 is the top of the map (largest y); :attr:`OccupancyGrid.occupied` is flipped at load so that its row 0
is the *lowest* y: cell ``(i, j)`` covers ``x in origin_x + [j, j + 1] * res``, ``y in origin_y + [i, i + 1] * res``
in the map frame, which is rotated by ``origin_yaw_rad`` about the origin (the pose of the lower-left pixel).

Examples
--------
>>> grid = load_map(shipped_map("willow"))                              # doctest: +SKIP
>>> grid.cast(np.array([[10.0, 20.0]]), np.zeros((1, 181)), 8.0).shape  # doctest: +SKIP
(1, 181)
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from contourfollow.controller.geometry import fan_directions
from contourfollow.errors import InputError
from contourfollow.sim import gridcast

_MAP_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
_MODES = ("trinary", "scale", "raw")
SHIPPED_MAPS = ("willow", "aces")


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """An occupancy grid with its exact distance transform; implements the simulator's Environment protocol.

    Parameters
    ----------
    occupied : (h, w) bool array
        True for obstacle cells (everything not free); **row 0 is the lowest y** (image row 0 flipped to the top).
    resolution_m : float
        Cell side (m), > 0.
    origin_xy : (float, float)
        World position of the lower-left corner of cell (0, 0) (m).
    origin_yaw_rad : float
        Rotation of the map frame in the world (rad); 0 for almost every map.
    source : Path or None
        The YAML file the grid came from, for messages.
    warnings : tuple of str
        What loading noticed and let pass (fields of the YAML that were ignored).

    Attributes
    ----------
    distance_m : (h, w) float array
        Euclidean distance from each cell centre to the nearest occupied cell centre (the outside of the map
        counts as occupied), in metres; 0 in occupied cells.
    """

    occupied: np.ndarray
    resolution_m: float
    origin_xy: tuple[float, float] = (0.0, 0.0)
    origin_yaw_rad: float = 0.0
    source: Path | None = None
    warnings: tuple[str, ...] = ()
    distance_m: np.ndarray = field(init=False, repr=False)
    _safe: np.ndarray = field(init=False, repr=False)
    _feat_r: np.ndarray = field(init=False, repr=False)
    _feat_c: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        occ = np.asarray(self.occupied)
        if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
            raise InputError(f"occupied of OccupancyGrid must be a non-empty 2-D array; got shape {occ.shape}")
        occ = np.ascontiguousarray(occ, dtype=bool)
        occ.setflags(write=False)
        res = float(self.resolution_m)
        if not (math.isfinite(res) and res > 0):
            raise InputError(f"resolution_m of OccupancyGrid must be > 0; got {self.resolution_m!r}")
        ox, oy = (float(c) for c in self.origin_xy)
        yaw = float(self.origin_yaw_rad)
        if not all(math.isfinite(c) for c in (ox, oy, yaw)):
            raise InputError(f"origin of OccupancyGrid must be finite; got {(ox, oy, yaw)}")
        padded = np.ones((occ.shape[0] + 2, occ.shape[1] + 2), dtype=bool)
        padded[1:-1, 1:-1] = occ
        d2, fr, fc = gridcast.feature_transform(padded)
        dist = np.sqrt(d2[1:-1, 1:-1]) * res
        dist.setflags(write=False)
        for name, value in (
            ("occupied", occ),
            ("resolution_m", res),
            ("origin_xy", (ox, oy)),
            ("origin_yaw_rad", yaw),
            ("distance_m", dist),
            ("_safe", gridcast.safe_radius_cells(padded)),
            ("_feat_r", fr),
            ("_feat_c", fc),
        ):
            object.__setattr__(self, name, value)

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, columns)`` of the grid."""
        return self.occupied.shape

    # -- frames ----------------------------------------------------------------------------------------------------
    def _to_cells(self, points_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World points (m) -> padded grid coordinates ``(u, v)`` (cells)."""
        p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        dx, dy = p[:, 0] - self.origin_xy[0], p[:, 1] - self.origin_xy[1]
        if self.origin_yaw_rad != 0.0:
            c, s = math.cos(self.origin_yaw_rad), math.sin(self.origin_yaw_rad)
            dx, dy = c * dx + s * dy, -s * dx + c * dy
        return dx / self.resolution_m + 1.0, dy / self.resolution_m + 1.0

    # -- Environment protocol --------------------------------------------------------------------------------------
    def cast(
        self,
        origins_xy: np.ndarray,
        angles_rad: np.ndarray,
        range_max_m: float,
        *,
        exact: bool = False,
        parallel: bool = False,
    ) -> np.ndarray:
        """Ranges (m) of rays to the entry of the first obstacle cell.

        Parameters
        ----------
        origins_xy : (n, 2) array
            Ray origins in the world frame (m).
        angles_rad : (n, k) array
            World-frame ray directions.
        range_max_m : float
            Longest range reported; farther hits give ``inf``.
        exact : bool
            Use the plain DDA reference instead of the compiled marcher (same results, much slower).
        parallel : bool
            Spread large batches over numba's threads.

        Returns
        -------
        (n, k) float array
            Ranges (m), ``inf`` where nothing is hit within ``range_max_m``, 0 from inside an obstacle.
        """
        u, v = self._to_cells(origins_xy)
        ang = np.asarray(angles_rad, dtype=float).reshape(u.size, -1) - self.origin_yaw_rad
        tmax = float(range_max_m) / self.resolution_m
        if exact:
            cells = gridcast.cast_exact_cells(self._safe, u, v, ang, tmax)
        else:
            cells = gridcast.cast_fast_cells(self._safe, u, v, ang, tmax, parallel=parallel)
        return cells * self.resolution_m

    def cast_fan(
        self, origins_xy: np.ndarray, headings_rad: np.ndarray, offsets_rad: np.ndarray, range_max_m: float
    ) -> np.ndarray:
        """:meth:`cast` of the rays at world angles ``headings[i] + offsets[j]`` (a laser's beams), along the unit
        vectors of :func:`~contourfollow.controller.geometry.fan_directions` (``(n, k)`` ranges, m): what the
        simulated laser casts, two trigonometric calls a scan instead of two a ray."""
        u, v = self._to_cells(origins_xy)
        dx, dy = fan_directions(np.asarray(headings_rad, dtype=float).ravel() - self.origin_yaw_rad, offsets_rad)
        return (
            gridcast.cast_fast_dirs(self._safe, u, v, dx, dy, float(range_max_m) / self.resolution_m)
            * self.resolution_m
        )

    def clearance(self, points_xy: np.ndarray) -> np.ndarray:
        """Distance (m) from each point to the nearest obstacle cell's boundary; 0 inside one or off the map."""
        u, v = self._to_cells(points_xy)
        return gridcast.clearance_fast(self._safe, self._feat_r, self._feat_c, u, v) * self.resolution_m

    def side_distance(self, pose_xyt: np.ndarray, side_sign: np.ndarray, max_m: float) -> np.ndarray:
        """Distance (m) from each robot centre to the nearest obstacle in the half-plane on one side.

        Parameters
        ----------
        pose_xyt : (n, 3) array
            Robot poses ``[x_m, y_m, theta_rad]``.
        side_sign : (n,) array or scalar
            +1 for the right side (robot-frame y <= 0), -1 for the left (y >= 0).
        max_m : float
            Search radius; ``inf`` when no obstacle lies within it.
        """
        poses = np.asarray(pose_xyt, dtype=float).reshape(-1, 3)
        signs = np.broadcast_to(np.asarray(side_sign, dtype=float), (poses.shape[0],))
        u, v = self._to_cells(poses[:, :2])
        max_cells = float(max_m) / self.resolution_m
        out = gridcast.side_distance_fast(self._safe, u, v, poses[:, 2] - self.origin_yaw_rad, signs, max_cells)
        return out * self.resolution_m

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the map in the world frame (m)."""
        h, w = self.shape
        corners = np.array([[0.0, 0.0], [w, 0.0], [0.0, h], [w, h]]) * self.resolution_m
        c, s = math.cos(self.origin_yaw_rad), math.sin(self.origin_yaw_rad)
        x = self.origin_xy[0] + c * corners[:, 0] - s * corners[:, 1]
        y = self.origin_xy[1] + s * corners[:, 0] + c * corners[:, 1]
        return float(x.min()), float(y.min()), float(x.max()), float(y.max())

    def is_free(self, points_xy: np.ndarray, radius_m: float) -> np.ndarray:
        """True where a disc of ``radius_m`` at the point overlaps no obstacle (clearance >= radius)."""
        return self.clearance(points_xy) >= float(radius_m)

    def cell_centres(self) -> np.ndarray:
        """World coordinates (m) of all cell centres, shape ``(h, w, 2)``, row 0 the lowest y."""
        h, w = self.shape
        jj, ii = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
        lx, ly = jj * self.resolution_m, ii * self.resolution_m
        c, s = math.cos(self.origin_yaw_rad), math.sin(self.origin_yaw_rad)
        return np.stack([self.origin_xy[0] + c * lx - s * ly, self.origin_xy[1] + s * lx + c * ly], axis=-1)


def shipped_map(name: str) -> Path:
    """Path of the YAML of a map shipped with the package (``"willow"``, ``"aces"``)."""
    if name not in SHIPPED_MAPS:
        close = difflib.get_close_matches(name, SHIPPED_MAPS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise InputError(f"unknown shipped map {name!r}{hint}; known: {', '.join(SHIPPED_MAPS)}")
    folder = Path(__file__).resolve().parent.parent / "data" / "maps" / name
    found = sorted(folder.glob("*.yaml"))
    if not found:
        raise InputError(f"shipped map {name!r} is missing its YAML in {folder}")
    return found[0]


def load_map(yaml_path: str | Path) -> OccupancyGrid:
    """Load a ROS ``map_server`` map (YAML + PGM/PNG) as an :class:`OccupancyGrid`.

    Raises
    ------
    InputError
        Naming the file and the field for a missing or unreadable file, a missing, unknown or bad field.
    """
    path = Path(yaml_path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise InputError(f"{path}: cannot read the map YAML ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: a map YAML must be text; got binary data") from None
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: a map YAML must be a mapping with fields {', '.join(_MAP_KEYS)}")
    notes = _unknown_fields(path, data)
    for key in ("image", "resolution", "origin"):
        if key not in data:
            raise InputError(f"{path}: missing field {key!r}")
    res = _number(path, data, "resolution")
    if res <= 0:
        raise InputError(f"{path}: field 'resolution' must be > 0; got {res}")
    origin = data["origin"]
    if not isinstance(origin, (list, tuple)) or len(origin) != 3:
        raise InputError(f"{path}: field 'origin' must be [x, y, yaw]; got {origin!r}")
    ox, oy, yaw = (_number(path, {"origin": o}, "origin") for o in origin)
    occ_t = _number(path, data, "occupied_thresh", 0.65)
    free_t = _number(path, data, "free_thresh", 0.196)
    for key, value in (("occupied_thresh", occ_t), ("free_thresh", free_t)):
        if not 0.0 <= value <= 1.0:
            raise InputError(f"{path}: field {key!r} must be in [0, 1]; got {value}")
    if free_t > occ_t:
        raise InputError(f"{path}: field 'free_thresh' must be <= occupied_thresh ({occ_t}); got {free_t}")
    negate = data.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise InputError(f"{path}: field 'negate' must be 0 or 1; got {negate!r}")
    mode = data.get("mode", "trinary")
    if mode not in _MODES:
        raise InputError(f"{path}: field 'mode' must be one of {', '.join(_MODES)}; got {mode!r}")
    if not isinstance(data["image"], str) or not data["image"]:
        raise InputError(f"{path}: field 'image' must be a file name; got {data['image']!r}")
    image_path = Path(data["image"])
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    values = read_image(image_path, field_name=f"{path}: field 'image'")
    free = free_cells(values, negate=bool(negate), free_thresh=free_t, mode=mode)
    return OccupancyGrid(~free[::-1], res, (ox, oy), yaw, path, notes)


def _unknown_fields(path: Path, data: dict[str, Any]) -> tuple[str, ...]:
    """Warnings for fields ``map_server`` ignores; an error for a likely misspelling of a field that is missing.

    ROS ``map_server`` and nav2's ``map_io`` read only the known fields and ignore the rest, and real maps carry
    extras (``image_format``, ``elevation_image``, ...). A key that looks like a known field which the file does not
    have (``resolutoin``, ``free_threshold`` without ``free_thresh``) is a typo: map_server would then miss the field,
    so it is an error with a suggestion.
    """
    notes = []
    for key in data:
        if key in _MAP_KEYS:
            continue
        close = difflib.get_close_matches(str(key), _MAP_KEYS, n=1)
        if close and close[0] not in data:
            raise InputError(f"{path}: unknown field {key!r} (did you mean {close[0]!r}?)")
        notes.append(f"{path}: ignored unknown field {key!r} (map_server ignores it too)")
    return tuple(notes)


def free_cells(values: np.ndarray, negate: bool, free_thresh: float, mode: str = "trinary") -> np.ndarray:
    """Free-cell mask of an image (row 0 at the top) with ``map_server`` semantics; the rest is obstacle."""
    v = np.asarray(values, dtype=float)
    if mode == "raw":
        return (v <= 100.0) & (v / 100.0 < free_thresh)
    p = v / 255.0 if negate else (255.0 - v) / 255.0
    return p < free_thresh


def read_image(path: Path, field_name: str = "image") -> np.ndarray:
    """Grey values (0..255, float) of a PGM (P5 or P2, read here) or any image pillow reads; row 0 at the top.

    Colour images are averaged over their colour channels (alpha dropped), as ``map_server`` does.
    """
    if not path.is_file():
        raise InputError(f"{field_name}: image file {path} does not exist")
    raw = path.read_bytes()
    if raw[:2] in (b"P5", b"P2"):
        return _read_pgm(raw, path, field_name)
    try:
        from PIL import Image
    except ImportError:
        raise InputError(f"reading {path.name} needs pillow: pip install 'contourfollow[sim]'") from None
    try:
        with Image.open(path) as img:
            img.load()
            if img.mode in ("I;16", "I;16B", "I", "F"):
                arr = np.asarray(img, dtype=float)
                top = float(arr.max()) if arr.size else 1.0
                return arr * (255.0 / 65535.0) if top > 255.0 else arr
            if img.mode in ("L", "1"):
                return np.asarray(img.convert("L"), dtype=float)
            return np.asarray(img.convert("RGB"), dtype=float).mean(axis=2)
    except (OSError, ValueError) as exc:
        raise InputError(f"{field_name}: cannot read image {path} ({exc})") from None


def _read_pgm(raw: bytes, path: Path, field_name: str) -> np.ndarray:
    """Parse a binary (P5) or plain (P2) PGM; 16-bit values are scaled to 0..255."""
    tokens: list[bytes] = []
    pos = 2
    while len(tokens) < 3:
        while pos < len(raw) and raw[pos : pos + 1].isspace():
            pos += 1
        if pos < len(raw) and raw[pos : pos + 1] == b"#":
            while pos < len(raw) and raw[pos : pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(raw) and not raw[pos : pos + 1].isspace() and raw[pos : pos + 1] != b"#":
            pos += 1
        if start == pos:
            raise InputError(f"{field_name}: cannot read image {path} (truncated PGM header)")
        tokens.append(raw[start:pos])
    try:
        width, height, maxval = (int(t) for t in tokens)
    except ValueError:
        raise InputError(f"{field_name}: cannot read image {path} (bad PGM header {tokens!r})") from None
    if width < 1 or height < 1 or not 0 < maxval < 65536:
        raise InputError(f"{field_name}: cannot read image {path} (bad PGM size or maxval)")
    count = width * height
    if raw[:2] == b"P5":
        body = raw[pos + 1 :]
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        if len(body) < count * dtype.itemsize:
            raise InputError(f"{field_name}: cannot read image {path} (PGM data truncated)")
        arr = np.frombuffer(body, dtype=dtype, count=count).astype(float)
    else:
        try:
            arr = np.array(raw[pos:].split(), dtype=float)
        except ValueError:
            raise InputError(f"{field_name}: cannot read image {path} (non-numeric P2 data)") from None
        if arr.size < count:
            raise InputError(f"{field_name}: cannot read image {path} (PGM data truncated)")
        arr = arr[:count]
    if maxval != 255:
        arr = arr * (255.0 / maxval)
    return arr.reshape(height, width)


def _number(path: Path, data: dict[str, Any], key: str, default: float | None = None) -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise InputError(f"{path}: field {key!r} must be a finite number; got {value!r}")
    return float(value)
