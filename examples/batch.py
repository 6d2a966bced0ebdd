"""A batch of robots: many controllers stepped from arrays, in the simulator and with the array API directly.

Run: python examples/batch.py [N_ROBOTS] [DURATION_S]
"""

from __future__ import annotations

import sys

import numpy as np

from contourfollow import ContourFollower, Pose2D, preset
from contourfollow.sim.simulator import simulate_batch
from contourfollow.sim.world import Segment, build_world

n = int(sys.argv[1]) if len(sys.argv) > 1 else 8
duration_s = float(sys.argv[2]) if len(sys.argv) > 2 else 30.0

# 1. The simulator steps a list of controllers together (one batched ray cast per step). Each robot follows a
#    straight wall on its right, starting between 0.2 m too close and 0.2 m too far.
world = build_world([Segment((-5.0, 0.0), (100.0, 0.0))])
params = preset("default").with_overrides(d_des_m=0.5, v_mps=0.3, side="right")
offsets = np.linspace(-0.2, 0.2, n)
starts = [Pose2D(0.0, 0.5 + float(dy), 0.0) for dy in offsets]
results = simulate_batch(world, [ContourFollower(params) for _ in range(n)], starts, duration_s=duration_s, seed=0)
final_errors = [abs(float(r.true_distance_m[-1]) - 0.5) for r in results]
print(f"robots: {len(results)}")
print(f"max_final_error_mm: {1000 * max(final_errors):.2f}")

# 2. The same controllers through the array API, for your own loop: one (n, beams) array of ranges and one
#    (n, 3) array of odometry poses a step. Here every robot sees a wall 0.6 m to its right, parallel to it.
batch = ContourFollower.array_batch([ContourFollower(params) for _ in range(n)])
assert batch is not None
angles = np.deg2rad(np.arange(-90.0, 91.0))
with np.errstate(divide="ignore"):
    row = np.where(angles < -1e-9, 0.6 / np.sin(-angles), np.inf)
ranges = np.tile(np.where(row <= 8.0, row, np.inf), (n, 1))
poses = np.zeros((n, 3))
for k in range(5):
    out = batch.step_arrays(
        ranges,
        poses,
        0.1 * k,
        angle_min_rad=float(angles[0]),
        angle_increment_rad=float(np.deg2rad(1.0)),
        range_min_m=0.02,
        range_max_m=8.0,
        stamp_s=0.1 * k,
    )
print(f"array_v_mps: {float(out.v_mps[0]):.3f}")
print(f"array_omega_radps: {float(out.omega_radps[0]):.4f}")
print(f"array_all_equal: {bool(np.all(out.omega_radps == out.omega_radps[0]))}")
