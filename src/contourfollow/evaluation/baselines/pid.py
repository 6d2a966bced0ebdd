"""Two-beam PID wall follower, after the F1TENTH wall-following lab (lab 3), for a unicycle.

Written from the lab's published description: beam b perpendicular to the followed side and beam a at theta from b
towards the front give the heading away from the wall alpha = atan((a cos theta - b) / (a sin theta)) and the
distance D = b cos(alpha); the look-ahead distance D_{t+1} = D + L sin(alpha) is driven to d_des by a PID on
e = d_des - D_{t+1}. The lab's PID output is a steering angle; on a unicycle it is the turn rate
omega = side_sign (Kp e + Ki int e + Kd de/dt), turning away from the wall when too close. The lab steps the speed
down with the steering demand (full speed below 10 deg of steering, 1.0/1.5 of it below 20 deg, 0.5/1.5 above; the
car's steering limit is 24 deg): here the same fractions 10/24 and 20/24 of omega_max.

A beam with no return reads as ``range_max`` (the lab's treatment of inf/NaN), so past an open corner the
distance reads far and the PID turns towards the wall at its limit: the PID has no modes, it is always following.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contourfollow.controller.params import FollowerParams
from contourfollow.evaluation.baselines import _common as c
from contourfollow.types import Command, Mode, Pose2D, Scan, Status

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class TwoBeamPIDParams(c.BaselineParams):
    """Gains and geometry of :class:`TwoBeamPID` (defaults: the grid search of docs/baselines.md), after the fields
    of :class:`~contourfollow.evaluation.baselines._common.BaselineParams`.

    Parameters
    ----------
    kp_radps_per_m, ki_radps2_per_m, kd_rad_per_m : float
        PID gains from the look-ahead distance error (m) to the turn rate (rad/s).
    lookahead_m : float
        L of D_{t+1} = D + L sin(alpha).
    theta_deg : float
        Angle between beams b and a, in (0, 90) (the lab suggests 0..70).
    integral_limit_m_s : float
        Anti-windup: |int e dt| is kept below this.
    slow_fractions : (float, float)
        |omega demand| / omega_max above which the speed steps down to the first and then the second speed factor.
    speed_factors : (float, float, float)
        Fractions of v_mps used below, between and above the two thresholds.
    """

    kp_radps_per_m: float = 8.0
    ki_radps2_per_m: float = 0.2
    kd_rad_per_m: float = 0.0
    lookahead_m: float = 0.2
    theta_deg: float = 30.0
    integral_limit_m_s: float = 0.5
    slow_fractions: tuple[float, float] = (10.0 / 24.0, 20.0 / 24.0)
    speed_factors: tuple[float, float, float] = (1.0, 1.0 / 1.5, 0.5 / 1.5)

    def __post_init__(self) -> None:
        super().__post_init__()
        c.check_positive(self, "kp_radps_per_m", "lookahead_m", "integral_limit_m_s")
        c.check_non_negative(self, "ki_radps2_per_m", "kd_rad_per_m")
        c.check(self, "theta_deg", c.is_number(self.theta_deg) and 0.0 < self.theta_deg < 90.0, "in (0, 90)")
        lo_hi = tuple(self.slow_fractions)
        c.check(
            self,
            "slow_fractions",
            len(lo_hi) == 2 and all(c.is_number(x) for x in lo_hi) and 0.0 < lo_hi[0] <= lo_hi[1],
            "two numbers 0 < first <= second",
        )
        f = tuple(self.speed_factors)
        c.check(
            self,
            "speed_factors",
            len(f) == 3 and all(c.is_number(x) and 0.0 < x <= 1.0 for x in f),
            "three numbers in (0, 1]",
        )

    @classmethod
    def from_follower(cls, base: FollowerParams, **changes: object) -> TwoBeamPIDParams:
        """The tuned defaults with a scenario's distance, speed, side, period, mount and limits."""
        return c.replace_checked(cls(), {**c.common_from(base), **changes})


class TwoBeamPID(c.Baseline):
    """The F1TENTH two-beam PID wall follower behind the controller interface (module docstring).

    Examples
    --------
    >>> pid = TwoBeamPID(TwoBeamPIDParams(d_des_m=0.5, side="right"))
    >>> ranges = np.full(181, np.inf); ranges[:80] = 0.6 / np.cos(np.radians(np.arange(80)))
    >>> cmd, status = pid.step(Scan(ranges, -np.pi / 2, np.pi / 180, 0.02, 8.0), Pose2D(0, 0, 0), 0.0)
    >>> cmd.omega_radps < 0, status.mode.name   # 0.1 m too far from a right wall: turn right
    (True, 'WALL_FOLLOWING')
    """

    def __init__(self, params: TwoBeamPIDParams | None = None) -> None:
        self.params = params or TwoBeamPIDParams()
        self.reset()

    def reset(self) -> None:
        """Forget the side, the integral, the last error and its time."""
        super().reset()
        self._integral = 0.0
        self._last_e = math.nan

    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        """One control step (the ContourFollower contract)."""
        points, side = self._start_step(scan, odom_pose, t_s)
        p = self.params
        theta = p.theta_deg * _DEG
        b, a = np.nan_to_num(c.ranges_at(points, c.side_beams(side, theta)), nan=scan.range_max_m)
        alpha, dist = c.two_beam_wall(float(a), float(b), theta)
        e = p.d_des_m - (dist + p.lookahead_m * math.sin(alpha))
        dt = self._elapsed_s(t_s)
        self._integral = float(np.clip(self._integral + e * dt, -p.integral_limit_m_s, p.integral_limit_m_s))
        de = (e - self._last_e) / dt if math.isfinite(self._last_e) else 0.0
        self._last_e = e
        u = p.kp_radps_per_m * e + p.ki_radps2_per_m * self._integral + p.kd_rad_per_m * de
        demand = abs(u) / p.limits.omega_max_radps
        factor = p.speed_factors[int(demand > p.slow_fractions[0]) + int(demand > p.slow_fractions[1])]
        cmd, saturated = c.clip(Command(factor * p.v_mps, side.sign * u), p.limits)
        est = c.estimate(odom_pose.theta_rad, alpha, dist, p.d_des_m, side)
        return cmd, c.status(Mode.WALL_FOLLOWING, side, est, "two-beam PID", 0.0, saturated)
