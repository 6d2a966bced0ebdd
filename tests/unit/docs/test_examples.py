"""Every script in examples/ runs as a user would run it (a subprocess, short arguments) and prints what it says."""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"


def _values(text: str) -> dict[str, str]:
    return dict(re.findall(r"^(\w+): (.+)$", text, flags=re.MULTILINE))


def _library_scan(out: str, _: Path) -> None:
    v = _values(out)
    assert v["mode"] == "WALL_FOLLOWING" and v["side"] == "RIGHT"
    assert float(v["d_wall_m"]) == pytest.approx(0.6, abs=1e-3)  # the hand-made wall is 0.6 m away
    assert float(v["d_err_m"]) == pytest.approx(-0.1, abs=1e-3)  # d_des 0.5 m: 0.1 m too far
    assert float(v["v_mps"]) == pytest.approx(0.2)
    assert -0.3 < float(v["omega_radps"]) < -0.05  # a right turn, towards the wall


def _custom_scenario(out: str, _: Path) -> None:
    v = _values(out)
    assert v["scenario"] == "pillar" and v["collided"] == "False"
    assert float(v["duration_s"]) == pytest.approx(30.0)
    assert float(v["laps"]) > 0.9  # a lap round the pillar is 5.7 m, 30 s at 0.2 m/s drives 6 m
    assert float(v["settled_p95_mm"]) < 50.0
    assert v["acceptance_passed"] == "True"


def _custom_world(out: str, _: Path) -> None:
    v = _values(out)
    assert int(v["steps"]) == 400 and v["collided"] == "False"
    assert 8.0 < float(v["path_length_m"]) <= 10.0  # 40 s at up to 0.25 m/s
    assert float(v["min_clearance_m"]) > 0.05
    assert float(v["wall_following_share"]) > 0.6


def _batch(out: str, _: Path) -> None:
    v = _values(out)
    assert int(v["robots"]) == 4
    assert float(v["max_final_error_mm"]) < 10.0  # from 0.2 m off to within 10 mm in 30 s at 0.3 m/s
    assert float(v["array_v_mps"]) == pytest.approx(0.3)
    assert float(v["array_omega_radps"]) < 0.0 and v["array_all_equal"] == "True"


def _read_bag(out: str, tmp: Path) -> None:
    v = _values(out)
    assert (tmp / "wall.mcap").stat().st_size > 10_000
    assert int(v["scans"]) == 100 and int(v["scans_used"]) == 100
    assert float(v["last_pose_x_m"]) == pytest.approx(1.98, abs=1e-6)
    assert float(v["d_wall_est_m"]) == pytest.approx(0.45, abs=2e-3)
    assert float(v["omega_cmd_radps_last"]) > 0.0  # 0.05 m too near a right wall: turn left, away from it


def _campaign(out: str, _: Path) -> None:
    assert int(_values(out)["runs"]) == 8  # 2 variants x (no fault + dropout) x 2 seeds
    runs = re.findall(r"^(default|fast) (none|dropout) seed (\d): settled p95 ([\d.]+) mm, collided (\w+)$", out, re.M)
    assert len(runs) == 8
    assert all(collided == "False" and float(p95) < 50.0 for *_, p95, collided in runs)


CASES: dict[str, tuple[list[str], Callable[[str, Path], None]]] = {
    "library_scan.py": ([], _library_scan),
    "custom_scenario.py": (["30"], _custom_scenario),
    "custom_world.py": (["40"], _custom_world),
    "batch.py": (["4", "30"], _batch),
    "read_bag.py": (["{tmp}"], _read_bag),
    "campaign.py": (["20"], _campaign),
}


def test_every_example_script_is_run_here() -> None:
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CASES)


@pytest.mark.parametrize("script", sorted(CASES))
def test_example_runs_and_prints_its_numbers(script: str, tmp_path: Path) -> None:
    args, check = CASES[script]
    argv = [a.format(tmp=tmp_path) for a in args]
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *argv], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    check(done.stdout, tmp_path)
