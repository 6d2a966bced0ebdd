"""Scans per second of the ray casters, side by side with straightforward references.

Segment worlds: a 20 m x 20 m room (4 walls) with random segments inside, 50, 200 or 1000 in all; the project's
caster (numba, uniform-grid index) against numpy all-rays-against-all-segments
(:func:`~contourfollow.sim.raycast.cast_reference`) and a shapely intersection of each beam with the world.
Grids: the Willow map; the project's caster (numba distance-transform marching with an exact DDA finish) against
the numpy DDA cell walk. Every reference is checked against the project's caster on the same rays.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from contourfollow.evaluation.bench.timing import measure, numba_threads
from contourfollow.sim import raycast
from contourfollow.sim.grid import OccupancyGrid, load_map, shipped_map
from contourfollow.sim.world import SegmentWorld, rectangle

RANGE_MAX_M = 8.0
ROOM_M = 20.0


def segment_world(n_segments: int, rng: np.random.Generator) -> SegmentWorld:
    """A square room of ``ROOM_M`` with ``n_segments - 4`` random segments (0.3-1.5 m long) inside."""
    room = rectangle((ROOM_M / 2, ROOM_M / 2), (ROOM_M, ROOM_M)).to_segments()
    k = max(0, n_segments - room.shape[0])
    centre = rng.uniform(1.0, ROOM_M - 1.0, (k, 2))
    half = 0.5 * rng.uniform(0.3, 1.5, k)
    ang = rng.uniform(0.0, np.pi, k)
    d = np.column_stack((np.cos(ang), np.sin(ang))) * half[:, None]
    inner = np.hstack((centre - d, centre + d))
    return SegmentWorld(np.vstack((room, inner)), name=f"segments-{n_segments}")


def free_origins(env: Any, rng: np.random.Generator, n: int, clearance_m: float = 0.3) -> np.ndarray:
    """``n`` random points with at least ``clearance_m`` to all geometry (inside the room or the map)."""
    if isinstance(env, OccupancyGrid):
        centres = env.cell_centres().reshape(-1, 2)
        pool = centres[env.clearance(centres) > clearance_m]
        return pool[rng.integers(0, len(pool), n)] + rng.uniform(-0.04, 0.04, (n, 2))
    out = np.zeros((0, 2))
    while out.shape[0] < n:
        p = rng.uniform(0.0, ROOM_M, (4 * n, 2))
        out = np.vstack((out, p[env.clearance(p) > clearance_m]))
    return out[:n]


def scan_angles(rng: np.random.Generator, n: int, beams: int = 181, fov_rad: float = np.pi) -> np.ndarray:
    """World angles ``(n, beams)`` of scans with random headings, ``beams`` spread evenly over ``fov_rad``."""
    return rng.uniform(-np.pi, np.pi, (n, 1)) + np.linspace(-fov_rad / 2, fov_rad / 2, beams)[None, :]


def cast_shapely(segments: np.ndarray, origins: np.ndarray, angles: np.ndarray, range_max_m: float) -> np.ndarray:
    """Reference ranges by shapely: every beam a line of ``range_max_m``, intersected with the whole world."""
    import shapely

    world = shapely.multilinestrings(segments.reshape(-1, 2, 2))
    n, k = angles.shape
    o = np.repeat(origins, k, axis=0)
    a = angles.ravel()
    ends = o + range_max_m * np.column_stack((np.cos(a), np.sin(a)))
    beams = shapely.linestrings(np.stack((o, ends), axis=1))
    pts, idx = shapely.get_coordinates(shapely.intersection(beams, world), return_index=True)
    out = np.full(n * k, np.inf)
    np.minimum.at(out, idx, np.hypot(pts[:, 0] - o[idx, 0], pts[:, 1] - o[idx, 1]))
    out[out > range_max_m] = np.inf
    return out.reshape(n, k)


def have_shapely() -> bool:
    try:
        import shapely  # noqa: F401
    except ImportError:
        return False
    return True


def _max_diff(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| over rays both hit; inf when they disagree on which rays hit."""
    if not np.array_equal(np.isfinite(a), np.isfinite(b)):
        return float("inf")
    both = np.isfinite(a)
    return float(np.max(np.abs(a[both] - b[both]), initial=0.0))


def _row(world: str, caster: str, threads: int, rate: Any, beams: int, diff: float | None, **extra: Any) -> dict:
    return {
        "world": world,
        "caster": caster,
        "threads": threads,
        "beams": beams,
        "scans_per_s": rate.median,
        "rate": rate.as_dict(),
        "max_diff_vs_project_m": diff,
        **extra,
    }


