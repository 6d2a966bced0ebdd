"""A world built in Python (an L-shaped room) and one robot simulated in it with the contour follower.

Run: python examples/custom_world.py [DURATION_S]
"""

from __future__ import annotations

import sys

import numpy as np

from contourfollow import ContourFollower, Mode, Pose2D, preset
from contourfollow.evaluation.metrics import compute
from contourfollow.sim.simulator import simulate
from contourfollow.sim.world import Polygon, build_world, rectangle

duration_s = float(sys.argv[1]) if len(sys.argv) > 1 else 120.0

# An L-shaped room (a closed polygon, walls only) and a 0.8 x 0.5 m cabinet standing in it (solid).
room = Polygon(((0.0, 0.0), (6.0, 0.0), (6.0, 3.0), (3.0, 3.0), (3.0, 5.0), (0.0, 5.0)))
world = build_world([room, rectangle(center=(1.5, 1.5), size=(0.8, 0.5), solid=True)])

params = preset("default").with_overrides(d_des_m=0.4, v_mps=0.25, side="right")
start = Pose2D(3.0, 0.4, 0.0)  # 0.4 m from the bottom wall, heading +x: that wall is on the robot's right
result = simulate(world, ContourFollower(params), start, duration_s=duration_s, seed=1)
metrics = compute(result, scenario="l-room", seed=1, d_des_m=params.d_des_m)

wall_following = float(np.mean(result.mode == int(Mode.WALL_FOLLOWING)))
print(f"steps: {result.t_s.size}")
print(f"collided: {metrics.collided}")
print(f"path_length_m: {metrics.path_length_m:.2f}")
print(f"min_clearance_m: {metrics.min_clearance_m:.3f}")
print(f"wall_following_share: {wall_following:.3f}")
print(f"settled_p95_mm: {1000 * metrics.distance_error_m.p95:.1f}")
