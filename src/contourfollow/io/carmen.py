"""Read CARMEN laser logs (plain text, optionally gzip-compressed) into a :class:`Recording`.

Lines understood (fields separated by white space; ``#`` lines are comments)::

    PARAM name value ...
    ODOM x y theta tv rv accel ipc_timestamp hostname logger_timestamp
    FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_timestamp hostname logger_timestamp   (RLASER: rear)
    ROBOTLASER1 laser_type start_angle fov resolution max_range accuracy remission_mode
                n r1..rn m rem1..remm laser_x laser_y laser_theta robot_x robot_y robot_theta
                tv rv forward_safety_dist side_safety_dist turn_axis ipc_timestamp hostname logger_timestamp
    RAWLASER1 laser_type start_angle fov resolution max_range accuracy remission_mode
              n r1..rn m rem1..remm ipc_timestamp hostname logger_timestamp

Choices, all documented in :func:`read_carmen`:

* **Time** is the ``ipc_timestamp`` (the time the sensor-side process stamped the message) for every line kind;
  ``logger_timestamp`` (arrival at the logger) is ignored. Lines whose stamp is 0 carry no measurement time (in
  SLAM-corrected logs an ``ODOM`` line with stamp 0 repeats the corrected pose after every scan) and are dropped.
* **Beam angles** of ``FLASER``/``RLASER`` are not in the line. CARMEN's convention for a 180-degree laser:
  start = -fov/2 (robot's right), increment = fov/n for an even n (180, 360: -90..+89 deg) and fov/(n-1) for an odd
  n (181, 361: -90..+90 deg inclusive). ``PARAM laser_front_laser_fov`` / ``laser_front_laser_resolution``
  (degrees) override fov and increment when they fit the beam count.
* **No return**: readings within 0.1 % of the maximum range become ``inf`` (REP-117); readings <= 0 become ``NaN``.
  The maximum range is the ``max_range_m`` argument, else ``PARAM robot_front_laser_max``, else the per-line
  field (``ROBOTLASER``/``RAWLASER``), else the largest reading in the log when it is a repeated SICK-style
  saturation value between 49.9 and 82 m (e.g. 50 m or 81.83 m), else 81.91 m with no readings clipped.
* **Pose** of the robot at a scan: ``ROBOTLASER``: ``robot_x robot_y robot_theta``; ``FLASER``: the laser pose
  ``x y theta`` moved back by the laser offset (``PARAM robot_frontlaser_offset``), which in corrected logs is the
  corrected pose; when that is not finite (or for ``RAWLASER``) the nearest ``ODOM`` within 0.5 s; else ``NaN``.
"""

from __future__ import annotations

import gzip
import math
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contourfollow.controller.geometry import compose, inverse
from contourfollow.errors import InputError
from contourfollow.io.recording import Recording, poses_at, sort_by_stamp
from contourfollow.types import Pose2D, Scan

_KNOWN_KINDS = frozenset(
    {
        "PARAM",
        "ODOM",
        "FLASER",
        "RLASER",
        "ROBOTLASER1",
        "ROBOTLASER2",
        "RAWLASER1",
        "RAWLASER2",
        "RAWLASER3",
        "RAWLASER4",
        "SYNC",
        "TRUEPOS",
        "NEFF",
        "SONAR",
        "BUMPER",
        "GPSNMEA",
        "GPSGGA",
        "GPSRMC",
        "BASEVELOCITY",
        "VECTORMOVE",
        "ROBOTVELOCITY",
        "FOLLOWTRAJECTORY",
        "ARMSTATE",
        "IMU",
        "MARKER",
        "SCANMARK",
        "POSITIONLASER",
    }
)
_LASERS = {
    "front": ("ROBOTLASER1", "FLASER", "RAWLASER1"),
    "rear": ("ROBOTLASER2", "RLASER", "RAWLASER2"),
}
_NO_RETURN_REL_TOL = 1e-3
_DEFAULT_MAX_RANGE_M = 81.91


@dataclass(frozen=True)
class _LaserLine:
    """One parsed laser line, before angles and max range are settled."""

    stamp_s: float
    ranges_m: np.ndarray
    laser_pose: tuple[float, float, float] | None
    robot_pose: tuple[float, float, float] | None
    geometry: tuple[float, float, float, float] | None  # start_rad, fov_rad, resolution_rad, max_range_m


