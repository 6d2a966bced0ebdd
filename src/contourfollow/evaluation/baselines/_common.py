"""Pieces shared by the baselines: parameter checks and the parameters they all have, the start of a step (input
checks, scan points, the side) and the time since the last one, ranges at a bearing, the two-beam wall geometry,
the clip to the robot's limits, and the Status they report."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

import numpy as np

from contourfollow.controller import perception
from contourfollow.controller.params import FollowerParams, RobotLimits
from contourfollow.errors import InputError
from contourfollow.io.inputs import did_you_mean
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status, WallEstimate

T = TypeVar("T")


def check(owner: object, name: str, ok: bool, allowed: str) -> None:
    """Raise an :class:`InputError` naming the field, the allowed range and the value got unless ``ok``."""
    if not ok:
        raise InputError(f"{name} of {type(owner).__name__} must be {allowed}; got {getattr(owner, name)!r}")


def is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_positive(owner: object, *names: str) -> None:
    for n in names:
        v = getattr(owner, n)
        check(owner, n, is_number(v) and v > 0, "> 0")


def check_non_negative(owner: object, *names: str) -> None:
    for n in names:
        v = getattr(owner, n)
        check(owner, n, is_number(v) and v >= 0, ">= 0")


@dataclass(frozen=True)
class BaselineParams:
    """The parameters every baseline has, with their defaults, before its own: the distance, the speed, the side
    (``right``, ``left`` or ``auto``), the control period, the laser mount and the robot's limits."""

    d_des_m: float = 0.5
    v_mps: float = 0.2
    side: str = "auto"
    dt_s: float = 0.1
    laser_mount: Pose2D = field(default_factory=lambda: Pose2D(0.0, 0.0, 0.0))
    limits: RobotLimits = field(default_factory=RobotLimits)

    def __post_init__(self) -> None:
        check_positive(self, "d_des_m", "v_mps", "dt_s")
        check(self, "side", self.side in ("right", "left", "auto"), "'right', 'left' or 'auto'")
        check(self, "limits", isinstance(self.limits, RobotLimits), "a RobotLimits")
        check(self, "v_mps", self.v_mps <= self.limits.v_max_mps, f"<= limits.v_max_mps ({self.limits.v_max_mps})")
        check(
            self,
            "laser_mount",
            isinstance(self.laser_mount, Pose2D) and self.laser_mount.is_finite(),
            "a finite Pose2D",
        )


def common_from(base: FollowerParams) -> dict[str, object]:
    """The shared fields (distance, speed, side, period, mount, limits) of a scenario's follower parameters."""
    return {
        "d_des_m": base.d_des_m,
        "v_mps": base.v_mps,
        "side": base.side,
        "dt_s": base.dt_s,
        "laser_mount": base.laser_mount,
        "limits": base.limits,
    }


def replace_checked(obj: T, changes: dict[str, Any]) -> T:
    """``dataclasses.replace`` whose unknown keys are InputErrors that suggest the closest field."""
    names = [f.name for f in fields(obj)]  # type: ignore[arg-type]
    for key in changes:
        if key not in names:
            raise InputError(f"unknown parameter {key!r} of {type(obj).__name__}{did_you_mean(key, names)}")
    return dataclasses.replace(obj, **changes)  # type: ignore[type-var]


class Baseline:
    """What the baseline controllers share: the side, chosen at the first scan, and the time since the last step.

    ``params`` has ``laser_mount``, ``side`` and ``dt_s`` (a :class:`BaselineParams` or a ``FollowerParams``).
    """

    params: Any

    def reset(self) -> None:
        """Forget the side and the time of the last step."""
        self._side: Side | None = None
        self._t_prev = -math.inf

    def _start_step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[perception.ScanPoints, Side]:
        """The input checks of the controller contract, then the scan's points and the side (chosen now if not yet)."""
        check_scan_inputs(scan, odom_pose, t_s)
        points = perception.points_of(scan, self.params.laser_mount)
        if self._side is None:
            self._side = choose_side(points, self.params.side)
        return points, self._side

    def _elapsed_s(self, t_s: float) -> float:
        """Time since the last call (the control period at the first one, or when time did not advance)."""
        dt = t_s - self._t_prev if math.isfinite(self._t_prev) and t_s > self._t_prev else self.params.dt_s
        self._t_prev = t_s
        return dt


