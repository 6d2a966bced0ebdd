"""``run willow --map-out``: the map of a short run on the Willow Garage map against the true map (measured)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from contourfollow.cli.main import main


def run_map(tmp_path: Path, scenario: str, seed: int, duration_s: float) -> dict[str, Any]:
    out = tmp_path / f"run-{seed}"
    argv = [scenario, "--seed", str(seed), "--duration", str(duration_s), "--out", str(out), "--no-plot"]
    assert main(["run", *argv, "--map-out", str(out / "map")]) == 0
    return json.loads((out / "metrics.json").read_text())


@pytest.mark.parametrize("seed", [0, 1])
def test_a_short_willow_run_maps_its_walls(seed: int, tmp_path: Path) -> None:
    # 30 s (7-9 m) with the default odometry noise: 94.5 % and 95.2 % of the followed walls within a cell, 20 and
    # 0 false walls of about 420 mapped (4.9 %, 0 %), measured
    m = run_map(tmp_path, "willow", seed, 30.0)
    assert m["map_resolution_m"] == 0.1  # the true map's cells
    assert m["map_followed_wall_cells"] > 80
    assert m["map_walls_within_cell"] >= 0.9
    assert m["map_false_wall_share"] <= 0.07


def test_with_exact_odometry_the_map_is_the_truth(tmp_path: Path) -> None:
    # what is left without drift: the mapper and the score (120 s, measured: 214 followed wall cells, at least 95 %
    # of them within a cell, no false wall)
    scenario = tmp_path / "willow-exact.yaml"
    scenario.write_text(
        "name: willow-exact\nmap: willow\nstart: auto\nduration_s: 120\n"
        "controller: {preset: default, d_des_m: 0.4, v_mps: 0.3}\n"
        "odometry: {v_noise_frac: 0.0, omega_noise_frac: 0.0}\n"
    )
    m = run_map(tmp_path, str(scenario), 0, 120.0)
    assert m["map_odom_drift_m"] == {"max": 0.0, "final": 0.0}
    assert m["map_followed_wall_cells"] > 150
    assert m["map_walls_within_cell"] >= 0.95
    assert m["map_false_walls"] == 0
