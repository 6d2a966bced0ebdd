"""State-machine wall follower, after the Crazyflie wall-following demo and the bug algorithms, for a unicycle.

Written from the published behaviour: drive forward until a wall; turn on the spot to find it; align with it;
follow it with a proportional distance correction; rotate on the spot at an inner corner; go round an open corner on
an arc of radius R. The Crazyflie corrects its distance with a sideways velocity; a unicycle cannot, so here the
correction is a turn rate, omega = side_sign (kp (d_des - D) - ka alpha), with the heading away from the wall alpha
from two beams as in the F1TENTH lab (beam b perpendicular to the side, beam a at theta from it towards the front,
D = b cos alpha). "Ahead is blocked" means a return inside the corridor |y| <= front_half_width closer than
d_des + front_margin.

States and the Mode they report: FORWARD (no wall yet, straight ahead: CIRCLE, the paper's circle of infinite
radius), FIND_WALL, ALIGN and CORNER (turns on the spot: REORIENTATION), FOLLOW (WALL_FOLLOWING), ARC (CIRCLE).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from contourfollow.controller import perception
from contourfollow.controller.geometry import wrap_angle
from contourfollow.controller.params import FollowerParams
from contourfollow.evaluation.baselines import _common as c
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status

_DEG = math.pi / 180.0
_CLEAR_HYSTERESIS_M = 0.05  # ahead is clear again only this much beyond the blocking distance


class State(enum.Enum):
    FORWARD = "forward"
    FIND_WALL = "turn to find the wall"
    ALIGN = "align with the wall"
    FOLLOW = "follow the wall"
    CORNER = "rotate in the corner"
    ARC = "arc round the open corner"


MODE_OF = {
    State.FORWARD: Mode.CIRCLE,
    State.FIND_WALL: Mode.REORIENTATION,
    State.ALIGN: Mode.REORIENTATION,
    State.FOLLOW: Mode.WALL_FOLLOWING,
    State.CORNER: Mode.REORIENTATION,
    State.ARC: Mode.CIRCLE,
}


@dataclass(frozen=True)
class StateMachineParams(c.BaselineParams):
    """Gains and thresholds of :class:`StateMachineFollower` (defaults: the grid search of docs/baselines.md), after
    the fields of :class:`~contourfollow.evaluation.baselines._common.BaselineParams`.

    Parameters
    ----------
    kp_radps_per_m : float
        Turn rate per metre of distance error while following.
    ka_radps_per_rad : float
        Turn rate per radian of heading away from the wall, while following and aligning.
    turn_rate_radps : float
        Rate of the turns on the spot.
    theta_deg : float
        Angle between the two wall beams, in (0, 90).
    front_margin_m, front_half_width_m : float
        Ahead is blocked by a return within d_des + front_margin inside the corridor |y| <= front_half_width (the
        robot's half-width and a margin; less than d_des, or the followed wall itself blocks the way).
    lost_margin_m, found_margin_m : float
        The wall is lost when D > d_des + lost_margin (or beam b has no return), found when D < d_des + found_margin.
    align_tol_deg : float
        Aligned when |alpha| is below this.
    arc_radius_m : float or None
        Radius R of the arc round open corners; None means d_des.
    """

    kp_radps_per_m: float = 8.0
    ka_radps_per_rad: float = 4.0
    turn_rate_radps: float = 0.5
    theta_deg: float = 45.0
    front_margin_m: float = 0.05
    front_half_width_m: float = 0.28
    lost_margin_m: float = 0.1
    found_margin_m: float = 0.1
    align_tol_deg: float = 10.0
    arc_radius_m: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        c.check_positive(
            self,
            "kp_radps_per_m",
            "ka_radps_per_rad",
            "turn_rate_radps",
            "front_half_width_m",
            "lost_margin_m",
            "found_margin_m",
            "align_tol_deg",
        )
        c.check_non_negative(self, "front_margin_m")
        c.check(self, "theta_deg", c.is_number(self.theta_deg) and 0.0 < self.theta_deg < 90.0, "in (0, 90)")
        c.check(self, "found_margin_m", self.found_margin_m <= self.lost_margin_m, "<= lost_margin_m")
        c.check(self, "front_half_width_m", self.front_half_width_m < self.d_des_m, f"< d_des_m ({self.d_des_m})")
        if self.arc_radius_m is not None:
            c.check_positive(self, "arc_radius_m")

    @classmethod
    def from_follower(cls, base: FollowerParams, **changes: object) -> StateMachineParams:
        """The tuned defaults with a scenario's distance, speed, side, period, mount and limits; the corridor ahead
        is as wide as the paper's guard zone (``guard.d_lat_m``: the robot's half-width and a margin)."""
        return c.replace_checked(cls(), {**c.common_from(base), "front_half_width_m": base.guard.d_lat_m, **changes})

    @property
    def radius_m(self) -> float:
        return self.d_des_m if self.arc_radius_m is None else self.arc_radius_m


@dataclass(frozen=True)
class _Seen:
    """What one scan shows: the wall on the side (D, alpha; NaN when missing) and the free distance ahead."""

    d_m: float
    alpha_rad: float
    front_m: float


class StateMachineFollower(c.Baseline):
    """The Crazyflie / bug-algorithm state machine behind the controller interface (module docstring).

    Examples
    --------
    >>> sm = StateMachineFollower(StateMachineParams(d_des_m=0.5, side="right"))
    >>> ranges = np.full(181, np.inf); ranges[:80] = 0.5 / np.cos(np.radians(np.arange(80)))
    >>> cmd, status = sm.step(Scan(ranges, -np.pi / 2, np.pi / 180, 0.02, 8.0), Pose2D(0, 0, 0), 0.0)
    >>> status.mode.name, status.switch_reason     # parallel to a wall at d_des: aligned at once
    ('WALL_FOLLOWING', 'follow the wall')
    """

    def __init__(self, params: StateMachineParams | None = None) -> None:
        self.params = params or StateMachineParams()
        self.reset()

    def reset(self) -> None:
        """Back to FORWARD with no side chosen."""
        super().reset()
        self._state = State.FORWARD
        self._entered_s = 0.0
        self._turned_rad = 0.0
        self._last_heading = math.nan

    @property
    def state(self) -> State:
        return self._state

    def _see(self, points: perception.ScanPoints, side: Side) -> _Seen:
        p = self.params
        theta = p.theta_deg * _DEG
        b, a = c.ranges_at(points, c.side_beams(side, theta))
        if not np.isfinite(b):
            d, alpha = math.nan, math.nan
        elif np.isfinite(a):
            alpha, d = c.two_beam_wall(float(a), float(b), theta)
        else:
            d, alpha = float(b), math.nan
        return _Seen(d, alpha, c.front_distance(points, p.front_half_width_m))

    def _next(self, s: _Seen, t_s: float) -> State:
        """The state this scan switches to from the current one (the current one when none applies)."""
        p, st = self.params, self._state
        blocked = s.front_m < p.d_des_m + p.front_margin_m
        clear = s.front_m >= p.d_des_m + p.front_margin_m + _CLEAR_HYSTERESIS_M
        near = math.isfinite(s.d_m) and s.d_m < p.d_des_m + p.found_margin_m
        aligned = math.isfinite(s.alpha_rad) and abs(s.alpha_rad) < p.align_tol_deg * _DEG
        lost = not math.isfinite(s.d_m) or s.d_m > p.d_des_m + p.lost_margin_m
        if st in (State.FORWARD, State.FOLLOW, State.ARC) and blocked:
            return State.FIND_WALL if st is State.FORWARD else State.CORNER
        if st in (State.FIND_WALL, State.CORNER, State.ARC) and self._turned_rad > 2 * math.pi and clear:
            return State.FORWARD  # a full turn without finding the wall: search straight ahead
        if st is State.ALIGN and t_s - self._entered_s > 2 * math.pi / p.turn_rate_radps:
            return State.FOLLOW  # not aligned in the time of a full turn (two beams straddling an edge make it
            # swing back and forth on the spot): follow as it is
        if st is State.FORWARD and near:
            return State.ALIGN
        if st is State.FIND_WALL and near and clear:
            return State.ALIGN
        if st is State.ALIGN and (aligned or not math.isfinite(s.alpha_rad)):
            return State.FOLLOW if math.isfinite(s.d_m) else State.FIND_WALL
        if st is State.FOLLOW and lost:
            return State.ARC
        if st is State.CORNER and clear and aligned:
            return State.FOLLOW
        if st is State.ARC and near and aligned:
            return State.FOLLOW
        return st

    def _command(self, s: _Seen, sign: int) -> Command:
        p, st = self.params, self._state
        if st is State.FORWARD:
            return Command(p.v_mps, 0.0)
        if st in (State.FIND_WALL, State.CORNER):
            return Command(0.0, sign * p.turn_rate_radps)  # away from the wall
        if st is State.ALIGN:
            turn = float(np.clip(p.ka_radps_per_rad * s.alpha_rad, -p.turn_rate_radps, p.turn_rate_radps))
            return Command(0.0, -sign * turn)
        if st is State.ARC:
            return Command(p.v_mps, -sign * p.v_mps / p.radius_m)
        alpha = s.alpha_rad if math.isfinite(s.alpha_rad) else 0.0
        return Command(p.v_mps, sign * (p.kp_radps_per_m * (p.d_des_m - s.d_m) - p.ka_radps_per_rad * alpha))

    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        """One control step (the ContourFollower contract)."""
        first = self._side is None
        points, side = self._start_step(scan, odom_pose, t_s)
        if first:
            self._entered_s = t_s
        p, heading = self.params, odom_pose.theta_rad
        if math.isfinite(self._last_heading):
            self._turned_rad += abs(float(wrap_angle(heading - self._last_heading)))
        self._last_heading = heading
        seen = self._see(points, side)
        for _ in range(len(State)):  # follow the switches this scan calls for (FORWARD -> ALIGN -> FOLLOW)
            nxt = self._next(seen, t_s)
            if nxt is self._state:
                break
            self._state, self._entered_s, self._turned_rad = nxt, t_s, 0.0
        cmd, saturated = c.clip(self._command(seen, side.sign), p.limits)
        est = None
        if math.isfinite(seen.d_m):
            est = c.estimate(heading, seen.alpha_rad, seen.d_m, p.d_des_m, side)
        return cmd, c.status(MODE_OF[self._state], side, est, self._state.value, self._entered_s, saturated)
