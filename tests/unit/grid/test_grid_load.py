"""Loading ROS map_server maps: the shared real maps, hand-made PGM/PNG files, and broken files."""

from __future__ import annotations

import numpy as np
import pytest
from gridmaps import shared_map, write_map, write_pgm

from contourfollow.errors import InputError
from contourfollow.sim.grid import SHIPPED_MAPS, OccupancyGrid, free_cells, load_map, shipped_map

REAL = [
    ("willow", "willow-2010-02-18-0.10.yaml", (608, 566), 0.10),
    ("aces", "aces.yaml", (1134, 1129), 0.05),
    ("sri-kwing", "SRI-AIC-kwing.yaml", (293, 856), 0.10),
]


@pytest.mark.parametrize(("folder", "name", "shape", "res"), REAL)
def test_real_maps_load(folder: str, name: str, shape: tuple[int, int], res: float) -> None:
    grid = load_map(shared_map(folder, name))
    assert grid.shape == shape
    assert grid.resolution_m == res
    assert grid.bounds() == pytest.approx((0.0, 0.0, shape[1] * res, shape[0] * res))
    free = ~grid.occupied
    assert 0.1 < free.mean() < 0.5  # a building: mostly walls and unknown space, a connected share of free floor
    assert np.all(grid.distance_m[grid.occupied] == 0.0)
    assert np.all(grid.distance_m[free] >= res - 1e-12)


def test_willow_gray_walls_and_unknown_are_obstacles() -> None:
    grid = load_map(shared_map("willow", "willow-2010-02-18-0.10.yaml"))
    from contourfollow.sim.grid import read_image

    img = read_image(grid.source.parent / "willow-2010-02-18-0.10.pgm")
    strictly_occupied = (255.0 - img) / 255.0 > 0.65  # what map_server alone calls occupied
    assert grid.occupied.sum() > 5 * strictly_occupied.sum()
    assert np.array_equal(grid.occupied[::-1], ~((255.0 - img) / 255.0 < 0.196))


def test_shipped_maps_match_shared_copies() -> None:
    assert set(SHIPPED_MAPS) == {"willow", "aces"}
    for name in SHIPPED_MAPS:
        path = shipped_map(name)
        assert path.is_file() and (path.parent / "ATTRIBUTION.md").is_file()
    assert (shipped_map("aces").parent / "licence.txt").is_file()
    shipped = load_map(shipped_map("willow"))
    shared = load_map(shared_map("willow", "willow-2010-02-18-0.10.yaml"))
    assert np.array_equal(shipped.occupied, shared.occupied)
    with pytest.raises(InputError, match="did you mean 'willow'"):
        shipped_map("wilow")


@pytest.mark.parametrize("kind", ["p5", "p2", "png"])
def test_trinary_thresholds_and_row_orientation(tmp_path, kind: str) -> None:
    pixels = np.full((3, 4), 254)
    pixels[0, 0] = 0  # occupied, top-left of the image
    pixels[1, 1] = 205  # p = 0.196..: unknown -> obstacle
    pixels[1, 2] = 128  # p = 0.498: unknown -> obstacle
    pixels[2, 3] = 210  # p = 0.176: free
    image = "m.png" if kind == "png" else "m.pgm"
    grid = load_map(write_map(tmp_path, pixels, image=image, plain=kind == "p2", origin=[1.0, 2.0, 0.0]))
    expected = np.zeros((3, 4), dtype=bool)
    expected[2, 0] = True  # image row 0 is the top: it lands at the max-y row
    expected[1, 1] = expected[1, 2] = True
    assert np.array_equal(grid.occupied, expected)
    # The occupied top-left pixel covers x in [1.0, 1.1], y in [2.2, 2.3].
    assert grid.clearance(np.array([[1.05, 2.25]]))[0] == 0.0
    assert grid.clearance(np.array([[1.05, 2.05]]))[0] == pytest.approx(0.05)  # 0.05 from the map's left edge
    assert grid.is_free(np.array([[1.35, 2.25]]), 0.04)[0]  # the top-right pixel is free: the wall is top-left
    assert grid.bounds() == pytest.approx((1.0, 2.0, 1.4, 2.3))


def test_negate_and_raw_and_scale_modes(tmp_path) -> None:
    pixels = np.array([[0, 254, 100, 255]])
    neg = load_map(write_map(tmp_path, pixels, negate=1))
    assert neg.occupied.tolist() == [[False, True, True, True]]  # p = value/255: 0 free; 100/255 = 0.39 unknown
    raw = load_map(write_map(tmp_path, pixels, mode="raw"))
    assert raw.occupied.tolist() == [[False, True, True, True]]  # 0 % free, 100 % occupied, 255 unknown
    scale = load_map(write_map(tmp_path, pixels, mode="scale"))
    assert scale.occupied.tolist() == [[True, False, True, False]]
    assert free_cells(np.array([[10.0]]), negate=False, free_thresh=0.196, mode="raw").tolist() == [[True]]


