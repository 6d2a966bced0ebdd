"""The :class:`Environment` protocol: what the simulator asks of a world (segment world or grid map)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Environment(Protocol):
    """Geometry queries used by the lidar model, the simulator and the metrics.

    All inputs are world-frame numpy arrays in metres and radians; all methods are vectorised over the first axis.
    """

    def cast(self, origins_xy: np.ndarray, angles_rad: np.ndarray, range_max_m: float) -> np.ndarray:
        """Ranges ``(n, k)`` of rays from ``origins_xy (n, 2)`` at world angles ``angles_rad (n, k)``.

        ``inf`` where nothing is hit within ``range_max_m``.
        """
        ...

    def clearance(self, points_xy: np.ndarray) -> np.ndarray:
        """Distance ``(n,)`` from each point to the nearest geometry."""
        ...

    def side_distance(self, pose_xyt: np.ndarray, side_sign: np.ndarray, max_m: float) -> np.ndarray:
        """Distance ``(n,)`` from each robot centre to the nearest geometry point on one side of the robot.

        ``side_sign`` is +1 for the right half-plane (robot-frame ``y <= 0``) and -1 for the left (``y >= 0``);
        ``inf`` where nothing lies within ``max_m``. This is the true distance to the followed contour.
        """
        ...

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the geometry, metres."""
        ...

    def is_free(self, points_xy: np.ndarray, radius_m: float) -> np.ndarray:
        """Boolean ``(n,)``: a disc of ``radius_m`` at each point is clear of all geometry."""
        ...
