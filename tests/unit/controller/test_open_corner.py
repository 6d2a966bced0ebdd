"""The inner step after a door recess: the fused wall distance jumps, which counts as a loss of the wall.

Going past a recess 0.9 m wide and 0.25 m deep (the office scenario), the robot re-orients at the recess's far
side and then sees the wall beyond it at a grazing angle: d_000 moves smoothly and the loss statistic stays low,
but the line distance jumps by 0.15-0.2 m in one step. Treated as a wall estimate, that jump turned the robot away
and left it ~0.1 m too far from the wall for 10-20 s (the measured cause of the office p95 of 74-118 mm); treated
as a loss of the wall, the circle performer brings it back.
"""

from __future__ import annotations

import numpy as np

from contourfollow.follower import ContourFollower
from contourfollow.params import FollowerParams
from contourfollow.sim.simulator import simulate
from contourfollow.sim.world import world_from_dict
from contourfollow.types import Mode, Pose2D

RECESS = [[5.0, 5.0], [2.9, 5.0], [2.9, 5.25], [2.0, 5.25], [2.0, 5.0], [-2.0, 5.0]]


def _error_after_recess(seed: int) -> float:
    world = world_from_dict({"obstacles": [{"type": "polyline", "points": RECESS}]}, "recess")
    params = FollowerParams(d_des_m=0.38, v_mps=0.15, side="right")
    r = simulate(world, ContourFollower(params), Pose2D(4.0, 4.62, np.pi), duration_s=40.0, seed=seed)
    assert not r.collided
    after = (r.pose_true[:, 0] < 1.2) & (r.mode == int(Mode.WALL_FOLLOWING))
    assert after.sum() > 150  # it got past the recess and follows the wall beyond it
    return float(np.max(np.abs(r.true_distance_m[after] - 0.38)))


def test_wall_beyond_a_recess_is_rejoined_at_the_set_distance():
    worst = [_error_after_recess(seed) for seed in range(6)]
    # measured: mean 0.038 m with the jump rule, 0.090 m without it (wall law d_s 0.063 m); with d_s 0.105 m the
    # worst errors of the six seeds are 0.029, 0.053, 0.007, 0.083, 0.030, 0.012 m (mean 0.036)
    assert np.mean(worst) < 0.055, worst
    assert max(worst) < 0.09, worst  # every seed below the mean without the rule
