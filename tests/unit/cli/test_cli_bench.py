"""`contourfollow bench --quick`: runs, prints the tables, writes the JSON with every key; the IR-SIM adapter."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from contourfollow.cli.main import main
from contourfollow.evaluation.bench import TARGETS, casting
from contourfollow.evaluation.bench.loop import map_params


def test_bench_quick_writes_the_json_and_prints_the_tables(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path, md = tmp_path / "bench.json", tmp_path / "BENCH.md"
    assert main(["bench", "--quick", "--json", str(path), "--report", str(md)]) == 0
    out = capsys.readouterr().out
    for title in (
        "Ray casting",
        "Closed loop on Willow",
        "One controller step()",
        "How the cost grows",
        "IR-SIM",
        "Targets",
    ):
        assert title in out
    if importlib.util.find_spec("irsim") is None:
        assert "contourfollow[irsim]" in out  # the install hint whole (rich once took "[irsim]" for markup)
    report = json.loads(path.read_text())
    assert report["complete"] is True and report["quick"] is True
    assert report["command"] == f"contourfollow bench --json {path} --report {md} --quick"
    page = md.read_text()
    assert page.startswith("# Benchmarks\n") and f"`{report['command']}`" in page and report["machine"]["date"] in page
    assert page.count("\n## ") == 6 and "**Targets:** willow scans per s" in page
    willow = next(r for r in report["scans"] if r["world"] == "willow" and r["threads"] == 1 and "rate" in r)
    assert f"{willow['scans_per_s']:,.0f}" in page  # the figures are the JSON's
    m = report["machine"]
    assert {"date", "cpu", "cpu_count", "python", "versions", "numba_threads_available"} <= set(m)
    assert {"numpy", "numba", "shapely", "ir-sim"} <= set(m["versions"])

    scans = report["scans"]
    worlds = {r["world"] for r in scans}
    assert worlds == {"segments-50", "segments-200", "willow"}
    for world in worlds:
        rows = [r for r in scans if r["world"] == world and "rate" in r]
        casters = {r["caster"] for r in rows}
        assert "contourfollow (numba)" in casters and len(casters) >= 2  # the project's and a reference
        for r in rows:
            assert r["scans_per_s"] > 0 and r["beams"] == 181
            assert r["max_diff_vs_project_m"] < 1e-9  # every reference agrees with the project's caster
    assert {r["threads"] for r in scans if "rate" in r} <= {1, 2}

    for key in ("single_robot", "batch"):
        for b in report[key]:
            assert b["robot_steps_per_s"] > 0 and b["sim_s_per_wall_s"] > 0 and b["robot_steps"] > 0
    assert {"ContourFollower", "none (turn on the spot)"} <= {b["controller"] for b in report["batch"]}
    steps = report["controller_step"]
    assert [s["inputs"] for s in steps if s["controller"] == "ContourFollower"] == [
        "willow run (replayed scans)",
        "straight wall",
    ]
    assert all(0 < s["median_us"] <= s["p90_us"] for s in steps)
    sc = report["scaling"]
    assert [b["beams"] for b in sc["beams"]] == [91, 181] and sc["map_size"][0]["cells"] == 566 * 608
    assert {r["robots"] for r in sc["robots"]} == {1, 8} and sc["segments"]
    assert set(report["irsim"]) & {"absent", "skipped"}  # never run with --quick
    assert set(report["checks"]) == set(TARGETS)
    for c in report["checks"].values():
        assert c["met"] == (c["measured"] >= c["target"]) and math.isfinite(c["measured"])


def test_bench_json_into_a_missing_folder_is_a_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["bench", "--quick", "--json", str(tmp_path / "no" / "b.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not exist" in err


def test_the_references_agree_with_the_project_caster() -> None:
    rng = np.random.default_rng(4)
    world = casting.segment_world(120, rng)
    assert world.n_segments == 120
    o = casting.free_origins(world, rng, 30)
    assert (world.clearance(o) > 0.3).all()
    a = casting.scan_angles(rng, 30, 37)
    fast = world.cast(o, a, 8.0)
    assert 0.5 < np.isfinite(fast).mean() < 1.0  # hits and misses (8 m range in a 20 m room)
    if casting.have_shapely():
        ref = casting.cast_shapely(world.segments, o, a, 8.0)
        assert np.array_equal(np.isinf(ref), np.isinf(fast))
        np.testing.assert_allclose(ref[np.isfinite(ref)], fast[np.isfinite(fast)], atol=1e-9)


def test_irsim_sees_the_same_map_as_our_simulator(tmp_path: Path) -> None:
    pytest.importorskip("irsim", reason="IR-SIM is not installed (optional extra: pip install 'contourfollow[irsim]')")
    from contourfollow.evaluation.bench import irsim
    from contourfollow.sim.grid import OccupancyGrid
    from contourfollow.sim.lidar import LidarParams
    from contourfollow.sim.robot import RobotParams
    from contourfollow.types import Pose2D

    occ = np.zeros((40, 60), dtype=bool)  # 6 m x 4 m at 0.1 m, a pillar off-centre; the border is a wall
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[25:30, 40:44] = True
    grid = OccupancyGrid(occ, 0.1, origin_xy=(2.0, -1.0))
    start = Pose2D(3.0, 0.5, 0.3)
    lidar = LidarParams(sigma_m=0.0)
    env = irsim.make_env(grid, tmp_path, start, lidar, RobotParams(), 0.1)
    scan = irsim.scan_of(env, 0.0)
    assert scan.n_beams == 181
    angles = start.theta_rad + lidar.beam_angles_rad()
    ours = grid.cast(np.array([[start.x_m, start.y_m]]), angles[None, :], 8.0)[0]
    assert np.isfinite(scan.ranges_m).all() and np.isfinite(ours).all()
    diff = np.abs(scan.ranges_m - ours)
    assert np.median(diff) < 0.02 and diff.max() < 0.15  # IR-SIM's cell edges vs ours: within a cell or two
    res = irsim.closed_loop(grid, start, map_params(), 1.0, lidar=lidar)
    assert res["steps"] == 10 and res["sim_s_per_wall_s"] > 0
