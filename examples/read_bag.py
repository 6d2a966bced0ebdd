"""Write a tiny ROS 2 bag, read it back, and replay the controller over it open loop.

The bag holds 10 s of a robot driving at 0.2 m/s beside a straight wall 0.45 m to its right (scans on /scan,
odometry on /odom). With a bag of your own, start at `read_bag`.

Run: python examples/read_bag.py [OUT_DIR]       (default: a temporary folder)
The same from the command line: contourfollow replay BAG --side right --distance 0.5 --no-plot
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from contourfollow import Command, Pose2D, Scan
from contourfollow.io.rosbag import BagStep, read_bag, write_bag
from contourfollow.replay.run import replay, replay_params

out_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp())
out_dir.mkdir(parents=True, exist_ok=True)

# 1. Make the bag: 100 scans at 10 Hz (a real robot's bag comes from `ros2 bag record /scan /odom`).
angles = np.deg2rad(np.arange(-90.0, 91.0))
with np.errstate(divide="ignore"):
    ranges = np.where(angles < -1e-9, 0.45 / np.sin(-angles), np.inf)
ranges = np.where(ranges <= 8.0, ranges, np.inf)
steps = [
    BagStep(
        stamp_s=0.1 * k,
        scan=Scan(ranges, float(angles[0]), float(np.deg2rad(1.0)), 0.02, 8.0, stamp_s=0.1 * k),
        odom_pose=Pose2D(0.02 * k, 0.0, 0.0),
        odom_twist=Command(0.2, 0.0),
        cmd=Command(0.2, 0.0),
    )
    for k in range(100)
]
bag = write_bag(out_dir / "wall.mcap", steps, overwrite=True)

# 2. Read it: scans and the odometry pose at each scan's stamp.
recording = read_bag(bag, scan_topic="/scan", odom_topic="/odom")
print(f"scans: {len(recording.scans)}")
print(f"last_pose_x_m: {float(recording.poses[-1, 0]):.3f}")

# 3. Replay: what the controller would have commanded at each scan, here for a wall at 0.5 m.
params = replay_params(recording, distance_m=0.5, speed_mps=0.2, side="right")
result = replay(recording, params, name="wall")
used = result.used
print(f"scans_used: {int(used.sum())}")
print(f"d_wall_est_m: {float(np.nanmedian(result.d_wall_est_m[used])):.4f}")
print(f"omega_cmd_radps_last: {float(result.omega_cmd_radps[used][-1]):.4f}")  # > 0: away from a wall too near