def test_origin_yaw_rotates_the_map(tmp_path) -> None:
    pixels = np.full((10, 20), 254)
    pixels[:, 15] = 0  # a wall at map x in [1.5, 1.6]
    grid = load_map(write_map(tmp_path, pixels, origin=[0.0, 0.0, float(np.pi / 2)]))
    # Map x is world y: from world (-0.5, 0.5) the wall lies 1.0 m straight up (+y).
    r = grid.cast(np.array([[-0.5, 0.5]]), np.array([[np.pi / 2]]), 5.0)
    assert r[0, 0] == pytest.approx(1.0)
    assert grid.bounds() == pytest.approx((-1.0, 0.0, 0.0, 2.0))


_FREE_IMAGE = np.full((2, 2), 254)


def _yaml(tmp_path, text: str, image: np.ndarray | None = _FREE_IMAGE) -> object:
    if image is not None:
        write_pgm(tmp_path / "m.pgm", image)
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


GOOD = "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"


@pytest.mark.parametrize(
    ("text", "field"),
    [
        (GOOD.replace("resolution: 0.1\n", ""), "'resolution'"),
        (GOOD.replace("resolution: 0.1", "resolution: 0"), "'resolution' must be > 0"),
        (GOOD.replace("resolution: 0.1", "resolution: -0.5"), "'resolution' must be > 0"),
        (GOOD.replace("resolution: 0.1", "resolution: fast"), "'resolution' must be a finite number"),
        (GOOD.replace("image: m.pgm\n", ""), "missing field 'image'"),
        (GOOD.replace("origin: [0, 0, 0]", "origin: [0, 0]"), "'origin' must be"),
        (GOOD.replace("free_thresh: 0.196", "free_thresh: 0.9"), "'free_thresh' must be <="),
        (GOOD.replace("occupied_thresh: 0.65", "occupied_thresh: 1.5"), "'occupied_thresh' must be in"),
        (GOOD.replace("negate: 0", "negate: 2"), "'negate'"),
        (GOOD + "mode: fancy\n", "'mode'"),
        (GOOD.replace("resolution: 0.1", "resolutoin: 0.1"), "did you mean 'resolution'"),
        (GOOD.replace("free_thresh: 0.196", "free_threshold: 0.196"), "did you mean 'free_thresh'"),
        (GOOD.replace("m.pgm", "missing.pgm"), "missing.pgm does not exist"),
        ("- just\n- a list\n", "must be a mapping"),
        ("image: [unclosed\n", "not valid YAML"),
    ],
)
def test_broken_maps_name_file_and_field(tmp_path, text: str, field: str) -> None:
    path = _yaml(tmp_path, text)
    with pytest.raises(InputError) as err:
        load_map(path)
    assert str(path) in str(err.value)
    assert field in str(err.value)


def test_fields_map_server_ignores_are_accepted_with_a_warning(tmp_path) -> None:
    plain = load_map(_yaml(tmp_path, GOOD))
    assert plain.warnings == ()
    extra = GOOD + "image_format: pgm\nelevation_image: e.pgm\nmin_height: -1.2\nresolutoin: 0.2\n"
    grid = load_map(_yaml(tmp_path, extra, image=None))
    assert np.array_equal(grid.occupied, plain.occupied) and grid.resolution_m == plain.resolution_m
    assert len(grid.warnings) == 4
    for key, note in zip(("image_format", "elevation_image", "min_height", "resolutoin"), grid.warnings, strict=False):
        assert f"ignored unknown field {key!r}" in note and "bad.yaml" in note


def test_unreadable_images(tmp_path) -> None:
    (tmp_path / "m.png").write_bytes(b"not an image at all")
    path = _yaml(tmp_path, GOOD.replace("m.pgm", "m.png"), image=None)
    with pytest.raises(InputError, match=r"field 'image': cannot read image .*m\.png"):
        load_map(path)
    (tmp_path / "m.pgm").write_bytes(b"P5\n4 4\n255\n\x00\x00")
    with pytest.raises(InputError, match="PGM data truncated"):
        load_map(_yaml(tmp_path, GOOD, image=None))
    with pytest.raises(InputError, match="cannot read the map YAML"):
        load_map(tmp_path / "nope.yaml")


def test_grid_validation() -> None:
    with pytest.raises(InputError, match="resolution_m of OccupancyGrid must be > 0"):
        OccupancyGrid(np.zeros((2, 2), dtype=bool), 0.0)
    with pytest.raises(InputError, match="non-empty 2-D"):
        OccupancyGrid(np.zeros(3, dtype=bool), 0.1)
