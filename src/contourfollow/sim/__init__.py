"""2D simulator: segment worlds, ray casting, robot and lidar models, and the closed loop.

The simulator core needs only numpy; numba (the ``sim`` extra) makes ray casting fast and is imported lazily.
"""

from contourfollow.sim.environment import Environment
from contourfollow.sim.lidar import LidarParams, endpoints_world, laser_poses, simulate_scan, simulate_scans, to_scan
from contourfollow.sim.result import RunResult
from contourfollow.sim.robot import (
    PERFECT_ODOMETRY,
    OdometryModel,
    RobotParams,
    advance_odometry,
    integrate_unicycle,
    limit_command,
)
from contourfollow.sim.simulator import Controller, simulate, simulate_batch
from contourfollow.sim.world import (
    Arc,
    Circle,
    Polygon,
    Polyline,
    Segment,
    SegmentWorld,
    build_world,
    rectangle,
    shape_from_dict,
    world_from_dict,
)

__all__ = [
    "Arc",
    "Circle",
    "Controller",
    "Environment",
    "LidarParams",
    "OdometryModel",
    "PERFECT_ODOMETRY",
    "Polygon",
    "Polyline",
    "RobotParams",
    "RunResult",
    "Segment",
    "SegmentWorld",
    "advance_odometry",
    "build_world",
    "endpoints_world",
    "integrate_unicycle",
    "laser_poses",
    "limit_command",
    "rectangle",
    "shape_from_dict",
    "simulate",
    "simulate_batch",
    "simulate_scan",
    "simulate_scans",
    "to_scan",
    "world_from_dict",
]
