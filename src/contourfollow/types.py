"""Frozen data types that flow through contourfollow.

Conventions (ROS REP-103): x forward, y left, angles counter-clockwise positive, SI units. A :class:`Scan` follows
``sensor_msgs/LaserScan`` (REP-117: ``inf``/``NaN`` mean "no return").
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from contourfollow.errors import InputError


class Side(enum.Enum):
    """Side of the robot on which the followed contour lies."""

    RIGHT = "right"
    LEFT = "left"

    @property
    def sign(self) -> int:
        """+1 for a right wall, -1 for a left wall (the sign of the distance term in the law)."""
        return 1 if self is Side.RIGHT else -1

    @classmethod
    def parse(cls, text: str) -> Side:
        """Parse ``"right"`` or ``"left"`` (case-insensitive)."""
        if not isinstance(text, str):
            raise InputError(f"side must be 'right' or 'left'; got {text!r}")
        try:
            return cls(text.strip().lower())
        except ValueError:
            raise InputError(f"side must be 'right' or 'left'; got {text!r}") from None


class Mode(enum.IntEnum):
    """Behaviour selected by the supervisor; the value is the paper's sigma (3 = stopped by the watchdog)."""

    WALL_FOLLOWING = 0
    REORIENTATION = 1
    CIRCLE = 2
    STOPPED = 3


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _real(value: object, what: str) -> float:
    """``float(value)`` for a real number (bool, str, None and complex are refused); may be non-finite."""
    if isinstance(value, float) or (isinstance(value, int) and not isinstance(value, bool)):  # fast, common
        return float(value)
    if isinstance(value, (bool, np.bool_, str, bytes)) or value is None or np.iscomplexobj(value):  # type: ignore[arg-type]
        raise InputError(f"{what} must be a real number; got {_short(value)}")
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a real number; got {_short(value)}") from None


@dataclass(frozen=True, slots=True)
class Pose2D:
    """A planar pose: position in metres and heading in radians (real numbers; non-finite values are allowed and
    mean "unknown": the controller stops on them)."""

    x_m: float
    y_m: float
    theta_rad: float

    def __post_init__(self) -> None:
        if isinstance(self.x_m, float) and isinstance(self.y_m, float) and isinstance(self.theta_rad, float):
            return  # the common case (np.float64 is a float)
        for name in ("x_m", "y_m", "theta_rad"):
            object.__setattr__(self, name, _real(getattr(self, name), f"Pose2D.{name}"))

    def as_array(self) -> np.ndarray:
        """Return ``[x_m, y_m, theta_rad]``."""
        return np.array([self.x_m, self.y_m, self.theta_rad], dtype=float)

    def is_finite(self) -> bool:
        """True when all three components are finite."""
        return bool(np.isfinite(self.x_m) and np.isfinite(self.y_m) and np.isfinite(self.theta_rad))


@dataclass(frozen=True, slots=True)
class Command:
    """A unicycle velocity command."""

    v_mps: float
    omega_radps: float


STOP = Command(0.0, 0.0)


@dataclass(frozen=True)
class Scan:
    """One laser scan in ``sensor_msgs/LaserScan`` form.

    Parameters
    ----------
    ranges_m : array of float
        One range per beam; ``inf``, ``NaN`` and values outside ``[range_min_m, range_max_m]`` mean no return.
    angle_min_rad : float
        Angle of the first beam in the laser frame (0 straight ahead, counter-clockwise positive).
    angle_increment_rad : float
        Angle between consecutive beams (may be negative for a scanner that turns clockwise).
    range_min_m, range_max_m : float
        Valid range interval.
    stamp_s : float
        Acquisition time.

    Examples
    --------
    >>> s = Scan(np.full(181, 2.0), -np.pi / 2, np.pi / 180, 0.02, 8.0, 0.0)
    >>> s.n_beams
    181
    """

    ranges_m: np.ndarray
    angle_min_rad: float
    angle_increment_rad: float
    range_min_m: float
    range_max_m: float
    stamp_s: float = 0.0

    def __post_init__(self) -> None:
        if np.iscomplexobj(self.ranges_m):
            raise InputError("Scan.ranges_m must hold real numbers; got complex values")
        try:
            ranges = np.asarray(self.ranges_m, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"Scan.ranges_m must be an array of numbers; got {_short(self.ranges_m)}") from None
        if ranges.ndim != 1:
            raise InputError(f"Scan.ranges_m must be one-dimensional; got shape {ranges.shape}")
        ranges = ranges.copy()
        ranges.setflags(write=False)
        object.__setattr__(self, "ranges_m", ranges)
        for name in ("angle_min_rad", "angle_increment_rad", "range_min_m", "range_max_m", "stamp_s"):
            value = _real(getattr(self, name), f"Scan.{name}")
            if not np.isfinite(value):
                raise InputError(f"Scan.{name} must be finite; got {value}")
            object.__setattr__(self, name, value)
        if ranges.size > 1 and self.angle_increment_rad == 0.0:
            raise InputError("Scan.angle_increment_rad must be non-zero for a scan of more than one beam; got 0.0")
        if not 0.0 <= self.range_min_m < self.range_max_m:
            raise InputError(
                f"Scan needs 0 <= range_min_m < range_max_m; got {self.range_min_m} and {self.range_max_m}"
            )

    @property
    def n_beams(self) -> int:
        """Number of beams."""
        return int(self.ranges_m.size)

    def angles_rad(self) -> np.ndarray:
        """Beam angles in the laser frame."""
        return self.angle_min_rad + self.angle_increment_rad * np.arange(self.n_beams)

    def valid_mask(self) -> np.ndarray:
        """True where a beam has a return (finite and inside the valid range)."""
        r = self.ranges_m
        with np.errstate(invalid="ignore"):
            return np.isfinite(r) & (r >= self.range_min_m) & (r <= self.range_max_m)


@dataclass(frozen=True)
class WallObservation:
    """What one scan says about the followed wall (perception output).

    ``d000_m`` is the range of the perpendicular beam (0 deg right, 180 deg left) from the robot centre;
    ``points_xy_m[i]`` the robot-frame end-point of wall beam i (NaN where no return); ``chord_m[i]`` the distance
    between the end-points of beam 0 and beam i;
    ``beam_angles_rad[i]`` the world-frame wall angle of eq. 3 from beam i (index 0 unused), ``NaN`` where a beam had
    no return; ``wall_lost``/``wall_found`` the two sides of the loss-of-wall hysteresis; the impact fields give the
    world bearing and range of the nearest point inside the guard zone (NaN when it is empty).
    """

    side: Side
    d000_m: float
    points_xy_m: np.ndarray
    chord_m: np.ndarray
    beam_angles_rad: np.ndarray
    loss_statistic: float
    wall_lost: bool
    wall_found: bool
    guard_hit: bool
    impact_angle_rad: float
    impact_range_m: float


@dataclass(frozen=True)
class WallEstimate:
    """Fused wall state after the Kalman filter (eqs. 4-13)."""

    theta_wall_rad: float
    theta_wall_rate_radps: float
    d_wall_m: float
    theta_err_rad: float
    d_err_m: float
    variance_rad2: float


@dataclass(frozen=True)
class Status:
    """What the controller did on one step and why."""

    mode: Mode
    side: Side
    estimate: WallEstimate | None
    observation: WallObservation | None
    switch_reason: str
    last_switch_s: float
    saturated: bool
    lyapunov: float = float("nan")
    notes: tuple[str, ...] = field(default_factory=tuple)
