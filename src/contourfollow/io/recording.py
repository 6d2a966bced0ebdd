"""The common in-memory form of recorded laser data (CARMEN logs, ROS bags).

A :class:`Recording` is what every reader in :mod:`contourfollow.io` returns: the scans in time order, the robot
pose at each scan time, the laser mounting and the odometry stream it came with, and the list of quirks met while
reading (dropped lines, re-sorted stamps). Readers build it with :meth:`Recording.build`, which sorts and warns.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from contourfollow.controller.geometry import compose, wrap_angle
from contourfollow.errors import InputError
from contourfollow.types import Pose2D, Scan

IDENTITY = Pose2D(0.0, 0.0, 0.0)


def _empty_poses() -> np.ndarray:
    return np.empty((0, 3), dtype=float)


def _empty_stamps() -> np.ndarray:
    return np.empty(0, dtype=float)


def _frozen(array: np.ndarray) -> np.ndarray:
    a = np.array(array, dtype=float)
    a.setflags(write=False)
    return a


def count_backwards(stamps_s: np.ndarray) -> int:
    """Number of places where a stamp is smaller than the one before it.

    Examples
    --------
    >>> count_backwards(np.array([0.0, 2.0, 1.0, 3.0, 2.5]))
    2
    """
    t = np.asarray(stamps_s, dtype=float)
    return int(np.count_nonzero(np.diff(t) < 0.0)) if t.size > 1 else 0


def sort_by_stamp(stamps_s: np.ndarray, what: str, warnings: list[str]) -> np.ndarray:
    """Stable order that sorts ``stamps_s``; appends ``"<k> <what> timestamps went backwards; sorted"`` if k > 0."""
    t = np.asarray(stamps_s, dtype=float)
    back = count_backwards(t)
    if back:
        warnings.append(f"{back} {what} timestamps went backwards; sorted")
    return np.argsort(t, kind="stable")


@dataclass(frozen=True)
class Recording:
    """Recorded laser scans with the robot pose at each scan time.

    Parameters
    ----------
    scans : tuple of Scan
        Scans sorted by ``stamp_s`` (non-decreasing). Beam counts may change between scans; each scan keeps its
        own ``angle_min_rad`` and ``angle_increment_rad``.
    poses : ndarray, shape (n, 3)
        Robot (base) pose ``[x_m, y_m, theta_rad]`` at each scan time, in the recording's world/odometry frame;
        a row of ``NaN`` where no pose was close enough in time.
    source : Path or None
        File or directory read.
    warnings : tuple of str
        Quirks met while reading, one line each (e.g. ``"dropped 841 zero-stamp ODOM lines"``).
    laser_mount : Pose2D
        Pose of the laser in the robot (base) frame; the scan of a laser at ``laser_mount`` on a robot at ``pose``
        sees the world from ``compose(pose, laser_mount)``.
    odom_stamps_s : ndarray, shape (m,)
        Stamps of the odometry stream the poses came from (sorted; empty if none).
    odom_poses : ndarray, shape (m, 3)
        Odometry poses ``[x_m, y_m, theta_rad]`` at ``odom_stamps_s``.

    Examples
    --------
    >>> s = Scan(np.full(3, 1.0), -0.1, 0.1, 0.0, 5.0, 2.0)
    >>> r = Recording.build([s], np.zeros((1, 3)))
    >>> r.n_scans, r.stamps_s().tolist()
    (1, [2.0])
    """

    scans: tuple[Scan, ...]
    poses: np.ndarray
    source: Path | None = None
    warnings: tuple[str, ...] = ()
    laser_mount: Pose2D = IDENTITY
    odom_stamps_s: np.ndarray = field(default_factory=_empty_stamps)
    odom_poses: np.ndarray = field(default_factory=_empty_poses)

    def __post_init__(self) -> None:
        scans = tuple(self.scans)
        object.__setattr__(self, "scans", scans)
        object.__setattr__(self, "warnings", tuple(str(w) for w in self.warnings))
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))
        poses = np.asarray(self.poses, dtype=float)
        if poses.size == 0:
            poses = poses.reshape(0, 3)
        poses = _frozen(poses)
        if poses.shape != (len(scans), 3):
            raise InputError(f"Recording.poses must have shape ({len(scans)}, 3); got {poses.shape}")
        object.__setattr__(self, "poses", poses)
        stamps = np.array([s.stamp_s for s in scans], dtype=float)
        if count_backwards(stamps):
            raise InputError("Recording.scans must be sorted by stamp_s; use Recording.build to sort them")
        odom_t = _frozen(np.asarray(self.odom_stamps_s, dtype=float).reshape(-1))
        odom_p = _frozen(np.asarray(self.odom_poses, dtype=float).reshape(-1, 3))
        if odom_p.shape[0] != odom_t.size:
            raise InputError(
                f"Recording.odom_poses must have one row per odom stamp ({odom_t.size}); got {odom_p.shape[0]}"
            )
        object.__setattr__(self, "odom_stamps_s", odom_t)
        object.__setattr__(self, "odom_poses", odom_p)

    @classmethod
    def build(
        cls,
        scans: Sequence[Scan],
        poses: np.ndarray,
        source: Path | str | None = None,
        warnings: Sequence[str] = (),
        laser_mount: Pose2D = IDENTITY,
        odom_stamps_s: np.ndarray | None = None,
        odom_poses: np.ndarray | None = None,
    ) -> Recording:
        """Make a recording from scans and odometry in any order: stable-sort both by stamp and warn if needed."""
        notes = list(warnings)
        scans = list(scans)
        poses = np.asarray(poses, dtype=float).reshape(len(scans), 3)
        order = sort_by_stamp(np.array([s.stamp_s for s in scans], dtype=float), "scan", notes)
        if odom_stamps_s is None:
            odom_t, odom_p = _empty_stamps(), _empty_poses()
        else:
            odom_t = np.asarray(odom_stamps_s, dtype=float).reshape(-1)
            odom_p = np.asarray(odom_poses, dtype=float).reshape(-1, 3)
            odom_order = sort_by_stamp(odom_t, "odometry", notes)
            odom_t, odom_p = odom_t[odom_order], odom_p[odom_order]
        return cls(
            scans=tuple(scans[i] for i in order),
            poses=poses[order],
            source=None if source is None else Path(source),
            warnings=tuple(notes),
            laser_mount=laser_mount,
            odom_stamps_s=odom_t,
            odom_poses=odom_p,
        )

    @property
    def n_scans(self) -> int:
        """Number of scans."""
        return len(self.scans)

    def __len__(self) -> int:
        return len(self.scans)

    def stamps_s(self) -> np.ndarray:
        """Scan stamps, shape ``(n,)``."""
        return np.array([s.stamp_s for s in self.scans], dtype=float)

    def beam_counts(self) -> np.ndarray:
        """Beams per scan, shape ``(n,)``."""
        return np.array([s.n_beams for s in self.scans], dtype=int)

    def pose_at(self, index: int) -> Pose2D | None:
        """Robot pose at scan ``index``, or ``None`` when the recording has none for it."""
        row = self.poses[index]
        if not np.all(np.isfinite(row)):
            return None
        return Pose2D(float(row[0]), float(row[1]), float(row[2]))

    def laser_pose_at(self, index: int) -> Pose2D | None:
        """World pose of the laser at scan ``index`` (robot pose composed with ``laser_mount``), or ``None``."""
        pose = self.pose_at(index)
        return None if pose is None else compose(pose, self.laser_mount)

    def duration_s(self) -> float:
        """Time from the first to the last scan (0 for fewer than two scans)."""
        return float(self.scans[-1].stamp_s - self.scans[0].stamp_s) if len(self.scans) > 1 else 0.0


def poses_at(
    query_s: np.ndarray,
    stamps_s: np.ndarray,
    poses: np.ndarray,
    *,
    tolerance_s: float,
    max_interp_gap_s: float = 0.0,
) -> np.ndarray:
    """Poses at the query times from a sorted pose stream.

    A query at a sample's time gets that sample; one bracketed by two samples at most ``max_interp_gap_s`` apart is
    interpolated linearly (heading along the shorter arc); otherwise the nearest sample within ``tolerance_s`` is
    used; otherwise the row is ``NaN``.

    Parameters
    ----------
    query_s : ndarray, shape (n,)
        Times wanted, s.
    stamps_s : ndarray, shape (m,)
        Sorted sample times, s.
    poses : ndarray, shape (m, 3)
        ``[x_m, y_m, theta_rad]`` samples.
    tolerance_s : float
        Largest time to the nearest sample, s.
    max_interp_gap_s : float
        Largest gap between the two bracketing samples for interpolation, s (0 turns interpolation off).

    Returns
    -------
    ndarray, shape (n, 3)

    Examples
    --------
    >>> p = poses_at(np.array([0.5, 5.0]), np.array([0.0, 1.0]), np.array([[0, 0, 0], [1, 0, 0.2]]),
    ...              tolerance_s=0.2, max_interp_gap_s=1.0)
    >>> p[0].round(3).tolist(), bool(np.isnan(p[1, 0]))
    ([0.5, 0.0, 0.1], True)
    """
    q = np.asarray(query_s, dtype=float).reshape(-1)
    t = np.asarray(stamps_s, dtype=float).reshape(-1)
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    out = np.full((q.size, 3), np.nan)
    if t.size == 0 or q.size == 0:
        return out
    hi = np.clip(np.searchsorted(t, q, side="left"), 0, t.size - 1)
    lo = np.clip(hi - 1, 0, t.size - 1)
    # nearest
    pick = np.where(np.abs(t[lo] - q) <= np.abs(t[hi] - q), lo, hi)
    near = np.abs(t[pick] - q) <= tolerance_s
    out[near] = p[pick[near]]
    # interpolation between bracketing neighbours
    gap = t[hi] - t[lo]
    bracket = (t[lo] <= q) & (q <= t[hi]) & (gap > 0.0) & (gap <= max_interp_gap_s)
    if np.any(bracket):
        i0, i1 = lo[bracket], hi[bracket]
        w = ((q[bracket] - t[i0]) / gap[bracket])[:, None]
        d = p[i1] - p[i0]
        d[:, 2] = wrap_angle(d[:, 2])
        mixed = p[i0] + w * d
        mixed[:, 2] = wrap_angle(mixed[:, 2])
        out[bracket] = mixed
    exact = t[pick] == q  # a sample at the query time is taken as it is (p0 + 1.0 (p1 - p0) need not equal p1)
    out[exact] = p[pick[exact]]
    return out
