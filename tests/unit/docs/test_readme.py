"""The README: at most 150 lines, its quick commands run as shown, and its results agree with their reports."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
README = (ROOT / "README.md").read_text()
CLI = Path(sys.executable).parent / "contourfollow"

# commands of the README not run here, each with its reason; every other command in it is run
NOT_RUN = {
    "contourfollow replay LOG.log.gz": "a log of the user's own",
    "contourfollow ros-sim": "needs rclpy (the ROS 2 tier, tests/ros)",
    "contourfollow-ros": "needs rclpy (the ROS 2 tier, tests/ros)",
    "contourfollow compare": "minutes of runs (tests/unit/cli/test_cli_compare.py runs a small comparison)",
    "contourfollow bench": "a minute and a half (tests/unit/cli/test_cli_bench.py runs it)",
    "contourfollow navigate willow": "minutes of a building map (tests/scenarios/test_navigate.py runs navigate)",
}


def _commands() -> list[str]:
    blocks = re.findall(r"^```[a-z]*\n(.*?)^```", README, flags=re.MULTILINE | re.DOTALL)
    lines = [line.split("#", 1)[0].strip() for block in blocks for line in block.splitlines()]
    return [line for line in lines if line.startswith("contourfollow")]


def _to_run() -> list[str]:
    return [c for c in _commands() if not any(c.startswith(skip) for skip in NOT_RUN)]


def test_the_readme_is_short() -> None:
    assert len(README.splitlines()) <= 150


def test_the_readme_shows_every_job() -> None:
    commands = " ".join(_commands())
    for job in (
        "contourfollow run",
        "contourfollow replay",
        "contourfollow-ros",
        "contourfollow sweep",
        "contourfollow compare",
        "contourfollow bench",
        "contourfollow list",
        "contourfollow check-gains",
    ):
        assert job in commands, job
    assert "make demo" in README and "make test" in README and 'pip install -e ".[all]"' in README
    assert (ROOT / "docs" / "figures" / "office-run.png").is_file() and "docs/figures/office-run.png" in README


def test_the_quick_commands_run_as_shown(tmp_path: Path) -> None:
    # the user's checkout: the README's relative paths (src/..., examples/...) resolve, outputs land in tmp_path
    for name in ("src", "examples"):
        (tmp_path / name).symlink_to(ROOT / name)
    commands = _to_run()
    assert len(commands) >= 7
    for command in commands:  # in order: the replay reads the bag the run before it wrote
        argv = shlex.split(command)
        done = subprocess.run([str(CLI), *argv[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, f"{command}\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
    box = json.loads((tmp_path / "out" / "box" / "metrics.json").read_text())
    assert box["scenario"] == "box" and box["seed"] == 3 and box["collided"] is False
    assert (tmp_path / "out" / "wall.mcap").stat().st_size > 10_000
    replayed = json.loads((tmp_path / "out" / "replay" / "metrics.json").read_text())
    assert replayed["scans_used"] == 200  # 20 s of scans at 10 Hz
    assert (tmp_path / "out" / "SMALL.md").read_text().count("straight-wall") >= 1


def _results() -> list[tuple[str, str]]:
    table = README.split("<!-- results:begin")[1].split("<!-- results:end -->")[0]
    rows = [r for r in table.splitlines() if r.startswith("|") and "](" in r]
    out = []
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        source = re.search(r"\]\(([^)]+)\)", cells[-1])
        assert source is not None, row
        out.append((cells[1], source.group(1)))
    return out


@pytest.mark.parametrize(("result", "source"), _results())
def test_every_figure_of_the_results_is_in_its_report(result: str, source: str) -> None:
    report = (ROOT / source).read_text()
    figures = re.findall(r"\d[\d,]*(?:\.\d+)?(?:/\d+)?", result)
    assert figures
    missing = [f for f in figures if not re.search(rf"(?<![\d,.]){re.escape(f)}(?![\d,]|\.\d)", report)]
    assert not missing, f"{source} does not hold {missing}"


# a figure of a results cell: not the digits of a name (p95, Bug2), nor a label (1 m/s, 8 scenarios, 2 threads)
_FIGURE = r"(?<![A-Za-z\d.,])\d[\d,]*(?:\.\d+)?(?:/\d+)?(?! m/s| scenarios| building maps| threads| goals)"


@pytest.mark.parametrize(("result", "source"), _results())
def test_the_figures_of_each_clause_come_from_one_line_of_the_report(result: str, source: str) -> None:
    # a clause (between colons, slashes and brackets) quotes one row of its report: figures found on different
    # lines would let a stale figure pass where the same number happens to stand elsewhere
    lines = (ROOT / source).read_text().splitlines()
    for clause in re.split(r"\(|\)| / |: ", result):
        figures = re.findall(_FIGURE, clause)
        if len(figures) < 2:
            continue
        together = [
            line for line in lines if all(re.search(rf"(?<![\d,.]){re.escape(f)}(?![\d,]|\.\d)", line) for f in figures)
        ]
        assert together, f"no line of {source} holds {figures} together ({clause.strip()!r})"
