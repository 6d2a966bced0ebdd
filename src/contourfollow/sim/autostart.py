"""Start poses: a reproducible automatic start beside a wall, and a check of explicit starts.

Works with any :class:`~contourfollow.sim.environment.Environment` through ``clearance``, ``is_free``,
``side_distance`` and ``bounds``: the clearance is sampled on a lattice (the cell centres of an occupancy grid, a
regular lattice over the padded bounds otherwise), the free space eroded by the robot radius plus a margin is split
into 4-connected components, and the start is drawn from the largest enclosed one — the building's interior rather
than a free speck behind a wall, a ray of free space through a doorway into unknown space, or the outside of a
segment world's outer wall. Within it, the start lies in the largest component of the points at least d_des
(less the tolerance) from every obstacle: a robot following at d_des can reach every wall of that region, while a
closet whose only way out is narrower than 2 d_des keeps it inside.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.sim import _gridjit
from contourfollow.types import Pose2D, Side

_MAX_LATTICE_POINTS = 1_000_000


def check_start(env: Any, pose: Pose2D, robot_radius_m: float) -> None:
    """Raise :class:`InputError` when a disc of ``robot_radius_m`` at ``pose`` is not clear of every obstacle.

    Examples
    --------
    >>> check_start(grid, Pose2D(1.0, 2.0, 0.0), 0.25)  # doctest: +SKIP
    """
    if not pose.is_finite():
        raise InputError(f"start pose must be finite; got {pose}")
    if not bool(np.asarray(env.is_free(np.array([[pose.x_m, pose.y_m]]), float(robot_radius_m)))[0]):
        raise InputError(
            f"start pose ({pose.x_m:.3f}, {pose.y_m:.3f}) is inside an obstacle or closer than "
            f"{robot_radius_m} m to one"
        )


def auto_start(
    env: Any,
    rng: np.random.Generator,
    d_des_m: float,
    side: str | Side = "right",
    robot_radius_m: float = 0.25,
    *,
    tolerance_m: float | None = None,
    margin_m: float = 0.05,
    lattice_m: float | None = None,
    straight_m: float = 0.4,
    max_tries: int = 500,
) -> Pose2D:
    """Pick a start pose at about ``d_des_m`` from a wall, heading along it with the wall on ``side``.

    The first pose of :func:`auto_starts` with ``count=1``; see there for the parameters.
    """
    return auto_starts(
        env,
        rng,
        1,
        d_des_m,
        side,
        robot_radius_m,
        tolerance_m=tolerance_m,
        margin_m=margin_m,
        lattice_m=lattice_m,
        straight_m=straight_m,
        max_tries=max_tries,
    )[0]


def auto_starts(
    env: Any,
    rng: np.random.Generator,
    count: int,
    d_des_m: float,
    side: str | Side = "right",
    robot_radius_m: float = 0.25,
    *,
    tolerance_m: float | None = None,
    margin_m: float = 0.05,
    lattice_m: float | None = None,
    straight_m: float = 0.4,
    max_tries: int = 500,
) -> list[Pose2D]:
    """``count`` distinct start poses at about ``d_des_m`` from a wall, heading along it with the wall on ``side``.

    The free space is analysed once for all of them (a batch of robots needs this).

    Parameters
    ----------
    env : Environment
        An occupancy grid or a segment world.
    rng : numpy.random.Generator
        The only source of randomness: the same seed gives the same pose.
    d_des_m : float
        Desired distance from the robot centre to the wall; must be >= ``robot_radius_m + margin_m``.
    side : "right" or "left"
        Side on which the wall must lie.
    robot_radius_m : float
        Robot radius; the start keeps ``robot_radius_m + margin_m`` from every obstacle.
    tolerance_m : float, optional
        Allowed ``|clearance - d_des_m|``; default ``max(half a lattice step, 2 cm)``.
    margin_m : float
        Extra clearance beyond the radius.
    lattice_m : float, optional
        Sampling step for environments that are not grids (default about ``d_des_m / 5``, at most 5 cm).
    straight_m : float
        Poses whose wall stays at ``d_des_m`` (within twice the tolerance) ``straight_m`` ahead and behind are
        preferred; others are used only when no such pose exists.
    max_tries : int
        Candidates examined per pass (at least ``4 * count``).

    Returns
    -------
    list of Pose2D
        World-frame start poses, in the order drawn.

    Raises
    ------
    InputError
        When the request is impossible or the environment has no such pose.

    Examples
    --------
    >>> poses = auto_starts(grid, np.random.default_rng(1), 10, 0.5, "right")  # doctest: +SKIP
    """
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError(f"count of auto_starts must be an int >= 1; got {count!r}")
    side = side if isinstance(side, Side) else Side.parse(str(side))
    d_des = float(d_des_m)
    radius = float(robot_radius_m) + float(margin_m)
    if not (math.isfinite(d_des) and d_des >= radius):
        raise InputError(f"d_des_m of auto_start must be >= robot_radius_m + margin_m ({radius:.3f}); got {d_des_m}")
    points, step = _lattice(env, d_des, float(robot_radius_m), lattice_m)
    shape = points.shape[:2]
    flat = points.reshape(-1, 2)
    clear = np.asarray(env.clearance(flat), dtype=float)
    free = np.asarray(env.is_free(flat, radius), dtype=bool).reshape(shape)
    region = _largest_component(free)
    if not region.any():
        raise InputError(
            f"no free space for a robot of radius {robot_radius_m} m (+{margin_m} m margin) in {env!r:.80}"
        )
    tol = float(tolerance_m) if tolerance_m is not None else max(0.5 * step, 0.02)
    # the start must also lie in the largest region where the follower keeps d_des from everything: not in a
    # pocket it could only leave through a gap narrower than 2 d_des (checked on the drawn poses, so that the
    # starts of other seeds stay where they were)
    follow = _largest_component(region & (clear.reshape(shape) >= d_des - tol))
    follow = follow if follow.any() else region
    near = region.ravel() & (np.abs(clear - d_des) <= tol)
    candidates = np.flatnonzero(near)
    if candidates.size == 0:
        raise InputError(f"no free pose at {d_des} m +- {tol:.3f} m from a wall in the largest free region")
    order = rng.permutation(candidates)[: max(int(max_tries), 4 * int(count))]
    found: list[Pose2D] = []
    used: set[int] = set()
    for strict in (True, False):
        for index in order:
            if int(index) in used:
                continue
            pose = _refine(env, flat[index], d_des, side, radius, tol, step, straight_m if strict else 0.0)
            if pose is not None and _in_region(pose, points, follow):  # follow lies within region
                found.append(pose)
                used.add(int(index))
                if len(found) == count:
                    return found
    raise InputError(
        f"only {len(found)} of {count} poses at {d_des} m from a wall on the {side.value} passed the "
        f"checks ({order.size} candidates tried)"
    )


def _lattice(env: Any, d_des: float, robot_radius: float, lattice_m: float | None) -> tuple[np.ndarray, float]:
    """Sampling points ``(rows, cols, 2)`` and their spacing (m)."""
    if hasattr(env, "cell_centres") and hasattr(env, "resolution_m") and lattice_m is None:
        return env.cell_centres(), float(env.resolution_m)
    xmin, ymin, xmax, ymax = env.bounds()
    pad = d_des + robot_radius + 0.5
    xmin, ymin, xmax, ymax = xmin - pad, ymin - pad, xmax + pad, ymax + pad
    step = float(lattice_m) if lattice_m is not None else min(0.05, d_des / 5.0)
    step = max(step, math.sqrt((xmax - xmin) * (ymax - ymin) / _MAX_LATTICE_POINTS))
    xs = np.arange(xmin + step / 2, xmax, step)
    ys = np.arange(ymin + step / 2, ymax, step)
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx, gy], axis=-1), step


def _largest_component(mask: np.ndarray) -> np.ndarray:
    """The largest 4-connected component of ``mask``, preferring those that do not touch the lattice border.

    A component touching the border is the unbounded outside of a segment world; it is used only when there is
    no enclosed one (an object standing in open space). All False when the mask is empty.
    """
    labels, count = _gridjit.label_components(np.ascontiguousarray(mask, dtype=np.bool_))
    if count == 0:
        return np.zeros(mask.shape, dtype=bool)
    sizes = np.bincount(labels.ravel(), minlength=count + 1)
    sizes[0] = 0
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    enclosed = sizes.copy()
    enclosed[border] = 0
    return labels == int(np.argmax(enclosed if enclosed.any() else sizes))


def _refine(
    env: Any, p0: np.ndarray, d_des: float, side: Side, radius: float, tol: float, step: float, straight_m: float
) -> Pose2D | None:
    """Slide a candidate along the clearance gradient to ``d_des``; head along the wall; check; or ``None``."""
    p = np.asarray(p0, dtype=float).copy()
    h = max(step, 0.02)
    for _ in range(3):
        probe = p + np.array([[h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h], [0.0, 0.0]])
        c = np.asarray(env.clearance(probe), dtype=float)
        grad = np.array([c[0] - c[1], c[2] - c[3]]) / (2.0 * h)
        norm = float(np.hypot(*grad))
        if not 0.8 <= norm <= 1.2:  # a ridge, a corner or a speck: the wall direction is ill-defined
            return None
        normal = grad / norm  # points away from the wall
        p = p + (d_des - c[4]) * normal
    if side is Side.RIGHT:
        theta = math.atan2(-normal[0], normal[1])
    else:
        theta = math.atan2(normal[0], -normal[1])
    pose = Pose2D(float(p[0]), float(p[1]), theta)
    if abs(float(env.clearance(p[None, :])[0]) - d_des) > tol or not bool(env.is_free(p[None, :], radius)[0]):
        return None
    wall = float(env.side_distance(pose.as_array()[None, :], np.array([side.sign]), 2.0 * d_des + 1.0)[0])
    if abs(wall - d_des) > tol:
        return None
    if straight_m > 0.0:
        along = np.array([math.cos(theta), math.sin(theta)])
        ends = p[None, :] + np.array([[straight_m], [-straight_m]]) * along[None, :]
        if np.any(np.abs(np.asarray(env.clearance(ends)) - d_des) > 2.0 * tol):
            return None
        if not np.all(env.is_free(ends, radius)):
            return None
    return pose


def _in_region(pose: Pose2D, points: np.ndarray, region: np.ndarray) -> bool:
    """True when the lattice point nearest to the pose belongs to the chosen component."""
    flat = points.reshape(-1, 2)
    nearest = int(np.argmin(np.hypot(flat[:, 0] - pose.x_m, flat[:, 1] - pose.y_m)))
    return bool(region.ravel()[nearest])
