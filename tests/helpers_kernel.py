"""Encoders between the tests' vocabulary (the deleted reference's dataclass states and inputs) and the compiled
controller's rows (:mod:`contourfollow.controller.state`), and thin adapters from the package's types to the kernels'
array arguments.

Nothing here decides anything: each function packs values into the rows or argument lists the kernels take, calls
one kernel, or reads the rows back under the reference's field names. The behaviour under test is the kernels'.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from contourfollow.controller import estimation, laws, perception, supervisor
from contourfollow.controller import state as L
from contourfollow.controller.params import FilterParams, FollowerParams, SupervisorParams, WallLawParams
from contourfollow.types import Command, Mode

_NAN = math.nan


def rows_equal(a: np.ndarray, b: np.ndarray) -> bool:
    """Two rows equal entry by entry, NaN equal to NaN."""
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))


# --------------------------------------------------------------------------------------------------- supervisor
@dataclasses.dataclass(frozen=True)
class SupervisorInputs:
    """What ``supervisor.transition`` takes besides the rows, under the reference's names and defaults."""

    t_s: float
    heading_rad: float
    guard_hit: bool
    guard_hit_grown: bool
    impact_angle_rad: float
    wall_lost: bool
    wall_found: bool
    d_err_m: float
    theta_err_raw_rad: float = 0.0
    x_m: float = 0.0
    y_m: float = 0.0
    small_object: bool = False
    crisp: bool = False


@dataclasses.dataclass(frozen=True, eq=False)
class Supervisor:
    """The supervisor's part of a state row pair ``(sf, si)``, read back under the reference's field names.

    ``params`` only turns the reason code into its text. Equality is equality of the rows.
    """

    sf: np.ndarray
    si: np.ndarray
    params: FollowerParams = FollowerParams()

    @property
    def mode(self) -> Mode:
        return Mode(int(self.si[L.T_SUP_MODE]))

    @property
    def entered_s(self) -> float:
        return float(self.sf[L.S_SUP_ENTERED])

    @property
    def reason(self) -> str:
        return L.reason_text(self.si[L.T_SUP_REASON], self.si[L.T_SUP_REASON_ARG], self.params)

    @property
    def d_err_lost_m(self) -> float:
        return float(self.sf[L.S_SUP_D_ERR_LOST])

    @property
    def theta_target_rad(self) -> float:
        return float(self.sf[L.S_SUP_TARGET])

    @property
    def circle_theta0_rad(self) -> float:
        return float(self.sf[L.S_SUP_THETA0])

    @property
    def searching(self) -> bool:
        return bool(self.si[L.T_SUP_SEARCHING])

    @property
    def left_x_m(self) -> float:
        return float(self.sf[L.S_SUP_LEFT_X])

    @property
    def left_y_m(self) -> float:
        return float(self.sf[L.S_SUP_LEFT_Y])

    def copy(self, params: FollowerParams | None = None) -> Supervisor:
        return Supervisor(self.sf.copy(), self.si.copy(), self.params if params is None else params)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Supervisor) and rows_equal(self.sf, other.sf) and rows_equal(self.si, other.si)

    __hash__ = None  # type: ignore[assignment]


def supervisor_state(
    mode: Mode,
    entered_s: float,
    reason: int,
    reason_arg: int = 0,
    *,
    d_err_lost_m: float = _NAN,
    theta_target_rad: float = _NAN,
    circle_theta0_rad: float = _NAN,
    searching: bool = False,
    left_x_m: float = _NAN,
    left_y_m: float = _NAN,
    params: FollowerParams = FollowerParams(),
) -> Supervisor:
    """Rows of a supervisor in ``mode`` entered at ``entered_s`` for switch reason code ``reason`` (``state.W_*``)
    with the given fields (the others at set_state's defaults)."""
    sf, si = L.fresh_state(0)
    supervisor.set_state(
        sf, si, int(mode), entered_s, reason, reason_arg, d_err_lost_m, theta_target_rad, circle_theta0_rad, searching
    )
    sf[L.S_SUP_LEFT_X], sf[L.S_SUP_LEFT_Y] = left_x_m, left_y_m
    return Supervisor(sf, si, params)


