"""The circle performer closed round the nearest point of the contour (docs/theory.md section 6).

In the circle the robot follows the tangent at the nearest end-point on its side with the wall law and the
feed-forward of :func:`laws.orbit_rate`; without such a point (none within 2 d_des, or the nearest at an end of the
field of view) it drives the paper's open-loop circle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.controller import laws, perception
from contourfollow.controller.compiled import has_numba
from contourfollow.controller.params import WallLawParams
from contourfollow.types import Pose2D, Scan

INC = math.radians(1.0)


def _points(ranges: np.ndarray) -> perception.ScanPoints:
    return perception.scan_points(Scan(ranges, -math.pi / 2, INC, 0.02, 8.0), Pose2D(0.0, 0.0, 0.0))


def test_nearest_side_point_takes_the_followed_side_within_range() -> None:
    r = np.full(181, np.inf)
    # objects two beams wide (a lone return is a false echo) 60 deg right and 60 deg left, nearest at 60 deg (equal
    # ranges would be a tie decided by the last bit of the distances)
    r[30:32], r[150:152] = (0.5, 0.51), (0.3, 0.31)
    rho, beta = perception.nearest_side_point(_points(r), +1, 0.8)
    assert (rho, beta) == pytest.approx((0.5, math.radians(-60.0)))
    rho, beta = perception.nearest_side_point(_points(r), -1, 0.8)
    assert (rho, beta) == pytest.approx((0.3, math.radians(60.0)))
    assert math.isnan(perception.nearest_side_point(_points(r), +1, 0.45)[0])  # beyond the range


def test_nearest_side_point_at_the_end_of_the_field_of_view_is_not_used() -> None:
    r = np.full(181, np.inf)
    r[3:5], r[40:42] = 0.4, 0.6  # 87 deg right: within 5 deg of the scan's end, the contour may go on beyond it
    assert all(math.isnan(x) for x in perception.nearest_side_point(_points(r), +1, 1.0))
    r[3:5] = np.inf
    r[5:7] = 0.4  # 85 deg: just inside
    assert perception.nearest_side_point(_points(r), +1, 1.0)[0] == pytest.approx(0.4)
    r[5:7], r[0:2] = np.inf, 0.4  # the perpendicular beam (the scan's end): taken only with edge_rad = 0
    assert math.isnan(perception.nearest_side_point(_points(r), +1, 1.0)[0])
    assert perception.nearest_side_point(_points(r), +1, 1.0, 0.0) == pytest.approx((0.4, -math.pi / 2))


def test_nearest_side_point_passes_over_a_lone_return() -> None:
    r = np.full(181, np.inf)
    r[40:60] = 0.6
    r[30] = 0.3  # a false echo: no neighbouring beam's return near it
    assert perception.nearest_side_point(_points(r), +1, 1.0)[0] == pytest.approx(0.6)
    r[31] = 0.301  # two beams 5 mm apart: an object
    assert perception.nearest_side_point(_points(r), +1, 1.0)[0] == pytest.approx(0.3)


def _orbit(x0: float, y0: float, th0: float, v: float = 0.2, radius: float = 0.4, dt: float = 0.01,
           t_end: float = 40.0) -> tuple[np.ndarray, np.ndarray]:
    """A unicycle round a point at the origin (on its right) under the orbit law; ranges and Lyapunov values."""
    p = WallLawParams()
    x, y, th = x0, y0, th0
    rho_hist, v_hist = [], []
    for _ in range(int(t_end / dt)):
        rho = math.hypot(x, y)
        beta = math.atan2(-y, -x) - th  # bearing of the point from the robot
        theta_err = math.remainder(beta + math.pi / 2, 2 * math.pi)
        d_err = radius - rho
        cmd = laws.wall_following(theta_err, d_err, laws.orbit_rate(theta_err, rho, v, +1), v, +1, p)
        rho_hist.append(rho)
        v_hist.append(laws.lyapunov(theta_err, d_err, p))
        x, y, th = x + v * dt * math.cos(th), y + v * dt * math.sin(th), th + cmd.omega_radps * dt
    return np.array(rho_hist), np.array(v_hist)


@pytest.mark.parametrize(("x0", "th0"), [(0.6, math.pi / 2), (0.3, math.pi / 2 + 0.3), (0.5, math.pi / 2 - 0.4)])
def test_orbit_law_goes_round_the_point_at_the_circle_radius_and_its_lyapunov_function_never_grows(
        x0: float, th0: float) -> None:
    # from (-x0, 0) heading up (or 0.3-0.4 rad off it) the point at the origin is on the robot's right
    rho, lyap = _orbit(-x0, 0.0, th0)
    assert abs(rho[-200:] - 0.4).max() < 2e-3  # settled on the circle of radius R = 0.4 m
    # V' = -K theta~ tanh(k theta~) <= 0: what V gains over the run is the Euler error of the 10 ms steps
    # (measured 0.7-2.7e-4 of V(0); 33x less with 1 ms steps)
    assert np.diff(lyap).clip(min=0.0).sum() < 1e-3 * lyap[0]
    assert lyap[-1] < 1e-3 * lyap[0]  # measured: 1.5-2.1e-4 of V(0) after 40 s


def test_orbit_rate_is_the_turn_of_the_circle_when_aligned() -> None:
    assert laws.orbit_rate(0.0, 0.4, 0.2, +1) == pytest.approx(-0.5)  # clockwise round a point on the right
    assert laws.orbit_rate(0.0, 0.4, 0.2, -1) == pytest.approx(0.5)
    assert laws.orbit_rate(math.pi / 2, 0.4, 0.2, +1) == pytest.approx(0.0, abs=1e-12)  # heading at the point


@pytest.mark.skipif(not has_numba(), reason="numba (the sim extra) is not installed")
def test_compiled_nearest_side_point_equals_the_reference() -> None:
    from contourfollow.controller.compiled._kperception import nearest_side_point, scan_points

    rng = np.random.default_rng(3)
    found = passed_over = 0
    for _ in range(200):
        # a contour wavering between 0.2 and 1.4 m, with gaps and false short echoes
        r = 0.8 + 0.6 * np.sin(rng.uniform(0, 2 * np.pi) + np.linspace(0, rng.uniform(1, 12), 181))
        r += rng.normal(0, 0.01, 181)
        spikes = rng.random(181) < 0.05
        r[spikes] = rng.uniform(0.05, 1.0, 181)[spikes] * r[spikes]
        r[rng.random(181) < 0.3] = np.inf
        pts = _points(r)
        found += np.isfinite(perception.nearest_side_point(pts, +1, 0.8, 0.0)[0])
        side = (np.arange(181) < 90) & (r <= 0.8)
        passed_over += side.any() and perception.nearest_side_point(pts, +1, 0.8, 0.0)[0] > r[side].min()
        empty = np.empty((3, 0))
        n, xy, _, beam = scan_points(r, -math.pi / 2, INC, 0.02, 8.0, 0.0, 0.0, 0.0, empty)
        for sign, edge in ((+1, perception.FOV_EDGE_RAD), (-1, perception.FOV_EDGE_RAD), (+1, 0.0), (-1, 0.0)):
            want = perception.nearest_side_point(pts, sign, 0.8, edge)
            got = nearest_side_point(n, xy, beam, INC, 181, sign, 0.8, edge)
            assert np.allclose(got, want, equal_nan=True, rtol=0, atol=1e-12)
    assert found > 100 and passed_over > 20  # the cases had nearest points, and lone returns passed over
