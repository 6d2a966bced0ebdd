"""``contourfollow map-from-log``: a map_server map from a CARMEN log, written atomically; bad input exits 2."""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np
import pytest
from helpers_room import POSES, room_ranges

from contourfollow.cli.main import main
from contourfollow.io.carmen import carmen_beam_angles, read_carmen
from contourfollow.io.mapping import FREE, MappingParams, map_from_recording
from contourfollow.sim.grid import load_map


def room_log(path: Path) -> Path:
    """A gzip CARMEN log of the synthetic room: 180-beam FLASER lines from POSES turned four ways."""
    a0, inc = carmen_beam_angles(180)
    angles = a0 + inc * np.arange(180)
    lines = ["PARAM robot_frontlaser_offset 0.0 nohost 0"]
    t = 1.0
    for x, y, th in POSES:
        for turn in (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi):
            pose = np.array([x, y, th + turn])
            r = " ".join(f"{v:.4f}" for v in room_ranges(pose, angles))
            lines.append(f"FLASER 180 {r} {x} {y} {pose[2]} {x} {y} {pose[2]} {t} host {t}")
            lines.append(f"ODOM {x} {y} {pose[2]} 0 0 0 0 host 0")  # the corrected-log echo, stamp 0
            t += 0.5
    path.write_bytes(gzip.compress(("\n".join(lines) + "\n").encode()))
    return path


def test_map_from_log_writes_a_map_the_loader_reads(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = room_log(tmp_path / "room-corrected.log.gz")
    out = tmp_path / "maps"
    assert (
        main(
            ["map-from-log", str(log), "--out", str(out), "--resolution", "0.1", "--max-range", "8", "--no-return", "2"]
        )
        == 0
    )
    stdout = capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["room.pgm", "room.yaml"]  # no temporary files left
    grid = load_map(out / "room.yaml")
    expected = map_from_recording(read_carmen(log), MappingParams(resolution_m=0.1, max_range_m=8.0, no_return_m=2.0))
    assert grid.resolution_m == 0.1 and np.array_equal(grid.occupied, expected.labels != FREE)
    counts = expected.counts()
    h, w = expected.shape
    for text in (
        f"{w} x {h} cells",
        "cells free",
        f"{counts['free']} (",
        f"{counts['occupied']} (",
        f"{counts['unknown']} (",
        f"{len(POSES) * 4} / 0",
        str(out / "room.yaml"),
    ):
        assert text in stdout, text


def test_name_option_and_default_name(tmp_path: Path) -> None:
    log = room_log(tmp_path / "lab.log.gz")
    assert main(["map-from-log", str(log), "--out", str(tmp_path / "a"), "--resolution", "0.2"]) == 0
    assert (tmp_path / "a" / "lab.yaml").is_file()
    assert main(["map-from-log", str(log), "--out", str(tmp_path / "b"), "--resolution", "0.2", "--name", "x1"]) == 0
    assert "image: x1.pgm" in (tmp_path / "b" / "x1.yaml").read_text()


@pytest.mark.parametrize(
    ("make", "args", "message"),
    [
        (lambda p: p.write_text(""), [], "is empty"),
        (lambda p: p.write_bytes(gzip.compress(b"")), [], "is empty"),
        (lambda p: p.write_text("hello world\nnot a log\n"), [], "not a CARMEN log"),
        (lambda p: p.write_text("PARAM a 1 nohost 0\nODOM 0 0 0 0 0 0 1.0 h 1.0\n"), [], "no front laser scans"),
        (lambda p: p.write_text("FLASER 3 1 1 1 nan nan nan nan nan nan 1.0 h 1.0\n"), [], "finite pose"),
        (lambda p: None, [], "does not exist"),
        (room_log, ["--resolution", "-0.1"], "--resolution must be a positive number"),
        (room_log, ["--max-range", "0"], "--max-range must be a positive number"),
        (room_log, ["--no-return", "-1"], "--no-return must be a number of metres >= 0"),
        (room_log, ["--no-return", "nan"], "--no-return must be a number of metres >= 0"),
        (room_log, ["--resolution", "20"], "resolution_m of MappingParams must be in (0, 10]"),
        (room_log, ["--name", "../escape"], "--name must be"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], make, args: list[str], message: str
) -> None:
    log = tmp_path / "bad.log"
    make(log)
    out = tmp_path / "out"
    assert main(["map-from-log", str(log), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("contourfollow: error: ") and message in err, err
    assert not out.exists() or not any(out.iterdir())
