"""Open-loop replay: recorded scans and poses through the controller, recording what it would have done.

The robot moves as recorded; each scan is given to :meth:`ContourFollower.step` with the robot pose at the scan's
time (the readers interpolate the odometry there, see :mod:`contourfollow.io`) and the scan's stamp as ``t_s``.
A scan without a pose is skipped (not given to the controller) and counted. What the controller would have
commanded, its mode, its wall estimate and the raw per-beam wall angles of each scan are kept per scan in a
:class:`ReplayResult`; :mod:`contourfollow.replay.stats` turns it into metrics.

Examples
--------
>>> from contourfollow.io.detect import read_log
>>> rec, fmt = read_log("intel-corrected.log.gz")  # doctest: +SKIP
>>> res = replay(rec, replay_params(rec, "default"), name="intel", fmt=fmt)  # doctest: +SKIP
>>> res.to_csv("trace.csv")  # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from contourfollow.controller import perception
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.geometry import circular_mean, to_world, wrap_angle
from contourfollow.controller.params import FollowerParams, preset
from contourfollow.errors import InputError
from contourfollow.io.recording import Recording
from contourfollow.types import Mode, Pose2D, Side

SKIPPED = -1  # mode value of a scan that was not given to the controller
#: largest range whose end-point is kept for the world-frame plot, m (far returns through doors add only noise)
PLOT_RANGE_M = 30.0


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """One row per recorded scan (skipped scans included, with ``used`` False and NaN outputs).

    ``raw_angles_rad[i]`` holds the world-frame wall angle of eq. 3 from each of the filter's beams
    (``kalman.first_beam_deg..last_beam_deg``) of scan ``i``, before any curvature correction; ``line_angle_rad``
    and ``line_rms_m`` are the direction (along travel, world frame) and RMS residual of a total-least-squares line
    through the wall end-points of beams 0..last; ``heading_change_rad`` the odometry heading change from the
    previous used scan. ``endpoints_xy`` holds the world-frame end-points of every valid return within
    :data:`PLOT_RANGE_M` of the used scans (float32).
    """

    name: str
    fmt: str
    source: str
    params: FollowerParams
    t_s: np.ndarray
    used: np.ndarray
    pose: np.ndarray
    n_beams: np.ndarray
    v_cmd_mps: np.ndarray
    omega_cmd_radps: np.ndarray
    mode: np.ndarray
    side_sign: np.ndarray
    d_wall_est_m: np.ndarray
    theta_err_rad: np.ndarray
    d_err_m: np.ndarray
    theta_wall_rad: np.ndarray
    theta_wall_rate_radps: np.ndarray
    variance_rad2: np.ndarray
    saturated: np.ndarray
    d000_m: np.ndarray
    wall_found: np.ndarray
    wall_lost: np.ndarray
    guard_hit: np.ndarray
    raw_angles_rad: np.ndarray
    line_angle_rad: np.ndarray
    line_rms_m: np.ndarray
    heading_change_rad: np.ndarray
    switch_t_s: np.ndarray
    switch_from: np.ndarray
    switch_to: np.ndarray
    switch_reason: tuple[str, ...]
    endpoints_xy: np.ndarray
    warnings: tuple[str, ...] = ()
    truncated: bool = False

    @property
    def n_scans(self) -> int:
        """Number of rows (scans read, used or skipped)."""
        return int(self.t_s.size)

    def raw_angle_mean_rad(self) -> np.ndarray:
        """Circular mean of each scan's raw per-beam wall angles (NaN without any)."""
        return np.array(
            [circular_mean(np.ascontiguousarray(row, dtype=float), len(row)) for row in self.raw_angles_rad],
            dtype=float,
        )

    def to_csv(self, path: str | Path, straight: np.ndarray | None = None) -> None:
        """Write one row per scan with fixed ``%.6f`` formatting; ``straight`` adds the straight-stretch flag."""
        cols: list[tuple[str, np.ndarray, str]] = [
            ("t_s", self.t_s, "%.6f"),
            ("used", self.used, "%d"),
            ("n_beams", self.n_beams, "%d"),
            ("x_m", self.pose[:, 0], "%.6f"),
            ("y_m", self.pose[:, 1], "%.6f"),
            ("theta_rad", self.pose[:, 2], "%.6f"),
            ("v_cmd_mps", self.v_cmd_mps, "%.6f"),
            ("omega_cmd_radps", self.omega_cmd_radps, "%.6f"),
            ("mode", self.mode, "%d"),
            ("side_sign", self.side_sign, "%d"),
            ("d_wall_est_m", self.d_wall_est_m, "%.6f"),
            ("theta_err_rad", self.theta_err_rad, "%.6f"),
            ("d_err_m", self.d_err_m, "%.6f"),
            ("theta_wall_rad", self.theta_wall_rad, "%.6f"),
            ("theta_wall_rate_radps", self.theta_wall_rate_radps, "%.6f"),
            ("variance_rad2", self.variance_rad2, "%.6g"),
            ("saturated", self.saturated, "%d"),
            ("d000_m", self.d000_m, "%.6f"),
            ("wall_found", self.wall_found, "%d"),
            ("wall_lost", self.wall_lost, "%d"),
            ("guard_hit", self.guard_hit, "%d"),
            ("raw_angle_mean_rad", self.raw_angle_mean_rad(), "%.6f"),
            ("raw_beams", np.isfinite(self.raw_angles_rad).sum(axis=1), "%d"),
            ("line_angle_rad", self.line_angle_rad, "%.6f"),
            ("line_rms_m", self.line_rms_m, "%.6f"),
        ]
        if straight is not None:
            cols.append(("straight", np.asarray(straight), "%d"))
        table = (
            np.column_stack([np.asarray(c[1], dtype=float) for c in cols]) if self.n_scans else np.zeros((0, len(cols)))
        )
        np.savetxt(
            path, table, fmt=[c[2] for c in cols], delimiter=",", header=",".join(c[0] for c in cols), comments=""
        )


