"""The supervisor of Fig. 14 as a pure transition function (NOTES.md item 10).

- any behaviour -> re-orientation (sigma = 1) when the guard zone is invaded (a possible crash);
- re-orientation -> wall following (sigma = 0) when the guard zone, grown by a margin, is empty again and the
  robot has re-oriented for at least ``min_reorient_s`` (after half a turn, ``plain_zone_after_rad``, the zone
  without the margin);
- wall following -> circle (sigma = 2) when the wall is lost;
- circle -> wall following when the wall is found again (a consistent line over all wall beams) with d~ within
  ``reacquire_tol_m`` of d~_lost and the robot within ``reacquire_angle_rad`` of parallel to it, after at least
  ``min_dwell_s`` in the circle (round a convex corner the circle of radius d_des keeps the robot at d_des from
  the corner until it is parallel to the next face).
At start with no wall in sight the circle runs with an infinite radius (straight ahead) until a wall is found or the
guard zone is hit. The same search starts when the robot has gone once round an object too small to be a wall
or has gone round in a pocket of clutter (:func:`track_orbit`); a wall is then taken up only ``small_orbit_m`` away
from where the robot left it. When the robot has stayed within ``small_orbit_m`` of a point for ``stuck_s``
(:func:`track_progress`), it follows the other side from then on. Lost and found use different windows and
thresholds (hysteresis), so that a scan that sits on a threshold cannot make the supervisor chatter. Every switch
carries its reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from contourfollow.controller.geometry import norm, wrap_angle
from contourfollow.controller.params import SupervisorParams
from contourfollow.types import Mode


@dataclass(frozen=True)
class SupervisorInputs:
    """What the supervisor looks at on one step."""

    t_s: float
    heading_rad: float  # odometry heading
    guard_hit: bool  # guard zone invaded (normal size)
    guard_hit_grown: bool  # guard zone grown by the exit margin invaded
    impact_angle_rad: float  # world bearing of the nearest point in the zone
    wall_lost: bool
    wall_found: bool
    d_err_m: float  # current d~ (NaN when the wall is not seen)
    theta_err_raw_rad: float = 0.0  # heading error against the raw (unfiltered) wall angle of this scan
    x_m: float = 0.0  # odometry position
    y_m: float = 0.0
    small_object: bool = False  # a full turn round the followed contour within small_orbit_m (track_orbit)
    crisp: bool = False  # the robot follows its turn command crisply (response.fraction >= crisp_response)


@dataclass(frozen=True)
class SupervisorState:
    """Mode and the memory each behaviour needs."""

    mode: Mode
    entered_s: float
    reason: str
    d_err_lost_m: float = math.nan  # d~ just before the wall was lost
    theta_target_rad: float = math.nan  # theta_d of re-orientation
    circle_theta0_rad: float = math.nan  # heading at the switch into the circle
    searching: bool = False  # circle with an infinite radius: no wall seen yet
    left_x_m: float = math.nan  # where the robot left a small object (searching only)
    left_y_m: float = math.nan
    turned_rad: float = 0.0  # re-orientation: how far the robot has turned (either way) since it began
    heading_prev_rad: float = math.nan  # re-orientation: the heading at the previous step


@dataclass(frozen=True)
class OrbitState:
    """Net turn since the anchor point (odometry), for :func:`track_orbit`."""

    anchor_x_m: float = math.nan
    anchor_y_m: float = math.nan
    heading_rad: float = math.nan  # heading at the previous step
    turned_rad: float = 0.0


def track_orbit(orbit: OrbitState, x_m: float, y_m: float, heading_rad: float, radius_m: float) -> OrbitState:
    """Accumulate the robot's net turn while it stays within ``radius_m`` of the anchor.

    Going once round a small object turns the robot by 2 pi (one way round it); so does going round inside a
    pocket of clutter (the other way). Leaving the disc moves the anchor to the current position and starts
    again from zero, so a wall, a room, or an object larger than the disc, never completes the turn.
    """
    if not math.isfinite(orbit.anchor_x_m) or norm(x_m - orbit.anchor_x_m, y_m - orbit.anchor_y_m) > radius_m:
        return OrbitState(x_m, y_m, heading_rad, 0.0)
    turned = orbit.turned_rad + float(wrap_angle(heading_rad - orbit.heading_rad))
    return OrbitState(orbit.anchor_x_m, orbit.anchor_y_m, heading_rad, turned)


def orbit_closed(orbit: OrbitState, radius_m: float) -> bool:
    """Whether ``orbit`` has gone once round (and the rule is on)."""
    return radius_m > 0.0 and abs(orbit.turned_rad) >= 2.0 * math.pi


@dataclass(frozen=True)
class ProgressState:
    """Where and when the robot was last farther than the radius from the previous anchor (odometry)."""

    anchor_x_m: float = math.nan
    anchor_y_m: float = math.nan
    anchor_t_s: float = math.nan


def track_progress(progress: ProgressState, x_m: float, y_m: float, t_s: float, radius_m: float,
                   stuck_s: float) -> tuple[ProgressState, bool]:
    """The progress anchor after this step, and whether the robot has stayed within ``radius_m`` of it for
    ``stuck_s`` (the anchor then moves to the current position, so that the next verdict takes as long again).

    Leaving the disc moves the anchor to the current position. ``stuck_s = 0`` never finds the robot stuck.
    """
    if stuck_s <= 0.0:
        return progress, False
    if not math.isfinite(progress.anchor_x_m) or \
            norm(x_m - progress.anchor_x_m, y_m - progress.anchor_y_m) > radius_m:
        return ProgressState(x_m, y_m, t_s), False
    if t_s - progress.anchor_t_s >= stuck_s:
        return ProgressState(x_m, y_m, t_s), True
    return progress, False


def stuck_reason(stuck_s: float, radius_m: float, side_name: str) -> str:
    """The switch reason when :func:`track_progress` found the robot stuck."""
    return f"no progress: within {radius_m:g} m for {stuck_s:g} s, following the {side_name} side"


def initial_state(t_s: float, wall_visible: bool, heading_rad: float) -> SupervisorState:
    """Wall following when a wall is seen at start; otherwise drive straight (circle of infinite radius)."""
    if wall_visible:
        return SupervisorState(Mode.WALL_FOLLOWING, t_s, "start: wall in sight")
    return SupervisorState(Mode.CIRCLE, t_s, "start: no wall in sight, driving straight to find one",
                           circle_theta0_rad=heading_rad, searching=True)


def reorientation_target(impact_angle_rad: float, side_sign: int, heading_rad: float | None = None,
                         min_turn_rad: float = 0.0) -> float:
    """theta_d = theta_impact + 90 deg for a right wall (a left turn), - 90 deg for a left wall (NOTES item 9).

    With ``heading_rad`` the target is at least ``min_turn_rad`` away from it, in the turning direction: an
    obstacle almost beside the robot would otherwise give theta_d = the current heading, and re-orienting on the
    spot to where the robot already points cannot empty the zone.
    """
    target = float(wrap_angle(impact_angle_rad + side_sign * math.pi / 2))
    if heading_rad is not None and side_sign * float(wrap_angle(target - heading_rad)) < min_turn_rad:
        target = float(wrap_angle(heading_rad + side_sign * min_turn_rad))
    return target


def transition(
    state: SupervisorState, inp: SupervisorInputs, side_sign: int, last_d_err_m: float, p: SupervisorParams
) -> tuple[SupervisorState, bool]:
    """One supervisor step; returns the new state and whether the mode changed.

    ``last_d_err_m`` is the last valid d~ seen while following (kept as d~_lost at a loss of wall).
    """
    dwell = inp.t_s - state.entered_s
    if state.mode is Mode.REORIENTATION:
        step = abs(float(wrap_angle(inp.heading_rad - state.heading_prev_rad))) \
            if math.isfinite(state.heading_prev_rad) else 0.0
        state = replace(state, turned_rad=state.turned_rad + step, heading_prev_rad=inp.heading_rad)
        # after half a turn (plain_zone_after_rad) without the grown zone ever empty (a notch, a narrow passage:
        # every heading has a point within the margin), the zone without the margin decides
        occupied = inp.guard_hit_grown if state.turned_rad < p.plain_zone_after_rad else inp.guard_hit
        if not occupied and dwell >= p.min_reorient_s:
            return SupervisorState(Mode.WALL_FOLLOWING, inp.t_s, "guard zone clear: following the wall"), True
        retarget = p.retarget_crisp_rad if inp.crisp else p.retarget_rad
        if occupied and abs(wrap_angle(state.theta_target_rad - inp.heading_rad)) < retarget:
            # (nearly) reached theta_d but the (grown) zone is still occupied: update theta_d (the paper's "updated
            # so as to attain an open area"); turn at least min_turn further
            impact = inp.impact_angle_rad if math.isfinite(inp.impact_angle_rad) else inp.heading_rad
            target = reorientation_target(impact, side_sign, inp.heading_rad, p.min_turn_rad)
            return replace(state, theta_target_rad=target), False
        return state, False
    if inp.guard_hit:
        target = reorientation_target(inp.impact_angle_rad, side_sign, inp.heading_rad, p.min_turn_rad)
        reason = f"guard zone invaded from {state.mode.name.lower()}: possible crash"
        return SupervisorState(Mode.REORIENTATION, inp.t_s, reason, theta_target_rad=target), True
    if inp.small_object and not state.searching:
        reason = f"went once round within {p.small_orbit_m:g} m: a contour too small to follow, driving on"
        return SupervisorState(Mode.CIRCLE, inp.t_s, reason, circle_theta0_rad=inp.heading_rad, searching=True,
                               left_x_m=inp.x_m, left_y_m=inp.y_m), True
    if state.mode is Mode.WALL_FOLLOWING:
        if inp.wall_lost:
            lost = last_d_err_m if math.isfinite(last_d_err_m) else 0.0
            return SupervisorState(Mode.CIRCLE, inp.t_s, "wall lost: performing the circle", d_err_lost_m=lost,
                                   circle_theta0_rad=inp.heading_rad), True
        return state, False
    aligned = math.isfinite(inp.theta_err_raw_rad) and abs(inp.theta_err_raw_rad) <= p.reacquire_angle_rad
    if state.mode is Mode.CIRCLE and inp.wall_found and aligned and dwell >= p.min_dwell_s:
        if state.searching:
            away = not math.isfinite(state.left_x_m) or \
                norm(inp.x_m - state.left_x_m, inp.y_m - state.left_y_m) >= p.small_orbit_m
            if away:
                return SupervisorState(Mode.WALL_FOLLOWING, inp.t_s, "wall found: following it"), True
            return state, False
        if math.isfinite(inp.d_err_m) and abs(inp.d_err_m - state.d_err_lost_m) <= p.reacquire_tol_m:
            return SupervisorState(Mode.WALL_FOLLOWING, inp.t_s, "wall found again with d~ close to d~_lost"), True
    return state, False
