"""`contourfollow navigate` in-process: bad goals are one-line errors with exit 2; a run writes its three files."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from contourfollow.cli.main import main


@pytest.mark.parametrize(
    "goal, words",
    [
        ("8,50", "off the map"),
        ("-3,5", "off the map"),
        ("3.5,7.5", "inside an obstacle"),  # the solid box of closed-room.yaml
        ("16.0,5.0", "inside an obstacle"),  # on the hall's wall
        ("nan,3", "finite"),
        ("1,2,3", "X,Y"),
        ("north", "X,Y"),
    ],
)
def test_a_bad_goal_is_one_line_and_exit_2(
    goal: str, words: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["navigate", "closed-room", f"--goal={goal}", "--out", str(tmp_path / "o"), "--no-plot"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("contourfollow: error: ") and words in err
    assert "Traceback" not in err
    assert not (tmp_path / "o" / "metrics.json").exists()


def test_navigate_needs_a_goal_and_a_known_strategy(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["navigate", "closed-room"]) == 2
    assert "--goal" in capsys.readouterr().err
    assert main(["navigate", "closed-room", "--goal", "12,5", "--strategy", "bug1"]) == 2
    assert "bug1" in capsys.readouterr().err


def test_navigate_writes_metrics_trace_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "nav"
    assert main(["navigate", "closed-room", "--goal", "14,8", "--strategy", "bug2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    m = json.loads((out / "metrics.json").read_text())
    for key in (
        "reached",
        "unreachable_declared",
        "collided",
        "path_length_m",
        "time_s",
        "final_goal_error_m",
        "shortest_path_m",
        "behaviour_shares",
    ):
        assert key in m
    assert m["reached"] is True and m["collided"] is False and m["strategy"] == "bug2"
    assert set(m["final_goal_error_m"]) == {"odom", "true"} and m["final_goal_error_m"]["odom"] <= 0.25
    assert m["path_length_m"] >= m["shortest_path_m"] * 0.97
    assert sum(m["behaviour_shares"].values()) == pytest.approx(1.0, abs=1e-3)
    with (out / "trace.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == round(m["time_s"] / 0.1)
    assert {r["behaviour"] for r in rows} >= {"0", "2"}
    assert rows[-1]["behaviour"] == "2"
    assert (out / "plot.png").stat().st_size > 10_000
    assert "reached" in printed


def test_a_goal_in_the_closed_room_ends_unreachable_with_exit_0(tmp_path: Path) -> None:
    out = tmp_path / "room"
    assert main(["navigate", "closed-room", "--goal", "8,5", "--out", str(out), "--no-plot"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["unreachable_declared"] is True and m["reached"] is False and m["outcome"] == "unreachable"
    assert not (out / "plot.png").exists()
