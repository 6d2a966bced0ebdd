"""The circle performer closed round the nearest point of the contour (docs/theory.md section 8).

In the circle the robot follows the tangent at the nearest end-point on its side with the wall law and the
feed-forward of :func:`laws.orbit_rate`; without such a point (none within 2 d_des, or the nearest at an end of the
field of view) it drives the paper's open-loop circle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers_kernel import nearest_side_point_of, wall_law

from contourfollow.controller import laws, perception
from contourfollow.controller.params import WallLawParams
from contourfollow.types import Pose2D, Scan

INC = math.radians(1.0)


def _points(ranges: np.ndarray) -> perception.ScanPoints:
    return perception.points_of(Scan(ranges, -math.pi / 2, INC, 0.02, 8.0), Pose2D(0.0, 0.0, 0.0))


def test_nearest_side_point_takes_the_followed_side_within_range() -> None:
    r = np.full(181, np.inf)
    # objects two beams wide (a lone return is a false echo) 60 deg right and 60 deg left, nearest at 60 deg (equal
    # ranges would be a tie decided by the last bit of the distances)
    r[30:32], r[150:152] = (0.5, 0.51), (0.3, 0.31)
    rho, beta = nearest_side_point_of(_points(r), +1, 0.8)
    assert (rho, beta) == pytest.approx((0.5, math.radians(-60.0)))
    rho, beta = nearest_side_point_of(_points(r), -1, 0.8)
    assert (rho, beta) == pytest.approx((0.3, math.radians(60.0)))
    assert math.isnan(nearest_side_point_of(_points(r), +1, 0.45)[0])  # beyond the range


def test_nearest_side_point_at_the_end_of_the_field_of_view_is_not_used() -> None:
    r = np.full(181, np.inf)
    r[3:5], r[40:42] = 0.4, 0.6  # 87 deg right: within 5 deg of the scan's end, the contour may go on beyond it
    assert all(math.isnan(x) for x in nearest_side_point_of(_points(r), +1, 1.0))
    r[3:5] = np.inf
    r[5:7] = 0.4  # 85 deg: just inside
    assert nearest_side_point_of(_points(r), +1, 1.0)[0] == pytest.approx(0.4)
    r[5:7], r[0:2] = np.inf, 0.4  # the perpendicular beam (the scan's end): taken only with edge_rad = 0
    assert math.isnan(nearest_side_point_of(_points(r), +1, 1.0)[0])
    assert nearest_side_point_of(_points(r), +1, 1.0, 0.0) == pytest.approx((0.4, -math.pi / 2))


def test_nearest_side_point_passes_over_a_lone_return() -> None:
    r = np.full(181, np.inf)
    r[40:60] = 0.6
    r[30] = 0.3  # a false echo: no neighbouring beam's return near it
    assert nearest_side_point_of(_points(r), +1, 1.0)[0] == pytest.approx(0.6)
    r[31] = 0.301  # two beams 5 mm apart: an object
    assert nearest_side_point_of(_points(r), +1, 1.0)[0] == pytest.approx(0.3)


def _orbit(
    x0: float, y0: float, th0: float, v: float = 0.2, radius: float = 0.4, dt: float = 0.01, t_end: float = 40.0
) -> tuple[np.ndarray, np.ndarray]:
    """A unicycle round a point at the origin (on its right) under the orbit law; ranges and Lyapunov values."""
    p = WallLawParams()
    x, y, th = x0, y0, th0
    rho_hist, v_hist = [], []
    for _ in range(int(t_end / dt)):
        rho = math.hypot(x, y)
        beta = math.atan2(-y, -x) - th  # bearing of the point from the robot
        theta_err = math.remainder(beta + math.pi / 2, 2 * math.pi)
        d_err = radius - rho
        cmd = wall_law(theta_err, d_err, laws.orbit_rate(theta_err, rho, v, +1), v, +1, p)
        rho_hist.append(rho)
        v_hist.append(laws.lyapunov(theta_err, d_err, p.k1_per_m2, p.d_s_m))
        x, y, th = x + v * dt * math.cos(th), y + v * dt * math.sin(th), th + cmd.omega_radps * dt
    return np.array(rho_hist), np.array(v_hist)


@pytest.mark.parametrize(("x0", "th0"), [(0.6, math.pi / 2), (0.3, math.pi / 2 + 0.3), (0.5, math.pi / 2 - 0.4)])
def test_orbit_law_goes_round_the_point_at_the_circle_radius_and_its_lyapunov_function_never_grows(
    x0: float, th0: float
) -> None:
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


def _nearest_by_definition(r: np.ndarray, sign: int, max_range: float, edge: float) -> tuple[float, float]:
    """Oracle from the ranges themselves (docs of perception.nearest_side_point and sample_range): among the
    returns on the followed side (``sign * y < 0``) within ``max_range`` whose nearest return on either side, at
    most two beams without a return away, lies within the depth-jump distance (0.05 m + 5 range increments per
    beam between them), the nearest; NaNs when there is none or when its beam lies within ``edge`` of an end of
    the scan."""
    a = -math.pi / 2 + INC * np.arange(r.size)
    ok = np.isfinite(r) & (r >= 0.02) & (r <= 8.0)
    rr = np.where(ok, r, np.nan)
    x, y = rr * np.cos(a), rr * np.sin(a)
    supported = np.zeros(r.size, bool)
    for k in np.flatnonzero(ok):
        for step in (-1, 1):
            q = next((k + step * g for g in (1, 2, 3) if 0 <= k + step * g < r.size and ok[k + step * g]), None)
            if q is not None and math.hypot(x[q] - x[k], y[q] - y[k]) <= 0.05 + 5.0 * max(r[k], r[q]) * INC * abs(
                q - k
            ):
                supported[k] = True
    cand = np.flatnonzero(ok & supported & (sign * y < 0.0) & (r <= max_range))
    if cand.size == 0:
        return math.nan, math.nan
    k = cand[np.argmin(r[cand])]
    if k < edge / INC or r.size - 1 - k < edge / INC:
        return math.nan, math.nan
    return float(r[k]), float(a[k])


def test_nearest_side_point_is_the_nearest_supported_return_on_the_side() -> None:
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
        found += np.isfinite(nearest_side_point_of(pts, +1, 0.8, 0.0)[0])
        side = (np.arange(181) < 90) & (r <= 0.8)
        passed_over += side.any() and nearest_side_point_of(pts, +1, 0.8, 0.0)[0] > r[side].min()
        for sign, edge in ((+1, perception.FOV_EDGE_RAD), (-1, perception.FOV_EDGE_RAD), (+1, 0.0), (-1, 0.0)):
            want = _nearest_by_definition(r, sign, 0.8, edge)
            got = nearest_side_point_of(pts, sign, 0.8, edge)
            assert np.allclose(got, want, equal_nan=True, rtol=0, atol=1e-12)
    assert found > 100 and passed_over > 20  # the cases had nearest points, and lone returns passed over
