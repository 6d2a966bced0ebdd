"""`replay` on hand-made CARMEN logs: every CARMEN beam count, beam counts that change, stamps out of order, scans
without a pose; the numbers it reports on a corridor whose geometry is known."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from carmen_corridor import LEFT_M, RIGHT_M, corridor_lines, write

from contourfollow.cli import main as cli
from contourfollow.io.detect import read_log
from contourfollow.replay.run import SKIPPED, line_fit, replay, replay_params
from contourfollow.replay.stats import StraightRule, replay_metrics, straight_stretches
from contourfollow.types import Mode

ROTATION = 0.5  # world direction of the corridor, rad


def _wall_distance(points_xy: np.ndarray) -> np.ndarray:
    """Distance of world points to the nearer of the two corridor walls."""
    c, s = math.cos(ROTATION), math.sin(ROTATION)
    y_c = -s * points_xy[:, 0] + c * points_xy[:, 1]  # coordinate across the corridor
    return np.minimum(np.abs(y_c + RIGHT_M), np.abs(y_c - LEFT_M))


@pytest.mark.parametrize("beams", [180, 181, 360, 361])
def test_corridor_every_beam_count(tmp_path: Path, beams: int) -> None:
    lines, poses = corridor_lines([beams] * 150, rotation_rad=ROTATION)
    rec, fmt = read_log(write(tmp_path / f"c{beams}.log", lines))
    assert fmt == "carmen" and rec.n_scans == 150
    res = replay(rec, replay_params(rec, "default", side="right"), name="corridor", fmt=fmt)
    assert res.used.all()
    wf = res.mode == int(Mode.WALL_FOLLOWING)
    assert wf.mean() >= 0.95
    # the robot is 0.48..0.52 m from the right wall; heading wiggles by 3 deg
    true_d = RIGHT_M + 0.02 * np.sin(0.3 * np.arange(150))
    assert np.median(np.abs(res.d_wall_est_m[wf] - true_d[wf])) < 0.01
    err = np.angle(np.exp(1j * (res.theta_wall_rad[wf] - ROTATION)))  # fused wall angle against the true one
    assert math.degrees(np.sqrt(np.mean(err**2))) < 1.5 and math.degrees(np.max(np.abs(err))) < 4.5  # 1.1, 3.4
    # end-points drawn in the world frame lie on the corridor's walls
    assert np.percentile(_wall_distance(res.endpoints_xy.astype(float)), 99) < 0.03
    m = replay_metrics(rec, res, preset_name="default")
    assert m["beam_counts"] == {str(beams): 150} and m["scans_skipped"] == 0
    assert sum(m["mode_fraction"].values()) == pytest.approx(1.0)
    fb = m["filter_benefit"]
    assert fb["stretches"] >= 1 and fb["scans"] >= 100
    # 5 mm range noise: per beam 2.5-2.7 deg, fused 1.05-1.13 deg; the mean over a scan's beams only 1.8-1.9 deg
    # (eq. 3 measures every beam's angle from beam 0's end-point: their errors share that point's noise)
    assert fb["fused_std_deg"] < 0.6 * fb["raw_beam_std_deg"]
    assert fb["fused_std_deg"] < fb["raw_scan_mean_std_deg"] < fb["raw_beam_std_deg"]


def test_mixed_counts_out_of_order_and_scans_without_pose_through_the_cli(tmp_path: Path, capsys) -> None:
    counts = [180, 181, 360, 361] * 30
    lines, _ = corridor_lines(counts, rotation_rad=ROTATION)
    lines[10], lines[11] = lines[11], lines[10]  # stamps go back once
    for k in (40, 41, 90):  # no pose on the line and no ODOM line near it
        toks = lines[k].split()
        n = int(toks[1])
        toks[2 + n : 2 + n + 6] = ["nan"] * 6
        lines[k] = " ".join(toks)
    log = write(tmp_path / "mixed.log", lines)
    assert cli.main(["replay", str(log), "--out", str(tmp_path / "out"), "--no-plot", "--side", "right"]) == 0
    out = capsys.readouterr().out
    assert "scans used / skipped" in out and "117 / 3" in out
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["beam_counts"] == {"180": 30, "181": 30, "360": 30, "361": 30}
    assert (m["scans"], m["scans_used"], m["scans_skipped"], m["skipped_no_pose"]) == (120, 117, 3, 3)
    assert any("went backwards" in w for w in m["reader_warnings"])
    assert m["mode_fraction"]["wall_following"] > 0.9
    rows = np.genfromtxt(tmp_path / "out" / "trace.csv", delimiter=",", names=True)
    assert rows.size == 120 and np.all(np.diff(rows["t_s"]) >= 0)
    assert int((rows["used"] == 0).sum()) == 3 and np.all(rows["mode"][rows["used"] == 0] == SKIPPED)
    assert set(np.unique(rows["n_beams"]).astype(int)) == {180, 181, 360, 361}


def test_distance_and_speed_auto(tmp_path: Path) -> None:
    lines, _ = corridor_lines([181] * 60)
    rec, _ = read_log(write(tmp_path / "c.log", lines))
    p = replay_params(rec, "default", distance_m="auto", speed_mps="auto")
    assert p.side == "right" and p.d_des_m == pytest.approx(RIGHT_M, abs=0.02)  # the nearer wall, its median range
    assert p.v_mps == pytest.approx(0.2, abs=0.01)
    p = replay_params(rec, "default", distance_m="auto", side="left")
    assert p.side == "left" and p.d_des_m == pytest.approx(LEFT_M, abs=0.03)


def test_straight_stretches_end_where_the_wall_turns(tmp_path: Path) -> None:
    lines_a, _ = corridor_lines([181] * 40, rotation_rad=0.0)
    lines_b, _ = corridor_lines([181] * 40, rotation_rad=0.6, seed=1)
    # second half: the same corridor turned by 0.6 rad, later in time
    shifted = []
    for ln in lines_b:
        toks = ln.split()
        toks[-1] = toks[-3] = f"{float(toks[-1]) + 100.0:.6f}"
        shifted.append(" ".join(toks))
    rec, _ = read_log(write(tmp_path / "turn.log", lines_a + shifted))
    res = replay(rec, replay_params(rec, "default", side="right"))
    stretches = straight_stretches(res)
    assert stretches and all(b <= 40 or a >= 40 for a, b in stretches)
    assert sum(b - a for a, b in stretches) >= 60
    assert straight_stretches(res, StraightRule(max_line_rms_m=1e-6)) == []  # 5 mm noise: no line that tight


def test_line_fit() -> None:
    t = np.linspace(0.0, 2.0, 21)
    pts = np.column_stack((t * math.cos(-0.3), t * math.sin(-0.3) - 0.5))
    pts[:, 1] += np.where(np.arange(21) % 2, 0.01, -0.01) * math.cos(-0.3)
    angle, rms = line_fit(np.vstack((pts, [[np.nan, np.nan]])))
    assert angle == pytest.approx(-0.3, abs=1e-3) and rms == pytest.approx(0.01, rel=0.1)
    assert math.isnan(line_fit(pts[:2])[0])
    with pytest.raises(ValueError, match="max_line_rms_m of StraightRule must be > 0"):
        StraightRule(max_line_rms_m=0.0)


def test_a_log_without_any_pose_is_an_error(tmp_path: Path, capsys) -> None:
    lines = []
    for ln in corridor_lines([181] * 10)[0]:
        toks = ln.split()
        toks[183:189] = ["nan"] * 6
        lines.append(" ".join(toks))
    assert cli.main(["replay", str(write(tmp_path / "p.log", lines)), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("contourfollow: error: none of the 10 scans of") and "have no pose" in err
