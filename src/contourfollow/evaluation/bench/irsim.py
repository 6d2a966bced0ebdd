"""The same closed loop in IR-SIM (optional: ``pip install 'contourfollow[irsim]'``), for a side-by-side ratio.

The grid is written as an image IR-SIM reads (black = every cell that is not free, as in our simulator), with the
world size and offset of the map, and a diff-drive robot of the same radius, speed limits and accelerations
carrying a 181-beam, 180 degree, 8 m lidar with the same range noise. Our :class:`ContourFollower` drives it:
each step reads IR-SIM's scan (misses and blind-zone returns become ``inf``), steps the controller with IR-SIM's
pose as odometry (IR-SIM has no odometry model) and applies the command with ``env.step``. Only the loop is
timed; building the IR-SIM world is reported separately.
"""

from __future__ import annotations

import importlib.util
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams
from contourfollow.sim.grid import OccupancyGrid
from contourfollow.sim.lidar import LidarParams
from contourfollow.sim.robot import RobotParams
from contourfollow.types import Pose2D, Scan

EXTRA_HINT = "IR-SIM is not installed: pip install 'contourfollow[irsim]'"


def absent_reason() -> str | None:
    """None when IR-SIM can be imported, else the one-line message naming the extra."""
    return None if importlib.util.find_spec("irsim") is not None else EXTRA_HINT


def world_config(
    grid: OccupancyGrid, image: Path, start: Pose2D, lidar: LidarParams, robot: RobotParams, dt_s: float
) -> dict[str, Any]:
    """IR-SIM's world description (the YAML mapping) of our map, robot and lidar."""
    if grid.origin_yaw_rad != 0.0:
        raise ValueError("IR-SIM worlds are axis-aligned; the map's origin yaw must be 0")
    h, w = grid.shape
    accel = [robot.accel_max_mps2 or float("inf"), robot.alpha_max_radps2 or float("inf")]
    fov = lidar.angle_increment_rad * (lidar.n_beams - 1)
    return {
        "world": {
            "height": h * grid.resolution_m,
            "width": w * grid.resolution_m,
            "step_time": dt_s,
            "offset": [float(grid.origin_xy[0]), float(grid.origin_xy[1])],
            "collision_mode": "stop",
            "control_mode": "auto",
            "obstacle_map": str(image),
        },
        "robot": [
            {
                "kinematics": {"name": "diff"},
                "shape": {"name": "circle", "radius": robot.radius_m},
                "state": [start.x_m, start.y_m, start.theta_rad],
                "goal": [start.x_m, start.y_m, start.theta_rad],
                "vel_min": [-robot.v_max_mps, -robot.omega_max_radps],
                "vel_max": [robot.v_max_mps, robot.omega_max_radps],
                "acce": accel,
                "sensors": [
                    {
                        "type": "lidar2d",
                        "range_min": lidar.range_min_m,
                        "range_max": lidar.range_max_m,
                        "angle_range": fov,
                        "number": lidar.n_beams,
                        "noise": lidar.sigma_m > 0,
                        "std": lidar.sigma_m,
                        "offset": [lidar.mount.x_m, lidar.mount.y_m, lidar.mount.theta_rad],
                    }
                ],
            }
        ],
    }


def make_env(
    grid: OccupancyGrid, folder: Path, start: Pose2D, lidar: LidarParams, robot: RobotParams, dt_s: float, seed: int = 0
) -> Any:
    """A headless IR-SIM environment of our map and robot, its files written in ``folder``."""
    import matplotlib

    matplotlib.use("Agg")  # before IR-SIM imports pyplot: no attempts at GUI backends
    import irsim
    from PIL import Image

    image = folder / "map.png"
    Image.fromarray(np.where(grid.occupied[::-1], 0, 255).astype(np.uint8), mode="L").save(image)
    path = folder / "world.yaml"
    path.write_text(yaml.safe_dump(world_config(grid, image, start, lidar, robot, dt_s)))
    return irsim.make(str(path), disable_all_plot=True, log_level="ERROR", seed=seed)


def scan_of(env: Any, t_s: float) -> Scan:
    """IR-SIM's current lidar scan as our :class:`Scan` (REP-117: no return is ``inf``)."""
    s = env.get_lidar_scan()
    ranges = np.where(np.asarray(s["valid"], bool), np.asarray(s["ranges"], float), np.inf)
    return Scan(
        ranges, float(s["angle_min"]), float(s["angle_increment"]), float(s["range_min"]), float(s["range_max"]), t_s
    )


def pose_of(env: Any) -> Pose2D:
    """IR-SIM's robot pose."""
    st = np.asarray(env.get_robot_state(), float).ravel()
    return Pose2D(float(st[0]), float(st[1]), float(st[2]))


def closed_loop(
    grid: OccupancyGrid,
    start: Pose2D,
    params: FollowerParams,
    duration_s: float,
    *,
    lidar: LidarParams | None = None,
    robot: RobotParams | None = None,
    make: Callable[[FollowerParams], Any] = ContourFollower,
) -> dict[str, Any]:
    """Run our controller (from ``make``) in IR-SIM for ``duration_s``; simulated seconds per wall second."""
    lidar = LidarParams() if lidar is None else lidar
    robot = RobotParams() if robot is None else robot
    steps = max(1, int(round(duration_s / params.dt_s)))
    with tempfile.TemporaryDirectory(prefix="contourfollow-irsim-") as tmp:
        t0 = time.perf_counter()
        env = make_env(grid, Path(tmp), start, lidar, robot, params.dt_s)
        setup = time.perf_counter() - t0
    ctrl = make(params)
    ctrl.reset()
    path = 0.0
    last = start
    t0 = time.perf_counter()
    for i in range(steps):
        t = i * params.dt_s
        pose = pose_of(env)
        cmd, _ = ctrl.step(scan_of(env, t), pose, t)
        env.step(action=np.array([[cmd.v_mps], [cmd.omega_radps]]))
        path += float(np.hypot(pose.x_m - last.x_m, pose.y_m - last.y_m))
        last = pose
    wall = time.perf_counter() - t0
    return {
        "sim_s": steps * params.dt_s,
        "steps": steps,
        "wall_s": wall,
        "setup_s": setup,
        "sim_s_per_wall_s": steps * params.dt_s / wall,
        "path_length_m": path,
        "collided": bool(getattr(env.robot, "collision", False)),
    }