def carmen_beam_angles(
    n_beams: int, fov_deg: float | None = None, resolution_deg: float | None = None
) -> tuple[float, float]:
    """First-beam angle and increment, rad, of an ``FLASER``/``RLASER`` scan of ``n_beams`` readings.

    Examples
    --------
    >>> [round(math.degrees(a), 3) for a in carmen_beam_angles(180)]
    [-90.0, 1.0]
    >>> [round(math.degrees(a), 3) for a in carmen_beam_angles(361)]
    [-90.0, 0.5]
    """
    fov = math.radians(180.0 if fov_deg is None else fov_deg)
    if n_beams <= 1:
        return -fov / 2.0, math.radians(1.0)
    conventional = fov / (n_beams - 1) if n_beams % 2 == 1 else fov / n_beams
    inc = conventional
    if resolution_deg is not None and resolution_deg > 0.0:
        candidate = math.radians(resolution_deg)
        if abs((n_beams - 1) * candidate - fov) <= 1.01 * candidate:
            inc = candidate
    return -fov / 2.0, inc


def _read_text(path: Path) -> str:
    try:
        data = path.read_bytes()
    except OSError as err:
        raise InputError(f"cannot read CARMEN log {path}: {err.strerror or err}") from None
    if data[:2] == b"\x1f\x8b":
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError, zlib.error) as err:
            raise InputError(f"{path} is gzip data but cannot be decompressed: {err}") from None
    if not data.strip():
        raise InputError(f"{path} is empty; expected a CARMEN log")
    if b"\x00" in data[:65536]:
        raise InputError(f"{path} is not a CARMEN log (binary data)")
    return data.decode("latin-1")


def _floats(tokens: list[str]) -> np.ndarray:
    return np.fromiter(map(float, tokens), dtype=float, count=len(tokens))


def _parse_flaser(toks: list[str]) -> _LaserLine:
    n = int(toks[1])
    rest = toks[2 + n :]
    if n < 0 or len(rest) < 7:
        raise ValueError("too few fields")
    p = [float(v) for v in rest[:7]]
    return _LaserLine(p[6], _floats(toks[2 : 2 + n]), (p[0], p[1], p[2]), None, None)


def _parse_laser_header(toks: list[str]) -> tuple[tuple[float, float, float, float], np.ndarray, list[str]]:
    start, fov, res, max_r = (float(v) for v in toks[2:6])
    n = int(toks[8])
    ranges = _floats(toks[9 : 9 + n])
    m = int(toks[9 + n])
    if n < 0 or m < 0:
        raise ValueError("negative count")
    return (start, fov, res, max_r), ranges, toks[10 + n + m :]


def _parse_robotlaser(toks: list[str]) -> _LaserLine:
    geometry, ranges, rest = _parse_laser_header(toks)
    if len(rest) < 12:
        raise ValueError("too few fields")
    p = [float(v) for v in rest[:12]]
    return _LaserLine(p[11], ranges, (p[0], p[1], p[2]), (p[3], p[4], p[5]), geometry)


def _parse_rawlaser(toks: list[str]) -> _LaserLine:
    geometry, ranges, rest = _parse_laser_header(toks)
    if len(rest) < 1:
        raise ValueError("too few fields")
    return _LaserLine(float(rest[0]), ranges, None, None, geometry)


_PARSERS = {
    "FLASER": _parse_flaser,
    "RLASER": _parse_flaser,
    "ROBOTLASER1": _parse_robotlaser,
    "ROBOTLASER2": _parse_robotlaser,
    "RAWLASER1": _parse_rawlaser,
    "RAWLASER2": _parse_rawlaser,
}


def _param_float(params: dict[str, str], name: str) -> float | None:
    try:
        return float(params[name])
    except (KeyError, ValueError):
        return None


