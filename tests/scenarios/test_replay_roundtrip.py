"""A run written with `run --bag` and replayed with `replay` gives the live run's estimates, modes and commands again.

What a bag cannot carry: ``sensor_msgs/LaserScan`` holds ranges and its angle fields as float32, and stamps are
integer nanoseconds. The live controller saw float64. Where no decision of the controller sits within that rounding
of a threshold, replay and run agree to the trace's printed precision on every step (straight-wall in all three
formats; box with a scanner layout that float32 holds exactly). The replay is bit-for-bit the controller run on the
rounded data. With the default layout the angle of beam 0 is stored 4.4e-8 rad off -pi/2; the controller's
"paper beam on a scanner beam" test (perception.sample_ranges) admits 1e-6 rad, so box with the default
layout replays to the live run too (with the earlier 1e-9 rad it diverged at the first corner).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from contourfollow.cli import main as cli
from contourfollow.cli.main import RecordingController, _bag_steps
from contourfollow.controller.follower import ContourFollower
from contourfollow.io import rosmsg
from contourfollow.io.detect import read_log
from contourfollow.io.rosbag import write_bag
from contourfollow.replay.run import replay, replay_params
from contourfollow.scenarios import load, runner
from contourfollow.types import Pose2D, Scan

pytest.importorskip("rosbags", reason="bags need rosbags (contourfollow[ros])")

COLUMNS = [
    ("x_odom_m", "x_m"),
    ("y_odom_m", "y_m"),
    ("theta_odom_rad", "theta_rad"),
    ("v_cmd_mps", "v_cmd_mps"),
    ("omega_cmd_radps", "omega_cmd_radps"),
    ("d_wall_est_m", "d_wall_est_m"),
    ("theta_err_rad", "theta_err_rad"),
    ("d_err_m", "d_err_m"),
    ("theta_wall_rad", "theta_wall_rad"),
]
TOL = 2e-6  # both traces print %.6f: two roundings of 5e-7, plus float32 ranges (measured <= 8e-7 on omega)
F32 = {
    "angle_min_rad": float(np.float32(-np.pi / 2)),
    "angle_increment_rad": float(np.float32(np.pi / 180)),
    "range_min_m": float(np.float32(0.02)),
}


def _run_and_replay(tmp_path: Path, scenario: str, suffix: str, seconds: int, seed: int = 4):
    sc = load(scenario) if not scenario.endswith(".yaml") else None
    p = runner.controller_params(sc) if sc is not None else None
    bag = tmp_path / f"run{suffix}"
    assert (
        cli.main(
            [
                "run",
                scenario,
                "--seed",
                str(seed),
                "--duration",
                str(seconds),
                "--no-plot",
                "--out",
                str(tmp_path / "run"),
                "--bag",
                str(bag),
            ]
        )
        == 0
    )
    if p is None:
        p = runner.controller_params(load(scenario))
    argv = [
        "replay",
        str(bag),
        "--out",
        str(tmp_path / "replay"),
        "--no-plot",
        "--distance",
        str(p.d_des_m),
        "--speed",
        str(p.v_mps),
        "--side",
        p.side,
    ]
    assert cli.main(argv) == 0
    rec, _ = read_log(bag)
    assert replay_params(rec, "default", distance_m=p.d_des_m, speed_mps=p.v_mps, side=p.side) == p
    live = np.genfromtxt(tmp_path / "run" / "trace.csv", delimiter=",", names=True)
    again = np.genfromtxt(tmp_path / "replay" / "trace.csv", delimiter=",", names=True)
    return live, again


def _disagreement(live: np.ndarray, again: np.ndarray) -> dict[str, float]:
    assert live.size == again.size and np.all(again["used"] == 1)
    out = {
        "t_s": float(np.max(np.abs(live["t_s"] - again["t_s"]))),
        "mode": float(np.count_nonzero(live["mode"] != again["mode"])),
        "side": float(np.count_nonzero(live["side_sign"] != again["side_sign"])),
    }
    for a, b in COLUMNS:
        x, y = live[a], again[b]
        out[f"{a} nan"] = float(np.count_nonzero(np.isnan(x) != np.isnan(y)))
        d = np.abs(x - y)
        if "theta" in a:
            d = np.abs((x - y + np.pi) % (2 * np.pi) - np.pi)
        out[a] = float(np.nanmax(d)) if np.isfinite(d).any() else 0.0
    return out


def _assert_same(live: np.ndarray, again: np.ndarray) -> None:
    bad = {
        k: v for k, v in _disagreement(live, again).items() if v > (0 if k in ("mode", "side") or "nan" in k else TOL)
    }
    assert not bad, f"replay differs from the live run: {bad}"


@pytest.mark.parametrize("suffix", [".mcap", ".db3", ".bag"])
def test_straight_wall_replays_to_the_live_trace(tmp_path: Path, suffix: str) -> None:
    live, again = _run_and_replay(tmp_path, "straight-wall", suffix, 30)
    assert live.size == 300
    _assert_same(live, again)


def _box_with_layout(tmp_path: Path, lidar: dict[str, float]) -> str:
    doc = yaml.safe_load(Path(load("box").source).read_text())
    doc["lidar"] = lidar
    path = tmp_path / "box-f32.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def test_box_with_a_float32_exact_layout_replays_to_the_live_trace(tmp_path: Path) -> None:
    """The bag keeps float32 ranges of the live run's float64 ones: over 1,200 scans of ~180 beams, about a
    million comparisons with a threshold (which neighbour supports a return), a rounding of 1e-7 m can flip one
    that lies that close to it. The behaviour is the same (every mode and side); the estimate then differs by
    what one beam more or less in a fit makes, decaying in the Kalman filter (measured: 28 steps, 1.5e-5 rad)."""
    live, again = _run_and_replay(tmp_path, _box_with_layout(tmp_path, F32), ".mcap", 120)
    switches = np.count_nonzero(np.diff(live["mode"]))
    assert live.size == 1200 and switches >= 10  # re-orientations, circles and wall following
    got = _disagreement(live, again)
    assert all(got[k] == 0 for k in got if k in ("mode", "side") or "nan" in k), got
    assert max(got[a] for a, _ in COLUMNS) <= 1e-4, got
    beyond = sum(np.count_nonzero(np.abs(live[a] - again[b]) > TOL) for a, b in COLUMNS if "theta" not in a)
    assert beyond <= 0.05 * live.size, beyond


def _rounded_as_in_a_bag(step) -> tuple[Scan, Pose2D, float]:
    """What a bag keeps of one step: float32 LaserScan fields, heading through a quaternion, stamps in ns."""
    s, f32 = step.scan, (lambda v: float(np.float32(v)))
    t = rosmsg.ns_to_s(rosmsg.s_to_ns(step.t_s))
    scan = Scan(
        np.asarray(s.ranges_m, np.float32).astype(float),
        f32(s.angle_min_rad),
        f32(s.angle_increment_rad),
        f32(s.range_min_m),
        f32(s.range_max_m),
        t,
    )
    o = step.odom_pose
    yaw = rosmsg.yaw_from_quaternion(*rosmsg.quaternion_from_yaw(o.theta_rad))
    return scan, Pose2D(o.x_m, o.y_m, yaw), t


@pytest.fixture(scope="module")
def box_default_layout(tmp_path_factory):
    sc = load("box")
    p = runner.controller_params(sc)
    rec = RecordingController(ContourFollower(p))
    out = runner.run(sc, 4, duration_s=60, controller=rec)
    bag = write_bag(tmp_path_factory.mktemp("box") / "box.mcap", _bag_steps(rec, out.result))
    recording, fmt = read_log(bag)
    return (
        p,
        rec,
        out.result,
        replay(
            recording,
            replay_params(recording, "default", distance_m=p.d_des_m, speed_mps=p.v_mps, side=p.side),
            fmt=fmt,
        ),
    )


def test_replay_is_the_controller_on_the_rounded_data_bit_for_bit(box_default_layout) -> None:
    p, rec, _, res = box_default_layout
    follower = ContourFollower(dataclasses.replace(p))
    steps = [follower.step(*_rounded_as_in_a_bag(s)) for s in rec.steps]
    assert np.array_equal(res.mode, [int(st.mode) for _, st in steps])
    assert np.array_equal(res.omega_cmd_radps, [c.omega_radps for c, _ in steps])
    theta = [st.estimate.theta_wall_rad if st.estimate else np.nan for _, st in steps]
    assert np.array_equal(res.theta_wall_rad, theta, equal_nan=True)


def test_box_with_the_default_layout_replays_to_the_live_run(box_default_layout) -> None:
    _, _, live, res = box_default_layout
    assert np.array_equal(res.mode, live.mode)
    d = np.abs(res.theta_wall_rad - live.theta_wall_rad)
    # float32 rounding (see the float32-exact layout's test): within 1e-6 rad but where a borderline support flips
    assert np.nanmax(d) < 1e-4 and np.count_nonzero(d >= 1e-6) <= 0.05 * d.size
