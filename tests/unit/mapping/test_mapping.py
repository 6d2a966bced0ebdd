"""Occupancy grids from scans at known poses (contourfollow.io.mapping): a synthetic room, the cell walk, the files."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from helpers_room import PILLAR, POSES, ROOM, room_ranges, wall_distance

from contourfollow.errors import InputError
from contourfollow.io.mapping import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    MappingParams,
    map_from_scans,
    map_pgm,
    map_yaml,
    ray_cells,
    ray_cells_reference,
)
from contourfollow.sim.grid import load_map
from contourfollow.types import Pose2D, Scan

RES = 0.05


def room_scans(n_beams: int = 360, range_max_m: float = 10.0) -> list[Scan]:
    inc = 2 * math.pi / n_beams
    angles = -math.pi + inc * np.arange(n_beams)
    return [Scan(room_ranges(p, angles), -math.pi, inc, 0.0, range_max_m, float(i)) for i, p in enumerate(POSES)]


@pytest.fixture(scope="module")
def room_map():
    return map_from_scans(room_scans(), POSES, params=MappingParams(resolution_m=RES))


def _wall_cells(grid) -> np.ndarray:
    """Mask of the cells the walls run through (walls lie mid-cell)."""
    h, w = grid.shape
    mask = np.zeros((h, w), dtype=bool)
    for x0, y0, x1, y1 in (ROOM, PILLAR):
        for t in np.linspace(0.0, 1.0, 4000):
            for x, y in (
                (x0 + t * (x1 - x0), y0),
                (x0 + t * (x1 - x0), y1),
                (x0, y0 + t * (y1 - y0)),
                (x1, y0 + t * (y1 - y0)),
            ):
                mask[int((y - grid.origin_xy[1]) // RES), int((x - grid.origin_xy[0]) // RES)] = True
    return mask


def _centres(grid) -> np.ndarray:
    h, w = grid.shape
    jj, ii = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    return np.stack([grid.origin_xy[0] + jj * RES, grid.origin_xy[1] + ii * RES], axis=-1)


def test_room_walls_are_occupied_where_they_are(room_map) -> None:
    walls = _wall_cells(room_map)
    occupied = room_map.labels == OCCUPIED
    assert walls.sum() > 400
    assert occupied[walls].mean() >= 0.95
    # no occupied cell is farther than one cell from a wall
    assert wall_distance(_centres(room_map)[occupied]).max() <= RES + 1e-9


def test_room_interior_is_free_and_the_outside_unknown(room_map) -> None:
    c = _centres(room_map)
    x, y = c[..., 0], c[..., 1]
    d = wall_distance(c)
    in_room = (x > ROOM[0]) & (x < ROOM[2]) & (y > ROOM[1]) & (y < ROOM[3])
    in_pillar = (x > PILLAR[0]) & (x < PILLAR[2]) & (y > PILLAR[1]) & (y < PILLAR[3])
    interior = in_room & ~in_pillar & (d > 1.5 * RES)
    assert interior.sum() > 8000
    assert (room_map.labels[interior] == FREE).mean() >= 0.99
    assert (room_map.labels[interior] == OCCUPIED).sum() == 0
    # nothing beyond the walls was seen: outside the room and inside the pillar stays unknown
    hidden = (~in_room | in_pillar) & (d > 1.5 * RES)
    assert (room_map.labels[hidden] == UNKNOWN).all()
    counts = room_map.counts()
    assert sum(counts.values()) == room_map.shape[0] * room_map.shape[1]
    assert room_map.scans_used == len(POSES) and room_map.scans_skipped == 0


def test_a_far_return_marks_free_space_up_to_the_range_only() -> None:
    inc = 2 * math.pi / 720
    beyond = Scan(np.full(720, 25.0), -math.pi, inc, 0.0, 30.0, 1.0)  # a return beyond max_range_m: free only
    m = map_from_scans([beyond], np.zeros((1, 3)), params=MappingParams(resolution_m=RES, max_range_m=3.0))
    c = _centres(m)
    r = np.hypot(c[..., 0], c[..., 1])
    assert m.counts()["occupied"] == 0
    assert (m.labels[r < 2.9] == FREE).mean() > 0.98
    assert (m.labels[r > 3.0 + 2 * RES] == UNKNOWN).all()


@pytest.mark.parametrize("no_return", [np.inf, 30.0])  # inf (REP-117) or the scan's range_max: no return
@pytest.mark.parametrize("no_return_m", [0.0, 1.0, 5.0])
def test_a_beam_without_return_clears_only_no_return_m(no_return: float, no_return_m: float) -> None:
    inc = 2 * math.pi / 720
    scan = Scan(np.full(720, no_return), -math.pi, inc, 0.0, 30.0, 0.0)
    params = MappingParams(resolution_m=RES, max_range_m=3.0, no_return_m=no_return_m)
    if no_return_m == 0.0:
        with pytest.raises(InputError, match="usable beam"):
            map_from_scans([scan], np.zeros((1, 3)), params=params)
        return
    m = map_from_scans([scan], np.zeros((1, 3)), params=params)
    r = np.hypot(*np.moveaxis(_centres(m), -1, 0))
    reach = min(no_return_m, 3.0)  # never beyond max_range_m
    assert m.counts()["occupied"] == 0
    assert (m.labels[r < reach - 0.1] == FREE).mean() > 0.98
    assert (m.labels[r > reach + 2 * RES] == UNKNOWN).all()


def test_a_passer_by_seen_once_is_outvoted_by_later_beams() -> None:
    wall = Scan(np.array([3.0]), 0.0, 0.1, 0.0, 10.0, 0.0)
    person = Scan(np.array([1.5]), 0.0, 0.1, 0.0, 10.0, 1.0)
    m = map_from_scans(
        [person] + [wall] * 9, np.tile([0.01, 0.01, 0.0], (10, 1)), params=MappingParams(resolution_m=RES)
    )
    row = int((0.01 - m.origin_xy[1]) // RES)
    col_person, col_wall = (int((x - m.origin_xy[0]) // RES) for x in (1.51, 3.01))
    assert m.hits[row, col_person] == 1 and m.misses[row, col_person] == 9
    assert m.labels[row, col_person] == FREE and m.labels[row, col_wall] == OCCUPIED


def test_scans_without_a_finite_pose_are_skipped_and_counted() -> None:
    scans = room_scans(90)
    poses = POSES.copy()
    poses[3] = np.nan
    m = map_from_scans(scans, poses, params=MappingParams(resolution_m=0.1))
    assert (m.scans_used, m.scans_skipped) == (len(POSES) - 1, 1)


def test_laser_mount_moves_the_beams() -> None:
    scan = Scan(np.array([1.0]), 0.0, 0.1, 0.0, 10.0, 0.0)
    m = map_from_scans(
        [scan],
        np.array([[0.0, 0.0, math.pi / 2]]),
        Pose2D(0.5, 0.0, 0.0),
        MappingParams(resolution_m=0.1, margin_m=0.0),
    )
    ((row, col),) = np.argwhere(m.labels == OCCUPIED)
    x, y = m.origin_xy[0] + (col + 0.5) * 0.1, m.origin_xy[1] + (row + 0.5) * 0.1
    assert (x, y) == pytest.approx((0.05, 1.55))  # laser at (0, 0.5) looking along +y, hit at y = 1.5


def test_cell_walk_matches_the_plain_reference() -> None:
    rng = np.random.default_rng(3)
    start = rng.uniform(-20, 20, (500, 2))
    end = np.vstack(
        [
            rng.uniform(-20, 20, (400, 2)),
            start[400:450] + np.column_stack([rng.uniform(-9, 9, 50), np.zeros(50)]),  # along x
            start[450:] + rng.uniform(-0.3, 0.3, (50, 2)),
        ]
    )  # short, within a cell or two
    ray, row, col = ray_cells(start, end)
    for i in range(start.shape[0]):
        got = list(zip(row[ray == i].tolist(), col[ray == i].tolist(), strict=True))
        assert got == ray_cells_reference(tuple(start[i]), tuple(end[i])), i
    _, row, col = ray_cells(np.array([[0.5, 0.5]]), np.array([[0.7, 0.6]]))
    assert (row.tolist(), col.tolist()) == ([0], [0])


def test_round_trip_through_the_map_loader(room_map, tmp_path: Path) -> None:
    (tmp_path / "room.pgm").write_bytes(map_pgm(room_map))
    (tmp_path / "room.yaml").write_text(map_yaml(room_map, "room.pgm"))
    grid = load_map(tmp_path / "room.yaml")
    assert grid.shape == room_map.shape and grid.resolution_m == RES
    assert grid.origin_xy == pytest.approx(room_map.origin_xy, abs=1e-12)
    assert np.array_equal(grid.occupied, room_map.labels != FREE)  # unknown is an obstacle too
    # the simulator's laser sees the walls where they are: one cell thick, centred on the true wall
    angles = np.linspace(-math.pi, math.pi, 721)[None, :]
    for pose in POSES:
        got = grid.cast(pose[None, :2], angles, 10.0, exact=True)[0]
        want = room_ranges(np.array([pose[0], pose[1], 0.0]), angles[0], thickness_m=RES)
        assert np.abs(got - want).max() <= 1e-9


@pytest.mark.parametrize(
    ("field", "value", "allowed"),
    [
        ("resolution_m", 0.0, "> 0"),
        ("resolution_m", 11.0, "in (0, 10]"),
        ("max_range_m", -1.0, "> 0"),
        ("max_range_m", float("nan"), "> 0"),
        ("occupied_ratio", 0.0, "in (0, 1]"),
        ("free_ratio", 0.3, "in [0, occupied_ratio = 0.25]"),
        ("min_visits", 0, ">= 1"),
        ("min_visits", 1.5, "an int"),
        ("margin_m", -0.1, ">= 0"),
    ],
)
def test_bad_parameters_name_the_field(field: str, value: float, allowed: str) -> None:
    with pytest.raises(InputError, match=rf"^{field} of MappingParams must be {re.escape(allowed)}"):
        MappingParams(**{field: value})


def test_bad_input_is_an_input_error() -> None:
    scans = room_scans(36)
    with pytest.raises(InputError, match="no scans"):
        map_from_scans([], np.zeros((0, 3)))
    with pytest.raises(InputError, match="shape"):
        map_from_scans(scans, np.zeros((3, 3)))
    with pytest.raises(InputError, match="finite pose"):
        map_from_scans(scans, np.full((len(scans), 3), np.nan))
    with pytest.raises(InputError, match="MappingParams"):
        map_from_scans(scans, POSES, params={"resolution_m": 0.1})  # type: ignore[arg-type]
    with pytest.raises(InputError, match="cells"):
        map_from_scans(scans, POSES, params=MappingParams(resolution_m=1e-4))
