"""The paper's printed errors that the project corrects, each shown with numbers (docs/theory.md, "Errata").

The other errata have their evidence in the tests named in that section; these are the ones no other test shows
directly: the printed right-wall sign diverges where the corrected one converges (erratum E1), and the paper's
unit-less gains read as the ``paper-cf`` preset reads them give the loop the paper reports (E6).
"""

from __future__ import annotations

import math

import pytest

from contourfollow.controller import laws
from contourfollow.controller.params import preset


def _ideal_right_wall(sign: int, d_err0: float, seconds: float) -> float:
    """|d~| after ``seconds`` beside an ideal straight wall on the right (theta_wall' = 0), d~' = +v sin(theta~),
    theta~' = -omega, the law's distance term multiplied by ``sign`` (+1: the corrected law, -1: as printed)."""
    p = preset("default")
    w, v, dt = p.wall, 0.2, 0.01
    d_err, theta_err = d_err0, 0.0
    for _ in range(round(seconds / dt)):
        _, omega = laws.wall_following(
            theta_err, d_err, 0.0, v, sign, w.K_theta_radps, w.k_theta_per_rad, w.k1_per_m2, w.d_s_m
        )
        d_err += v * math.sin(theta_err) * dt
        theta_err -= omega * dt
        if abs(d_err) > 2.0:
            break
    return abs(d_err)


@pytest.mark.parametrize("d_err0", [-0.3, 0.3])  # 0.3 m too far from the wall, 0.3 m too close
def test_the_right_wall_law_with_the_printed_sign_diverges_and_the_corrected_one_converges(d_err0: float) -> None:
    assert _ideal_right_wall(+1, d_err0, 60.0) < 0.005
    assert _ideal_right_wall(-1, d_err0, 60.0) > 1.0


def test_the_paper_cf_gains_read_in_si_with_mm_per_s_inside_k_d_give_the_reported_loop() -> None:
    p = preset("paper-cf")
    w = p.wall
    omega_n = math.sqrt(w.k1_per_m2) * p.v_mps  # s^2 + K k s + k1 v^2 = 0
    zeta = w.K_theta_radps * w.k_theta_per_rad / (2.0 * omega_n)
    assert (w.K_theta_radps, w.k_theta_per_rad, w.k1_per_m2, w.d_s_m) == (0.25, 5.0, 20.0, 1.0)
    assert omega_n == pytest.approx(0.671, abs=1e-3)
    assert zeta == pytest.approx(0.932, abs=1e-3)
    # the printed k1 = 0.02 in SI: a loop of natural frequency 0.021 rad/s, a period of about five minutes
    assert 2 * math.pi / (math.sqrt(0.02) * p.v_mps) == pytest.approx(296.2, abs=0.1)


def test_k_d_is_scale_free_with_its_length() -> None:
    # k1/(1 + |d~|/d_s): the same physical error and gain in mm or in m give the same distance term k_d d~
    k1_m, d_s_m, d_err_m = 11.1, 0.105, 0.05
    k1_mm, d_s_mm, d_err_mm = k1_m * 1e-6, d_s_m * 1e3, d_err_m * 1e3
    term_m = laws.k_d(d_err_m, k1_m, d_s_m) * d_err_m
    term_mm = laws.k_d(d_err_mm, k1_mm, d_s_mm) * d_err_mm * 1e3  # back to m in the product with d~ in mm
    assert term_mm == pytest.approx(term_m, rel=1e-12)
