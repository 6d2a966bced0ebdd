"""Frozen, validated parameters of the contour follower and its named presets.

All gains are in SI: lengths in m, speeds in m/s, angles in rad. ``docs/theory.md`` says how the paper's printed
numbers (given without units) are read for the ``paper-wf`` and ``paper-cf`` presets.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from typing import Any

from contourfollow.errors import InputError
from contourfollow.types import Pose2D


def _check(owner: object, name: str, ok: bool, allowed: str) -> None:
    if not ok:
        value = getattr(owner, name)
        raise InputError(f"{name} of {type(owner).__name__} must be {allowed}; got {value!r}")


_KINDS = {"float": "a number", "int": "an int", "bool": "true or false", "str": "a string"}


def _typed(owner: object) -> None:
    """Each field has the type its annotation names (numbers, ints, bools, strings, nested parameter classes), so
    that the range checks that follow compare numbers; a wrong type is an InputError naming the field."""
    for f in dataclasses.fields(owner):  # type: ignore[arg-type]
        v, t = getattr(owner, f.name), str(f.type)
        base = t.replace(" | None", "")
        if v is None and t.endswith("| None"):
            continue
        if base == "float":
            ok = isinstance(v, (int, float)) and not isinstance(v, bool)
        elif base == "int":
            ok = isinstance(v, int) and not isinstance(v, bool)
        elif base == "bool":
            ok = isinstance(v, bool)
        elif base == "str":
            ok = isinstance(v, str)
        elif isinstance(globals().get(base), type):
            ok = isinstance(v, globals()[base])
        else:
            continue
        if not ok:
            kind = _KINDS.get(base, f"a {base}")
            raise InputError(f"{f.name} of {type(owner).__name__} must be {kind}; got {v!r}")


def _positive(owner: object, *names: str) -> None:
    for n in names:
        v = getattr(owner, n)
        _check(owner, n, isinstance(v, (int, float)) and math.isfinite(v) and v > 0, "> 0")


def _non_negative(owner: object, *names: str) -> None:
    for n in names:
        v = getattr(owner, n)
        _check(owner, n, isinstance(v, (int, float)) and math.isfinite(v) and v >= 0, ">= 0")


@dataclass(frozen=True)
class WallLawParams:
    """Wall-following law (eqs. 29/44b with the sign of erratum E1, docs/theory.md) and the distance gain k_d of eq. 16.

    omega = theta_wall' + K_theta tanh(k_theta theta~) +- k_d(d~) d~ v sin(theta~)/theta~,
    k_d(d~) = k1 / (1 + |d~|/d_s).

    ``v_design_mps`` is the speed the gains were designed for. With ``rules.speed_schedule``, a top speed above or
    below it follows the gains of :func:`~contourfollow.controller.saturation.gains_for_speed`: k1 scaled by
    v_design/v (the distance term k1 d_s v keeps its bound of the design speed, eq. 24) and k_theta by
    sqrt(v/v_design) (the linearisation keeps its damping ratio).
    """

    # defaults: saturation.design_gains(v_max=0.3 m/s, omega_max=1.0 rad/s, damping_ratio=0.7 at 0.3 m/s,
    # settling length 0.3 m, heading and distance shares 0.35 each): saturation-free at 0.3 m/s (the real-map
    # speed) with 0.3 rad/s left for theta_wall', and up to 0.5 m/s with 0.07 rad/s left (docs/theory.md section 6:
    # the design for 0.5 m/s, d_s = 0.063 m, gave the distance term only 0.21 rad/s at 0.3 m/s).
    K_theta_radps: float = 0.35
    k_theta_per_rad: float = 4.0
    k1_per_m2: float = 1.0 / 0.09
    d_s_m: float = 0.105
    v_design_mps: float = 0.3

    def __post_init__(self) -> None:
        _typed(self)
        _positive(self, "K_theta_radps", "k_theta_per_rad", "k1_per_m2", "d_s_m", "v_design_mps")


@dataclass(frozen=True)
class TurnLawParams:
    """Heading regulator shared by re-orientation (eq. 38) and the circle performer (eq. 35).

    ``K_theta_radps`` defaults to the default turn-rate limit (1 rad/s): re-orientation is a turn on the spot
    (v = 0), so every second it takes is lost progress, and with K <= omega_max the law stays saturation-free. At
    0.5 rad/s re-orientation took 30-45 % of the time on the real maps (docs/theory.md). ``k_theta_per_rad`` 6
    instead of 3 took the real-map runs failing the acceptance from 28 to 12 of 1536, but with a 0.2 s actuator lag
    64 of 160 paper-scenario runs lost their accuracy (7 with 3): not kept (docs/theory.md section 8).
    """

    K_theta_radps: float = 1.0
    k_theta_per_rad: float = 3.0

    def __post_init__(self) -> None:
        _typed(self)
        _positive(self, "K_theta_radps", "k_theta_per_rad")


@dataclass(frozen=True)
class FilterParams:
    """Decentralized Kalman filter of the wall angle (eqs. 4-11) with the fixes of erratum E4 (docs/theory.md).

    ``q_rad2`` is the process noise added per step (0 reproduces the paper's filter); ``gate_rad`` rejects a
    per-beam angle whose innovation exceeds it (0.5 rad: on a map's cell staircase a 0.1 m step over the 0.07 m
    chord of the 10 deg beam at 0.4 m tilts that beam's angle by up to 0.9 rad, and with 0.25 rad the gate threw
    away most beams where a wall bends away, so the angle lagged; docs/theory.md section 3); ``rate_tau_s`` is the
    time constant of the first-order filter on theta_wall'. The wall beams default to 10..30 deg: the paper's 6..15 deg
    (kept in the paper presets, as
    ``PAPER_BEAMS``) span only 0.13 m of wall at 0.5 m, and with 10 mm range noise their angles scatter by several
    degrees, all sharing the error of beam 0 (measured: settled error p95 28 mm on the straight wall against 9 mm
    with 10..30). With ``predict_rate`` the prior turns at that rate (m = theta + theta_wall' dt), so that a wall
    of constant curvature is tracked without lag; ``False`` (and ``q_rad2 = 0``) is the paper's filter.
    """

    mu: float = 0.1
    q_rad2: float = 2e-4
    r_floor_rad2: float = 1e-4
    r_init_rad2: float = 0.05
    p_init_rad2: float = 0.1
    gate_rad: float = 0.5
    rate_tau_s: float = 0.5
    predict_rate: bool = True
    max_rejected_steps: int = 5
    first_beam_deg: int = 10
    last_beam_deg: int = 30

    def __post_init__(self) -> None:
        _typed(self)
        _check(self, "mu", 0.0 < self.mu < 1.0, "in (0, 1)")
        _non_negative(self, "q_rad2")
        _positive(self, "r_floor_rad2", "r_init_rad2", "p_init_rad2", "gate_rad", "rate_tau_s")
        _check(self, "first_beam_deg", 1 <= self.first_beam_deg <= 45, "in [1, 45]")
        _check(self, "max_rejected_steps", self.max_rejected_steps >= 1, ">= 1")
        _check(self, "last_beam_deg", self.first_beam_deg <= self.last_beam_deg <= 45, "in [first_beam_deg, 45]")


@dataclass(frozen=True)
class GuardZoneParams:
    """Guard zone (Fig. 2): a rectangle ahead of the robot centre, ``d_front`` long and ``2 d_lat`` wide.

    ``d_front`` follows the current wall distance (the paper's choice), clipped to ``[d_front_min_m,
    d_front_max_m]``. ``d_lat_m`` must exceed the robot's half-width and stay below ``d_des``. The zone counts as
    invaded when at least ``instant_points`` end-points lie in it, or at least ``min_points`` in this scan and the
    one before (``rules.guard_persistence``; off: ``min_points`` at once). Only supported returns count
    (``rules.lone_returns``): a single false echo never does, two neighbouring false echoes that agree are rare
    and do not come back in the next scan, while anything solid 5 mm wide at 0.3 m spans two beams 1 degree apart
    and stays; three points are a real object, acted on in the scan that shows them.
    """

    d_lat_m: float = 0.28
    d_front_min_m: float = 0.32
    d_front_max_m: float = 0.6
    min_points: int = 2
    instant_points: int = 3

    def __post_init__(self) -> None:
        _typed(self)
        _positive(self, "d_lat_m", "d_front_min_m", "d_front_max_m")
        _check(self, "min_points", self.min_points >= 1, ">= 1")
        _check(self, "instant_points", self.instant_points >= self.min_points, ">= min_points")
        _check(self, "d_front_max_m", self.d_front_max_m >= self.d_front_min_m, ">= d_front_min_m")


@dataclass(frozen=True)
class LossParams:
    """Loss-of-wall detection (erratum E7, docs/theory.md).

    The statistic is the RMS perpendicular residual of side-beam end-points about their total-least-squares line,
    divided by d_000: scale-free, about 0.8 sigma/d on a straight wall, large at an open corner. The wall is lost
    when the statistic over beams 0..``lost_window_deg`` exceeds ``threshold_high`` (these beams pass an open
    corner last, so the switch to the circle happens just before it), and found again only when the statistic over
    all the wall beams 0..15 is below ``threshold_low`` with at least ``min_valid_beams`` returns (hysteresis: a
    wider window and a lower threshold). A missing perpendicular beam, or a wall farther than
    ``max_distance_factor * d_des``, is a loss too, and so is a jump of d_000 by more than ``jump_m`` from one scan
    to the next (a step in the contour: a door recess, the end of a cabinet). While following, a fused wall distance
    that grows past ``drift_factor * d_des`` is a loss as well (an open corner rounded wide, the wall drifting away
    from the robot); one that is already beyond it, at a start, converges. A return on the followed side nearer than
    the fused wall line by more than ``nearer_m`` is a loss (the line runs on past an open corner beside the
    robot). On maps of 0.1 m cells whose walls run slanted to the grid set ``nearer_m`` to 0.13: with 0.1 each step
    of a wall's staircase, with range noise, reads as an open corner about half the time (measured: 8 -> 1 of 192
    runs failing the real-map acceptance on two such maps; Willow, 0.1 m cells but walls along the grid, 7 of 384
    either way); on the Intel map (0.05 m) 0.13 left more runs trapped in pockets (14 -> 27 of 384), so the default
    stays 0.1 (docs/theory.md section 8).
    """

    threshold_high: float = 0.12
    threshold_low: float = 0.06
    jump_m: float = 0.1
    nearer_m: float = 0.1
    lost_window_deg: int = 5
    max_distance_factor: float = 2.0
    min_valid_beams: int = 12
    drift_factor: float = 1.5

    def __post_init__(self) -> None:
        _typed(self)
        _positive(self, "threshold_high", "threshold_low", "max_distance_factor", "jump_m", "nearer_m", "drift_factor")
        _check(self, "threshold_low", self.threshold_low <= self.threshold_high, "<= threshold_high")
        _check(self, "lost_window_deg", 2 <= self.lost_window_deg <= 45, "in [2, 45]")
        _check(self, "min_valid_beams", 3 <= self.min_valid_beams <= 46, "in [3, 46]")


@dataclass(frozen=True)
class SupervisorParams:
    """Switching logic (Fig. 14) with hysteresis and dwell times so that it cannot chatter.

    ``min_dwell_s``: least time in the circle before the wall may be taken up again; ``reacquire_tol_m``: how close
    d~ must come to d~_lost to leave the circle (the paper's condition d~ = d~_lost; 0.08 m: on box and office, 20
    seeds each, 0.15 m let the robot leave the circle off its distance, settled p95 worst 48 and 39 mm against 31
    and 30), ``reacquire_angle_rad`` how
    nearly parallel to the wall the robot must be; ``guard_exit_margin_m``: the
    guard zone grows by this much while re-orienting, so that the robot leaves it only when it is clearly empty;
    ``min_reorient_s``: least time spent re-orienting; ``min_turn_rad``: the least turn a re-orientation target
    asks for (an obstacle beside the robot would otherwise ask for none); ``retarget_rad``: a re-orientation still
    blocked within this of theta_d takes a new theta_d (at least ``min_turn_rad`` on); ``retarget_crisp_rad`` takes its
    place once the controller has measured that the robot follows its turn command crisply: the measured response
    (:mod:`contourfollow.controller.response`, the fraction of a change of turn command the odometry shows one step
    later;
    1 - exp(-dt/tau) for a drive lagging by tau) is at least ``crisp_response``. With 0.05 the turn slows down
    towards each theta_d (the law's tail) and leaves the zone turning slowly; with 0.35 (``min_turn_rad``) it keeps
    turning at K tanh(k min_turn) until the zone clears: in clutter re-orientation takes up to a third less time
    (real maps 28 -> 21 of 1536 runs failing the acceptance, unseen maps 10 -> 2 of 768), but a robot whose turn
    lags the command by 0.2 s then overshoots each exit (32 of 80 paper runs lost their accuracy, 3 with 0.05).
    ``crisp_response`` 0.9 counts the simulated default robot (1.00) as crisp and a 0.05 s lag (0.86), a 0.1 s lag
    (0.63) or half its angular-acceleration limit (0.75-0.8) as not (docs/theory.md section 8); set
    ``retarget_crisp_rad`` to ``retarget_rad`` to never sustain the turn. ``plain_zone_after_rad``: once a
    re-orientation has turned this far (summed either way) without its grown zone ever empty, the zone without the
    margin decides (pi, half a turn: with a full turn robots spun on the spot for a minute and more in narrow places,
    where the plain zone is empty only over 10-30 degrees of heading that a turn at 1 rad/s passes in a few scans).
    ``small_orbit_m``: when the robot turns
    once round (a net turn of 2 pi either way) without getting farther than this from where the turn began, it is
    going round an object too small to be a wall (a post, a speck in a map) or round a pocket of clutter: it
    leaves, drives straight and takes up a wall only once this far from where it left (0 turns the rule off).
    ``stuck_s``: when the robot has not got farther than ``small_orbit_m`` from where it was this long ago, its
    contour at d_des has closed in a pocket too small to follow (clutter, a closet, a cage of map specks): it
    switches to the other side and starts afresh (only with ``side = "auto"``: a forced side is kept; 0 turns the
    rule off).
    """

    min_dwell_s: float = 0.5
    reacquire_tol_m: float = 0.08
    reacquire_angle_rad: float = 0.35
    guard_exit_margin_m: float = 0.03
    min_reorient_s: float = 0.2
    min_turn_rad: float = 0.35
    retarget_rad: float = 0.05
    retarget_crisp_rad: float = 0.35
    crisp_response: float = 0.9
    plain_zone_after_rad: float = math.pi
    small_orbit_m: float = 1.5
    stuck_s: float = 30.0

    def __post_init__(self) -> None:
        _typed(self)
        _non_negative(
            self, "min_dwell_s", "guard_exit_margin_m", "min_reorient_s", "min_turn_rad", "small_orbit_m", "stuck_s"
        )
        _positive(
            self, "reacquire_tol_m", "reacquire_angle_rad", "retarget_rad", "retarget_crisp_rad", "plain_zone_after_rad"
        )
        _check(self, "crisp_response", 0.0 < self.crisp_response <= 1.0, "in (0, 1]")


@dataclass(frozen=True)
class RobotLimits:
    """Actuator limits the controller respects (the command is clipped to them as a last line of defence).

    ``accel_max_mps2`` is the deceleration the robot can count on (its acceleration limit; the simulator's default
    robot has 0.5 m/s^2). With it the controller keeps the robot able to stop before what lies ahead
    (docs/theory.md section 8): the guard zone reaches at least the stopping distance beyond ``guard.d_lat_m``,
    and the speed is held to what can stop within the free length of the path the command drives. ``None``: the
    robot is taken to stop at once (the paper's assumption; right at its 0.15-0.2 m/s).
    """

    v_max_mps: float = 0.5
    omega_max_radps: float = 1.0
    accel_max_mps2: float | None = 0.5

    def __post_init__(self) -> None:
        _typed(self)
        _positive(self, "v_max_mps", "omega_max_radps")
        if self.accel_max_mps2 is not None:
            _positive(self, "accel_max_mps2")


@dataclass(frozen=True)
class ProtectiveZoneParams:
    """The protective zone (``rules.protective_stop``), in the spirit of a safety scanner's protective field.

    The zone is the ground the robot's footprint (a disc of ``footprint_radius_m``) sweeps along the arc its
    command drives, as far as it needs to stop ``margin_m`` short of what it would touch, from its speed at
    ``limits.accel_max_mps2`` (1 m/s^2 when that is unknown): it grows with the speed and bends with the turn.
    An obstacle in it holds the speed to what can still stop short of it (the turn rate scaled with it, so that
    the path stays the same arc), and below ``min_speed_mps`` the robot stops (``Mode.STOPPED``, the reason in
    ``Status``) until the zone is clear. Turning on the spot a round robot sweeps no new ground: nothing there
    to stop for.
    """

    footprint_radius_m: float = 0.25
    margin_m: float = 0.05
    min_speed_mps: float = 0.02

    def __post_init__(self) -> None:
        _typed(self)
        _positive(self, "footprint_radius_m", "min_speed_mps")
        _check(self, "margin_m", self.margin_m >= 0.0, ">= 0")


@dataclass(frozen=True)
class EngineeringRules:
    """The rules the project adds to the paper's controller, each of which can be switched off (all on by default).

    The paper's controller is the three laws, the Kalman filter, the guard zone, the loss statistic and the
    supervisor of Fig. 14; the parameters of those are the paper's (``wall``, ``turn``, ``kalman``, ``guard``,
    ``loss.threshold_*``, d_des, v, R). Each rule below was added for a failure measured without it
    (docs/theory.md has the ablation table: what switching each off does to the paper scenarios and the real maps).
    A rule switched off takes its parameters' neutral values; the parameters keep their values for when it is on.

    inside_footprint : bool
        A return inside the robot's footprint (``protect.footprint_radius_m``, less 2 cm) is missing, not an
        obstacle: nothing real lies there while the robot has not hit it, and false echoes close to the scanner
        agree with each other (their end-points are a few centimetres apart whatever their beams), so that
        ``lone_returns`` cannot tell them from a surface.
    lone_returns : bool
        A return that neither neighbouring beam supports (perception.drop_lone_returns) is missing, not an
        obstacle: a false echo (a spike) cannot invade the guard zone, break the wall line or read as a corner.
    guard_persistence : bool
        Fewer than ``guard.instant_points`` points in the guard zone invade it only when the scan before had at
        least ``guard.min_points`` there too (a real obstacle persists from one scan to the next, a false echo
        does not).
    loss_persistence : bool
        While following, a loss of the wall (by any of the loss rules) needs the evidence of two scans in a row; the
        scan in between compares d_000 and the fused distance with their values before it.
    blind_hold : bool
        A scan without any return or +inf (a blackout) says nothing: the current behaviour goes on from the last
        estimate (the heading along the wall, the circle, the turn), its speed falling to zero at
        ``scan_timeout_s``, instead of reading as a lost wall.
    fill_perpendicular : bool
        A missing perpendicular beam reads on the line through the wall beams' other returns, when they lie on
        one (perception.fill_perpendicular): one dropped beam is not a lost wall.
    protective_stop : bool
        An obstacle in the protective zone (``protect``) slows and then stops the robot.
    close_gaps : bool
        A gap narrower than the guard zone (2 ``guard.d_lat_m``) between two supported returns is wall
        (perception.close_gaps): dotted glass walls, chair legs, SLAM specks.
    jump_loss : bool
        A jump of d_000 or of the fused wall distance by more than ``loss.jump_m`` from one scan to the next is a
        loss of the wall (a step in the contour).
    drift_loss : bool
        A fused wall distance that grows past ``loss.drift_factor`` d_des while following is a loss (an open
        corner rounded wide).
    nearer_loss : bool
        A return on the followed side nearer than the wall line by ``loss.nearer_m`` is a loss (the line runs on
        past an open corner beside the robot).
    grown_exit : bool
        While re-orienting, the guard zone is grown by ``supervisor.guard_exit_margin_m`` (leave it only when it is
        clearly empty).
    plain_zone : bool
        After ``supervisor.plain_zone_after_rad`` of turning without the grown zone ever empty, the plain zone
        decides (no endless spin in narrow places).
    sustained_turn : bool
        On a robot measured to follow its turn command crisply (``supervisor.crisp_response``), a blocked
        re-orientation re-targets ``supervisor.retarget_crisp_rad`` short of theta_d instead of ``retarget_rad``.
    small_orbit : bool
        Once round a contour within ``supervisor.small_orbit_m`` (a post, a speck): leave it and drive on.
    stuck_switch : bool
        No progress beyond ``supervisor.small_orbit_m`` for ``supervisor.stuck_s`` (with ``side = "auto"``): follow
        the other side.
    speed_governor : bool
        With a known deceleration (``limits.accel_max_mps2``): the guard zone reaches the stopping distance and the
        circle's speed is held to what can stop within the free arc ahead.
    speed_schedule : bool
        The wall law takes the gains for the top speed ``v_mps`` (above or below ``wall.v_design_mps``; docs/theory.md
        section 12). Above ``wall.v_design_mps``, ``v_mps`` is the top speed and the controller chooses the speed
        (up to it, the paper's constant speed): in wall following the speed is the largest for which eq. 24 holds
        with the wall's curvature (the fused theta_wall' over v), lower where the wall angle is uncertain; in every
        moving behaviour it is what can slow, at ``limits.accel_max_mps2``, to nothing by the guard zone's nominal
        length ahead, rising by at most that acceleration from one step to the next; the guard zone reaches the
        stopping distance from the speed of the moment.
    contour_circle : bool
        The circle performer follows the contour's nearest point (the wall law about its tangent) rather than the
        open-loop circle of eq. 31 alone.
    watchdog : bool
        Stop when no usable scan came for ``scan_timeout_s`` or the scanner repeats itself (``frozen_scan_count``)
        (non-finite odometry always stops the robot).
    """

    inside_footprint: bool = True
    lone_returns: bool = True
    guard_persistence: bool = True
    loss_persistence: bool = True
    blind_hold: bool = True
    fill_perpendicular: bool = True
    protective_stop: bool = True
    close_gaps: bool = True
    jump_loss: bool = True
    drift_loss: bool = True
    nearer_loss: bool = True
    grown_exit: bool = True
    plain_zone: bool = True
    sustained_turn: bool = True
    small_orbit: bool = True
    stuck_switch: bool = True
    speed_governor: bool = True
    speed_schedule: bool = True
    contour_circle: bool = True
    watchdog: bool = True

    def __post_init__(self) -> None:
        _typed(self)


#: the values of ``FollowerParams.side``
SIDES = ("right", "left", "auto", "centre")


@dataclass(frozen=True)
class CentreParams:
    """How ``side = "centre"`` holds the middle of a corridor
    (:class:`~contourfollow.controller.centre.CentreFollower`).

    Each side's wall is a line fitted to the returns within ``window_deg`` of that side's perpendicular beam and
    at most ``max_half_width_m`` far; a side *sees its wall* when at least ``min_inlier_share`` of those beams lie
    within ``inlier_m`` of the line and the line runs within ``max_wall_angle_deg`` of the robot's heading. Where
    both sides see walls within ``parallel_deg`` of each other, half their distance sum is the corridor's half
    width, low-passed with time constant ``width_tau_s``; a half width that differs from the held one by more than
    ``width_jump_m`` is taken only once it has been seen over ``width_settle_m`` of travel (a junction or a door's
    far wall does not pull the robot across). The robot follows one of the walls at the half width; when that wall
    has not been seen for ``open_scans`` scans running and the other has, while in wall following, it follows the
    other (a corner is the followed wall's controller's to turn).
    """

    window_deg: float = 20.0
    max_half_width_m: float = 2.5
    inlier_m: float = 0.04
    min_inlier_share: float = 0.6
    max_wall_angle_deg: float = 35.0
    parallel_deg: float = 8.0
    width_tau_s: float = 1.0
    width_jump_m: float = 0.15
    width_settle_m: float = 2.0
    open_scans: int = 2

    def __post_init__(self) -> None:
        _typed(self)
        _positive(self, "window_deg", "max_half_width_m", "inlier_m", "max_wall_angle_deg", "parallel_deg")
        _positive(self, "width_tau_s", "width_jump_m", "width_settle_m")
        _check(self, "window_deg", self.window_deg <= 60.0, "<= 60")
        _check(self, "min_inlier_share", 0.0 < self.min_inlier_share <= 1.0, "in (0, 1]")
        _check(self, "open_scans", self.open_scans >= 1, ">= 1")


@dataclass(frozen=True)
class FollowerParams:
    """Everything the :class:`~contourfollow.controller.follower.ContourFollower` needs.

    Parameters
    ----------
    d_des_m : float
        Desired distance from the robot centre to the followed contour.
    v_mps : float
        Forward speed in wall-following and circle (the paper's v_max).
    side : str
        ``"right"``, ``"left"``, ``"auto"`` (nearer wall at start, then kept) or ``"centre"`` (the middle of a
        corridor, held by :class:`~contourfollow.controller.centre.CentreFollower` with ``centre``).
    circle_radius_m : float or None
        Radius R of the circle performer; ``None`` means R = d_des.
    dt_s : float
        Control period, used for theta_wall' and dwell times.
    laser_mount : Pose2D
        Pose of the laser in the robot frame.
    distance_estimator : str
        ``"line"``: distance from the robot centre to the line through the centroid of the wall beams' end-points
        (beams 0..15) along the fused wall angle (range noise averaged over up to 16 beams); ``"eq12"``: the
        paper's d_000 cos(theta~).
    curvature_correction : bool
        Correct each chord angle of eq. 3 for the wall's curvature, estimated as theta_wall'/v: on a curved wall
        the chord from beam 0 to beam i is rotated by half the arc it spans (docs/theory.md).
    protect : ProtectiveZoneParams
        The robot's footprint and the protective zone round it.
    rules : EngineeringRules
        The rules added to the paper's controller, each of which can be switched off.
    centre : CentreParams
        How ``side = "centre"`` measures the corridor and picks the wall it follows.
    """

    d_des_m: float = 0.5
    v_mps: float = 0.2
    side: str = "auto"
    circle_radius_m: float | None = None
    dt_s: float = 0.1
    scan_timeout_s: float = 0.5
    frozen_scan_count: int = 5
    distance_estimator: str = "line"
    curvature_correction: bool = True
    laser_mount: Pose2D = field(default_factory=lambda: Pose2D(0.0, 0.0, 0.0))
    wall: WallLawParams = field(default_factory=WallLawParams)
    turn: TurnLawParams = field(default_factory=TurnLawParams)
    kalman: FilterParams = field(default_factory=FilterParams)
    guard: GuardZoneParams = field(default_factory=GuardZoneParams)
    loss: LossParams = field(default_factory=LossParams)
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)
    limits: RobotLimits = field(default_factory=RobotLimits)
    protect: ProtectiveZoneParams = field(default_factory=ProtectiveZoneParams)
    rules: EngineeringRules = field(default_factory=EngineeringRules)
    centre: CentreParams = field(default_factory=CentreParams)

    def __post_init__(self) -> None:
        _typed(self)
        _positive(self, "d_des_m", "v_mps", "dt_s", "scan_timeout_s")
        _check(self, "side", self.side in SIDES, "'right', 'left', 'auto' or 'centre'")
        if self.circle_radius_m is not None:
            _positive(self, "circle_radius_m")
        _check(self, "v_mps", self.v_mps <= self.limits.v_max_mps, f"<= limits.v_max_mps ({self.limits.v_max_mps})")
        _check(self, "d_des_m", self.d_des_m > self.guard.d_lat_m, f"> guard.d_lat_m ({self.guard.d_lat_m})")
        _check(self, "frozen_scan_count", self.frozen_scan_count >= 2, ">= 2")
        _check(self, "distance_estimator", self.distance_estimator in ("line", "eq12"), "'line' or 'eq12'")
        if not isinstance(self.laser_mount, Pose2D) or not self.laser_mount.is_finite():
            raise InputError(f"laser_mount of FollowerParams must be a finite Pose2D; got {self.laser_mount!r}")

    @property
    def radius_m(self) -> float:
        """Circle-performer radius R (defaults to d_des)."""
        return self.d_des_m if self.circle_radius_m is None else self.circle_radius_m

    def with_overrides(self, **changes: Any) -> FollowerParams:
        """A copy with top-level fields replaced, e.g. ``p.with_overrides(v_mps=0.3)``."""
        return dataclasses.replace(self, **changes)


def from_dict(data: dict[str, Any], base: FollowerParams | None = None, source: str = "parameters") -> FollowerParams:
    """Build parameters from a nested mapping (as read from YAML), starting from ``base``.

    Unknown keys are errors that name the key and suggest the closest known one.
    """
    params: FollowerParams = _merge(base or FollowerParams(), data, source)
    return params


def _merge(obj: Any, data: dict[str, Any], where: str) -> Any:
    if not isinstance(data, dict):
        raise InputError(f"{where} must be a mapping; got {type(data).__name__}")
    names = [f.name for f in dataclasses.fields(obj)]
    changes: dict[str, Any] = {}
    for key, value in data.items():
        if key not in names:
            close = difflib.get_close_matches(str(key), names, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise InputError(f"unknown key {key!r} in {where}{hint}")
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current) and not isinstance(current, Pose2D):
            changes[key] = _merge(current, value, f"{where}.{key}")
        elif isinstance(current, Pose2D):
            try:
                x, y, th = (float(v) for v in value)
            except (TypeError, ValueError):
                raise InputError(f"{where}.{key} must be [x_m, y_m, theta_rad]; got {value!r}") from None
            changes[key] = Pose2D(x, y, th)
        else:
            changes[key] = value
    try:
        return dataclasses.replace(obj, **changes)
    except TypeError as exc:
        raise InputError(f"bad value in {where}: {exc}") from None


_DEG = math.pi / 180.0

PAPER_BEAMS = FilterParams(first_beam_deg=6, last_beam_deg=15)

# The experiments (section 3.6) print k1 = 0.025, K = 11.5, k = 0.3 without units. Read: K in deg/s, k per deg
# (11.5 rad/s is beyond any Pioneer), lengths in m with speeds in mm/s inside the k_d term, so k1 = 0.025 * 1000 /m^2,
# d_s = 1 m (k_d = k1/(1+|d~|) with d~ in m).
PAPER_WF = FollowerParams(
    d_des_m=0.5,
    v_mps=0.2,
    wall=WallLawParams(
        K_theta_radps=11.5 * _DEG, k_theta_per_rad=0.3 / _DEG, k1_per_m2=25.0, d_s_m=1.0, v_design_mps=0.2
    ),
    turn=TurnLawParams(K_theta_radps=11.5 * _DEG, k_theta_per_rad=0.3 / _DEG),
    kalman=PAPER_BEAMS,
    limits=RobotLimits(v_max_mps=0.5, omega_max_radps=5.0),
)

# Section 4.5 prints v = 150 mm/s, k1 = 0.02, K = 0.25, k = 5, T = 100 ms, d_des = 0.38 m. Read: K in rad/s, k per
# rad, k1 with speeds in mm/s (0.02 * 1000 /m^2), d_s = 1 m.
PAPER_CF = FollowerParams(
    d_des_m=0.38,
    v_mps=0.15,
    wall=WallLawParams(K_theta_radps=0.25, k_theta_per_rad=5.0, k1_per_m2=20.0, d_s_m=1.0, v_design_mps=0.15),
    turn=TurnLawParams(K_theta_radps=0.25, k_theta_per_rad=5.0),
    kalman=PAPER_BEAMS,
    limits=RobotLimits(v_max_mps=0.5, omega_max_radps=5.0),
)

DEFAULT = FollowerParams()

PRESETS: dict[str, FollowerParams] = {"default": DEFAULT, "paper-wf": PAPER_WF, "paper-cf": PAPER_CF}


def preset(name: str) -> FollowerParams:
    """Return a named preset (``default``, ``paper-wf``, ``paper-cf``); unknown names suggest the closest one."""
    if not isinstance(name, str):
        raise InputError(f"preset name must be a string; got {name!r}; known: {', '.join(PRESETS)}")
    try:
        return PRESETS[name]
    except KeyError:
        close = difflib.get_close_matches(name, list(PRESETS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise InputError(f"unknown preset {name!r}{hint}; known: {', '.join(PRESETS)}") from None
