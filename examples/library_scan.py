"""The controller on a hand-made scan: a straight wall 0.6 m to the robot's right, the robot parallel to it.

Run: python examples/library_scan.py
"""

from __future__ import annotations

import numpy as np

from contourfollow import ContourFollower, Pose2D, Scan, preset

# A 181-beam scan from -90 deg (the robot's right) to +90 deg (its left), 1 deg apart, in sensor_msgs/LaserScan
# form. The wall is the line y = -0.6 m in the robot frame: beam angle a (< 0) meets it at range 0.6 / sin(-a);
# the beams that point ahead or to the left see nothing (inf: no return within range, REP-117).
angles = np.deg2rad(np.arange(-90.0, 91.0))
with np.errstate(divide="ignore"):
    ranges = np.where(angles < -1e-9, 0.6 / np.sin(-angles), np.inf)
ranges = np.where(ranges <= 8.0, ranges, np.inf)

follower = ContourFollower(preset("default").with_overrides(d_des_m=0.5, v_mps=0.2, side="right"))
pose = Pose2D(0.0, 0.0, 0.0)  # odometry: the robot stands still at the origin, heading along +x
for k in range(10):  # ten scans at 10 Hz
    t_s = 0.1 * k
    scan = Scan(ranges, float(angles[0]), float(np.deg2rad(1.0)), 0.02, 8.0, stamp_s=t_s)
    command, status = follower.step(scan, pose, t_s)

estimate = status.estimate
assert estimate is not None
print(f"mode: {status.mode.name}")
print(f"side: {status.side.name}")
print(f"d_wall_m: {estimate.d_wall_m:.4f}")
print(f"d_err_m: {estimate.d_err_m:.4f}")
print(f"theta_err_deg: {np.rad2deg(estimate.theta_err_rad):.3f}")
print(f"v_mps: {command.v_mps:.3f}")
print(f"omega_radps: {command.omega_radps:.4f}")  # negative: a right turn, towards the wall 0.1 m too far
