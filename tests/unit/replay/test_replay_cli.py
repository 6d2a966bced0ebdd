"""`contourfollow replay` on files that are not what their names say, and on the two shared real logs."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest
from carmen_corridor import corridor_lines, write

from contourfollow.cli import main as cli
from contourfollow.cli.replay import log_name
from contourfollow.io.detect import log_format, sniff
from contourfollow.scenarios import shared_dir

LOGS = (shared_dir() or Path("/nonexistent")) / "data" / "logs"  # $CONTOURFOLLOW_SHARED_DIR or ../shared
MCAP_HEAD = b"\x89MCAP0\r\n" + bytes(64)


def _fails_with(capsys, argv: list[str], *fragments: str) -> None:
    assert cli.main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("contourfollow: error: "), captured.err
    for fragment in fragments:
        assert fragment in lines[0]
    assert "Traceback" not in captured.err and captured.out == ""


@pytest.mark.parametrize(
    ("name", "content", "fragments"),
    [
        ("empty.log", b"", ("is empty",)),
        ("empty.mcap", b"", ("is empty",)),
        ("blank.log.gz", b"\n\n  \n", ("is empty",)),
        ("notes.mcap", b"FLASER 3 1 2 3 0 0 0 0 0 0 1.0 host 1.0\n", ("named like an MCAP file", "holds text")),
        ("run.db3", MCAP_HEAD, ("named like an SQLite database", "holds an MCAP file")),
        ("run.bag", b"SQLite format 3\x00" + bytes(100), ("named like a ROS 1 bag", "holds an SQLite database")),
        ("scan.log", MCAP_HEAD, ("named like a CARMEN log", "holds an MCAP file")),
        ("image.log", b"\x89PNG\r\n\x1a\n" + bytes(200), ("named like a CARMEN log", "holds binary data")),
        ("odd.dat", bytes(range(256)) * 4, ("holds binary data", "expected a CARMEN log")),
        ("broken.log.gz", b"\x1f\x8b\x08\x00garbage-that-is-not-deflate", ("cannot be decompressed",)),
        ("prose.log", b"Dear diary,\ntoday the robot did not move.\n", ("is not a CARMEN log",)),
        ("params.log", b"PARAM robot_front_laser_max 50\nODOM 0 0 0 0 0 0 1.0 host 1.0\n", ("has no front laser",)),
        ("fake.mcap", MCAP_HEAD, ("cannot read bag",)),
    ],
)
def test_a_file_that_is_not_what_its_name_says_is_one_line_and_exit_2(tmp_path, capsys, name, content, fragments):
    path = tmp_path / name
    path.write_bytes(content)
    _fails_with(capsys, ["replay", str(path), "--out", str(tmp_path / "o"), "--no-plot"], *fragments)
    assert not (tmp_path / "o" / "metrics.json").exists()


def test_missing_file_directory_and_bad_options(tmp_path, capsys):
    _fails_with(capsys, ["replay", str(tmp_path / "nothing.log")], "does not exist")
    (tmp_path / "folder").mkdir()
    _fails_with(capsys, ["replay", str(tmp_path / "folder")], "not a ROS 2 bag")
    log = write(tmp_path / "c.log", corridor_lines([181] * 20)[0])
    _fails_with(capsys, ["replay", str(log), "--distance", "far"], "--distance must be a number or 'auto'")
    _fails_with(capsys, ["replay", str(log), "--speed", "-1"], "--speed must be > 0")
    _fails_with(capsys, ["replay", str(log), "--preset", "defualt"], "unknown preset 'defualt'", "did you mean")
    _fails_with(capsys, ["replay", str(log), "--distance", "0.1"], "d_des_m")  # inside the guard zone
    _fails_with(capsys, ["replay", str(log), "--max-scans", "0"], "--max-scans must be >= 1")


def test_gzip_and_plain_text_are_both_carmen_whatever_the_suffix(tmp_path):
    text = ("\n".join(corridor_lines([180] * 5)[0]) + "\n").encode()
    (tmp_path / "a.log").write_bytes(gzip.compress(text))
    (tmp_path / "b.log.gz").write_bytes(text)
    (tmp_path / "c.clf").write_bytes(text)
    assert [sniff(tmp_path / n) for n in ("a.log", "b.log.gz", "c.clf")] == ["gzip", "text", "text"]
    assert {log_format(tmp_path / n) for n in ("a.log", "b.log.gz", "c.clf")} == {"carmen"}
    assert log_name(Path("x/aces-corrected.log.gz")) == "aces-corrected" and log_name(Path("run.mcap")) == "run"


def test_max_scans_and_plot(tmp_path, capsys):
    log = write(tmp_path / "c.log", corridor_lines([361] * 50)[0])
    assert cli.main(["replay", str(log), "--out", str(tmp_path / "o"), "--max-scans", "30"]) == 0
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert m["scans"] == 30 and m["truncated"] is True
    png = (tmp_path / "o" / "plot.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000
    assert "(truncated)" in capsys.readouterr().out


@pytest.mark.skipif(not LOGS.is_dir(), reason="needs ../shared/data/logs (the shared real CARMEN logs)")
@pytest.mark.parametrize(
    ("log", "scans", "plot"), [("aces-corrected.log.gz", 440, True), ("intel-corrected.log.gz", 910, False)]
)
def test_shared_real_logs_run_to_the_end(tmp_path, capsys, log, scans, plot):
    out = tmp_path / "out"
    argv = ["replay", str(LOGS / log), "--out", str(out)] + ([] if plot else ["--no-plot"])
    assert cli.main(argv) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert (m["scans"], m["scans_used"], m["beam_counts"]) == (scans, scans, {"180": scans})
    assert sum(m["mode_fraction"].values()) == pytest.approx(1.0)
    assert m["time_in_mode_s"]["wall_following"] > 0 and m["switches"] > 10
    fb = m["filter_benefit"]
    # measured: ACES 13 stretches / 90 scans, raw 5.7 deg, fused 2.5 deg; Intel 4 / 24, raw 2.8, fused 1.7
    assert fb["stretches"] >= 3 and fb["scans"] >= 20
    assert fb["fused_std_deg"] < 0.8 * fb["raw_beam_std_deg"]
    rows = np.genfromtxt(out / "trace.csv", delimiter=",", names=True)
    assert rows.size == scans and int(rows["straight"].sum()) == fb["scans"]
    assert (out / "plot.png").exists() is plot
    assert "contourfollow replay" in capsys.readouterr().out
