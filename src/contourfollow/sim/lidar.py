"""2D laser scanner model (default: the paper's SICK LMS, 181 beams over 180 deg).

Readings follow ROS REP-117:

* no object within ``range_max_m`` -> ``+inf``;
* an object closer than ``range_min_m`` (true range, or the range after noise) -> ``-inf`` ("too close to measure");
* otherwise the true range plus Gaussian noise of ``sigma_m``.

Because every noisy value below ``range_min_m`` (>= 0) becomes ``-inf``, noise never produces a negative range, and a
noisy value above ``range_max_m`` becomes ``+inf``. Rays are cast a little beyond ``range_max_m`` (4 sigma) so that
noise near the limit is symmetric. The coding is the simulator loop's own (:func:`contourfollow.sim._kstep.code_range`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from contourfollow.controller.geometry import fan_directions
from contourfollow.errors import InputError
from contourfollow.sim.environment import Environment
from contourfollow.sim.robot import _kernels
from contourfollow.types import Pose2D, Scan


@dataclass(frozen=True)
class LidarParams:
    """Scanner geometry and noise.

    Parameters
    ----------
    n_beams : int
    angle_min_rad : float
        Angle of the first beam in the laser frame.
    angle_increment_rad : float
    range_min_m, range_max_m : float
    sigma_m : float
        Standard deviation of the additive Gaussian range noise (0 = noiseless).
    mount : Pose2D
        Pose of the laser in the robot frame.
    """

    n_beams: int = 181
    angle_min_rad: float = -math.pi / 2
    angle_increment_rad: float = math.pi / 180
    range_min_m: float = 0.02
    range_max_m: float = 8.0
    sigma_m: float = 0.01
    mount: Pose2D = field(default_factory=lambda: Pose2D(0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        def bad(name: str, allowed: str) -> InputError:
            return InputError(f"{name} of LidarParams must be {allowed}; got {getattr(self, name)!r}")

        if isinstance(self.n_beams, bool) or not isinstance(self.n_beams, int) or self.n_beams < 1:
            raise bad("n_beams", "an int >= 1")
        for name in ("angle_min_rad", "angle_increment_rad", "range_min_m", "range_max_m", "sigma_m"):
            if not (isinstance(getattr(self, name), (int, float)) and math.isfinite(getattr(self, name))):
                raise bad(name, "finite")
        if self.n_beams > 1 and self.angle_increment_rad == 0.0:
            raise bad("angle_increment_rad", "non-zero")
        if self.range_min_m < 0:
            raise bad("range_min_m", ">= 0")
        if self.range_max_m <= self.range_min_m:
            raise bad("range_max_m", f"> range_min_m ({self.range_min_m})")
        if self.sigma_m < 0:
            raise bad("sigma_m", ">= 0")
        if not isinstance(self.mount, Pose2D) or not self.mount.is_finite():
            raise bad("mount", "a finite Pose2D")

    def beam_angles_rad(self) -> np.ndarray:
        """Beam angles ``(k,)`` in the laser frame."""
        return self.angle_min_rad + self.angle_increment_rad * np.arange(self.n_beams)


def laser_poses(poses: np.ndarray, params: LidarParams) -> np.ndarray:
    """World poses ``(n, 3)`` of the laser for robot poses ``(n, 3)``."""
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    m = params.mount
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    return np.column_stack((p[:, 0] + c * m.x_m - s * m.y_m, p[:, 1] + s * m.x_m + c * m.y_m, p[:, 2] + m.theta_rad))


def simulate_scans(
    env: Environment,
    poses: np.ndarray,
    params: LidarParams,
    rng: np.random.Generator | list[np.random.Generator] | None,
    stamp_s: float = 0.0,
) -> np.ndarray:
    """Noisy ranges ``(n, k)`` seen from robot poses ``(n, 3)``, REP-117 coded (see the module docstring).

    Parameters
    ----------
    env : Environment
    poses : (n, 3) array
        True robot poses.
    params : LidarParams
    rng : Generator, list of n Generators, or None
        One generator draws an ``(n, k)`` block; a list gives each robot its own stream (``k`` draws each, so a robot
        sees the same noise whatever the batch size); ``None`` only when ``sigma_m == 0``.
    stamp_s : float
        Unused here (kept so the call matches :func:`simulate_scan`).
    """
    lp = laser_poses(poses, params)
    beams, reach = params.beam_angles_rad(), params.range_max_m + 4.0 * params.sigma_m
    cast_fan = getattr(env, "cast_fan", None)  # a grid casts along fan_directions (as the compiled loop does)
    if cast_fan is not None:
        r = np.asarray(cast_fan(lp[:, :2], lp[:, 2], beams, reach), dtype=float)
    else:
        r = np.asarray(env.cast(lp[:, :2], lp[:, 2:3] + beams[None, :], reach), dtype=float)
    n, k = r.shape
    z = None
    if params.sigma_m > 0:
        if rng is None:
            raise InputError("rng of simulate_scans must be a numpy Generator when sigma_m > 0; got None")
        if isinstance(rng, np.random.Generator):
            z = rng.standard_normal((n, k))
        else:
            z = np.stack([g.standard_normal(k) for g in rng]) if n else np.zeros((0, k))
    r = np.array(r, dtype=np.float64, order="C")
    _kernels().code_rows(
        r,
        np.zeros((0, 0)) if z is None else z,
        float(params.sigma_m),
        float(params.range_min_m),
        float(params.range_max_m),
    )
    return r


def to_scan(ranges_m: np.ndarray, params: LidarParams, stamp_s: float = 0.0) -> Scan:
    """Wrap one row of ranges ``(k,)`` as a :class:`~contourfollow.types.Scan`."""
    return Scan(
        ranges_m, params.angle_min_rad, params.angle_increment_rad, params.range_min_m, params.range_max_m, stamp_s
    )


def simulate_scan(
    env: Environment, pose: Pose2D, params: LidarParams, rng: np.random.Generator | None, stamp_s: float = 0.0
) -> Scan:
    """One noisy :class:`~contourfollow.types.Scan` from a robot pose.

    Examples
    --------
    >>> from contourfollow.sim.world import Segment, build_world
    >>> w = build_world([Segment((2.0, -5.0), (2.0, 5.0))])
    >>> s = simulate_scan(w, Pose2D(0, 0, 0), LidarParams(sigma_m=0.0), None)
    >>> float(s.ranges_m[90]), float(s.ranges_m[0])
    (2.0, inf)
    """
    if not isinstance(pose, Pose2D):
        raise InputError(f"pose of simulate_scan must be a Pose2D; got {type(pose).__name__}")
    r = simulate_scans(env, pose.as_array()[None, :], params, rng, stamp_s)
    return to_scan(r[0], params, stamp_s)


def endpoints_world(ranges_m: np.ndarray, poses: np.ndarray, params: LidarParams) -> np.ndarray:
    """World-frame end-points ``(m, 2)`` of all finite beams of ``ranges_m (n, k)`` seen from robot ``poses (n, 3)``,
    robot by robot in beam order."""
    r = np.asarray(ranges_m, dtype=float).reshape(-1, params.n_beams)
    lp = laser_poses(poses, params)
    c, s = fan_directions(lp[:, 2], params.beam_angles_rad())
    ok = np.isfinite(r)
    r = np.where(ok, r, 0.0)  # no inf * 0 where a direction component is 0
    x = lp[:, 0:1] + r * c
    y = lp[:, 1:2] + r * s
    return np.column_stack((x[ok], y[ok]))
