"""Property tests of every registered controller: whatever the scans, odometry and limits, the command is finite,
0 <= v <= v_max and |omega| <= omega_max, and the status carries a Mode and the side.

Scans mix closed-form walls (with a wall ahead or an open end, so that every state is reached) with random ranges
and special values (inf, -inf, NaN, negatives, 0, 1e300); layouts are real scanner layouts or random ones.
"""

from __future__ import annotations

import math

import numpy as np
from helpers_wall import scan_of_lines, unicycle
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from contourfollow.controller.params import FollowerParams, RobotLimits
from contourfollow.evaluation.baselines import controller_names, make_controller
from contourfollow.types import Mode, Pose2D, Scan, Side

COMMON = settings(
    deadline=None, max_examples=300, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)
SPECIALS = np.array([np.inf, -np.inf, np.nan, -1.0, 0.0, 1e300, -1e300, 5e-324])
LAYOUTS = [
    (181, -math.pi / 2, math.pi / 180, 0.02, 8.0),
    (720, 0.0, math.pi / 360, 0.05, 12.0),
    (360, -math.pi, math.pi / 180, 0.15, 6.0),
    (1081, -3 * math.pi / 4, math.pi / 720, 0.02, 30.0),
]
BASELINES = [n for n in controller_names() if n != "contour-follower"]  # the follower has its own property tests


@st.composite
def layouts(draw: st.DrawFn) -> tuple[int, float, float, float, float]:
    if draw(st.booleans()):
        return draw(st.sampled_from(LAYOUTS))
    n = draw(st.integers(0, 800))
    inc = draw(st.floats(-0.1, 0.1).filter(lambda x: abs(x) > 1e-6))
    range_min = draw(st.floats(0.0, 0.5))
    return n, draw(st.floats(-4.0, 4.0)), inc, range_min, range_min + draw(st.floats(1e-3, 50.0))


def scan_for(rng: np.random.Generator, layout: tuple[int, float, float, float, float], pose: Pose2D, kind: str) -> Scan:
    n, angle_min, inc, range_min, range_max = layout
    angles = angle_min + inc * np.arange(n)
    if kind in ("wall", "corner", "end"):
        lines = [(0.0, 1.0, 0.0)]
        if kind == "corner":
            lines.append((1.0, 0.0, pose.x_m + rng.uniform(0.2, 2.0)))
        with np.errstate(all="ignore"):
            ranges = scan_of_lines(pose, lines, angles, range_max_m=range_max)
        if kind == "end":  # the wall ends just behind the robot: an open corner
            phi = pose.theta_rad + angles
            with np.errstate(all="ignore"):
                x_hit = pose.x_m + ranges * np.cos(phi)
            ranges = np.where(x_hit > pose.x_m + rng.uniform(-0.3, 0.3), np.inf, ranges)
    else:
        ranges = rng.uniform(-1.0, 10.0, n) * rng.choice([1.0, 1e-3, 1e3])
    bad = rng.random(n) < rng.choice([0.0, 0.0, 0.05, 0.5])
    return Scan(
        np.where(bad, rng.choice(SPECIALS, n), ranges), angle_min, inc, range_min, range_max, float(rng.uniform(0, 100))
    )


@COMMON
@given(
    data=st.data(),
    name=st.sampled_from(BASELINES),
    steps=st.integers(1, 12),
    side=st.sampled_from(["right", "left", "auto"]),
    omega_max=st.floats(0.05, 8.0),
    v=st.floats(0.01, 1.5),
    seed=st.integers(0, 2**32 - 1),
)
def test_baseline_commands_are_finite_and_within_the_limits(
    data: st.DataObject, name: str, steps: int, side: str, omega_max: float, v: float, seed: int
) -> None:
    limits = RobotLimits(v_max_mps=max(v, data.draw(st.floats(0.01, 2.0))), omega_max_radps=omega_max)
    base = FollowerParams(v_mps=v, side=side, limits=limits, d_des_m=data.draw(st.floats(0.3, 1.5)))
    ctrl = make_controller(name, base)
    rng = np.random.default_rng(seed)
    pose = Pose2D(
        float(rng.uniform(-5, 5)),
        float(rng.choice([-1, 1]) * rng.uniform(0.3, 1.2)),
        float(rng.uniform(-math.pi, math.pi)),
    )
    layout = data.draw(layouts())
    t = float(rng.uniform(-10, 10))
    kind = data.draw(st.sampled_from(["wall", "wall", "corner", "end", "random"]))
    for _ in range(steps):
        odom = pose if rng.random() < 0.8 else Pose2D(*rng.uniform(-1e6, 1e6, 3))
        cmd, status = ctrl.step(scan_for(rng, layout, pose, kind), odom, t)
        assert math.isfinite(cmd.v_mps) and math.isfinite(cmd.omega_radps), cmd
        assert 0.0 <= cmd.v_mps <= limits.v_max_mps, cmd
        assert abs(cmd.omega_radps) <= limits.omega_max_radps, cmd
        assert isinstance(status.mode, Mode) and isinstance(status.side, Side)
        if side != "auto":
            assert status.side is Side.parse(side)
        dt = float(rng.choice([base.dt_s, base.dt_s, 0.0, -0.1, 1.0]))
        t += dt
        pose = unicycle(pose, cmd.v_mps, cmd.omega_radps, max(dt, 0.0))