def with_fields(s: Supervisor, **fields: float) -> Supervisor:
    """A copy of ``s`` with some float fields replaced (d_err_lost_m, theta_target_rad, circle_theta0_rad)."""
    cols = {"d_err_lost_m": L.S_SUP_D_ERR_LOST, "theta_target_rad": L.S_SUP_TARGET, "circle_theta0_rad": L.S_SUP_THETA0}
    out = s.copy()
    for name, value in fields.items():
        out.sf[cols[name]] = value
    return out


def transition(
    s: Supervisor, i: SupervisorInputs, sign: int, last_d_err_m: float, p: SupervisorParams
) -> tuple[Supervisor, bool]:
    """``supervisor.transition`` on a copy of ``s``'s rows with supervisor parameters ``p``: the new state and
    whether the mode changed (``s`` itself is left as it was)."""
    params = FollowerParams(supervisor=p)
    pf, _ = L.pack_params(params)
    new = s.copy(params)
    switched = supervisor.transition(
        pf,
        new.sf,
        new.si,
        i.t_s,
        i.heading_rad,
        i.guard_hit,
        i.guard_hit_grown,
        i.impact_angle_rad,
        i.wall_lost,
        i.wall_found,
        i.d_err_m,
        i.theta_err_raw_rad,
        sign,
        last_d_err_m,
        i.x_m,
        i.y_m,
        i.small_object,
        i.crisp,
    )
    return new, bool(switched)


def orbit_turned(points: list[tuple[float, float, float]], radius_m: float) -> list[float]:
    """``supervisor.track_orbit`` over the odometry ``points`` (x, y, heading) from a fresh row: the net turn
    (``sf[S_ORBIT_TURNED]``) after each point."""
    sf, _ = L.fresh_state(0)
    out = []
    for x, y, th in points:
        supervisor.track_orbit(sf, x, y, th, radius_m)
        out.append(float(sf[L.S_ORBIT_TURNED]))
    return out


def orbit_closed_after(points: list[tuple[float, float, float]], radius_m: float) -> bool:
    """``supervisor.orbit_closed`` after ``supervisor.track_orbit`` over the odometry ``points``."""
    sf, _ = L.fresh_state(0)
    for x, y, th in points:
        supervisor.track_orbit(sf, x, y, th, radius_m)
    return bool(supervisor.orbit_closed(sf, radius_m))


# --------------------------------------------------------------------------------------------------- estimation
class Filter:
    """The filter's part of a controller's rows for ``FilterParams``; each method calls the kernel of the same
    name in place, and the properties read the rows back under the reference's FilterState names."""

    def __init__(self, params: FilterParams) -> None:
        self.pf, self.pi = L.pack_params(FollowerParams(kalman=params))
        self.sf, self.si = L.fresh_state(0)
        self.nk = params.last_beam_deg - params.first_beam_deg + 1
        estimation.empty_state(self.pf, self.sf, self.si, self.nk)

    def copy(self) -> Filter:
        out = object.__new__(Filter)
        out.pf, out.pi, out.sf, out.si, out.nk = self.pf, self.pi, self.sf.copy(), self.si.copy(), self.nk
        return out

    def reset(self, z: np.ndarray) -> Filter:
        estimation.reset(self.pf, self.sf, self.si, np.asarray(z, dtype=float), self.nk)
        return self

    def update(self, z: np.ndarray, dt: float) -> Filter:
        estimation.update(self.pf, self.pi, self.sf, self.si, np.asarray(z, dtype=float), self.nk, dt)
        return self

    def predict_only(self) -> Filter:
        estimation.predict_only(self.pf, self.sf, self.si, self.nk)
        return self

    @property
    def theta_rad(self) -> float:
        return float(self.sf[L.S_KF_THETA])

    @property
    def p_rad2(self) -> float:
        return float(self.sf[L.S_KF_P])

    @property
    def rate_radps(self) -> float:
        return float(self.sf[L.S_KF_RATE])

    @property
    def initialised(self) -> bool:
        return bool(self.si[L.T_KF_INIT])

    @property
    def local_rad(self) -> np.ndarray:
        return self.sf[L.S_KF_LOCAL : L.S_KF_LOCAL + self.nk].copy()


