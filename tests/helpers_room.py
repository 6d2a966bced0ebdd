"""A synthetic room for the mapping tests: exact laser ranges from known poses against axis-aligned boxes.

The room is the inside of ``ROOM`` with a square pillar ``PILLAR`` (x0, y0, x1, y1 in m). Every wall lies in the
middle of a 0.05 m cell (the maps' origin is a multiple of the resolution), so that each wall has one cell row.
"""

from __future__ import annotations

import numpy as np

ROOM = (0.025, 0.025, 6.025, 4.025)
PILLAR = (2.525, 1.525, 3.025, 2.025)
#: Scan poses [x, y, theta] inside the room, around the pillar, facing all ways.
POSES = np.array(
    [[x, y, th] for x in (0.8, 1.9, 4.2, 5.3) for y in (0.7, 2.0, 3.3) for th in (0.3,)]
    + [[1.5, 1.0, 2.0], [4.5, 3.0, -1.0], [2.8, 0.7, 1.6], [2.8, 3.3, -1.5]]
)


def _box_exit(px: np.ndarray, py: np.ndarray, c: np.ndarray, s: np.ndarray, box: tuple[float, ...]) -> np.ndarray:
    """Distance from points inside ``box`` to its boundary along (c, s)."""
    x0, y0, x1, y1 = box
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (x1 - px) / c, np.where(c < 0, (x0 - px) / c, np.inf))
        ty = np.where(s > 0, (y1 - py) / s, np.where(s < 0, (y0 - py) / s, np.inf))
    return np.minimum(tx, ty)


def _box_entry(px: np.ndarray, py: np.ndarray, c: np.ndarray, s: np.ndarray, box: tuple[float, ...]) -> np.ndarray:
    """Distance from points outside ``box`` to where the ray enters it (inf if it misses)."""
    x0, y0, x1, y1 = box
    with np.errstate(divide="ignore", invalid="ignore"):
        ax, bx = (x0 - px) / c, (x1 - px) / c
        ay, by = (y0 - py) / s, (y1 - py) / s
    t_in = np.maximum(np.minimum(ax, bx), np.minimum(ay, by))
    t_out = np.minimum(np.maximum(ax, bx), np.maximum(ay, by))
    return np.where((t_out >= t_in) & (t_in > 0), t_in, np.inf)


def room_ranges(pose: np.ndarray, angles_rad: np.ndarray, thickness_m: float = 0.0) -> np.ndarray:
    """Exact ranges (m) from ``pose`` [x, y, theta] along the laser-frame ``angles_rad`` in the room, its walls
    grown by ``thickness_m / 2`` on each side."""
    a = pose[2] + np.asarray(angles_rad, dtype=float)
    c, s = np.cos(a), np.sin(a)
    px, py = np.full_like(a, pose[0]), np.full_like(a, pose[1])
    h = thickness_m / 2.0
    room = (ROOM[0] + h, ROOM[1] + h, ROOM[2] - h, ROOM[3] - h)
    pillar = (PILLAR[0] - h, PILLAR[1] - h, PILLAR[2] + h, PILLAR[3] + h)
    return np.minimum(_box_exit(px, py, c, s, room), _box_entry(px, py, c, s, pillar))


def wall_distance(points_xy: np.ndarray) -> np.ndarray:
    """Distance (m) from each point to the nearest wall (room boundary or pillar boundary)."""
    p = np.asarray(points_xy, dtype=float)
    x, y = p[..., 0], p[..., 1]

    def rect_boundary(box: tuple[float, ...]) -> np.ndarray:
        x0, y0, x1, y1 = box
        dx = np.maximum(np.maximum(x0 - x, x - x1), 0.0)
        dy = np.maximum(np.maximum(y0 - y, y - y1), 0.0)
        outside = np.hypot(dx, dy)
        inside = np.minimum(np.minimum(x - x0, x1 - x), np.minimum(y - y0, y1 - y))
        return np.where(outside > 0, outside, inside)

    return np.minimum(rect_boundary(ROOM), rect_boundary(PILLAR))
