"""`run --param`: controller parameter overrides reach the controller and metrics.json; bad ones are one line,
exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from contourfollow.cli.main import main, param_overrides
from contourfollow.errors import InputError


def test_param_overrides_nest_like_a_parameter_file() -> None:
    got = param_overrides(
        [
            "supervisor.retarget_rad=0.35",
            "loss.nearer_m=0.13",
            "v_mps=0.25",
            "supervisor.min_turn_rad=0.4",
            "kalman.predict_rate=false",
        ]
    )
    assert got == {
        "supervisor": {"retarget_rad": 0.35, "min_turn_rad": 0.4},
        "loss": {"nearer_m": 0.13},
        "v_mps": 0.25,
        "kalman": {"predict_rate": False},
    }
    assert param_overrides(None) == {}


@pytest.mark.parametrize("items", [["loss=1", "loss.nearer_m=0.1"], ["loss.nearer_m=0.1", "loss=1"]])
def test_a_name_cannot_be_both_a_group_and_a_value(items: list[str]) -> None:
    with pytest.raises(InputError, match="--param loss"):
        param_overrides(items)


def test_run_with_params_applies_and_records_them(tmp_path: Path) -> None:
    out = tmp_path / "o"
    args = ["run", "straight-wall", "--duration", "6", "--no-plot", "--out", str(out)]
    assert main(args) == 0
    plain = json.loads((out / "metrics.json").read_text())
    assert "params" not in plain
    assert main([*args, "--param", "v_mps=0.05", "--param", "supervisor.retarget_rad=0.35"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["params"] == {"v_mps": 0.05, "supervisor": {"retarget_rad": 0.35}}
    assert doc["path_length_m"] <= 0.05 * 6 + 0.01 < plain["path_length_m"]  # the scenario's own speed is 0.15


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        (
            "supervisor.retrget_rad=0.3",
            "unknown key 'retrget_rad' in --param.supervisor (did you mean 'retarget_rad'?)",
        ),
        ("supervisor.retarget_rad=-1", "retarget_rad of SupervisorParams must be > 0; got -1"),
        ("supervisor=3", "--param.supervisor must be a mapping; got int"),
        ("retarget_rad", "--param must be NAME=VALUE or GROUP.NAME=VALUE"),
        ("loss..nearer_m=0.1", "--param must be NAME=VALUE or GROUP.NAME=VALUE"),
        ("loss.nearer_m=[1", "--param value in 'loss.nearer_m=[1' is not a number or word"),
    ],
)
def test_bad_param_is_one_line_exit_2(
    spec: str, needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", "box", "--duration", "1", "--no-plot", "--out", str(tmp_path), "--param", spec]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err