def replay_params(
    recording: Recording,
    preset_name: str = "default",
    *,
    distance_m: float | str | None = None,
    speed_mps: float | str | None = None,
    side: str | None = None,
) -> FollowerParams:
    """Controller parameters for replaying ``recording``: a preset, overrides, and the recording's laser mount.

    ``distance_m="auto"`` takes the median perpendicular range on the followed side over the recording (with
    ``side`` ``"auto"`` or None, the side whose median is smaller, which is then fixed); ``speed_mps="auto"`` the
    median recorded speed between used scans. ``None`` keeps the preset's value. A speed above the preset's
    ``limits.v_max_mps`` raises that limit with it, as ``contourfollow run --speed`` does.
    """
    p = dataclasses.replace(preset(preset_name), laser_mount=recording.laser_mount)
    changes: dict[str, Any] = {}
    if side is not None:
        changes["side"] = side
    if isinstance(distance_m, str):
        chosen, d = typical_wall_distance(recording, side if side not in (None, "auto") else None)
        changes.update(d_des_m=d, side=chosen.value)
    elif distance_m is not None:
        changes["d_des_m"] = float(distance_m)
    v = recorded_speed_mps(recording) if isinstance(speed_mps, str) else speed_mps
    if v is not None:
        changes["v_mps"] = float(v)
        if v > p.limits.v_max_mps:
            changes["limits"] = dataclasses.replace(p.limits, v_max_mps=float(v))
    return dataclasses.replace(p, **changes) if changes else p


