"""Each equation of the controller against a hand-worked number, for a right (+1) and a left (-1) wall.

Conventions (docs/theory.md): paper beam alpha 0 = robot's right, 90 = ahead, 180 = left; d~ = d_des - d_wall,
theta~ = theta_wall - theta; right wall: omega = theta_wall' + K tanh(k theta~) + k_d(d~) d~ v sin(theta~)/theta~,
left wall the same with - on the distance term.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers_kernel import beam_wall_angles_of, wall_law
from helpers_wall import make_scan, scan_of_lines

from contourfollow.controller import laws, perception, saturation, supervisor
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.geometry import norm, wrap_angle
from contourfollow.controller.params import TurnLawParams, WallLawParams, preset
from contourfollow.types import Pose2D, Side

DEG = math.pi / 180.0
# the gains of the worked example
P = WallLawParams(K_theta_radps=0.3, k_theta_per_rad=3.0, k1_per_m2=4.0, d_s_m=0.2)
TURN = TurnLawParams(K_theta_radps=0.6, k_theta_per_rad=3.0)


# --------------------------------------------------------------------------- wrap_angle
@pytest.mark.parametrize(
    ("angle", "expected"),
    [
        (0.0, 0.0),
        (math.pi, math.pi),  # the interval is (-pi, pi]: +pi stays
        (-math.pi, math.pi),  # -pi maps to +pi
        (3 * math.pi / 2, -math.pi / 2),
        (-3 * math.pi / 2, math.pi / 2),
        (2 * math.pi, 0.0),
        (7.0, 7.0 - 2 * math.pi),  # 0.716814
        (-7.0, -7.0 + 2 * math.pi),
        (100.0, 100.0 - 32 * math.pi),  # 100 - 100.530965 = -0.530965
        (0.5, 0.5),
    ],
)
def test_wrap_angle_hand_values(angle: float, expected: float) -> None:
    assert wrap_angle(angle) == pytest.approx(expected, abs=1e-12)


def test_wrap_angle_array_keeps_shape() -> None:
    out = wrap_angle(np.array([[4.0, -4.0], [0.1, 2 * math.pi + 0.1]]))
    assert out.shape == (2, 2)
    np.testing.assert_allclose(out, [[4.0 - 2 * math.pi, -4.0 + 2 * math.pi], [0.1, 0.1]], atol=1e-12)


def test_wrap_angle_returns_an_angle_in_the_interval_as_it_is() -> None:
    a = np.random.default_rng(0).uniform(-math.pi, math.pi, 10_000)
    assert np.array_equal(wrap_angle(a), a)  # pi - mod(pi - a, 2 pi) would move most of them by an ulp
    assert all(wrap_angle(float(x)) == float(x) for x in a[:100])


def test_norm_is_hypot_within_an_ulp_everywhere() -> None:
    rng = np.random.default_rng(1)
    scale = 10.0 ** rng.uniform(-320, 308, 20_000)  # subnormal to near overflow
    x, y = rng.standard_normal(20_000) * scale, rng.standard_normal(20_000) * scale
    ref = np.hypot(x, y)
    assert np.all(np.abs(norm(x, y) - ref) <= 2.0 * np.spacing(ref))
    assert norm(3.0, 4.0) == 5.0 and norm(1e300, 1e300) == math.hypot(1e300, 1e300)
    assert norm(0.0, 0.0) == 0.0 and norm(math.inf, math.nan) == math.inf and math.isnan(norm(math.nan, 1.0))
    assert all(norm(float(a), float(b)) == v for a, b, v in zip(x[:200], y[:200], norm(x[:200], y[:200]), strict=True))


# --------------------------------------------------------------------------- eqs. 2-3 per-beam wall angles
def _ranges_right(d: float, beta: float, last: int = 15) -> np.ndarray:
    """Right wall at perpendicular distance d, direction beta in the robot frame: r(alpha) = d / cos(alpha - beta)."""
    alpha = np.arange(last + 1) * DEG
    return d / np.cos(alpha - beta)


def _ranges_left(d: float, beta: float, last: int = 15) -> np.ndarray:
    """Left wall, beams 180, 179, ... 180 - last: r(180 - i) = d / cos(i + beta)."""
    i = np.arange(last + 1) * DEG
    return d / np.cos(i + beta)


def test_beam_wall_angle_hand_worked_right() -> None:
    # beam 0 reads 0.5/cos(10 deg) = 0.507713 -> end-point (0, -0.507713);
    # beam 10 reads 0.5 -> end-point (0.5 sin 10deg, -0.5 cos 10deg) = (0.086824, -0.492404);
    # direction atan2(0.015309, 0.086824) = 10 deg in the robot frame; the heading 0.2 rad is added.
    r = np.full(11, np.nan)
    r[0], r[10] = 0.5 / math.cos(10 * DEG), 0.5
    alphas = perception.side_alphas_rad(Side.RIGHT, 10)
    ang = beam_wall_angles_of(r, alphas, heading_rad=0.2)
    assert math.isnan(ang[0])
    assert ang[10] == pytest.approx(0.2 + 10 * DEG, abs=1e-12)
    assert np.isnan(ang[1:10]).all()  # missing ranges give NaN, never a number


@pytest.mark.parametrize("beta_deg", [-30.0, -10.0, 0.0, 10.0, 25.0])
@pytest.mark.parametrize("heading", [0.0, 0.2, -3.0])
@pytest.mark.parametrize(
    ("side", "ranges"), [(Side.RIGHT, _ranges_right), (Side.LEFT, _ranges_left)], ids=["right", "left"]
)
def test_beam_wall_angles_wall_at_known_angle(side: Side, ranges, beta_deg: float, heading: float) -> None:
    beta = beta_deg * DEG
    r = ranges(0.5, beta)
    ang = beam_wall_angles_of(r, perception.side_alphas_rad(side, 15), heading)
    assert math.isnan(ang[0])
    np.testing.assert_allclose(wrap_angle(ang[1:] - (heading + beta)), 0.0, atol=1e-12)


def test_beam_wall_angle_hand_worked_left() -> None:
    # left: beam 180 reads 0.5 -> (0, 0.5); beam 170 reads 0.5/cos(10deg) -> (0.088163, 0.5): direction 0,
    # plus heading -0.4.
    r = np.full(11, np.nan)
    r[0], r[10] = 0.5, 0.5 / math.cos(10 * DEG)
    ang = beam_wall_angles_of(r, perception.side_alphas_rad(Side.LEFT, 10), heading_rad=-0.4)
    assert ang[10] == pytest.approx(-0.4, abs=1e-12)


def test_side_alphas() -> None:
    np.testing.assert_allclose(perception.side_alphas_rad(Side.RIGHT, 3), np.array([0, 1, 2, 3]) * DEG)
    np.testing.assert_allclose(perception.side_alphas_rad(Side.LEFT, 3), np.array([180, 179, 178, 177]) * DEG)


# --------------------------------------------------------------------------- eqs. 12-13 through the follower
ANG181 = -math.pi / 2 + DEG * np.arange(181)


@pytest.mark.parametrize("estimator", ["eq12", "line"])
@pytest.mark.parametrize(("side", "y_robot"), [("right", 0.47), ("left", -0.47)])
def test_wall_distance_eq12_and_errors_eq13(side: str, y_robot: float, estimator: str) -> None:
    # wall y = 0 (direction 0); robot 0.47 m from it with heading 0.12 rad.
    # d000 = 0.47 / cos(0.12) = 0.473404 (eq. 12 undoes the tilt): d_wall = d000 cos(theta~) = 0.47;
    # theta~ = theta_wall - theta = 0 - 0.12 = -0.12; d~ = d_des - d_wall = 0.5 - 0.47 = +0.03.
    # On a straight wall the 'line' estimator (centroid of the wall end-points) must give the same numbers.
    params = preset("default").with_overrides(v_mps=0.2, d_des_m=0.5, side=side, distance_estimator=estimator)
    pose = Pose2D(2.0, y_robot, 0.12)
    r = scan_of_lines(pose, [(0.0, 1.0, 0.0)], ANG181)
    _, st = ContourFollower(params).step(make_scan(r, -math.pi / 2, DEG), pose, 0.0)
    assert st.side.value == side
    est, obs = st.estimate, st.observation
    assert obs is not None and est is not None
    assert obs.d000_m == pytest.approx(0.47 / math.cos(0.12), abs=1e-9)
    assert obs.d000_m == pytest.approx(0.473404, abs=1e-6)
    assert est.theta_wall_rad == pytest.approx(0.0, abs=1e-9)
    assert est.theta_err_rad == pytest.approx(-0.12, abs=1e-9)
    assert est.d_wall_m == pytest.approx(0.47, abs=1e-9)
    assert est.d_err_m == pytest.approx(0.03, abs=1e-9)


# --------------------------------------------------------------------------- k_d and the wall law
@pytest.mark.parametrize(
    ("d_err", "expected"),
    [(0.0, 4.0), (0.05, 3.2), (-0.05, 3.2), (0.2, 2.0), (-0.6, 1.0), (1.8, 0.4)],
)
def test_k_d_hand_values(d_err: float, expected: float) -> None:
    # k_d = k1 / (1 + |d~|/d_s) with k1 = 4, d_s = 0.2: 0.05 -> 4/1.25 = 3.2, 0.2 -> 2, 0.6 -> 1, 1.8 -> 0.4
    assert laws.k_d(d_err, P.k1_per_m2, P.d_s_m) == pytest.approx(expected, rel=1e-12)


def test_wall_law_hand_worked_right_and_left() -> None:
    # K tanh(k theta~) = 0.3 tanh(0.3) = 0.0873938; k_d(0.05) = 3.2;
    # distance term = 3.2 * 0.05 * 0.2 * sin(0.1)/0.1 = 0.0319467
    right = wall_law(0.1, 0.05, 0.0, 0.2, +1, P)
    left = wall_law(0.1, 0.05, 0.0, 0.2, -1, P)
    assert right.v_mps == 0.2 and left.v_mps == 0.2
    assert right.omega_radps == pytest.approx(0.1193405, abs=1e-7)
    assert left.omega_radps == pytest.approx(0.0554471, abs=1e-7)


def test_wall_law_adds_wall_rate_and_signs_make_sense() -> None:
    base = wall_law(0.1, 0.05, 0.0, 0.2, +1, P).omega_radps
    assert wall_law(0.1, 0.05, 0.05, 0.2, +1, P).omega_radps == pytest.approx(base + 0.05, abs=1e-12)
    # aligned (theta~ = 0), too close (d~ = +0.1 > 0): away from the wall = left turn (omega > 0) for a right wall,
    # right turn for a left wall; k_d(0.1) = 4/1.5: 2.6667 * 0.1 * 0.2 = 0.0533333
    assert wall_law(0.0, 0.1, 0.0, 0.2, +1, P).omega_radps == pytest.approx(0.0533333, abs=1e-7)
    assert wall_law(0.0, 0.1, 0.0, 0.2, -1, P).omega_radps == pytest.approx(-0.0533333, abs=1e-7)
    # too far (d~ = -0.1): towards the wall
    assert wall_law(0.0, -0.1, 0.0, 0.2, +1, P).omega_radps == pytest.approx(-0.0533333, abs=1e-7)
    assert wall_law(0.0, -0.1, 0.0, 0.2, -1, P).omega_radps == pytest.approx(0.0533333, abs=1e-7)


# --------------------------------------------------------------------------- circle performer (eqs. 31, 35)
def _circle_omega(theta_err: float, v: float, radius: float, sign: int) -> float:
    """The circle performer's turn rate as the step composes it: theta_circ' + K tanh(k theta~)."""
    return laws.circle_rate(v, radius, sign) + laws.heading_regulator(
        theta_err, TURN.K_theta_radps, TURN.k_theta_per_rad
    )


def test_circle_law_hand_worked() -> None:
    # theta_circ' = -side_sign v/R = -+0.2/0.5 = -+0.4; K tanh(k theta~) = 0.6 tanh(0.6) = 0.3222297
    # v/R = 0.4 rad/s is within 0.9 omega_max (1 rad/s): the circle drives at v
    assert laws.circle_speed(0.2, 0.5, 1.0) == 0.2
    assert laws.circle_rate(0.2, 0.5, +1) == pytest.approx(-0.4, abs=1e-12)
    assert laws.circle_rate(0.2, 0.5, -1) == pytest.approx(0.4, abs=1e-12)
    assert _circle_omega(0.2, 0.2, 0.5, +1) == pytest.approx(-0.0777703, abs=1e-7)
    assert _circle_omega(0.2, 0.2, 0.5, -1) == pytest.approx(0.7222297, abs=1e-7)
    # an infinite radius drives straight: only the heading regulator remains
    assert laws.circle_rate(0.2, math.inf, +1) == 0.0
    assert _circle_omega(0.0, 0.2, math.inf, +1) == 0.0


def test_circle_reference_starts_at_switch_heading() -> None:
    # theta_circ(t) = theta(t_s) - side_sign v/R (t - t_s): 1.0 -+ 0.4 * 2.5
    assert laws.circle_reference(1.0, 2.0, 4.5, 0.2, 0.5, +1) == pytest.approx(0.0, abs=1e-12)
    assert laws.circle_reference(1.0, 2.0, 4.5, 0.2, 0.5, -1) == pytest.approx(2.0, abs=1e-12)
    assert laws.circle_reference(1.0, 2.0, 2.0, 0.2, 0.5, +1) == 1.0  # at t_s it equals theta(t_s)
    assert laws.circle_reference(1.0, 2.0, 9.0, 0.2, math.inf, +1) == 1.0


# --------------------------------------------------------------------------- re-orientation (eqs. 36-38)
def test_reorientation_law_hand_worked() -> None:
    # turning on the spot (v = 0, composed in step.law): omega = 0.6 tanh(-1.5) = -0.5430890
    omega = laws.heading_regulator(-0.5, TURN.K_theta_radps, TURN.k_theta_per_rad)
    assert omega == pytest.approx(-0.5430890, abs=1e-7)


@pytest.mark.parametrize(
    ("impact", "sign", "expected"),
    [
        (0.3, +1, 0.3 + math.pi / 2),  # right wall: +90 deg (a left turn): 1.870796
        (0.3, -1, 0.3 - math.pi / 2),  # left wall: -90 deg: -1.270796
        (3.0, +1, -1.7123890),  # 3 + 1.570796 = 4.570796 wraps to -1.712389
        (-3.0, -1, 1.7123890),
    ],
)
def test_reorientation_target(impact: float, sign: int, expected: float) -> None:
    # without a least turn (min_turn = -inf: the heading never moves the target)
    assert supervisor.reorientation_target(impact, sign, 0.0, -math.inf) == pytest.approx(expected, abs=1e-7)


# --------------------------------------------------------------------------- Lyapunov function (eq. 15)
def test_lyapunov_hand_worked() -> None:
    # 0.1^2/2 + 4 * 0.2^2 (0.25 - ln 1.25) = 0.005 + 0.16 * 0.0268564 = 0.0092970
    assert laws.lyapunov(0.1, 0.05, P.k1_per_m2, P.d_s_m) == pytest.approx(0.0092970, abs=1e-7)
    assert laws.lyapunov(0.0, 0.0, P.k1_per_m2, P.d_s_m) == 0.0


@pytest.mark.parametrize("d_err", [-1.5, -0.3, -0.05, 0.02, 0.1, 0.7, 3.0])
@pytest.mark.parametrize("theta_err", [0.0, -0.4, 1.2])
def test_lyapunov_equals_numeric_integral(d_err: float, theta_err: float) -> None:
    x = np.linspace(0.0, d_err, 20001)
    kd = P.k1_per_m2 / (1.0 + np.abs(x) / P.d_s_m)
    integral = float(np.trapezoid(kd * x, x))
    assert integral > 0.0  # the integral of k_d(x) x is positive for either sign of d~
    assert laws.lyapunov(theta_err, d_err, P.k1_per_m2, P.d_s_m) == pytest.approx(
        0.5 * theta_err**2 + integral, rel=1e-7, abs=1e-12
    )


def test_lyapunov_rate_is_minus_k_theta_tanh() -> None:
    # V' = -K theta~ tanh(k theta~): -0.3 * 0.1 * tanh(0.3) = -0.00873938; even in theta~
    assert laws.lyapunov_rate(0.1, P.K_theta_radps, P.k_theta_per_rad) == pytest.approx(-0.00873938, abs=1e-8)
    assert laws.lyapunov_rate(-0.1, P.K_theta_radps, P.k_theta_per_rad) == pytest.approx(-0.00873938, abs=1e-8)


# --------------------------------------------------------------------------- saturation (eqs. 24, 26)
def test_saturation_analyse_hand_worked() -> None:
    r = saturation.analyse(P, omega_max_radps=1.0, v_max_mps=0.2)
    assert r.heading_term_radps == pytest.approx(0.3)
    assert r.distance_term_radps == pytest.approx(0.16)  # k1 d_s v_max = 4 * 0.2 * 0.2
    assert r.admissible_wall_rate_radps == pytest.approx(0.54)  # 1 - 0.3 - 0.16
    assert r.saturation_free is True
    assert r.natural_frequency_radps == pytest.approx(0.4)  # sqrt(4) * 0.2
    assert r.damping_ratio == pytest.approx(1.125)  # 0.3 * 3 / (2 * 0.4)
    assert r.min_wall_radius_m == pytest.approx(0.2 / 0.54)


def test_saturation_analyse_flags_a_too_small_omega_max() -> None:
    r = saturation.analyse(P, omega_max_radps=0.4, v_max_mps=0.2)
    assert r.admissible_wall_rate_radps == pytest.approx(-0.06)
    assert r.saturation_free is False
    assert math.isinf(r.min_wall_radius_m)


def test_distance_term_bound_is_the_supremum() -> None:
    d = np.concatenate([-np.logspace(-4, 4, 400), np.logspace(-4, 4, 400)])
    th = np.linspace(-math.pi, math.pi, 101)
    terms = [abs(laws.k_d(x, P.k1_per_m2, P.d_s_m) * x * 0.2 * laws.sinc(t)) for x in d for t in th]
    bound = saturation.distance_term_bound(P, 0.2)
    assert max(terms) <= bound
    assert max(terms) > 0.999 * bound  # approached as |d~| grows


def test_law_within_bound_never_exceeds_omega_max() -> None:
    """With |theta_wall'| inside the admissible rate of eq. 26, |omega| <= omega_max for every theta~, d~ (eq. 24)."""
    omega_max, v = 1.0, 0.2
    adm = saturation.analyse(P, omega_max, v).admissible_wall_rate_radps
    worst = 0.0
    for rate in (-adm, 0.0, adm):
        for t in np.linspace(-math.pi, math.pi, 61):
            for d in (-100.0, -1.0, -0.1, 0.0, 0.1, 1.0, 100.0):
                for sign in (+1, -1):
                    worst = max(worst, abs(wall_law(t, d, rate, v, sign, P).omega_radps))
    assert worst <= omega_max + 1e-12
    assert worst > 0.95 * omega_max  # the bound is tight, not vacuous


