"""`make docs`: the site builds with every warning an error, and holds the API reference and the theory."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def test_the_site_builds_strict_with_the_api_reference_and_the_errata(tmp_path: Path) -> None:
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    log = done.stdout + done.stderr
    assert done.returncode == 0, log
    assert "WARNING" not in log, log
    # the API reference is generated from the docstrings: the wall law's own docstring is on the controller page
    controller = (site / "api" / "controller" / "index.html").read_text()
    assert "wall_following" in controller and "sign corrected" in controller
    public = (site / "api" / "public" / "index.html").read_text()
    for name in ("ContourFollower", "FollowerParams", "preset", "Scan", "Pose2D", "Command", "Status", "Mode", "Side"):
        assert re.search(rf'id="contourfollow\.[\w.]*\.{name}"', public), name
    theory = (site / "theory" / "index.html").read_text()
    assert theory.count("<strong>E") >= 16  # the errata E1-E16
    for page in ("scenarios", "maps", "faults", "campaigns", "ros2", "comparisons", "benchmarks", "examples"):
        assert (site / "guide" / page / "index.html").is_file(), page
