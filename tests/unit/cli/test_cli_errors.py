"""Bad input: exit code 2 and exactly one line ``contourfollow: error: ...`` on stderr, never a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from contourfollow.cli.main import main


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("contourfollow: error: ")
    assert "Traceback" not in err and "Traceback" not in out
    return lines[0]


def test_unknown_preset_in_check_gains(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-gains", "--preset", "paper-fw"]) == 2
    line = _one_error_line(capsys)
    assert "unknown preset 'paper-fw'" in line and "did you mean" in line


def test_non_positive_omega_max(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-gains", "--omega-max", "-1"]) == 2
    assert "omega_max must be > 0" in _one_error_line(capsys)


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_non_positive_or_non_finite_distance_in_check_gains(value: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-gains", "--distance", value]) == 2
    assert "--distance must be > 0" in _one_error_line(capsys)


def test_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "not found" in _one_error_line(capsys)


def test_malformed_yaml(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nworld: {obstacles: [\n  - {type: segment\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    line = _one_error_line(capsys)
    assert "malformed YAML" in line and "bad.yaml" in line
    assert not (tmp_path / "o").exists()


def test_unknown_key_in_scenario_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "s.yaml"
    f.write_text("name: s\nworld: {obstacles: [{type: segment, points: [[0, 0], [5, 0]]}]}\nduraton_s: 5\n")
    assert main(["run", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "did you mean 'duration_s'" in _one_error_line(capsys)


def test_unknown_scenario_name_suggests(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "straigth-wall", "--out", str(tmp_path / "o")]) == 2
    assert "did you mean 'straight-wall'" in _one_error_line(capsys)


def test_start_inside_an_obstacle(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "straight-wall", "--start", "0,0,0", "--out", str(tmp_path / "o"), "--no-plot"]) == 2
    assert "obstacle" in _one_error_line(capsys)
    assert not (tmp_path / "o" / "metrics.json").exists()


@pytest.mark.parametrize(
    "args, needle",
    [
        (["run", "straight-wall", "--start", "1,2"], "start"),
        (["run", "straight-wall", "--duration", "-3"], "duration"),
        (["run", "straight-wall", "--speed", "-0.2"], "v_mps"),
        (["run", "straight-wall", "--preset", "nope"], "unknown preset"),
        (["run", "straight-wall", "--seed", "x"], "invalid int value"),
        (["run", "straight-wall", "--side", "up"], "invalid choice"),
        (["run", "straight-wall", "--bag", "run.txt"], ".mcap"),
        (["run"], "required"),
        (["frobnicate"], "invalid choice"),
        ([], "required"),
    ],
)
def test_bad_arguments(args: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*args, "--out", str(tmp_path / "o")] if args and args[0] == "run" and len(args) > 1 else args) == 2
    assert needle in _one_error_line(capsys)


def test_help_exits_zero(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "--help"]) == 0
    assert "--bag" in capsys.readouterr().out


def test_keyboard_interrupt_exits_130(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from contourfollow.scenarios import runner

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run", interrupted)
    assert main(["run", "straight-wall", "--out", str(tmp_path / "o"), "--no-plot"]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err
    assert not (tmp_path / "o" / "metrics.json").exists()
