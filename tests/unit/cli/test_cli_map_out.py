"""``run --map-out DIR`` and ``navigate --map-out DIR``: a map_server map of the run, scored in metrics.json; an
unusable DIR is one line and exit 2 before the run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from contourfollow.cli.main import main
from contourfollow.sim.grid import load_map

MAP_KEYS = (
    "map_resolution_m",
    "map_band_m",
    "map_followed_wall_cells",
    "map_walls_within_cell",
    "map_occupied_cells",
    "map_false_walls",
    "map_false_wall_share",
    "map_odom_drift_m",
)


def test_run_writes_a_scored_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    maps, out = tmp_path / "maps", tmp_path / "run"
    argv = ["run", "straight-wall", "--duration", "20", "--map-out", str(maps), "--out", str(out), "--no-plot"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert sorted(p.name for p in maps.iterdir()) == ["map.pgm", "map.yaml"]  # no temporary files left
    grid = load_map(maps / "map.yaml")
    assert grid.resolution_m == 0.05 and grid.occupied.any() and not grid.occupied.all()
    m = json.loads((out / "metrics.json").read_text())
    assert all(key in m for key in MAP_KEYS)
    assert m["map_band_m"] == pytest.approx(2 * 0.5)  # twice the scenario's distance
    # 20 s along the wall: 216 wall cells within 1 m of the path, 92.1 % mapped within a cell (measured), and
    # nothing mapped where there is no wall
    assert m["map_followed_wall_cells"] > 150
    assert m["map_walls_within_cell"] >= 0.85
    assert m["map_false_walls"] == 0 and m["map_false_wall_share"] == 0.0
    assert "map vs truth" in printed and str(maps / "map.yaml") in printed


def test_navigate_writes_a_scored_map(tmp_path: Path) -> None:
    maps, out = tmp_path / "maps", tmp_path / "nav"
    argv = ["navigate", "closed-room", "--goal", "14,8", "--map-out", str(maps), "--out", str(out), "--no-plot"]
    assert main(argv) == 0
    assert sorted(p.name for p in maps.iterdir()) == ["map.pgm", "map.yaml"]
    load_map(maps / "map.yaml")
    m = json.loads((out / "metrics.json").read_text())
    assert all(key in m for key in MAP_KEYS) and m["reached"] is True
    assert m["map_walls_within_cell"] >= 0.8


@pytest.mark.parametrize("command", [["run", "straight-wall"], ["navigate", "closed-room", "--goal", "14,8"]])
def test_an_unusable_map_dir_is_one_line_and_exit_2(
    command: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory\n")
    out = tmp_path / "o"
    assert main([*command, "--map-out", str(blocker / "maps"), "--out", str(out), "--no-plot"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("contourfollow: error: ") and "--map-out" in err
    assert not (out / "metrics.json").exists()  # refused before the run