@pytest.mark.parametrize(("v_max", "omega_max", "zeta"), [(0.5, 1.0, 0.9), (0.2, 0.8, 0.7), (1.0, 2.5, 1.0)])
def test_design_gains_meets_bound_with_requested_damping(v_max: float, omega_max: float, zeta: float) -> None:
    g = saturation.design_gains(v_max, omega_max, damping_ratio=zeta, settling_length_m=0.5)
    r = saturation.analyse(g, omega_max, v_max)
    assert r.saturation_free
    assert r.damping_ratio == pytest.approx(zeta, rel=1e-12)
    assert r.natural_frequency_radps == pytest.approx(v_max / 0.5, rel=1e-12)  # k1 = 1/L^2
    # default shares: 35 % heading, 25 % distance, 40 % left for theta_wall'
    assert r.heading_term_radps == pytest.approx(0.35 * omega_max)
    assert r.distance_term_radps == pytest.approx(0.25 * omega_max)
    assert r.admissible_wall_rate_radps == pytest.approx(0.40 * omega_max)
    # more damping at a lower speed
    assert saturation.analyse(g, omega_max, v_max / 2).damping_ratio == pytest.approx(2 * zeta)


def test_default_preset_is_saturation_free() -> None:
    p = preset("default")
    assert saturation.analyse(p.wall, p.limits.omega_max_radps, p.v_mps).saturation_free


def test_default_wall_gains_are_the_documented_design_at_the_real_map_speed() -> None:
    g = saturation.design_gains(
        0.3, 1.0, damping_ratio=0.7, settling_length_m=0.3, heading_share=0.35, distance_share=0.35
    )
    d = WallLawParams()
    assert (d.K_theta_radps, d.k_theta_per_rad, d.k1_per_m2) == pytest.approx(
        (g.K_theta_radps, g.k_theta_per_rad, g.k1_per_m2)
    )
    assert d.d_s_m == pytest.approx(g.d_s_m) and d.d_s_m == pytest.approx(0.105)
    # saturation-free at 0.3 m/s with 0.3 rad/s left for the wall's turn rate, and still at 0.5 m/s
    assert saturation.analyse(d, 1.0, 0.3).admissible_wall_rate_radps == pytest.approx(0.3)
    assert saturation.analyse(d, 1.0, 0.5).saturation_free
