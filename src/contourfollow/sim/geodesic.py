"""Shortest paths through a world's free space for a disc robot, on a lattice (an occupancy grid's cells, or a
regular lattice over a segment world): the truth that navigation results are measured against, and the goals that
``--goal auto`` draws. Uses scipy's Dijkstra on a 16-neighbour lattice (straight, diagonal and knight's moves;
lengths within 3 % of the Euclidean ones in open space)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from contourfollow.errors import InputError

# half of the 16 moves (drow, dcol) (the graph has both directions), each with the cells it passes through
_MOVES: dict[tuple[int, int], tuple[tuple[int, int], ...]] = {
    (0, 1): (),
    (1, 0): (),
    (1, 1): (),
    (1, -1): (),
    (1, 2): ((0, 1), (1, 1)),
    (2, 1): ((1, 0), (1, 1)),
    (2, -1): ((1, 0), (1, -1)),
    (1, -2): ((0, -1), (1, -1)),
}


def _scipy() -> Any:
    try:
        from scipy.sparse import csgraph, csr_matrix
    except ImportError:  # pragma: no cover - the sim extra brings scipy
        raise InputError("shortest paths need 'scipy'; install the extra: pip install 'contourfollow[sim]'") from None
    return csgraph, csr_matrix


@dataclass(frozen=True, eq=False)
class FreeSpace:
    """A lattice over a world: ``points`` (rows, cols, 2) in metres, spacing ``step_m``, the clearance of each
    point ``clearance_m`` (distance to the nearest geometry)."""

    points: np.ndarray
    step_m: float
    clearance_m: np.ndarray

    @classmethod
    def of(cls, env: Any, lattice_m: float | None = None, pad_m: float = 1.0) -> FreeSpace:
        """The lattice of ``env``: its cell centres for a grid, ``lattice_m`` (default 0.05 m) over its bounds
        padded by ``pad_m`` otherwise."""
        if hasattr(env, "cell_centres") and hasattr(env, "resolution_m") and lattice_m is None:
            pts, step = env.cell_centres(), float(env.resolution_m)
        else:
            step = 0.05 if lattice_m is None else float(lattice_m)
            xmin, ymin, xmax, ymax = env.bounds()
            xmin, ymin, xmax, ymax = xmin - pad_m, ymin - pad_m, xmax + pad_m, ymax + pad_m
            gx, gy = np.meshgrid(np.arange(xmin + step / 2, xmax, step), np.arange(ymin + step / 2, ymax, step))
            pts = np.stack([gx, gy], axis=-1)
        clear = np.asarray(env.clearance(pts.reshape(-1, 2)), dtype=float).reshape(pts.shape[:2])
        return cls(pts, step, clear)

    def index_of(self, xy: tuple[float, float]) -> tuple[int, int]:
        """The lattice point nearest to ``xy``."""
        flat = self.points.reshape(-1, 2)
        k = int(np.argmin(np.hypot(flat[:, 0] - xy[0], flat[:, 1] - xy[1])))
        return divmod(k, self.points.shape[1])

    def distances_m(self, source_xy: tuple[float, float], min_clearance_m: float) -> np.ndarray:
        """Path length (m) from ``source_xy`` to every lattice point through points of clearance >=
        ``min_clearance_m`` (inf where no such path exists; the source's own clearance is not checked).

        Examples
        --------
        >>> from contourfollow.sim.world import Segment, build_world
        >>> fs = FreeSpace.of(build_world([Segment((0.0, -3.0), (0.0, 3.0))]), lattice_m=0.1)
        >>> d = fs.distances_m((-1.0, 0.0), 0.3)
        >>> round(float(d[fs.index_of((1.0, 0.0))]), 1)  # round the wall end at (0, 3): about 7.0 m exactly
        7.3
        """
        csgraph, csr_matrix = _scipy()
        rows, cols = self.clearance_m.shape
        ok = self.clearance_m >= min_clearance_m
        s = self.index_of(source_xy)
        ok = ok.copy()
        ok[s] = True
        ids = np.arange(rows * cols).reshape(rows, cols)
        src, dst, w = [], [], []
        for dr, dc in _MOVES:
            length = self.step_m * math.hypot(dr, dc)
            r0, r1 = max(0, -dr), rows - max(0, dr)
            c0, c1 = max(0, -dc), cols - max(0, dc)
            a = ok[r0:r1, c0:c1] & ok[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
            for hr, hc in _MOVES[(dr, dc)]:
                a &= ok[r0 + hr : r1 + hr, c0 + hc : c1 + hc]
            i = ids[r0:r1, c0:c1][a]
            j = ids[r0 + dr : r1 + dr, c0 + dc : c1 + dc][a]
            src += [i, j]
            dst += [j, i]
            w += [np.full(i.size, length)] * 2
        n = rows * cols
        graph = csr_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))), shape=(n, n))
        d = csgraph.dijkstra(graph, directed=True, indices=int(ids[s]))
        return np.asarray(d, dtype=float).reshape(rows, cols)


def shortest_path_m(env: Any, start_xy: tuple[float, float], goal_xy: tuple[float, float], radius_m: float) -> float:
    """Length of the shortest path of a disc of ``radius_m`` from ``start_xy`` to ``goal_xy`` (inf: none)."""
    fs = FreeSpace.of(env)
    d = fs.distances_m(start_xy, radius_m)
    return float(d[fs.index_of(goal_xy)])


def draw_goal(
    env: Any,
    start_xy: tuple[float, float],
    rng: np.random.Generator,
    *,
    min_path_m: float,
    corridor_clearance_m: float,
    goal_clearance_m: float,
) -> tuple[float, float]:
    """A goal drawn with ``rng`` among the lattice points at least ``goal_clearance_m`` from every obstacle and at
    least ``min_path_m`` of path from ``start_xy`` through space of clearance >= ``corridor_clearance_m`` (the
    part of the world a robot keeping that distance reaches).

    Raises
    ------
    InputError
        When no lattice point qualifies.
    """
    fs = FreeSpace.of(env)
    d = fs.distances_m(start_xy, corridor_clearance_m)
    ok = np.isfinite(d) & (d >= min_path_m) & (fs.clearance_m >= goal_clearance_m)
    candidates = np.flatnonzero(ok.ravel())
    if candidates.size == 0:
        raise InputError(
            f"no goal at least {min_path_m:g} m of path from the start ({start_xy[0]:.2f}, {start_xy[1]:.2f}) "
            f"with {goal_clearance_m:g} m clearance"
        )
    k = int(rng.choice(candidates))
    x, y = fs.points.reshape(-1, 2)[k]
    return float(x), float(y)
