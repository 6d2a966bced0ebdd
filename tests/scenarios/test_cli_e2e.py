"""The command line as a user drives it: a separate process, files on disk, exit codes (DESIGN.md contract)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

DESIGN_KEYS = (
    "scenario",
    "seed",
    "duration_s",
    "side",
    "collided",
    "collisions",
    "min_clearance_m",
    "distance_error_m",
    "distance_error_all_m",
    "time_in_mode_s",
    "switches",
    "max_abs_omega_radps",
    "saturated_steps",
    "path_length_m",
)
STATS = ("mean", "rms", "p95", "max")


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "contourfollow.cli.main", *args], cwd=cwd, capture_output=True, text=True, timeout=120
    )


@pytest.fixture(scope="module")
def first_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess[str]]:
    cwd = tmp_path_factory.mktemp("cli")
    return cwd, _cli("run", "straight-wall", "--duration", "20", "--out", "a", cwd=cwd)


def test_run_writes_the_contract_files(first_run: tuple[Path, subprocess.CompletedProcess[str]]) -> None:
    cwd, proc = first_run
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    out = cwd / "a"
    for name in ("metrics.json", "trace.csv", "plot.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert (out / "plot.png").read_bytes()[:4] == b"\x89PNG"
    assert "straight-wall" in proc.stdout and "min clearance" in proc.stdout


def test_metrics_json_has_the_design_keys(first_run: tuple[Path, subprocess.CompletedProcess[str]]) -> None:
    cwd, _ = first_run
    m = json.loads((cwd / "a" / "metrics.json").read_text())
    for key in DESIGN_KEYS:
        assert key in m, key
    for key in ("distance_error_m", "distance_error_all_m"):
        assert set(STATS) <= set(m[key])
    assert {"wall_following", "reorientation", "circle"} <= set(m["time_in_mode_s"])
    assert m["scenario"] == "straight-wall" and m["seed"] == 0 and m["duration_s"] == pytest.approx(20.0)
    assert m["side"] == "right" and m["collided"] is False and m["collisions"] == 0
    assert m["path_length_m"] == pytest.approx(0.2 * 20, rel=0.05)  # 0.2 m/s for 20 s
    assert 0.0 < m["min_clearance_m"] < 0.8
    assert sum(m["time_in_mode_s"].values()) == pytest.approx(20.0)


def test_same_seed_gives_a_byte_identical_trace(first_run: tuple[Path, subprocess.CompletedProcess[str]]) -> None:
    cwd, _ = first_run
    proc = _cli("run", "straight-wall", "--duration", "20", "--out", "b", "--no-plot", cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    assert (cwd / "b" / "trace.csv").read_bytes() == (cwd / "a" / "trace.csv").read_bytes()
    assert not (cwd / "b" / "plot.png").exists()


def test_bag_has_one_scan_per_trace_row_and_changes_nothing(
    first_run: tuple[Path, subprocess.CompletedProcess[str]],
) -> None:
    from contourfollow.io.rosbag import read_bag

    cwd, _ = first_run
    proc = _cli("run", "straight-wall", "--duration", "20", "--out", "c", "--no-plot", "--bag", "c/run.mcap", cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    rows = np.genfromtxt(cwd / "c" / "trace.csv", delimiter=",", names=True)
    rec = read_bag(cwd / "c" / "run.mcap")
    assert rec.n_scans == rows.size == 200
    np.testing.assert_allclose(rec.stamps_s(), rows["t_s"], atol=1e-9)
    np.testing.assert_allclose(rec.poses[:, :2], np.column_stack((rows["x_odom_m"], rows["y_odom_m"])), atol=1e-5)
    assert (cwd / "c" / "trace.csv").read_bytes() == (cwd / "a" / "trace.csv").read_bytes()
    assert (cwd / "c" / "metrics.json").read_text() == (cwd / "a" / "metrics.json").read_text()


def test_bad_input_is_one_line_and_exit_2(tmp_path: Path) -> None:
    proc = _cli("run", "straigth-wall", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        "contourfollow: error: unknown scenario 'straigth-wall' (did you mean 'straight-wall'?); "
        "see `contourfollow list`"
    ]
    assert proc.stdout == ""


def test_list_and_check_gains(tmp_path: Path) -> None:
    proc = _cli("list", cwd=tmp_path)
    assert proc.returncode == 0 and "straight-wall" in proc.stdout
    proc = _cli("check-gains", cwd=tmp_path)
    assert proc.returncode == 0 and "saturation-free: yes" in proc.stdout
