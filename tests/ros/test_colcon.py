"""The repository as a package of a ROS 2 workspace: built with colcon (ament_python), its entry point runs."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from conftest import BIN

ROOT = Path(__file__).resolve().parents[2]


def test_colcon_builds_the_package_and_the_installed_node_runs(tmp_path: Path) -> None:
    src = tmp_path / "ws" / "src" / "contourfollow"
    shutil.copytree(
        ROOT,
        src,
        ignore=shutil.ignore_patterns(
            ".git", ".venv*", "build", "install", "log", "contourfollow-out", "__pycache__", "*.egg-info"
        ),
    )
    ws = tmp_path / "ws"
    res = subprocess.run([str(BIN / "colcon"), "build"], cwd=ws, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    share = ws / "install" / "contourfollow" / "share" / "contourfollow"
    assert {p.name for p in share.rglob("*") if p.is_file()} >= {
        "package.xml",
        "contourfollow.yaml",
        "follow.launch.py",
    }
    site = next((ws / "install" / "contourfollow" / "lib").glob("python3.*/site-packages"))
    env = {**os.environ, "PYTHONPATH": str(site), "ROS_DOMAIN_ID": "101"}
    exe = ws / "install" / "contourfollow" / "bin" / "contourfollow-ros"
    run = subprocess.run(
        [
            str(BIN / "python"),
            str(exe),
            "--ros-args",
            "--params-file",
            str(share / "config" / "contourfollow.yaml"),
            "-p",
            "preset:=fastest",
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    err = run.stderr.strip().splitlines()
    assert run.returncode == 2 and err == ["contourfollow-ros: error: " + err[0].split("error: ", 1)[1]]
    assert "unknown preset 'fastest'" in err[0]
    installed = subprocess.run(
        [str(BIN / "python"), "-c", "import contourfollow; print(contourfollow.__file__)"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    ).stdout
    assert installed.startswith(str(site))
