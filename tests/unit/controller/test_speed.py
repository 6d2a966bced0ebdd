"""The speed schedule (rules.speed_schedule): the gains for a top speed, eq. 24's speed on a curved wall, the length
of wall the scan shows ahead, the Lyapunov function under a time-varying speed, and closed-loop runs at 1 m/s."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from contourfollow import ContourFollower, FollowerParams, preset
from contourfollow.controller import laws, perception, saturation
from contourfollow.controller.params import EngineeringRules, WallLawParams
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import run
from contourfollow.types import Mode


@pytest.mark.parametrize("v_top", [0.05, 0.15, 0.2, 0.5, 1.0, 1.2])
def test_the_gains_for_a_top_speed_keep_the_distance_term_and_the_damping_of_the_design(v_top: float) -> None:
    w = WallLawParams()
    g = saturation.gains_for_speed(w, v_top)
    design = saturation.analyse(w, 1.0, w.v_design_mps)
    scheduled = saturation.analyse(g, 1.0, v_top)
    assert scheduled.distance_term_radps == pytest.approx(design.distance_term_radps, rel=1e-12)
    assert scheduled.damping_ratio == pytest.approx(design.damping_ratio, rel=1e-12)
    assert scheduled.saturation_free and scheduled.admissible_wall_rate_radps == pytest.approx(0.3, abs=1e-12)
    # without the schedule the default gains at 1 m/s are not saturation-free at all
    assert not saturation.analyse(w, 1.0, v_top).saturation_free or v_top <= 0.557
    assert saturation.gains_for_speed(w, w.v_design_mps) == w  # at the design speed: unchanged


@pytest.mark.parametrize("v_top", [0.05, 0.15, 0.2])
def test_below_the_design_speed_the_gains_keep_the_distance_loop_fast(v_top: float) -> None:
    w = WallLawParams()
    g = saturation.gains_for_speed(w, v_top)

    # the slowest time constant of s^2 + K k s + k1 v^2: the design's gains run slow are overdamped and slow
    def slowest_s(p: WallLawParams) -> float:
        roots = np.roots([1.0, p.K_theta_radps * p.k_theta_per_rad, p.k1_per_m2 * v_top**2])
        return float(1.0 / np.min(-roots.real))

    unscheduled = saturation.analyse(w, 1.0, v_top)
    assert unscheduled.damping_ratio > 1.0 and slowest_s(w) > 1.15 * slowest_s(g)
    if v_top == 0.15:  # the paper scenarios' speed: 4.8 s against 2.0 s
        assert slowest_s(w) == pytest.approx(4.76, abs=0.01) and slowest_s(g) == pytest.approx(2.02, abs=0.01)


def test_the_paper_presets_keep_their_gains_at_their_own_speed() -> None:
    for name in ("paper-wf", "paper-cf"):
        assert saturation.scheduled_params(preset(name)).wall == preset(name).wall


@pytest.mark.parametrize("kappa", [0.0, 0.3, 1.0, 2.5, -2.5])
def test_curvature_speed_is_where_eq_24_holds_with_equality(kappa: float) -> None:
    w = WallLawParams()
    v = laws.curvature_speed(1.0, w.K_theta_radps, w.k1_per_m2, w.d_s_m, kappa)
    need = w.K_theta_radps + w.k1_per_m2 * w.d_s_m * v + abs(kappa) * v
    assert need == pytest.approx(1.0, rel=1e-12)
    assert laws.curvature_speed(0.3, 0.35, 1.0, 0.1, 0.0) == 0.0  # K alone takes omega_max: no speed admits it


def test_the_speed_table_of_check_gains() -> None:
    p = FollowerParams(v_mps=1.0, limits=dataclasses.replace(FollowerParams().limits, v_max_mps=1.0))
    table = dict(saturation.speed_table(p, 1.0))
    # (omega_max - K) / (k1 d_s + 1/R) with the top speed's k1 = 3.33 /m^2: 0.65 / (0.35 + 2) at R = 0.5 m
    assert table[0.5] == pytest.approx(0.65 / 2.35, rel=1e-9) and table[1.0] == pytest.approx(0.65 / 1.35, rel=1e-9)
    assert table[math.inf] == 1.0  # the top speed itself on a straight wall
    assert saturation.top_speed_warning(p) is None
    slow_turn = dataclasses.replace(p, limits=dataclasses.replace(p.limits, omega_max_radps=0.5))
    assert "0.429 m/s" in str(saturation.top_speed_warning(slow_turn))


def _wall_points(xs: np.ndarray, y: float) -> tuple[int, np.ndarray, np.ndarray]:
    xy = np.column_stack([xs, np.full(xs.size, y)])
    b = np.arctan2(xy[:, 1], xy[:, 0])
    order = np.argsort(b, kind="stable")
    return xs.size, np.ascontiguousarray(xy[order]), np.ascontiguousarray(b[order])


def test_the_wall_ahead_ends_where_its_last_point_is() -> None:
    # a wall 0.4 m to the right from 0.5 m behind to 1.2 m ahead, nothing beyond (a convex corner)
    n, xy, b = _wall_points(np.linspace(-0.5, 1.2, 60), -0.4)
    assert perception.wall_ahead(n, xy, b, 1, 0.0, 0.4) == pytest.approx(1.2)
    # the same wall seen on the left, mirrored
    n, xy, b = _wall_points(np.linspace(-0.5, 1.2, 60), 0.4)
    assert perception.wall_ahead(n, xy, b, -1, 0.0, 0.4) == pytest.approx(1.2)
    # a door at 0.8 m: beyond it the beams reach a wall 1 m further away, off the line (one return a beam)
    bearings = np.radians(np.arange(-90.0, -4.0, 1.0))
    near = -0.4 / np.tan(bearings)  # x where each ray meets y = -0.4
    x_hit = np.where(near <= 0.8, near, 1.4 / 0.4 * near)
    y_hit = np.where(near <= 0.8, -0.4, -1.4)
    xy = np.ascontiguousarray(np.column_stack([x_hit, y_hit]))
    got = perception.wall_ahead(xy.shape[0], xy, np.arctan2(xy[:, 1], xy[:, 0]), 1, 0.0, 0.4)
    assert 0.75 < got <= 0.8
    # a wall turned by 0.2 rad in the robot frame: the along-wall coordinate of its last point (its bearing -10 deg,
    # inside the sector that ends 5 deg from straight ahead)
    s = np.linspace(0.0, 1.0, 50)
    th = 0.2
    pts = np.column_stack([s * math.cos(th) + 0.4 * math.sin(th), s * math.sin(th) - 0.4 * math.cos(th)])
    bb = np.arctan2(pts[:, 1], pts[:, 0])
    order = np.argsort(bb, kind="stable")
    got = perception.wall_ahead(50, np.ascontiguousarray(pts[order]), np.ascontiguousarray(bb[order]), 1, th, 0.4)
    assert got == pytest.approx(1.0)


def test_the_lyapunov_function_decreases_whatever_the_speed_does() -> None:
    """V' = -K theta~ tanh(k theta~) under the law at the speed of the moment (docs/theory.md section 12): the
    error dynamics integrated (RK4, 1 ms) with v(t) between 0.05 and 1 m/s, changing at up to 2.5 m/s^2."""
    w = saturation.gains_for_speed(WallLawParams(), 1.0)
    gains = (w.K_theta_radps, w.k_theta_per_rad, w.k1_per_m2, w.d_s_m)
    sign, dt = 1, 1e-3

    def v_of(t: float) -> float:
        return 0.525 + 0.475 * math.sin(4.0 * t) * math.cos(1.3 * t)

    def rates(t: float, x: np.ndarray) -> np.ndarray:
        v = v_of(t)
        _, omega = laws.wall_following(x[0], x[1], 0.0, v, sign, *gains)
        return np.array([-omega, sign * v * math.sin(x[0])])  # theta~' = theta_wall' - omega, d~' = v sin theta~

    x = np.array([0.6, -0.25])
    values = []
    for i in range(20000):
        t = i * dt
        values.append(laws.lyapunov(x[0], x[1], w.k1_per_m2, w.d_s_m))
        k1 = rates(t, x)
        k2 = rates(t + dt / 2, x + dt / 2 * k1)
        k3 = rates(t + dt / 2, x + dt / 2 * k2)
        k4 = rates(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    dv = np.diff(values)
    assert dv.max() <= 1e-12, dv.max()  # never increases
    assert values[-1] < 1e-3 * values[0]  # and the errors die out
    # the rate is the formula's, which holds for any v > 0
    rate = laws.lyapunov_rate(0.3, w.K_theta_radps, w.k_theta_per_rad)
    assert rate == pytest.approx(-w.K_theta_radps * 0.3 * math.tanh(w.k_theta_per_rad * 0.3))


def test_a_straight_wall_is_followed_at_the_top_speed() -> None:
    out = run(load("straight-wall"), 0, speed_mps=1.0)
    m = out.metrics
    # measured: mean 0.94 m/s, 88 % of the steps at >= 95 % of 1 m/s, settled p95 23 mm
    assert m.collisions == 0 and m.mean_speed_mps > 0.85 and m.top_speed_share > 0.8
    assert m.distance_error_m.p95 < 0.03


def test_the_box_at_one_metre_per_second_brakes_before_each_corner() -> None:
    """Round the box at 1 m/s: the robot reaches the top speed on the long sides and enters the circle at every
    corner at the circle's speed (0.34 m/s at R = 0.38 m, omega_max 1 rad/s), having braked for the corner it saw
    coming; a lap takes 18 s against 59 s at the paper's 0.15 m/s. Without the schedule (the default gains at
    1 m/s, not saturation-free) it switched 198 times against 139, and a lap took 27 s.

    Not every circle starts at a corner: at 1 m/s the guard zone, stretched to the stopping distance (1.4 m),
    takes in the followed wall at a heading error of 5 degrees, and the re-orientation that follows can lose the
    wall in the middle of a side, at speed (3 of 49 circles on this seed, 15 of 477 on seeds 0-9)."""
    out = run(load("box"), 0, speed_mps=1.0)
    r, m = out.result, out.metrics
    entries = np.flatnonzero((r.mode[1:] == int(Mode.CIRCLE)) & (r.mode[:-1] == int(Mode.WALL_FOLLOWING))) + 1
    assert m.collisions == 0 and r.v_applied_mps.max() > 0.95 and entries.size >= 12
    x, y = r.pose_true[entries, 0], r.pose_true[entries, 1]
    at_corner = (np.abs(x) > 0.95) & (np.abs(y) > 0.55)  # beyond the box's corners (+-1.0, +-0.6), not beside a side
    assert np.count_nonzero(at_corner) >= 40, np.count_nonzero(at_corner)
    assert r.v_applied_mps[entries[at_corner]].max() < 0.4, r.v_applied_mps[entries]
    assert m.time_per_lap_s < 25.0 and m.distance_error_m.p95 < 0.05
    off = dataclasses.replace(out.params, rules=EngineeringRules(speed_schedule=False))
    blind = run(load("box"), 0, speed_mps=1.0, controller=ContourFollower(off))
    assert blind.metrics.switches > 1.3 * m.switches and blind.metrics.time_per_lap_s > 1.4 * m.time_per_lap_s