# --------------------------------------------------------------------------------------------------------- laws
def wall_law(theta_err: float, d_err: float, rate: float, v: float, sign: int, p: WallLawParams) -> Command:
    """``laws.wall_following`` with the gains of ``p``, as a Command."""
    out = laws.wall_following(theta_err, d_err, rate, v, sign, p.K_theta_radps, p.k_theta_per_rad, p.k1_per_m2, p.d_s_m)
    return Command(float(out[0]), float(out[1]))


# --------------------------------------------------------------------------------------------------- perception
def side_points(ranges: np.ndarray, alphas_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """End-points (robot frame) of ``ranges`` at the paper angles ``alphas_rad`` (90 deg = ahead), as the
    observation's ``points_xy_m`` holds them: ``r cos(alpha - 90 deg), r sin(alpha - 90 deg)``."""
    phi = np.asarray(alphas_rad, dtype=float) - np.pi / 2
    r = np.asarray(ranges, dtype=float)
    return r * np.cos(phi), r * np.sin(phi)


def beam_wall_angles_of(ranges: np.ndarray, alphas_rad: np.ndarray, heading_rad: float) -> np.ndarray:
    """``perception.beam_wall_angles`` of side ranges at the paper angles ``alphas_rad``."""
    r = np.ascontiguousarray(ranges, dtype=float)
    px, py = side_points(r, alphas_rad)
    out = np.empty(r.size)
    perception.beam_wall_angles(r, px, py, float(heading_rad), out)
    return out


def loss_statistic_of(ranges: np.ndarray, alphas_rad: np.ndarray, window_deg: int) -> float:
    """``perception.loss_statistic`` of side ranges at the paper angles ``alphas_rad`` over beams 0..window."""
    r = np.ascontiguousarray(ranges, dtype=float)
    px, py = side_points(r, alphas_rad)
    return float(perception.loss_statistic(r, px, py, window_deg))


def nearest_side_point_of(
    points: perception.ScanPoints, sign: int, max_range_m: float, edge_rad: float = perception.FOV_EDGE_RAD
) -> tuple[float, float]:
    """``perception.nearest_side_point`` of a ScanPoints (``perception.points_of``)."""
    rho, beta = perception.nearest_side_point(
        points.bearing_rad.size,
        points.xy_m,
        points.beam_index,
        points.increment_rad,
        points.n_beams,
        sign,
        max_range_m,
        edge_rad,
    )
    return float(rho), float(beta)


def guard_zone_of(points: perception.ScanPoints, d_front_m: float, d_lat_m: float) -> tuple[int, float, float]:
    """``perception.guard_zone`` of a ScanPoints: (points in the zone, bearing and range of the nearest)."""
    xy = np.ascontiguousarray(points.xy_m, dtype=float)
    count, bearing, rng = perception.guard_zone(xy.shape[0], xy, d_front_m, d_lat_m)
    return int(count), float(bearing), float(rng)


def free_along_arc_of(xy_m: np.ndarray, v_mps: float, omega_radps: float, half_width_m: float) -> float:
    """``perception.free_along_arc`` of all the end-points ``xy_m`` (n, 2)."""
    xy = np.ascontiguousarray(xy_m, dtype=float).reshape(-1, 2)
    return float(perception.free_along_arc(xy.shape[0], xy, v_mps, omega_radps, half_width_m))