def _auto_max_range(lines: list[_LaserLine], warnings: list[str], param_name: str) -> float:
    r = np.concatenate([ln.ranges_m for ln in lines]) if lines else np.empty(0)
    r = r[np.isfinite(r)]
    if r.size == 0:
        return _DEFAULT_MAX_RANGE_M
    top = float(r.max())
    hits = int(np.count_nonzero(r >= top * (1.0 - _NO_RETURN_REL_TOL)))
    if 49.9 <= top <= 82.0 and hits >= max(2, r.size // 1000):
        warnings.append(f"no PARAM {param_name}; took the largest reading {top:g} m ({hits} beams) as no-return")
        return top
    return max(_DEFAULT_MAX_RANGE_M, top)


def _to_scan(line: _LaserLine, angle_min: float, inc: float, max_range_m: float) -> Scan:
    r = np.array(line.ranges_m, dtype=float)
    with np.errstate(invalid="ignore"):
        r[r <= 0.0] = np.nan
        r[r >= max_range_m * (1.0 - _NO_RETURN_REL_TOL)] = np.inf
    return Scan(r, angle_min, inc, 0.0, max_range_m, line.stamp_s)


def _finite(p: tuple[float, float, float] | None) -> bool:
    return p is not None and all(math.isfinite(v) for v in p)


def read_carmen(
    path: str | Path,
    *,
    laser: str = "front",
    max_range_m: float | None = None,
    odom_tolerance_s: float = 0.5,
) -> Recording:
    """Read a CARMEN log (``.log`` or gzip-compressed, detected by its magic bytes) into a :class:`Recording`.

    Parameters
    ----------
    path : str or Path
        The log file.
    laser : {"front", "rear"}
        Which laser to read: ``front`` uses ``ROBOTLASER1``, else ``FLASER``, else ``RAWLASER1`` lines (the first
        kind present; the others describe the same scans); ``rear`` uses ``ROBOTLASER2``/``RLASER``/``RAWLASER2``.
    max_range_m : float, optional
        Maximum range, m; readings at it become ``inf``. Default: from the log (see the module docstring).
    odom_tolerance_s : float
        Largest time from a scan to the ``ODOM`` line used for its pose when the scan has none, s.

    Returns
    -------
    Recording
        Scans in stamp order (``ipc_timestamp``), robot poses (``NaN`` rows where none), the laser mount, the
        ``ODOM`` stream, and warnings for dropped zero-stamp lines, re-sorted stamps and skipped lines.

    Raises
    ------
    InputError
        The file cannot be read, is empty, is binary, has no CARMEN lines or no scans of the chosen laser.

    Examples
    --------
    >>> rec = read_carmen("intel-corrected.log.gz")  # doctest: +SKIP
    >>> rec.n_scans, rec.scans[0].n_beams  # doctest: +SKIP
    (910, 180)
    """
    path = Path(path)
    if laser not in _LASERS:
        raise InputError(f"laser must be one of {sorted(_LASERS)}; got {laser!r}")
    text = _read_text(path)
    params: dict[str, str] = {}
    odom: list[tuple[float, float, float, float]] = []
    lasers: dict[str, list[_LaserLine]] = {k: [] for k in _PARSERS}
    zero_stamp: dict[str, int] = {}
    bad: dict[str, tuple[int, int]] = {}
    ignored: dict[str, int] = {}
    recognised = 0
    for lineno, line in enumerate(text.splitlines(), 1):
        toks = line.split()
        if not toks or toks[0].startswith("#"):
            continue
        kind = toks[0]
        try:
            if kind == "ODOM":
                x, y, th, t = float(toks[1]), float(toks[2]), float(toks[3]), float(toks[7])
                recognised += 1
                if t == 0.0:
                    zero_stamp[kind] = zero_stamp.get(kind, 0) + 1
                else:
                    odom.append((t, x, y, th))
            elif kind in _PARSERS:
                parsed = _PARSERS[kind](toks)
                recognised += 1
                if parsed.stamp_s == 0.0:
                    zero_stamp[kind] = zero_stamp.get(kind, 0) + 1
                else:
                    lasers[kind].append(parsed)
            elif kind == "PARAM":
                params[toks[1]] = toks[2]
                recognised += 1
            elif kind in _KNOWN_KINDS:
                recognised += 1
                ignored[kind] = ignored.get(kind, 0) + 1
            else:
                ignored[kind] = ignored.get(kind, 0) + 1
        except (ValueError, IndexError, OverflowError):
            count, first = bad.get(kind, (0, lineno))
            bad[kind] = (count + 1, first)
    if recognised == 0:
        raise InputError(f"{path} is not a CARMEN log: no PARAM, ODOM or laser lines found")

    warnings: list[str] = []
    for kind, count in zero_stamp.items():
        warnings.append(f"dropped {count} zero-stamp {kind} lines")
    for kind, (count, first) in bad.items():
        warnings.append(f"skipped {count} malformed {kind} lines (first at line {first})")

    kinds = _LASERS[laser]
    chosen = next((k for k in kinds if lasers[k]), None)
    if chosen is None:
        raise InputError(f"{path} has no {laser} laser scans ({', '.join(kinds)} lines)")
    for other in kinds:
        if other != chosen and lasers[other]:
            warnings.append(f"ignored {len(lasers[other])} {other} lines (the same scans as the {chosen} lines)")
    other_laser = next(k for k in _LASERS if k != laser)
    n_other = sum(len(lasers[k]) for k in _LASERS[other_laser])
    if n_other:
        warnings.append(f"ignored {n_other} {other_laser} laser lines; read them with laser={other_laser!r}")
    if ignored:
        warnings.append("ignored lines: " + ", ".join(f"{k[:20]} x{v}" for k, v in sorted(ignored.items())))
    lines = lasers[chosen]

    # odometry stream, sorted
    odom_arr = np.array(odom, dtype=float).reshape(-1, 4)
    order = sort_by_stamp(odom_arr[:, 0], "ODOM", warnings)
    odom_arr = odom_arr[order]

    # maximum range and beam geometry
    limit = max_range_m if max_range_m is not None else _param_float(params, f"robot_{laser}_laser_max")
    if limit is not None and not (limit > 0.0 and math.isfinite(limit)):
        raise InputError(f"max_range_m must be a finite positive number; got {limit}")
    if limit is None and chosen in ("FLASER", "RLASER"):
        limit = _auto_max_range(lines, warnings, f"robot_{laser}_laser_max")
    fov_deg = _param_float(params, f"laser_{laser}_laser_fov")
    res_deg = _param_float(params, f"laser_{laser}_laser_resolution")

    scans: list[Scan] = []
    poses = np.full((len(lines), 3), np.nan)
    offset = _param_float(params, f"robot_{laser}laser_offset") or 0.0
    mount = Pose2D(offset, 0.0, 0.0) if laser == "front" else Pose2D(-offset, 0.0, math.pi)
    if chosen.startswith("ROBOTLASER"):
        posed = next((ln for ln in lines if _finite(ln.laser_pose) and _finite(ln.robot_pose)), None)
        if posed is not None:
            mount = compose(inverse(Pose2D(*posed.robot_pose)), Pose2D(*posed.laser_pose))  # type: ignore[misc]
    mount_inv = inverse(mount)
    for i, ln in enumerate(lines):
        if ln.geometry is not None:
            start, _, res, line_max = ln.geometry
            top = limit if limit is not None else (line_max if line_max > 0.0 else _DEFAULT_MAX_RANGE_M)
            scans.append(_to_scan(ln, start, res if res != 0.0 else math.radians(1.0), top))
        else:
            a0, inc = carmen_beam_angles(ln.ranges_m.size, fov_deg, res_deg)
            scans.append(_to_scan(ln, a0, inc, float(limit)))  # type: ignore[arg-type]
        if _finite(ln.robot_pose):
            poses[i] = ln.robot_pose
        elif _finite(ln.laser_pose):
            robot = compose(Pose2D(*ln.laser_pose), mount_inv)  # type: ignore[misc]
            poses[i] = (robot.x_m, robot.y_m, robot.theta_rad)
    missing = ~np.all(np.isfinite(poses), axis=1)
    if np.any(missing):
        stamps = np.array([s.stamp_s for s in scans])
        poses[missing] = poses_at(stamps[missing], odom_arr[:, 0], odom_arr[:, 1:], tolerance_s=odom_tolerance_s)
        still = int(np.count_nonzero(~np.all(np.isfinite(poses), axis=1)))
        if still:
            warnings.append(f"{still} scans have no pose (no ODOM within {odom_tolerance_s:g} s)")
    return Recording.build(
        scans,
        poses,
        source=path,
        warnings=warnings,
        laser_mount=mount,
        odom_stamps_s=odom_arr[:, 0],
        odom_poses=odom_arr[:, 1:],
    )
