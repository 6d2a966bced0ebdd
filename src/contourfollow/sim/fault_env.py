"""Environments changed by faults: a world with a moving disc in it, and the laser's view of a world with glass.

* :class:`WithDisc` wraps any :class:`~contourfollow.sim.environment.Environment` and adds a disc (the moving
  obstacle at one instant) to every query: casts, clearance, side distance, ``is_free`` (with the disc geometry
  of the simulator's loop, :mod:`contourfollow.sim._kstep`).
* :func:`glass_panes` picks glass panes; :func:`sensor_world` is the world the laser sees (glass segments removed),
  while collisions and clearance keep using the whole world.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from contourfollow.errors import InputError
from contourfollow.sim.environment import Environment


class WithDisc:
    """``env`` plus a disc of ``radius_m`` at ``centre_xy``: implements the Environment protocol."""

    def __init__(self, env: Environment, centre_xy: tuple[float, float], radius_m: float) -> None:
        self.env = env
        self.cx, self.cy = float(centre_xy[0]), float(centre_xy[1])
        self.radius_m = float(radius_m)
        self._disc = (1.0, self.cx, self.cy, self.radius_m)  # the compiled functions' disc

    def _kernels(self) -> Any:
        from contourfollow.sim.robot import _kernels

        return _kernels()

    def cast(self, origins_xy: np.ndarray, angles_rad: np.ndarray, range_max_m: float, **kw: object) -> np.ndarray:
        """The nearer of the world's hit and the disc's (``inf`` when neither is within ``range_max_m``)."""
        base = np.array(self.env.cast(origins_xy, angles_rad, range_max_m, **kw), dtype=float)
        o = np.ascontiguousarray(np.asarray(origins_xy, dtype=float).reshape(-1, 2))
        a = np.ascontiguousarray(np.broadcast_to(np.asarray(angles_rad, dtype=float), base.shape))
        self._kernels().disc_cast_rows(self._disc, o, a, float(range_max_m), base)
        return base

    def _disc_gap(self, p: np.ndarray) -> np.ndarray:
        return np.maximum(np.hypot(p[:, 0] - self.cx, p[:, 1] - self.cy) - self.radius_m, 0.0)

    def clearance(self, points_xy: np.ndarray) -> np.ndarray:
        """Distance to the nearest of the world and the disc (0 inside the disc)."""
        p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        return np.minimum(np.asarray(self.env.clearance(p), dtype=float), self._disc_gap(p))

    def side_distance(self, pose_xyt: np.ndarray, side_sign: np.ndarray, max_m: float) -> np.ndarray:
        """The world's side distance, or the nearest point of the disc in the same half-plane if that is nearer."""
        pose = np.ascontiguousarray(np.asarray(pose_xyt, dtype=float).reshape(-1, 3))
        base = np.array(self.env.side_distance(pose, side_sign, max_m), dtype=float).reshape(-1)
        sgn = np.ascontiguousarray(np.broadcast_to(np.asarray(side_sign, dtype=float), (pose.shape[0],)))
        self._kernels().disc_side_rows(self._disc, pose, sgn, float(max_m), base)
        return base

    def bounds(self) -> tuple[float, float, float, float]:
        """The world's bounds grown to hold the disc."""
        x0, y0, x1, y1 = self.env.bounds()
        r = self.radius_m
        return (min(x0, self.cx - r), min(y0, self.cy - r), max(x1, self.cx + r), max(y1, self.cy + r))

    def is_free(self, points_xy: np.ndarray, radius_m: float) -> np.ndarray:
        """Free in the world and clear of the disc."""
        p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        return np.asarray(self.env.is_free(p, radius_m), bool) & (self._disc_gap(p) >= radius_m)


def disc_centre(
    path: tuple[tuple[float, float], tuple[float, float]], speed_mps: float, t_s: float
) -> tuple[float, float]:
    """Where a disc going back and forth on ``path`` at ``speed_mps`` from its first end at t = 0 is at ``t_s``."""
    from contourfollow.sim import _kfaults as K

    fp = np.zeros(K.N_FP)
    (fp[K.F_DISC_X0], fp[K.F_DISC_Y0]), (fp[K.F_DISC_X1], fp[K.F_DISC_Y1]) = path
    fp[K.F_DISC_ON], fp[K.F_DISC_V] = 1.0, speed_mps
    _, cx, cy, _ = K.disc_at(fp, float(t_s))
    return (float(cx), float(cy))


def glass_panes(
    segments: np.ndarray, fraction: float, pane_m: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cut ``segments (n, 4)`` into panes no longer than ``pane_m``; each pane is glass with probability ``fraction``.

    Returns the panes ``(m, 4)``, their glass flags ``(m,)`` (one uniform draw per pane, in segment order) and the
    index of the segment each pane was cut from ``(m,)``.
    """
    segs = np.asarray(segments, dtype=float).reshape(-1, 4)
    length = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    parts = np.maximum(1, np.ceil(length / pane_m - 1e-9)).astype(np.int64)
    own = np.repeat(np.arange(segs.shape[0]), parts)
    k = np.arange(own.size) - np.repeat(np.cumsum(parts) - parts, parts)
    u0, u1 = k / parts[own], (k + 1) / parts[own]
    a, e = segs[own, :2], segs[own, 2:] - segs[own, :2]
    panes = np.column_stack((a + u0[:, None] * e, a + u1[:, None] * e))
    glass = np.less(rng.random(panes.shape[0]), fraction)
    return panes, glass, own


def sensor_world(env: Environment, glass: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> Environment:
    """The world as the laser sees it: without its glass segments (the world's own ``glass`` flags) and, when
    ``glass = (panes, flags, owner)`` (from :func:`glass_panes`) is given, cut into those panes without the glass ones.

    Anything glass needs a segment world. Collisions and clearance keep using ``env`` itself.
    """
    from contourfollow.sim.world import SegmentWorld

    own_flags = getattr(env, "glass", None)
    has_own = own_flags is not None and bool(np.any(own_flags))
    if glass is None and not has_own:
        return env
    if not isinstance(env, SegmentWorld):
        raise InputError(f"glass needs a segment world; got a {type(env).__name__}")
    if glass is None:
        panes, flags, owner = env.segments, np.zeros(env.n_segments, bool), np.arange(env.n_segments)
    else:
        panes, flags, owner = glass
    if has_own:
        flags = flags | np.asarray(own_flags, bool)[owner]
    return SegmentWorld(np.asarray(panes)[~flags], name=f"{env.name} (laser view)")