def caster_rows(
    sizes: dict[str, Any], repeats: int, min_time_s: float, two_threads: bool, seed: int = 0, progress: Any = None
) -> list[dict]:
    """scans/s of the project's casters and the references on segment worlds and the Willow grid."""
    rng = np.random.default_rng(seed)
    rows: list[dict] = []
    worlds: list[tuple[str, Any]] = [(f"segments-{n}", segment_world(n, rng)) for n in sizes["segments"]]
    worlds.append(("willow", load_map(shipped_map("willow"))))
    for name, env in worlds:
        o = free_origins(env, rng, sizes["scans"])
        a = scan_angles(rng, sizes["scans"])
        fast = env.cast(o, a, RANGE_MAX_M)
        extra = {"n_segments": env.n_segments} if isinstance(env, SegmentWorld) else {"cells": int(np.prod(env.shape))}
        rows.append(
            _row(
                name,
                "contourfollow (numba)",
                1,
                measure(lambda: env.cast(o, a, RANGE_MAX_M), len(o), repeats=repeats, min_time_s=min_time_s),
                a.shape[1],
                0.0,
                **extra,
            )
        )
        if two_threads:
            with numba_threads(2) as used:
                r = measure(
                    lambda: env.cast(o, a, RANGE_MAX_M, parallel=True), len(o), repeats=repeats, min_time_s=min_time_s
                )
            rows.append(_row(name, "contourfollow (numba)", used, r, a.shape[1], 0.0, **extra))
        m = sizes["reference_scans"]
        if isinstance(env, SegmentWorld):
            segs = env.segments
            ref = raycast.cast_reference(segs, o[:m], a[:m], RANGE_MAX_M)
            rows.append(
                _row(
                    name,
                    "numpy all rays x all segments",
                    1,
                    measure(
                        lambda: raycast.cast_reference(segs, o[:m], a[:m], RANGE_MAX_M),
                        m,
                        repeats=repeats,
                        min_time_s=min_time_s,
                    ),
                    a.shape[1],
                    _max_diff(ref, fast[:m]),
                    **extra,
                )
            )
            if have_shapely():
                ref = cast_shapely(segs, o[:m], a[:m], RANGE_MAX_M)
                rows.append(
                    _row(
                        name,
                        "shapely intersection",
                        1,
                        measure(
                            lambda: cast_shapely(segs, o[:m], a[:m], RANGE_MAX_M),
                            m,
                            repeats=repeats,
                            min_time_s=min_time_s,
                        ),
                        a.shape[1],
                        _max_diff(ref, fast[:m]),
                        **extra,
                    )
                )
            else:
                rows.append(
                    {
                        "world": name,
                        "caster": "shapely intersection",
                        "absent": "shapely is not installed: pip install 'contourfollow[bench]'",
                        **extra,
                    }
                )
        else:
            ref = env.cast(o[:m], a[:m], RANGE_MAX_M, exact=True)
            rows.append(
                _row(
                    name,
                    "numpy DDA cell walk",
                    1,
                    measure(
                        lambda: env.cast(o[:m], a[:m], RANGE_MAX_M, exact=True),
                        m,
                        repeats=repeats,
                        min_time_s=min_time_s,
                    ),
                    a.shape[1],
                    _max_diff(ref, fast[:m]),
                    **extra,
                )
            )
        if progress is not None:
            progress(name)
    return rows


def beam_scaling(beams: list[int], scans: int, repeats: int, min_time_s: float, seed: int = 1) -> list[dict]:
    """scans/s of the project's grid caster on Willow for several beam counts (180 degree field of view)."""
    rng = np.random.default_rng(seed)
    grid = load_map(shipped_map("willow"))
    o = free_origins(grid, rng, scans)
    out = []
    for k in beams:
        a = scan_angles(rng, scans, k)
        r = measure(lambda: grid.cast(o, a, RANGE_MAX_M), scans, repeats=repeats, min_time_s=min_time_s)
        out.append({"beams": k, "scans_per_s": r.median, "beams_per_s": r.median * k})
    return out


def map_scaling(factors: list[int], scans: int, repeats: int, min_time_s: float, seed: int = 2) -> list[dict]:
    """The Willow map upsampled by each factor (same building, finer cells): build time of the distance
    transforms and scans/s of the project's caster."""
    rng = np.random.default_rng(seed)
    base = load_map(shipped_map("willow"))
    o = free_origins(base, rng, scans)
    a = scan_angles(rng, scans)
    out = []
    for f in factors:
        occ = np.repeat(np.repeat(base.occupied, f, axis=0), f, axis=1)
        t0 = time.perf_counter()
        grid = OccupancyGrid(occ, base.resolution_m / f, base.origin_xy)
        build = time.perf_counter() - t0
        r = measure(lambda: grid.cast(o, a, RANGE_MAX_M), scans, repeats=repeats, min_time_s=min_time_s)
        out.append(
            {
                "map": f"willow x{f}",
                "resolution_m": grid.resolution_m,
                "cells": int(occ.size),
                "build_s": build,
                "scans_per_s": r.median,
            }
        )
    return out
