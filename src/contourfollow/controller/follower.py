"""ContourFollower: perception -> estimation -> supervisor -> law, one step per scan. Deterministic, no I/O."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from contourfollow.controller import estimation, laws, perception, response, supervisor
from contourfollow.errors import InputError
from contourfollow.controller.geometry import circular_mean, wrap_angle
from contourfollow.controller.params import FollowerParams
from contourfollow.controller.saturation import analyse
from contourfollow.types import STOP, Command, Mode, Pose2D, Scan, Side, Status, WallEstimate, WallObservation


def check_params(params: object) -> FollowerParams:
    """``params`` if it is a FollowerParams, the defaults for None; InputError otherwise."""
    if params is None:
        return FollowerParams()
    if not isinstance(params, FollowerParams):
        raise InputError(f"params must be a contourfollow.controller.params.FollowerParams; got {type(params).__name__}")
    return params


def check_time(t_s: object) -> float:
    """``t_s`` as a float when it is a finite real number of seconds; InputError otherwise."""
    if isinstance(t_s, bool) or not isinstance(t_s, (int, float, np.integer, np.floating)) or \
            not math.isfinite(t_s):
        raise InputError(f"t_s must be a finite number of seconds; got {t_s!r}")
    return float(t_s)


@dataclass
class _Memory:
    """Mutable per-run memory of the follower (everything that reset() clears)."""

    side: Side | None = None
    sup: supervisor.SupervisorState | None = None
    orbit: supervisor.OrbitState = dataclasses.field(default_factory=supervisor.OrbitState)
    progress: supervisor.ProgressState = dataclasses.field(default_factory=supervisor.ProgressState)
    kf: estimation.FilterState | None = None
    last_d_err_m: float = math.nan
    last_d000_m: float = math.nan
    last_d_wall_m: float = math.nan
    last_valid_scan_s: float = -math.inf
    last_ranges: np.ndarray | None = None
    repeats: int = 0
    stamp_repeats: int = 0
    repeats_stamp_s: float = math.nan
    repeat_heading_rad: float = 0.0
    t_prev_s: float = -math.inf
    response: response.ResponseState = dataclasses.field(default_factory=response.ResponseState)


class ContourFollower:
    """The switching contour-following controller of Toibero, Roberti and Carelli, with the fixes of NOTES.md.

    Examples
    --------
    >>> from contourfollow.controller.params import preset
    >>> f = ContourFollower(preset("default"))
    >>> ranges = np.full(181, np.inf); ranges[:20] = 0.5 / np.cos(np.radians(np.arange(20)))
    >>> cmd, status = f.step(Scan(ranges, -np.pi / 2, np.pi / 180, 0.02, 8.0), Pose2D(0, 0, 0), 0.0)
    >>> status.mode.name, status.side.name, round(float(status.estimate.d_wall_m), 3)
    ('WALL_FOLLOWING', 'RIGHT', 0.5)
    """

    def __init__(self, params: FollowerParams | None = None) -> None:
        self.params = check_params(params)
        report = analyse(self.params.wall, self.params.limits.omega_max_radps, self.params.v_mps)
        self._rate_bound = max(0.0, report.admissible_wall_rate_radps)
        self._d_front = perception.guard_front_m(self.params)
        self._v_circle = laws.circle_speed(self.params.v_mps, self.params.radius_m,
                                           self.params.limits.omega_max_radps)
        self._mem = _Memory()

    def reset(self) -> None:
        """Forget everything: the next step starts a new run (side selection included)."""
        self._mem = _Memory()

    @property
    def side(self) -> Side | None:
        """The followed side, once chosen."""
        return self._mem.side

    @property
    def turn_response(self) -> float:
        """The measured fraction of a change of turn command the robot shows one step later (1: crisp; NaN
        until a few seconds of steps have measured it; :mod:`contourfollow.controller.response`)."""
        return response.fraction(self._mem.response)

    # ------------------------------------------------------------------ step
    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        """One control step: the command to apply until the next scan and what the controller did.

        Raises
        ------
        InputError
            If ``scan`` is not a :class:`Scan` or ``odom_pose`` not a :class:`Pose2D` or ``t_s`` not finite.
        """
        if not isinstance(scan, Scan):
            raise InputError(f"scan must be a contourfollow.Scan; got {type(scan).__name__}")
        if not isinstance(odom_pose, Pose2D):
            raise InputError(f"odom_pose must be a contourfollow.Pose2D; got {type(odom_pose).__name__}")
        check_time(t_s)
        p, mem = self.params, self._mem
        mem.response = response.measure(mem.response, odom_pose.theta_rad, t_s)
        stop_reason = self._watchdog(scan, odom_pose, t_s)
        if stop_reason:
            mem.response = response.commanded(mem.response, STOP.omega_radps)
            return STOP, self._stopped_status(stop_reason, t_s)

        # a gap the guard zone cannot pass through is wall (dotted glass, chair legs, SLAM specks)
        scan = perception.close_gaps(scan, p.laser_mount, 2.0 * p.guard.d_lat_m)
        points = perception.scan_points(scan, p.laser_mount)
        heading = odom_pose.theta_rad
        if mem.side is None:
            mem.side = self._choose_side(points, heading)
        sp = p.supervisor
        mem.progress, stuck = supervisor.track_progress(mem.progress, odom_pose.x_m, odom_pose.y_m, t_s,
                                                        sp.small_orbit_m, sp.stuck_s if p.side == "auto" else 0.0)
        if stuck:  # a pocket too small to follow: the other side (unless forced), from scratch
            mem.side = Side.LEFT if mem.side is Side.RIGHT else Side.RIGHT
            mem.sup, mem.kf, mem.orbit = None, None, supervisor.OrbitState()
            mem.last_d_err_m = mem.last_d000_m = mem.last_d_wall_m = math.nan
        side, sign = mem.side, mem.side.sign

        mode_now = mem.sup.mode if mem.sup else Mode.WALL_FOLLOWING
        d_front = self._d_front
        obs = perception.observe(points, heading, side, p, d_front)
        grown = perception.observe(points, heading, side, p, d_front, p.supervisor.guard_exit_margin_m).guard_hit \
            if mode_now is Mode.REORIENTATION else obs.guard_hit

        jumped = math.isfinite(mem.last_d000_m) and np.isfinite(obs.d000_m) and \
            abs(obs.d000_m - mem.last_d000_m) > p.loss.jump_m
        mem.last_d000_m = obs.d000_m
        if jumped and not obs.wall_lost:
            obs = dataclasses.replace(obs, wall_lost=True, wall_found=False)
        z = self._wall_angles(obs)
        if mem.sup is None:
            visible = not obs.wall_lost
            mem.sup = supervisor.initial_state(t_s, visible, heading)
            if stuck:
                mem.sup = dataclasses.replace(mem.sup, reason=supervisor.stuck_reason(
                    sp.stuck_s, sp.small_orbit_m, side.name.lower()))
            mem.kf = estimation.reset(z, p.kalman) if visible else estimation.empty_state(p.kalman)

        estimate = self._estimate(obs, z, heading, t_s)
        d_wall = estimate.d_wall_m if estimate is not None else math.nan
        if mode_now is Mode.WALL_FOLLOWING and math.isfinite(mem.last_d_wall_m) and math.isfinite(d_wall) and \
                not obs.wall_lost and (abs(d_wall - mem.last_d_wall_m) > p.loss.jump_m or
                                       mem.last_d_wall_m <= p.loss.drift_factor * p.d_des_m < d_wall):
            # the fused distance jumped: the beams moved to another surface (an open corner seen at a grazing
            # angle); or it drifted out past drift_factor d_des: an open corner the robot is rounding wide
            obs = dataclasses.replace(obs, wall_lost=True, wall_found=False)
        if mode_now is Mode.WALL_FOLLOWING and math.isfinite(d_wall) and not obs.wall_lost:
            # a point on the followed side nearer than the wall line: the line runs on past an open corner that
            # is already beside or behind the robot (or something stands off the wall); the circle goes round it
            rho, _ = perception.nearest_side_point(points, sign, p.loss.max_distance_factor * p.d_des_m, 0.0)
            if rho < d_wall - p.loss.nearer_m:
                obs = dataclasses.replace(obs, wall_lost=True, wall_found=False)
        mem.last_d_wall_m = d_wall
        radius = p.supervisor.small_orbit_m
        mem.orbit = supervisor.OrbitState() if mem.sup.searching else \
            supervisor.track_orbit(mem.orbit, odom_pose.x_m, odom_pose.y_m, heading, radius)
        inp = supervisor.SupervisorInputs(
            t_s=t_s, heading_rad=heading, guard_hit=obs.guard_hit, guard_hit_grown=grown,
            impact_angle_rad=obs.impact_angle_rad, wall_lost=obs.wall_lost, wall_found=obs.wall_found,
            d_err_m=estimate.d_err_m if estimate else math.nan,
            theta_err_raw_rad=float(wrap_angle(circular_mean(z) - heading)) if np.isfinite(z).any() else math.nan,
            x_m=odom_pose.x_m, y_m=odom_pose.y_m, small_object=supervisor.orbit_closed(mem.orbit, radius),
            crisp=response.fraction(mem.response) >= sp.crisp_response,
        )
        mem.sup, switched = supervisor.transition(mem.sup, inp, sign, mem.last_d_err_m, p.supervisor)
        if switched and mem.sup.mode is Mode.WALL_FOLLOWING:
            # a new wall: its curvature is not known yet (the rate of the circle would bend its angles)
            mem.kf = estimation.reset(self._wall_angles(obs, corrected=False), p.kalman)
            estimate = self._estimate_from_state(obs, heading)
        raw = self._law(mem.sup, estimate, heading, t_s, sign, points)
        cmd, saturated = self._clip(raw)
        if mem.sup.mode is Mode.CIRCLE:
            cmd = self._govern(cmd, points)
        if estimate is not None and mem.sup.mode is Mode.WALL_FOLLOWING and not obs.wall_lost:
            mem.last_d_err_m = estimate.d_err_m
        mem.t_prev_s = t_s
        mem.response = response.commanded(mem.response, cmd.omega_radps)
        lyap = laws.lyapunov(estimate.theta_err_rad, estimate.d_err_m, p.wall) if estimate else math.nan
        return cmd, Status(mem.sup.mode, side, estimate, obs, mem.sup.reason, mem.sup.entered_s, saturated, lyap)

    # ------------------------------------------------------------------ pieces
    def _watchdog(self, scan: Scan, odom: Pose2D, t_s: float) -> str:
        """Reason to stop (bad odometry, stale or frozen scans), or ''.

        A scan is usable when some beam has a return or reads +inf (REP-117: nothing within range). No usable scan
        for longer than ``scan_timeout_s`` stops the robot. A scan is taken as frozen when ``frozen_scan_count``
        consecutive scans carry the same stamp, or the same ranges (with at least three returns: an empty scan
        looks the same everywhere) while odometry says the robot turned by more than 2 degrees (a turn always
        changes a real scan; a straight drive along a wall may not).
        """
        p, mem = self.params, self._mem
        if not odom.is_finite():
            return "odometry is not finite"
        usable = bool((scan.valid_mask() | np.isposinf(scan.ranges_m)).any())
        if not usable:
            if t_s - mem.last_valid_scan_s > p.scan_timeout_s:
                return f"no usable scan for more than {p.scan_timeout_s} s"
            return ""
        same = mem.last_ranges is not None and mem.last_ranges.shape == scan.ranges_m.shape and np.array_equal(
            mem.last_ranges, scan.ranges_m, equal_nan=True) and int(scan.valid_mask().sum()) >= 3
        same_stamp = scan.stamp_s != 0.0 and mem.repeats_stamp_s == scan.stamp_s  # 0 = unstamped
        mem.repeats = mem.repeats + 1 if same else 0
        mem.stamp_repeats = mem.stamp_repeats + 1 if same_stamp else 0
        if not same:
            mem.repeat_heading_rad = odom.theta_rad
        mem.repeats_stamp_s = scan.stamp_s
        mem.last_ranges = scan.ranges_m
        if mem.stamp_repeats + 1 >= p.frozen_scan_count:
            return f"scanner frozen: {mem.stamp_repeats + 1} scans with the same stamp"
        if mem.repeats + 1 >= p.frozen_scan_count:
            turned = abs(float(wrap_angle(odom.theta_rad - mem.repeat_heading_rad))) > math.radians(2.0)
            if turned:
                return f"scanner frozen: {mem.repeats + 1} identical scans while turning"
        mem.last_valid_scan_s = t_s
        return ""

    def _stopped_status(self, reason: str, t_s: float) -> Status:
        mem = self._mem
        side = mem.side or Side.RIGHT
        # a stop ends the current behaviour: following starts afresh when valid scans return
        mem.sup, mem.kf, mem.orbit, mem.progress = None, None, supervisor.OrbitState(), supervisor.ProgressState()
        return Status(Mode.STOPPED, side, None, None, reason, t_s, False)

    def _choose_side(self, points: perception.ScanPoints, heading: float) -> Side:
        """Forced side, or the nearer wall at start (section 2); right when neither is seen."""
        if self.params.side != "auto":
            return Side.parse(self.params.side)
        d = {}
        for s in (Side.RIGHT, Side.LEFT):
            o = perception.observe(points, heading, s, self.params, self.params.d_des_m)
            d[s] = o.d000_m if (np.isfinite(o.d000_m) and not o.wall_lost) else math.inf
        return Side.LEFT if d[Side.LEFT] < d[Side.RIGHT] else Side.RIGHT

    def _wall_angles(self, obs: WallObservation, corrected: bool = True) -> np.ndarray:
        """Per-beam wall angles fed to the filter, corrected for curvature when enabled and ``corrected``."""
        p = self.params
        sl = slice(p.kalman.first_beam_deg, p.kalman.last_beam_deg + 1)
        kappa = self._wall_curvature() if corrected else 0.0
        if kappa == 0.0:
            return obs.beam_angles_rad[sl]
        return np.asarray(wrap_angle(obs.beam_angles_rad[sl] - 0.5 * kappa * obs.chord_m[sl]), dtype=float)

    def _line_distance(self, obs: WallObservation, theta_wall: float, theta_err: float) -> float:
        """Distance to the line along the fused wall angle through the centroid of the wall end-points.

        Uses beams 0..lost_window_deg and the further beams whose angle agrees with the fused one within the
        filter's gate (before an open corner the far beams see another surface). The end-points lie on an arc of curvature kappa:
        their centroid sits kappa <x^2>/2 off the tangent line, which is corrected.
        """
        p = self.params
        pts = obs.points_xy_m
        n = pts.shape[0]
        agree = np.ones(n, bool)
        near = p.loss.lost_window_deg + 1
        dev = np.abs(np.asarray(wrap_angle(obs.beam_angles_rad[near:] - theta_wall), dtype=float))
        agree[near:] = np.nan_to_num(dev, nan=np.inf) <= p.kalman.gate_rad
        ok = agree & np.isfinite(pts[:, 0])
        if int(ok.sum()) < 3 or not ok[0]:
            return math.nan
        cx, cy = pts[ok, 0].mean(), pts[ok, 1].mean()
        d = abs(-cx * math.sin(theta_err) + cy * math.cos(theta_err))
        sign = self._mem.side.sign if self._mem.side else 1
        return d + sign * 0.5 * self._wall_curvature() * float(np.mean(pts[ok, 0] ** 2))

    def _wall_curvature(self) -> float:
        """Signed curvature of the wall (1/m, + turning left) from theta_wall': the path's curvature rate/v,
        moved from the robot's path to the wall, d_des to the side (concentric arcs)."""
        p, kf = self.params, self._mem.kf
        if not p.curvature_correction or kf is None or not kf.initialised or self._mem.side is None:
            return 0.0
        k_path = estimation.clip_rate(kf.rate_radps, self._rate_bound) / p.v_mps
        return k_path / max(0.2, 1.0 + self._mem.side.sign * k_path * p.d_des_m)

    def _estimate(self, obs: WallObservation, z: np.ndarray, heading: float, t_s: float) -> WallEstimate | None:
        p, mem = self.params, self._mem
        assert mem.kf is not None
        dt = p.dt_s if not math.isfinite(mem.t_prev_s) or t_s <= mem.t_prev_s else t_s - mem.t_prev_s
        if np.isfinite(z).any():
            mem.kf = estimation.update(mem.kf, z, p.kalman, dt)
        else:
            mem.kf = estimation.predict_only(mem.kf, p.kalman)
        return self._estimate_from_state(obs, heading)

    def _estimate_from_state(self, obs: WallObservation, heading: float) -> WallEstimate | None:
        kf = self._mem.kf
        if kf is None or not kf.initialised:
            return None
        theta_err = float(wrap_angle(kf.theta_rad - heading))
        d_wall = math.nan
        if self.params.distance_estimator == "line":
            d_wall = self._line_distance(obs, kf.theta_rad, theta_err)
        if not math.isfinite(d_wall):
            d_wall = obs.d000_m * math.cos(theta_err) if np.isfinite(obs.d000_m) else math.nan
        rate = estimation.clip_rate(kf.rate_radps, self._rate_bound)
        return WallEstimate(kf.theta_rad, rate, d_wall, theta_err, self.params.d_des_m - d_wall, kf.p_rad2)

    def _law(self, sup: supervisor.SupervisorState, est: WallEstimate | None, heading: float, t_s: float,
             sign: int, points: perception.ScanPoints) -> Command:
        p = self.params
        if sup.mode is Mode.REORIENTATION:
            return laws.reorientation(float(wrap_angle(sup.theta_target_rad - heading)), p.turn)
        if sup.mode is Mode.CIRCLE:
            radius, v = (math.inf, p.v_mps) if sup.searching else (p.radius_m, self._v_circle)
            if not sup.searching:
                # closed loop round the nearest point of the contour: the wall law about its tangent
                rho, beta = perception.nearest_side_point(points, sign, p.loss.max_distance_factor * p.d_des_m)
                if math.isfinite(rho):
                    theta_err = float(wrap_angle(beta + sign * math.pi / 2))
                    return laws.wall_following(theta_err, radius - rho, laws.orbit_rate(theta_err, rho, v, sign), v,
                                               sign, p.wall)
            ref = laws.circle_reference(sup.circle_theta0_rad, sup.entered_s, t_s, v, radius, sign)
            return laws.circle(float(wrap_angle(ref - heading)), v, radius, sign, p.turn)
        if est is None or not math.isfinite(est.d_err_m):
            # following but this scan shows no wall: hold the heading of the last estimate
            if est is None:
                return Command(p.v_mps, 0.0)
            return Command(p.v_mps, laws.heading_regulator(est.theta_err_rad, p.turn))
        return laws.wall_following(est.theta_err_rad, est.d_err_m, est.theta_wall_rate_radps, p.v_mps, sign, p.wall)

    def _govern(self, cmd: Command, points: perception.ScanPoints) -> Command:
        """In the circle, the speed held to what can stop within the free length of the commanded arc (when the
        deceleration is known): v <= stopping_speed(free_along_arc(v, omega))."""
        p = self.params
        accel = p.limits.accel_max_mps2
        if accel is None or not cmd.v_mps > 0.0:
            return cmd
        free = perception.free_along_arc(points.xy_m, cmd.v_mps, cmd.omega_radps, p.guard.d_lat_m)
        return Command(min(cmd.v_mps, laws.stopping_speed(free, accel, p.dt_s)), cmd.omega_radps)

    def _clip(self, cmd: Command) -> tuple[Command, bool]:
        lim = self.params.limits
        omega = cmd.omega_radps if math.isfinite(cmd.omega_radps) else 0.0
        v = cmd.v_mps if math.isfinite(cmd.v_mps) else 0.0
        saturated = abs(omega) > lim.omega_max_radps or not math.isfinite(cmd.omega_radps)
        return Command(float(np.clip(v, 0.0, lim.v_max_mps)),
                       float(np.clip(omega, -lim.omega_max_radps, lim.omega_max_radps))), saturated