def typical_wall_distance(recording: Recording, side: str | None = None) -> tuple[Side, float]:
    """Median range of the perpendicular beam (robot centre, 90 deg to the side) over the scans, m.

    With ``side`` None, both sides are measured and the nearer one (smaller median) is returned.

    Raises
    ------
    InputError
        When no scan sees a wall beside the robot.
    """
    sides = [Side.parse(side)] if side is not None else [Side.RIGHT, Side.LEFT]
    alphas = np.radians([0.0, 180.0])
    d = np.array(
        [perception.sample_ranges_of(perception.points_of(s, recording.laser_mount), alphas) for s in recording.scans]
    ).reshape(-1, 2)
    medians = {}
    for s in sides:
        col = d[:, 0 if s is Side.RIGHT else 1]
        col = col[np.isfinite(col)]
        medians[s] = float(np.median(col)) if col.size else math.inf
    best = min(medians, key=lambda s: medians[s])
    if not math.isfinite(medians[best]):
        raise InputError(f"--distance auto: no scan sees a wall beside the robot on the {best.value} side")
    return best, medians[best]


def recorded_speed_mps(recording: Recording) -> float:
    """Median speed between consecutive scans that have poses and distinct stamps, m/s."""
    ok = np.all(np.isfinite(recording.poses), axis=1)
    t, xy = recording.stamps_s()[ok], recording.poses[ok, :2]
    dt = np.diff(t)
    keep = dt > 0
    if not np.any(keep):
        raise InputError("--speed auto: the recording has no two posed scans with different stamps")
    return float(np.median(np.hypot(*np.diff(xy, axis=0)[keep].T) / dt[keep]))


def line_fit(points_xy: np.ndarray) -> tuple[float, float]:
    """Direction (rad, +x pointing half-plane) and RMS orthogonal residual (m) of the TLS line through the points.

    Rows with NaN are ignored; fewer than three points give ``(nan, nan)``.

    Examples
    --------
    >>> pts = np.array([[0.0, -1.0], [1.0, -1.0], [2.0, -1.02], [3.0, -1.0]])
    >>> a, rms = line_fit(pts)
    >>> round(a, 3), round(rms, 4)
    (-0.002, 0.0084)
    """
    p = np.asarray(points_xy, dtype=float)
    p = p[np.all(np.isfinite(p), axis=1)]
    if p.shape[0] < 3:
        return math.nan, math.nan
    q = p - p.mean(axis=0)
    evals, evecs = np.linalg.eigh(q.T @ q / q.shape[0])
    dx, dy = evecs[:, 1]
    if dx < 0 or (dx == 0 and dy < 0):
        dx, dy = -dx, -dy
    return float(math.atan2(dy, dx)), float(math.sqrt(max(evals[0], 0.0)))


def _world_endpoints(recording: Recording, index: int, pose: Pose2D) -> np.ndarray:
    scan = recording.scans[index]
    pts = perception.points_of(scan, recording.laser_mount).xy_m
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) <= PLOT_RANGE_M]
    return to_world(pose, pts).astype(np.float32)


