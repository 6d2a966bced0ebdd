"""Corridor centre: hold the middle of a corridor with the paper's wall-following law.

The paper's introduction proposes it: "navigation along corridors by setting a desired distance relative to the
centre of the corridor". :class:`CentreFollower` measures both walls in every scan (:func:`side_wall`), holds the
corridor's half width (:class:`CorridorWidth`) and follows one of the walls with a
:class:`~contourfollow.controller.follower.ContourFollower` whose desired distance is that half width. Where the
followed wall opens (a door, a junction) and the other wall is there, it follows the other; where both open it is
one-wall following, with the same switching logic. The half width moves only where both walls are seen and agree,
so a door or a junction on either side does not pull the robot across.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from contourfollow.controller.follower import ContourFollower, check_params, check_step_inputs
from contourfollow.controller.params import CentreParams, FollowerParams
from contourfollow.errors import InputError
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status

#: the half width is kept this far above the guard zone's lateral reach (the follower's distance must exceed it)
_HALF_WIDTH_MARGIN_M = 0.05


class SideWall(NamedTuple):
    """One side's wall as a scan shows it: perpendicular distance from the robot centre (m), the line's angle to
    the robot's heading (rad) and the share of the window's beams on the line; ``seen`` when the share and the
    angle pass :class:`~contourfollow.controller.params.CentreParams`."""

    distance_m: float
    angle_rad: float
    share: float
    seen: bool


_UNSEEN = SideWall(math.nan, math.nan, 0.0, False)


def side_wall(points_xy: np.ndarray, beam_angles_rad: np.ndarray, sign: int, p: CentreParams) -> SideWall:
    """The wall on side ``sign`` (+1 right, -1 left) from robot-frame points and their beam angles.

    The line with the most returns within ``p.inlier_m`` among those through pairs of returns half the window
    apart (a deterministic RANSAC: false echoes and a door frame do not tilt it), refitted by total least squares
    on its inliers.

    Examples
    --------
    >>> a = np.radians(np.arange(-110, -69))  # a wall 1 m to the right, parallel to the heading
    >>> pts = np.column_stack((-np.tan(a + np.pi / 2), -np.ones(a.size)))
    >>> w = side_wall(pts, a, +1, CentreParams())
    >>> round(w.distance_m, 6), round(w.angle_rad, 6), w.seen
    (1.0, 0.0, True)
    """
    perp = -sign * math.pi / 2
    half = math.radians(p.window_deg)
    in_window = np.abs(beam_angles_rad - perp) <= half + 1e-9
    n_window = int(np.count_nonzero(in_window))
    pts = points_xy[in_window]
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) <= p.max_half_width_m / math.cos(half)]
    if n_window == 0 or pts.shape[0] < 3:
        return _UNSEEN
    n = pts.shape[0]
    k = n // 2
    a, b = pts[: n - k], pts[k:]
    d = b - a
    normals = np.column_stack((-d[:, 1], d[:, 0])) / np.hypot(d[:, 0], d[:, 1])[:, None]
    offsets = np.einsum("ij,ij->i", normals, a)
    counts = np.count_nonzero(np.abs(pts @ normals.T - offsets) <= p.inlier_m, axis=0)
    best = int(np.argmax(counts))
    inliers = pts[np.abs(pts @ normals[best] - offsets[best]) <= p.inlier_m]
    if inliers.shape[0] < 3:
        return _UNSEEN
    centre = inliers.mean(axis=0)
    _, _, vt = np.linalg.svd(inliers - centre, full_matrices=False)
    direction, normal = vt[0], vt[1]
    inliers = pts[np.abs((pts - centre) @ normal) <= p.inlier_m]
    angle = math.atan2(direction[1], direction[0])
    angle = (angle + math.pi / 2) % math.pi - math.pi / 2  # a line's angle, in [-pi/2, pi/2)
    distance = abs(float(centre @ normal))
    share = inliers.shape[0] / n_window
    seen = share >= p.min_inlier_share and abs(angle) <= math.radians(p.max_wall_angle_deg)
    return SideWall(distance, angle, share, bool(seen))


class CorridorWidth:
    """The corridor's half width, from the two walls where both are seen and parallel (see
    :class:`~contourfollow.controller.params.CentreParams`).

    Examples
    --------
    >>> w = CorridorWidth(CentreParams(), dt_s=0.1, lo_m=0.3, initial_m=0.5)
    >>> right, left = SideWall(0.8, 0.0, 1.0, True), SideWall(1.2, 0.01, 1.0, True)
    >>> round(w.update(right, left, moved_m=0.02), 3)  # the first measurement is taken as it is
    1.0
    """

    def __init__(self, p: CentreParams, dt_s: float, lo_m: float, initial_m: float) -> None:
        self.p, self.dt_s, self.lo_m = p, float(dt_s), float(lo_m)
        self.half_m = max(self.lo_m, float(initial_m))
        self.measured = False
        self._pending_m = 0.0  # travel over which a jump of the half width has been seen

    def update(self, right: SideWall, left: SideWall, moved_m: float) -> float:
        """Take one scan's walls (and the odometry's travel since the last scan); return the half width."""
        p = self.p
        both = right.seen and left.seen and abs(right.angle_rad - left.angle_rad) <= math.radians(p.parallel_deg)
        if not both:
            return self.half_m
        new = max(self.lo_m, 0.5 * (right.distance_m + left.distance_m))
        if not self.measured:
            self.half_m, self.measured = new, True
            return self.half_m
        if abs(new - self.half_m) > p.width_jump_m:
            self._pending_m += moved_m
            if self._pending_m < p.width_settle_m:
                return self.half_m
        else:
            self._pending_m = 0.0
        self.half_m += (new - self.half_m) * min(1.0, self.dt_s / p.width_tau_s)
        return self.half_m


def _scan_points(scan: Scan, mount: Pose2D) -> tuple[np.ndarray, np.ndarray]:
    """Robot-frame end-points of every beam (NaN where no return) and the beams' robot-frame angles."""
    a = scan.angles_rad() + mount.theta_rad
    r = np.where(scan.valid_mask(), scan.ranges_m, np.nan)
    return np.column_stack((mount.x_m + r * np.cos(a), mount.y_m + r * np.sin(a))), a


