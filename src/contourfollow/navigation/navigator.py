"""Navigator: go to a goal around unknown obstacles, with the contour follower as the obstacle avoider.

The robot knows its laser, its odometry and the goal's position in its odometry frame. It drives towards the goal;
when an obstacle blocks its swept corridor it follows the obstacle's contour with a
:class:`~contourfollow.controller.follower.ContourFollower`, on the side that turns it towards the goal, until a
leave rule lets it drive towards the goal again:

* ``bug2``: back on the start-goal line (the m-line) after leaving it, nearer the goal than where it met the
  obstacle, with the way towards the goal free where the laser sees it;
* ``tangent`` (after TangentBug): the laser's range shows a point towards the goal nearer to it than the nearest
  point met so far on this contour, the robot being nearer the goal than where it met the contour (so the hit
  points come ever nearer the goal, as Bug2's do).

Back where it settled on the contour, heading the same way, without having left: it went round the obstacle, and
the goal cannot be reached (the loop is judged on odometry, with a tolerance that grows with the followed path).
The follower knows nothing of goals: the navigator only chooses its side, resets it at each new contour and passes
its commands on.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from contourfollow.controller.centre import CentreFollower
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams
from contourfollow.errors import InputError
from contourfollow.navigation import geometry as g
from contourfollow.navigation.params import NavigatorParams
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status

_DRIVE_BEARING_RAD = math.pi / 3  # the robot drives forward only with the goal this near ahead; it turns otherwise


class Behaviour(enum.IntEnum):
    """What the navigator is doing; the value is recorded per step."""

    GO_TO_GOAL = 0
    FOLLOW = 1
    REACHED = 2
    UNREACHABLE = 3


@dataclass(frozen=True)
class NavEvent:
    """A change of behaviour: at ``t_s`` the robot, at odometry ``(x_m, y_m)``, ``kind`` (``hit``, ``leave``,
    ``reached``, ``unreachable``), following on ``side`` (hit and leave), for ``reason``."""

    t_s: float
    kind: str
    x_m: float
    y_m: float
    side: str
    reason: str


class Navigator:
    """Go to ``goal_xy_m`` (odometry frame) with Bug2 or the tangent leave rule around contours followed by the
    paper's controller. A :class:`~contourfollow.sim.simulator.Controller`: ``reset()``, ``step(scan, odom_pose,
    t_s) -> (Command, Status)``; ``finished`` is true once the goal is reached or declared unreachable.

    Parameters
    ----------
    goal_xy_m : (float, float)
        The goal in the odometry frame, m.
    follower : FollowerParams, optional
        The contour follower's parameters (its ``side`` is chosen at each contour; speed and distance are used
        for the drive too).
    params : NavigatorParams, optional
        Leave rule and thresholds.
    followers : mapping, optional
        The wall followers to use, ``{"right": ..., "left": ...}``, each with ``reset()`` and ``step()`` and its side
        fixed (default: two :class:`ContourFollower` built from ``follower``; a baseline can take their place).

    Examples
    --------
    >>> nav = Navigator((5.0, 0.0))
    >>> ranges = np.full(181, np.inf)
    >>> cmd, status = nav.step(Scan(ranges, -np.pi / 2, np.pi / 180, 0.02, 8.0), Pose2D(0, 0, 0), 0.0)
    >>> nav.behaviour.name, round(cmd.v_mps, 2), round(cmd.omega_radps, 2)
    ('GO_TO_GOAL', 0.2, 0.0)
    """

    def __init__(
        self,
        goal_xy_m: tuple[float, float],
        follower: FollowerParams | None = None,
        params: NavigatorParams | None = None,
        followers: Mapping[str, Any] | None = None,
    ) -> None:
        goal = np.asarray(goal_xy_m, dtype=float)
        if goal.shape != (2,) or not np.all(np.isfinite(goal)):
            raise InputError(f"goal of Navigator must be two finite numbers (x_m, y_m); got {goal_xy_m!r}")
        self.goal_xy_m = goal
        self.follower_params = FollowerParams() if follower is None else follower
        self.nav = NavigatorParams() if params is None else params
        if not isinstance(self.follower_params, FollowerParams) or not isinstance(self.nav, NavigatorParams):
            raise InputError("Navigator needs FollowerParams and NavigatorParams")
        self.params = self.follower_params  # what the simulator reads d_des_m and v_mps from
        if followers is None and self.nav.side == "centre":  # the middle of corridors, first on the chosen side
            centre = dataclasses.replace(self.follower_params, side="centre")
            followers = {s: CentreFollower(centre, first_side=Side.parse(s)) for s in ("right", "left")}
        elif followers is None:
            followers = {
                s: ContourFollower(dataclasses.replace(self.follower_params, side=s)) for s in ("right", "left")
            }
        if set(followers) != {"right", "left"}:
            raise InputError(f"followers of Navigator must be keyed 'right' and 'left'; got {sorted(followers)}")
        self._followers = dict(followers)
        self.reset()

    # --- state -------------------------------------------------------------------------------------------------

    def reset(self) -> None:
        """Start afresh: the next step is the start of the m-line."""
        self.behaviour = Behaviour.GO_TO_GOAL
        self.behaviours: list[int] = []
        self.events: list[NavEvent] = []
        self.followed_m = 0.0  # along all contours
        self._start: np.ndarray | None = None
        self._side = "right"
        self._hit_xy = np.zeros(2)
        self._hit_goal_m = math.inf
        self._nearest_goal_m = math.inf
        self._contour_m = 0.0
        self._ref: tuple[np.ndarray, float] | None = None
        self._away = False
        self._off_line = False
        self._last_xy: np.ndarray | None = None
        for f in self._followers.values():
            f.reset()

    @property
    def finished(self) -> bool:
        """The goal was reached or declared unreachable: the run can end."""
        return self.behaviour in (Behaviour.REACHED, Behaviour.UNREACHABLE)

    @property
    def side(self) -> Side:
        """The side of the contour being (or last) followed."""
        return Side.parse(self._side)

    # --- the step ----------------------------------------------------------------------------------------------

    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        """One control step (see the class)."""
        if not isinstance(scan, Scan) or not isinstance(odom_pose, Pose2D):
            raise InputError("Navigator.step needs a Scan and a Pose2D")
        p = np.array([odom_pose.x_m, odom_pose.y_m])
        if self._start is None:
            self._start = p.copy()
        if self._last_xy is not None and self.behaviour is Behaviour.FOLLOW:
            ds = float(np.hypot(*(p - self._last_xy)))
            self.followed_m += ds
            self._contour_m += ds
        self._last_xy = p
        cmd, status = self._decide(scan, odom_pose, p, float(t_s))
        self.behaviours.append(int(self.behaviour))
        return cmd, status

    def _decide(self, scan: Scan, pose: Pose2D, p: np.ndarray, t_s: float) -> tuple[Command, Status]:
        fp, nav = self.follower_params, self.nav
        if self.finished:
            return self._stopped(t_s)
        to_goal = self.goal_xy_m - p
        dist = float(np.hypot(*to_goal))
        if dist <= nav.goal_tolerance_m:
            self._event(t_s, "reached", p, f"within {nav.goal_tolerance_m:g} m of the goal (odometry)")
            self.behaviour = Behaviour.REACHED
            return self._stopped(t_s)
        pts, beam_angles = g.scan_points(scan, fp.laser_mount)
        bearing = g.wrap(math.atan2(to_goal[1], to_goal[0]) - pose.theta_rad)
        half = self._half_width_m()
        rng_m = float(scan.range_max_m)
        if self.behaviour is Behaviour.FOLLOW:
            self._nearest_goal_m = min(self._nearest_goal_m, dist)
            if self._closed_loop(p, pose.theta_rad):
                self._event(
                    t_s,
                    "unreachable",
                    p,
                    f"back where the contour was met after {self._contour_m:.1f} m of following, without a leave",
                )
                self.behaviour = Behaviour.UNREACHABLE
                return self._stopped(t_s)
            reason = self._leave_reason(p, dist, bearing, pts, beam_angles, half, rng_m)
            if reason is None:
                cmd, status = self._followers[self._side].step(scan, pose, t_s)
                if self._ref is None and self._contour_m >= nav.loop_reference_m and status.mode is Mode.WALL_FOLLOWING:
                    self._ref = (p.copy(), pose.theta_rad)  # settled on the contour: the loop's reference
                return cmd, status
            self._event(t_s, "leave", p, reason)
            self.behaviour = Behaviour.GO_TO_GOAL
        ahead = g.corridor_free_m(pts, 0.0, half, rng_m)
        hit_m = fp.d_des_m + nav.hit_margin_m
        if ahead < hit_m and ahead < dist and abs(bearing) < _DRIVE_BEARING_RAD:  # turning on the spot hits nothing
            self._side = (
                g.side_towards_goal(pts, bearing, half, hit_m + nav.leave_clear_m, rng_m)
                if nav.side in ("auto", "centre")
                else nav.side
            )
            self._hit_xy = p.copy()
            self._hit_goal_m = dist
            self._nearest_goal_m = dist
            self._contour_m = 0.0
            self._ref, self._away, self._off_line = None, False, False
            self._event(t_s, "hit", p, f"obstacle {ahead:.2f} m ahead; keeping it on the {self._side}")
            self.behaviour = Behaviour.FOLLOW
            follower = self._followers[self._side]
            follower.reset()
            return follower.step(scan, pose, t_s)
        return self._drive(bearing, ahead, hit_m, t_s)

    def _drive(self, bearing: float, ahead_m: float, hit_m: float, t_s: float) -> tuple[Command, Status]:
        """Turn towards the goal, moving forward only while it lies ahead; slow down before an obstacle."""
        fp = self.follower_params
        omega_max = fp.limits.omega_max_radps
        omega = max(-omega_max, min(omega_max, self.nav.heading_gain_per_s * bearing))
        v = fp.v_mps * max(0.0, math.cos(bearing)) ** 2 if abs(bearing) < _DRIVE_BEARING_RAD else 0.0
        v = min(v, max(0.05, ahead_m - hit_m + 0.1))
        status = Status(Mode.CIRCLE, self.side, None, None, "navigator: towards the goal", t_s, False)
        return Command(v, omega), status

    def _stopped(self, t_s: float) -> tuple[Command, Status]:
        what = "goal reached" if self.behaviour is Behaviour.REACHED else "goal unreachable"
        return Command(0.0, 0.0), Status(Mode.STOPPED, self.side, None, None, f"navigator: {what}", t_s, False)

    def _half_width_m(self) -> float:
        return float(self.follower_params.protect.footprint_radius_m) + self.nav.corridor_margin_m

    def _event(self, t_s: float, kind: str, p: np.ndarray, reason: str) -> None:
        self.events.append(NavEvent(t_s, kind, float(p[0]), float(p[1]), self._side, reason))

    # --- the rules ---------------------------------------------------------------------------------------------

    def _leave_reason(
        self,
        p: np.ndarray,
        dist: float,
        bearing: float,
        pts: np.ndarray,
        beam_angles: np.ndarray,
        half: float,
        rng_m: float,
    ) -> str | None:
        """Why the contour may be left now, or None."""
        nav = self.nav
        if self._contour_m < nav.min_follow_m:
            return None
        seen = g.in_view(bearing, beam_angles, math.radians(5.0))
        free = g.corridor_free_m(pts, bearing, half, rng_m) if seen else 0.0
        need = min(dist, self.follower_params.d_des_m + nav.hit_margin_m + nav.leave_clear_m)
        if nav.strategy == "bug2":  # the way towards the goal is checked where the laser sees it
            assert self._start is not None
            off = g.line_distance_m(p, self._start, self.goal_xy_m)
            self._off_line = self._off_line or off > 2.0 * nav.mline_tolerance_m  # left the m-line since the hit
            if (
                self._off_line
                and off <= nav.mline_tolerance_m
                and dist <= self._hit_goal_m - nav.leave_progress_m
                and (free >= need or not seen)
            ):
                return f"on the m-line {self._hit_goal_m - dist:.2f} m nearer the goal than the hit point"
            return None
        if free < need:
            return None
        reach = max(0.0, dist - free) if free < rng_m else max(0.0, dist - rng_m)
        # nearer the goal than the hit point too: the hit points come ever nearer, no cycle between contours
        if reach <= self._nearest_goal_m - nav.leave_progress_m and dist <= self._hit_goal_m - nav.leave_progress_m:
            return f"the laser reaches {reach:.2f} m from the goal; nearest on the contour {self._nearest_goal_m:.2f} m"
        return None

    def _closed_loop(self, p: np.ndarray, theta: float) -> bool:
        """Whether the robot is back at the reference pose it took on this contour (the contour gone round)."""
        nav = self.nav
        if self._ref is None:
            return False
        tol = min(3.0 * nav.loop_tolerance_m, nav.loop_tolerance_m + nav.loop_drift_frac * self._contour_m)
        d = float(np.hypot(*(p - self._ref[0])))
        if d > 2.0 * tol:
            self._away = True
        return self._away and d <= tol and abs(g.wrap(theta - self._ref[1])) <= nav.loop_heading_rad


def behaviour_shares(behaviours: np.ndarray) -> dict[str, float]:
    """Share of the steps in each :class:`Behaviour` (lower-case names; they sum to 1 for a non-empty run).

    Examples
    --------
    >>> behaviour_shares(np.array([0, 0, 1, 2]))
    {'go_to_goal': 0.5, 'follow': 0.25, 'reached': 0.25, 'unreachable': 0.0}
    """
    n = max(1, behaviours.size)
    return {b.name.lower(): float(np.count_nonzero(behaviours == b.value)) / n for b in Behaviour}