def replay(
    recording: Recording,
    params: FollowerParams,
    *,
    name: str = "log",
    fmt: str = "",
    max_scans: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> ReplayResult:
    """Run the controller open loop over a recording.

    Parameters
    ----------
    recording : Recording
        Scans in stamp order with the robot pose at each (a NaN row: skipped).
    params : FollowerParams
        Controller parameters (see :func:`replay_params`; ``laser_mount`` should be the recording's).
    name, fmt : str
        Log name and format, carried into the result.
    max_scans : int, optional
        Replay only the first ``max_scans`` scans.
    progress : callable, optional
        Called with the fraction done (0..1).

    Returns
    -------
    ReplayResult
    """
    if max_scans is not None and max_scans < 1:
        raise InputError(f"max_scans must be >= 1; got {max_scans}")
    n = recording.n_scans if max_scans is None else min(max_scans, recording.n_scans)
    if n == 0:
        raise InputError(f"{recording.source or 'the recording'} holds no scans")
    if not np.all(np.isfinite(recording.poses[:n]), axis=1).any():
        notes = "; ".join(recording.warnings) or "no odometry"
        raise InputError(f"none of the {n} scans of {recording.source or 'the recording'} has a pose near it ({notes})")
    kal = params.kalman
    k = kal.last_beam_deg - kal.first_beam_deg + 1
    nan = np.full(n, np.nan)
    out = {
        key: nan.copy()
        for key in (
            "v_cmd_mps",
            "omega_cmd_radps",
            "d_wall_est_m",
            "theta_err_rad",
            "d_err_m",
            "theta_wall_rad",
            "theta_wall_rate_radps",
            "variance_rad2",
            "d000_m",
            "line_angle_rad",
            "line_rms_m",
            "heading_change_rad",
        )
    }
    raw = np.full((n, k), np.nan)
    mode = np.full(n, SKIPPED, np.int8)
    side_sign = np.zeros(n, np.int8)
    flags = {key: np.zeros(n, bool) for key in ("used", "saturated", "wall_found", "wall_lost", "guard_hit")}
    events: list[tuple[float, int, int, str]] = []
    points: list[np.ndarray] = []
    follower = ContourFollower(params)
    prev_mode, prev_heading = None, math.nan
    every = max(1, n // 100)
    for i in range(n):
        pose = recording.pose_at(i)
        if pose is not None:
            scan = recording.scans[i]
            cmd, st = follower.step(scan, pose, scan.stamp_s)
            flags["used"][i], flags["saturated"][i] = True, st.saturated
            mode[i], side_sign[i] = int(st.mode), st.side.sign
            out["v_cmd_mps"][i], out["omega_cmd_radps"][i] = cmd.v_mps, cmd.omega_radps
            out["heading_change_rad"][i] = abs(float(wrap_angle(pose.theta_rad - prev_heading)))
            prev_heading = pose.theta_rad
            e = st.estimate
            if e is not None:
                for key, value in (
                    ("d_wall_est_m", e.d_wall_m),
                    ("theta_err_rad", e.theta_err_rad),
                    ("d_err_m", e.d_err_m),
                    ("theta_wall_rad", e.theta_wall_rad),
                    ("theta_wall_rate_radps", e.theta_wall_rate_radps),
                    ("variance_rad2", e.variance_rad2),
                ):
                    out[key][i] = value
            obs = st.observation
            if obs is not None:
                out["d000_m"][i] = obs.d000_m
                flags["wall_found"][i], flags["wall_lost"][i] = obs.wall_found, obs.wall_lost
                flags["guard_hit"][i] = obs.guard_hit
                raw[i] = obs.beam_angles_rad[kal.first_beam_deg : kal.last_beam_deg + 1]
                a, rms = line_fit(obs.points_xy_m)
                out["line_angle_rad"][i] = wrap_angle(a + pose.theta_rad) if math.isfinite(a) else math.nan
                out["line_rms_m"][i] = rms
            if prev_mode is not None and int(st.mode) != prev_mode:
                events.append((scan.stamp_s, prev_mode, int(st.mode), st.switch_reason))
            prev_mode = int(st.mode)
            points.append(_world_endpoints(recording, i, pose))
        if progress is not None and (i % every == 0 or i == n - 1):
            progress((i + 1) / n)
    ev = list(zip(*events, strict=True)) if events else [(), (), (), ()]
    return ReplayResult(
        name=name,
        fmt=fmt,
        source=str(recording.source or ""),
        params=params,
        t_s=recording.stamps_s()[:n],
        pose=np.array(recording.poses[:n]),
        n_beams=recording.beam_counts()[:n],
        mode=mode,
        side_sign=side_sign,
        raw_angles_rad=raw,
        switch_t_s=np.array(ev[0], float),
        switch_from=np.array(ev[1], int),
        switch_to=np.array(ev[2], int),
        switch_reason=tuple(ev[3]),
        endpoints_xy=np.concatenate(points) if points else np.empty((0, 2), np.float32),
        warnings=recording.warnings,
        truncated=n < recording.n_scans,
        **out,
        **flags,
    )


def mode_name(value: int) -> str:
    """``"wall_following"``, ``"reorientation"``, ``"circle"``, ``"stopped"`` or ``"skipped"``."""
    return "skipped" if value == SKIPPED else Mode(value).name.lower()