class CentreFollower:
    """Hold the middle of a corridor (``params.side == "centre"``): the paper's wall-following law on one wall at
    the corridor's half width, with the other wall taking over where the followed one opens.

    The API is :class:`~contourfollow.controller.follower.ContourFollower`'s: ``step(scan, odom_pose, t_s) ->
    (Command, Status)``, ``reset()``, ``side`` (the wall followed now) and ``turn_response``; ``half_width_m`` is
    the held half width. Status notes say when the followed wall changed. ``first_side`` is the wall followed
    first (default: the right one, or the left when only it is seen at the first step).

    Examples
    --------
    >>> from contourfollow.controller.params import preset
    >>> f = CentreFollower(dataclasses.replace(preset("default"), side="centre"))
    >>> a = np.radians(np.arange(-90, 91))
    >>> ranges = np.full(a.size, np.inf)  # walls 0.8 m to the right and 1.2 m to the left, nothing ahead
    >>> side = np.abs(a) > np.radians(45)
    >>> ranges[side] = np.where(a[side] < 0, 0.8, 1.2) / np.abs(np.sin(a[side]))
    >>> cmd, status = f.step(Scan(ranges, -np.pi / 2, np.pi / 180, 0.02, 8.0), Pose2D(0, 0, 0), 0.0)
    >>> status.side.name, round(f.half_width_m, 3), round(status.estimate.d_err_m, 3), cmd.omega_radps > 0
    ('RIGHT', 1.0, 0.2, True)
    """

    def __init__(self, params: FollowerParams | None = None, first_side: Side | None = None) -> None:
        params = check_params(params)
        if params.side != "centre":
            raise InputError(f"CentreFollower needs params with side 'centre'; got {params.side!r}")
        if first_side is not None and not isinstance(first_side, Side):
            raise InputError(f"first_side of CentreFollower must be a Side or None; got {first_side!r}")
        self.params, self.first_side = params, first_side
        self._lo_m = params.guard.d_lat_m + _HALF_WIDTH_MARGIN_M
        self._followers = {
            s: ContourFollower(dataclasses.replace(params, side=s.value, d_des_m=max(self._lo_m, params.d_des_m)))
            for s in (Side.RIGHT, Side.LEFT)
        }
        self.reset()

    def reset(self) -> None:
        """Forget everything: the next step starts a new run."""
        for f in self._followers.values():
            f.reset()
        self._width = CorridorWidth(self.params.centre, self.params.dt_s, self._lo_m, self.params.d_des_m)
        self._active: Side | None = None
        self._unseen = 0
        self._mode = Mode.WALL_FOLLOWING
        self._last_xy: tuple[float, float] | None = None

    @property
    def side(self) -> Side | None:
        """The wall followed now (None before the first step)."""
        return self._active

    @property
    def half_width_m(self) -> float:
        """The held half width of the corridor (the desired distance to the followed wall)."""
        return self._width.half_m

    @property
    def turn_response(self) -> float:
        """The followed wall's controller's turn-response measure (see ``ContourFollower.turn_response``)."""
        return self._followers[self._active or Side.RIGHT].turn_response

    def warm_up(self) -> None:
        """Compile the step now (see ``ContourFollower.warm_up``) and forget the made-up scan."""
        for f in self._followers.values():
            f.warm_up()
        self.reset()

    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        """One control step (see the class)."""
        check_step_inputs(scan, odom_pose, t_s)
        pts, angles = _scan_points(scan, self.params.laser_mount)
        p = self.params.centre
        walls = {s: side_wall(pts, angles, s.sign, p) for s in (Side.RIGHT, Side.LEFT)}
        xy = (float(odom_pose.x_m), float(odom_pose.y_m))
        moved = 0.0 if self._last_xy is None else math.hypot(xy[0] - self._last_xy[0], xy[1] - self._last_xy[1])
        self._last_xy = xy
        half = self._width.update(walls[Side.RIGHT], walls[Side.LEFT], moved)
        notes: tuple[str, ...] = ()
        if self._active is None:
            only_left = walls[Side.LEFT].seen and not walls[Side.RIGHT].seen
            self._active = self.first_side or (Side.LEFT if only_left else Side.RIGHT)
        other = Side.LEFT if self._active is Side.RIGHT else Side.RIGHT
        self._unseen = 0 if walls[self._active].seen else self._unseen + 1
        # a corner is the followed wall's controller's to turn: the other wall takes over in wall following only
        if self._unseen >= p.open_scans and walls[other].seen and self._mode is Mode.WALL_FOLLOWING:
            self._followers[other].reset()
            notes = (f"corridor centre: the {self._active.value} wall opened; following the {other.value} wall",)
            self._active, self._unseen = other, 0
        follower = self._followers[self._active]
        follower.set_distance(half)
        cmd, status = follower.step(scan, odom_pose, t_s)
        self._mode = status.mode
        if notes:
            status = dataclasses.replace(status, notes=status.notes + notes)
        return cmd, status


def follower_for(params: FollowerParams | None = None) -> ContourFollower | CentreFollower:
    """The controller ``params`` ask for: a :class:`CentreFollower` for ``side = "centre"``, a
    :class:`~contourfollow.controller.follower.ContourFollower` otherwise."""
    params = check_params(params)
    return CentreFollower(params) if params.side == "centre" else ContourFollower(params)
