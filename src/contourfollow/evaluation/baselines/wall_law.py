"""The paper's wall-following law alone: the project's perception and wall-angle filter feeding
:func:`laws.wall_following`, with no supervisor (no re-orientation at a blocked front, no circle at a lost wall).

Per scan: the side beams and their per-beam wall angles (:func:`perception.observe`), the decentralized Kalman
filter (:func:`estimation.update`, on a state row of its own), the paper's distance d_wall = d_000 cos(theta~) (eq.
12), theta_wall' clipped
to the admissible bound of eq. 26, and the law (eqs. 29/44b). When the perpendicular beam has no return the heading
of the last wall estimate is held (the follower's own fallback). Always reports Mode.WALL_FOLLOWING: comparing it with
the full controller shows what the switching buys.

Differences from the full controller's wall following, kept on purpose so that only public functions are used: the
distance is the paper's eq. 12 (the controller's default is its private line estimator) and there is no curvature
correction of the beam angles.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from contourfollow.controller import estimation, laws, perception
from contourfollow.controller import state as L
from contourfollow.controller.geometry import wrap_angle
from contourfollow.controller.params import FollowerParams, WallLawParams
from contourfollow.controller.saturation import analyse
from contourfollow.evaluation.baselines import _common as c
from contourfollow.types import Command, Mode, Pose2D, Scan, Status, WallEstimate

#: the gains chosen by the grid search of docs/baselines.md (d_s: the controller's default when it was searched)
TUNED_WALL = WallLawParams(K_theta_radps=0.7, k_theta_per_rad=2.0, k1_per_m2=40.0, d_s_m=0.063)


def wall_law_params(base: FollowerParams, **wall: float) -> FollowerParams:
    """A scenario's follower parameters with the tuned wall-law gains (``wall`` overrides single gains)."""
    return dataclasses.replace(base, wall=c.replace_checked(TUNED_WALL, wall))


class WallLawOnly(c.Baseline):
    """Perception -> filter -> wall-following law, no supervisor (module docstring).

    Examples
    --------
    >>> from contourfollow.controller.params import FollowerParams
    >>> f = WallLawOnly(FollowerParams(side="right"))
    >>> ranges = np.full(181, np.inf); ranges[:60] = 0.6 / np.cos(np.radians(np.arange(60)))
    >>> cmd, status = f.step(Scan(ranges, -np.pi / 2, np.pi / 180, 0.02, 8.0), Pose2D(0, 0, 0), 0.0)
    >>> cmd.omega_radps < 0, status.mode.name, round(status.estimate.d_wall_m, 3)
    (True, 'WALL_FOLLOWING', 0.6)
    """

    def __init__(self, params: FollowerParams | None = None) -> None:
        self.params = params or FollowerParams()
        report = analyse(self.params.wall, self.params.limits.omega_max_radps, self.params.v_mps)
        self._rate_bound = max(0.0, report.admissible_wall_rate_radps)
        self._pf, self._pi = L.pack_params(self.params)
        self._nk = self.params.kalman.last_beam_deg - self.params.kalman.first_beam_deg + 1
        self.reset()

    def reset(self) -> None:
        """Forget the side, the filter and the time."""
        super().reset()
        self._sf, self._si = L.fresh_state(0)
        estimation.empty_state(self._pf, self._sf, self._si, self._nk)

    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        """One control step (the ContourFollower contract)."""
        points, side = self._start_step(scan, odom_pose, t_s)
        p, heading = self.params, odom_pose.theta_rad
        obs = perception.observe_of(points, heading, side, p, perception.front_distance(p.d_des_m, p.guard))
        z = np.ascontiguousarray(obs.beam_angles_rad[p.kalman.first_beam_deg : p.kalman.last_beam_deg + 1])
        dt = self._elapsed_s(t_s)
        sf, si = self._sf, self._si
        if np.isfinite(z).any():
            estimation.update(self._pf, self._pi, sf, si, z, self._nk, dt)
        else:
            estimation.predict_only(self._pf, sf, si, self._nk)
        est = None
        if not si[L.T_KF_INIT]:
            raw = Command(p.v_mps, 0.0)
        else:
            theta = float(sf[L.S_KF_THETA])
            theta_err = float(wrap_angle(theta - heading))
            d_wall = obs.d000_m * math.cos(theta_err) if np.isfinite(obs.d000_m) else math.nan
            rate = float(estimation.clip_rate(sf[L.S_KF_RATE], self._rate_bound))
            est = WallEstimate(theta, rate, d_wall, theta_err, p.d_des_m - d_wall, float(sf[L.S_KF_P]))
            w, t = p.wall, p.turn
            if math.isfinite(d_wall):
                raw = Command(
                    *laws.wall_following(
                        theta_err,
                        p.d_des_m - d_wall,
                        rate,
                        p.v_mps,
                        side.sign,
                        w.K_theta_radps,
                        w.k_theta_per_rad,
                        w.k1_per_m2,
                        w.d_s_m,
                    )
                )
            else:
                raw = Command(p.v_mps, laws.heading_regulator(theta_err, t.K_theta_radps, t.k_theta_per_rad))
        cmd, saturated = c.clip(raw, p.limits)
        return cmd, c.status(Mode.WALL_FOLLOWING, side, est, "wall-following law only", 0.0, saturated)
