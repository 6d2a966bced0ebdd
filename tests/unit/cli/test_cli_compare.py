"""``contourfollow compare``: a small comparison produces the table, results.jsonl, COMPARISON.md and the figures;
processes give the same numbers as one process; bad input exits 2 with one line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from contourfollow.cli.main import main
from contourfollow.evaluation.baselines import controller_names
from contourfollow.evaluation.compare.table import HEADERS

SMALL = ["compare", "--scenarios", "straight-wall,box", "--seeds", "1", "--speeds", "paper,1.0", "--duration", "12"]


def _records(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_small_comparison_writes_the_table_report_and_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    report = tmp_path / "rep" / "COMPARISON.md"
    assert main([*SMALL, "--out", str(tmp_path / "o"), "--report", str(report), "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    for h in ("scenario", "controller", "collided", "completed", "settled p95 (mm)", "WF/RO/C (%)"):
        assert h in out
    recs = _records(tmp_path / "o" / "results.jsonl")
    assert len(recs) == 2 * 2 * len(controller_names())  # scenarios x speeds x controllers, one seed
    assert {r["controller"] for r in recs} == set(controller_names())
    assert {(r["scenario"], r["v_mps"]) for r in recs} == {
        ("straight-wall", 0.2),
        ("straight-wall", 1.0),
        ("box", 0.15),
        ("box", 1.0),
    }
    # the duration is scaled with the speed: the same path length at 1.0 m/s as at 0.2 m/s
    # (a run that collides ends at the contact; wall-law-only does at 1.0 m/s)
    for r in (r for r in recs if r["scenario"] == "straight-wall"):
        planned = 12.0 if r["v_mps"] == 0.2 else 2.4
        if r["collided"]:
            assert r["duration_s"] <= planned + 1e-9
        else:
            assert r["duration_s"] == pytest.approx(planned)
    assert sum(not r["collided"] for r in recs if r["scenario"] == "straight-wall") >= len(controller_names())
    text = report.read_text()
    assert "contourfollow compare --controllers " in text and "--seeds 1 --speeds paper,1 --duration 12" in text
    assert "| " + " | ".join(HEADERS) + " |" in text
    assert text.count("| straight-wall |") == 2 * len(controller_names())
    assert "## Where each controller stops working" in text and "Date " in text
    for name in ("straight-wall", "box"):
        fig = report.parent / "docs" / "figures" / f"compare-{name}.png"
        assert fig.stat().st_size > 10_000
        assert f"docs/figures/compare-{name}.png" in text


def test_processes_give_the_same_records_as_one_process(tmp_path: Path) -> None:
    args = [
        "compare",
        "--scenarios",
        "box",
        "--seeds",
        "2",
        "--speeds",
        "paper",
        "--duration",
        "6",
        "--controllers",
        "pid-two-beam,state-machine",
        "--no-plot",
    ]
    assert main([*args, "--out", str(tmp_path / "a"), "--jobs", "1"]) == 0
    assert main([*args, "--out", str(tmp_path / "b"), "--jobs", "2"]) == 0

    def key(r: dict) -> tuple:
        return r["controller"], r["seed"]

    a = sorted(_records(tmp_path / "a" / "results.jsonl"), key=key)
    b = sorted(_records(tmp_path / "b" / "results.jsonl"), key=key)
    assert len(a) == 4 and a == b


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("contourfollow: error: ") and "Traceback" not in err + out
    return lines[0]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--controllers", "pid-two-bean"], "unknown controller 'pid-two-bean' (did you mean 'pid-two-beam'?)"),
        (["--scenarios", "straigth-wall"], "unknown scenario 'straigth-wall' (did you mean 'straight-wall'?)"),
        (["--scenarios", "wilow"], "did you mean 'willow'?"),
        (["--speeds", "fast"], "a speed must be 'paper' or a number in m/s; got 'fast'"),
        (["--speeds", "0"], "a speed must be > 0 m/s"),
        (["--seeds", "0"], "--seeds must be >= 1; got 0"),
        (["--duration", "-3"], "--duration must be > 0"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    assert main(["compare", "--out", str(tmp_path / "o"), "--no-plot", *extra]) == 2
    assert message in _one_error_line(capsys)
    assert not (tmp_path / "o" / "results.jsonl").exists()


def test_ctrl_c_keeps_the_finished_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from contourfollow.evaluation.compare import runs

    real, calls = runs.run_task, []

    def second_one_interrupted(task: runs.Task) -> list[dict]:
        calls.append(task)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(runs, "run_task", second_one_interrupted)
    report = tmp_path / "COMPARISON.md"
    args = [
        "compare",
        "--scenarios",
        "box",
        "--seeds",
        "2",
        "--speeds",
        "paper",
        "--duration",
        "4",
        "--controllers",
        "pid-two-beam",
        "--no-plot",
        "--jobs",
        "1",
    ]
    assert main([*args, "--out", str(tmp_path / "o"), "--report", str(report)]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert len(_records(tmp_path / "o" / "results.jsonl")) == 1  # the first task's run is kept
    assert not report.exists()  # no report of a comparison that did not finish


def test_ctrl_c_stops_the_worker_processes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import multiprocessing
    import time

    from contourfollow.cli import compare as cli_compare

    def interrupted(*args: object, **kwargs: object) -> None:
        time.sleep(0.5)  # the workers are running
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_compare, "wait", interrupted)
    args = [
        "compare",
        "--scenarios",
        "box",
        "--seeds",
        "2",
        "--speeds",
        "paper",
        "--controllers",
        "pid-two-beam",
        "--no-plot",
        "--jobs",
        "2",
        "--out",
        str(tmp_path / "o"),
    ]
    assert main(args) == 130
    assert "interrupted" in capsys.readouterr().err
    deadline = time.monotonic() + 10.0
    while multiprocessing.active_children() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not multiprocessing.active_children()
