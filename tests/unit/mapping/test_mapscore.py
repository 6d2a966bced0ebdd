"""The map of a run against the truth (contourfollow.evaluation.mapscore): a hand-made grid pair, the lattice, the
rasterised geometric world."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.evaluation.mapscore import TrueMap, map_of_run, odom_drift_m, score_map, true_map
from contourfollow.io.mapping import FREE, OCCUPIED, GridMap, MappingParams, map_from_scans
from contourfollow.sim.grid import OccupancyGrid
from contourfollow.sim.world import world_from_dict
from contourfollow.types import Pose2D, Scan

RES = 0.1


def grid_map(labels: np.ndarray, origin_xy: tuple[float, float]) -> GridMap:
    zeros = np.zeros(labels.shape, dtype=np.int64)
    return GridMap(zeros, zeros, labels, RES, origin_xy, 1, 0)


def hand_made() -> tuple[GridMap, TrueMap, np.ndarray]:
    """Truth (20 x 20 cells at the origin): a thin wall in row 5 and a wall three cells thick in rows 11-13, both
    over columns 2-17; the path runs along row 8. The map (25 x 25 cells, origin three cells left and two below)
    has the thin wall with column 9 and its neighbours missing, the thick wall's near face one row low (row 10),
    a cell beside the thin wall (row 6) and one false wall on the path (row 8)."""
    truth = np.zeros((20, 20), dtype=bool)
    truth[5, 2:18] = True
    truth[11:14, 2:18] = True
    labels = np.full((25, 25), FREE, dtype=np.uint8)
    dr, dc = 2, 3  # truth cell (r, c) is map cell (r + 2, c + 3)
    for c in range(2, 18):
        if c not in (8, 9, 10):
            labels[5 + dr, c + dc] = OCCUPIED
        labels[10 + dr, c + dc] = OCCUPIED
    labels[6 + dr, 3 + dc] = OCCUPIED
    labels[8 + dr, 15 + dc] = OCCUPIED
    path = np.column_stack([np.linspace(0.25, 1.75, 31), np.full(31, 0.85)])
    return grid_map(labels, (-0.3, -0.2)), TrueMap(truth, RES, (0.0, 0.0), False), path


def test_score_of_a_hand_made_pair() -> None:
    mapped, truth, path = hand_made()
    s = score_map(mapped, truth, path, band_m=0.35)
    # followed: the thin wall (16 cells, 3 from the path) and the thick wall's near face (16); its far face and
    # its ends' inner cells are more than 0.35 m away, its middle row is no surface
    assert s.followed_wall_cells == 32
    assert s.walls_within_cell == pytest.approx(31 / 32)  # only column 9 has no mapped cell within one
    assert s.occupied_cells == 13 + 16 + 2
    assert s.false_walls == 1 and s.false_wall_share == pytest.approx(1 / 31)
    assert s.to_metrics() == {
        "map_resolution_m": RES,
        "map_band_m": 0.35,
        "map_followed_wall_cells": 32,
        "map_walls_within_cell": round(31 / 32, 4),
        "map_occupied_cells": 31,
        "map_false_walls": 1,
        "map_false_wall_share": round(1 / 31, 4),
    }
    wide = score_map(mapped, truth, path, band_m=0.55)  # the far face (5 cells away) is now followed, never mapped
    assert wide.followed_wall_cells == 32 + 16 + 2 and wide.walls_within_cell == pytest.approx(31 / 50)


def test_the_outside_of_a_map_is_a_wall() -> None:
    truth = TrueMap(np.zeros((10, 10), dtype=bool), RES, (0.0, 0.0), True)
    labels = np.full((10, 10), FREE, dtype=np.uint8)
    path = np.array([[0.05, 0.05], [0.95, 0.05]])  # along the bottom edge: the outside row below it is followed,
    # and two outside cells of each side
    s = score_map(grid_map(labels, (0.0, 0.0)), truth, path, band_m=0.15)
    assert s.followed_wall_cells == 10 + 2 * 2 and s.walls_within_cell == 0.0
    assert s.occupied_cells == 0 and s.false_walls == 0 and s.false_wall_share is None


def test_score_needs_one_lattice() -> None:
    mapped, truth, path = hand_made()
    shifted = grid_map(mapped.labels, (-0.27, -0.2))
    with pytest.raises(InputError, match="one lattice"):
        score_map(shifted, truth, path, 0.35)
    with pytest.raises(InputError, match="cell sides differ"):
        score_map(mapped, TrueMap(truth.occupied, 0.05, (0.0, 0.0), False), path, 0.35)
    with pytest.raises(InputError, match="band_m"):
        score_map(mapped, truth, path, math.nan)


def test_map_from_scans_on_a_given_lattice() -> None:
    scan = Scan(np.full(8, 1.0), -math.pi, math.pi / 4, 0.0, 5.0, 0.0)
    poses = np.array([[0.0, 0.0, 0.0]])
    plain = map_from_scans([scan], poses, params=MappingParams(resolution_m=RES))
    laid = map_from_scans([scan], poses, params=MappingParams(resolution_m=RES), lattice_xy=(10.03, -7.06))
    assert np.allclose(np.asarray(plain.origin_xy) / RES, np.round(np.asarray(plain.origin_xy) / RES))
    off = (np.asarray(laid.origin_xy) - np.array([10.03, -7.06])) / RES
    assert np.allclose(off, np.round(off), atol=1e-6)
    assert laid.counts()["occupied"] > 0


def test_map_of_run_takes_a_grid_worlds_cells() -> None:
    occupied = np.zeros((40, 40), dtype=bool)
    occupied[[0, -1], :] = True
    occupied[:, [0, -1]] = True
    env = OccupancyGrid(occupied, RES, (0.03, -0.02))
    n = 360
    inc = 2 * math.pi / n
    pose = np.array([2.03, 1.98, 0.0])
    ranges = env.cast(pose[None, :2], (-math.pi + inc * np.arange(n))[None, :], 10.0)[0]
    grid = map_of_run([Scan(ranges, -math.pi, inc, 0.0, 10.0, 0.0)], pose[None, :], Pose2D(0, 0, 0), env)
    assert grid.resolution_m == RES
    truth = true_map(env, grid)
    assert truth.outside_occupied and truth.occupied is not None and truth.occupied.shape == (40, 40)
    s = score_map(grid, truth, pose[None, :2], band_m=3.0)
    assert s.walls_within_cell == 1.0 and s.false_walls == 0


def test_true_map_of_a_segment_world() -> None:
    env = world_from_dict({"obstacles": [{"type": "segment", "points": [[-2.0, 0.02], [2.0, 0.02]]}]})
    like = grid_map(np.full((20, 20), FREE, dtype=np.uint8), (-1.0, -1.0))
    truth = true_map(env, like)
    assert not truth.outside_occupied
    rows = np.flatnonzero(truth.occupied.any(axis=1))
    assert rows.tolist() == [10] and truth.occupied[10].all()  # the cells the wall crosses (y in [0, 0.1))
    on_line = world_from_dict({"obstacles": [{"type": "segment", "points": [[-2.0, 0.0], [2.0, 0.0]]}]})
    rows = np.flatnonzero(true_map(on_line, like).occupied.any(axis=1))
    assert rows.tolist() == [9, 10]  # along the line between two rows: both


def test_odom_drift() -> None:
    true = np.zeros((3, 3))
    odom = np.array([[0.0, 0.0, 0.0], [0.3, 0.4, 1.0], [0.0, 0.1, 0.0]])
    assert odom_drift_m(odom, true) == {"max": 0.5, "final": 0.1}
    assert odom_drift_m(np.zeros((0, 3)), np.zeros((0, 3))) == {"max": None, "final": None}