def check_scan_inputs(scan: object, odom_pose: object, t_s: float) -> None:
    """The input checks of ContourFollower.step, for the same contract."""
    if not isinstance(scan, Scan):
        raise InputError(f"scan must be a contourfollow.Scan; got {type(scan).__name__}")
    if not isinstance(odom_pose, Pose2D):
        raise InputError(f"odom_pose must be a contourfollow.Pose2D; got {type(odom_pose).__name__}")
    if not math.isfinite(t_s):
        raise InputError(f"t_s must be finite; got {t_s}")


def ranges_at(points: perception.ScanPoints, bearings_rad: np.ndarray) -> np.ndarray:
    """Ranges from the robot centre at robot-frame bearings (0 ahead, + left); NaN where there is no return.

    The project's beam sampling (:func:`perception.sample_ranges_of`, which takes the paper's angle, 90 deg = ahead).
    """
    return perception.sample_ranges_of(points, np.asarray(bearings_rad, dtype=float) + math.pi / 2)


def two_beam_wall(a_m: float, b_m: float, theta_rad: float) -> tuple[float, float]:
    """F1TENTH two-beam geometry: (alpha, D) from beam b perpendicular to the wall side and beam a at theta from b
    towards the front. alpha is the heading away from the wall (rad), D = b cos(alpha) the distance to it (m).

    Examples
    --------
    >>> d, phi, th = 0.5, 0.1, math.radians(50)   # 0.5 m from the wall, heading 0.1 rad away from it
    >>> alpha, dist = two_beam_wall(d / math.cos(phi + th), d / math.cos(phi), th)
    >>> round(alpha, 9), round(dist, 9)
    (0.1, 0.5)
    """
    alpha = math.atan2(a_m * math.cos(theta_rad) - b_m, a_m * math.sin(theta_rad))
    return alpha, b_m * math.cos(alpha)


def side_beams(side: Side, theta_rad: float) -> np.ndarray:
    """Robot-frame bearings of beams b (perpendicular to ``side``) and a (theta from b towards the front)."""
    b = -math.pi / 2 if side is Side.RIGHT else math.pi / 2
    return np.array([b, b + side.sign * theta_rad])


def choose_side(points: perception.ScanPoints, side: str) -> Side:
    """The forced side, or (``auto``) the side whose perpendicular beam is shorter; right when neither sees a wall."""
    if side != "auto":
        return Side.parse(side)
    right, left = (np.nan_to_num(ranges_at(points, np.array([b])), nan=np.inf)[0] for b in (-math.pi / 2, math.pi / 2))
    return Side.LEFT if left < right else Side.RIGHT


def front_distance(points: perception.ScanPoints, half_width_m: float) -> float:
    """Distance ahead to the nearest return inside the corridor |y| <= half_width (robot frame); inf if none."""
    xy = points.xy_m
    ahead = (xy[:, 0] > 0.0) & (np.abs(xy[:, 1]) <= half_width_m)
    return float(xy[ahead, 0].min()) if ahead.any() else math.inf


def clip(raw: Command, limits: RobotLimits) -> tuple[Command, bool]:
    """The command within the limits (0 <= v <= v_max, |omega| <= omega_max, non-finite -> 0) and whether the
    turn rate was clipped."""
    w = raw.omega_radps if math.isfinite(raw.omega_radps) else 0.0
    v = raw.v_mps if math.isfinite(raw.v_mps) else 0.0
    saturated = abs(w) > limits.omega_max_radps or not math.isfinite(raw.omega_radps)
    return Command(
        float(min(max(v, 0.0), limits.v_max_mps)), float(min(max(w, -limits.omega_max_radps), limits.omega_max_radps))
    ), saturated


def estimate(heading_rad: float, alpha_rad: float, d_wall_m: float, d_des_m: float, side: Side) -> WallEstimate:
    """The two-beam measurement as a WallEstimate (theta~ = -side_sign alpha: heading away from the wall)."""
    theta_err = -side.sign * alpha_rad
    return WallEstimate(heading_rad + theta_err, 0.0, d_wall_m, theta_err, d_des_m - d_wall_m, math.nan)


def status(mode: Mode, side: Side, est: WallEstimate | None, reason: str, entered_s: float, saturated: bool) -> Status:
    return Status(mode, side, est, None, reason, entered_s, saturated)
