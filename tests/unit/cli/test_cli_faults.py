"""`run --fault`: the faults reach the simulation and metrics.json; bad fault specs are one line and exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from contourfollow.cli.main import main


def test_run_with_faults_records_them(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o"
    args = ["run", "straight-wall", "--duration", "6", "--no-plot", "--out", str(out)]
    assert main([*args, "--fault", "dropout=0.3", "--fault", "latency.latency_s=0.2"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["faults"] == {"dropout": {"prob": 0.3, "value": "mixed"}, "latency": {"latency_s": 0.2}}
    assert "dropout=0.3 latency=0.2" in capsys.readouterr().out
    trace_faulty = (out / "trace.csv").read_text()
    assert main(args) == 0
    assert "faults" not in json.loads((out / "metrics.json").read_text())
    assert (out / "trace.csv").read_text() != trace_faulty


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        ("dropot=0.1", "unknown fault 'dropot' in --fault (did you mean 'dropout'?)"),
        ("dropout=2", "prob of Dropout (fault 'dropout') must be a number in [0, 1]; got 2"),
        ("latency.lag=1", "unknown key 'lag' in --fault: latency"),
        ("=3", "--fault must be NAME=LEVEL"),
    ],
)
def test_bad_fault_is_one_line_exit_2(
    spec: str, needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", "box", "--duration", "1", "--no-plot", "--out", str(tmp_path), "--fault", spec]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err
