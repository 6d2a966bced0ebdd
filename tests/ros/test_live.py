"""The node and the simulator bridge in separate processes over DDS: the closed loop, shutdown, faults on the wire."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import BIN, Listener, Procs, node_params, wait_exit

from contourfollow.io.ros.bridge import mode_shares
from contourfollow.scenarios import load, runner

RATE = 8.0  # simulated seconds per wall second in the closed-loop runs (lockstep: at most)
SIM = ("--sim-time", "-p", "use_sim_time:=true")


def bridge(procs: Procs, scenario: str, *args: str, name: str = "bridge") -> subprocess.Popen:
    return procs.start(name, "contourfollow", "ros-sim", scenario, *args)


@pytest.mark.parametrize("scenario", ["straight-wall", "box"])
def test_closed_loop_meets_the_acceptance_and_matches_the_in_process_run(
    scenario: str, procs: Procs, tmp_path: Path
) -> None:
    node = procs.node(node_params(tmp_path, scenario, use_sim_time=True))
    rec, bag = tmp_path / "live.npz", tmp_path / "live.mcap"
    b = bridge(
        procs,
        scenario,
        "--sim-time",
        "--lockstep",
        "--rate",
        str(RATE),
        "--duration",
        "60",
        "--record",
        str(rec),
        "--bag",
        str(bag),
    )
    assert wait_exit(b, 120) == 0, b.log_path.read_text()
    live = json.loads(rec.with_suffix(".json").read_text())
    ref = runner.run(load(scenario), 0, duration_s=60.0)
    m = ref.metrics
    print(
        f"{scenario}: live p95 {live['settled_p95_m']:.4f} m (in-process {m.distance_error_m.p95:.4f}), path "
        f"{live['path_length_m']:.2f} m ({m.path_length_m:.2f}), final {live['final_pose']} "
        f"({ref.result.pose_true[-1].tolist()}), fresh commands {live['fresh_command_share']:.3f}"
    )
    # the scenario's acceptance, judged on the minute (progress: distance along the contour)
    assert live["steps"] == 600 and live["collisions"] == 0 and live["acceptance_failures"] == []
    assert live["settled_p95_m"] <= live["settled_p95_limit_m"]
    assert live["path_length_m"] >= 0.95 * ref.params.v_mps * 60.0
    # the same run as in-process within: p95 5 mm, path 2 %, final position 0.15 m, behaviour shares 0.03
    assert live["fresh_command_share"] >= 0.98  # the node answered (nearly) every scan before the next
    assert abs(live["settled_p95_m"] - m.distance_error_m.p95) <= 0.005
    assert abs(live["path_length_m"] - m.path_length_m) <= 0.02 * m.path_length_m
    assert math.dist(live["final_pose"][:2], ref.result.pose_true[-1, :2]) <= 0.15
    ref_shares = mode_shares(ref.result.mode)
    for mode in ("wall_following", "circle", "reorientation"):
        assert abs(live["mode_shares"][mode] - ref_shares[mode]) <= 0.03, (mode, live["mode_shares"], ref_shares)
    if scenario == "box":
        assert live["laps"] >= 0.9 and abs(live["laps"] - m.laps) <= 0.05
    # the bag of the live loop replays open loop with the same behaviour shares
    out = tmp_path / "replay"
    p = ref.params
    res = subprocess.run(
        [
            str(BIN / "contourfollow"),
            "replay",
            str(bag),
            "--out",
            str(out),
            "--no-plot",
            "--distance",
            str(p.d_des_m),
            "--speed",
            str(p.v_mps),
            "--side",
            str(p.side),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    replay = json.loads((out / "metrics.json").read_text())["mode_fraction"]
    print(f"{scenario}: replay shares {replay}, live {live['mode_shares']}")
    for mode in ("wall_following", "circle", "reorientation"):
        assert abs(replay[mode] - live["mode_shares"][mode]) <= 0.03
    node.send_signal(signal.SIGINT)
    assert wait_exit(node, 10) == 0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_leaves_the_robot_standing(
    sig: signal.Signals, procs: Procs, listener: Listener, tmp_path: Path
) -> None:
    node = procs.node(node_params(tmp_path, "straight-wall", use_sim_time=True))
    bridge(procs, "straight-wall", "--sim-time", "--rate", "2")
    assert listener.wait_for(lambda s: sum(v > 0.1 for _, v, _ in s.cmds) >= 20, 60), "the node never drove"
    sent = time.monotonic()
    node.send_signal(sig)
    code = wait_exit(node, 10)
    took = time.monotonic() - sent
    log = node.log_path.read_text()
    assert listener.wait_for(lambda s: s.status and s.status[-1][1]["reason"] == "shutdown", 5)
    t_last, v_last, w_last = listener.cmds[-1]
    print(
        f"{sig.name}: exit {code} after {took:.2f} s; last command ({v_last}, {w_last}) "
        f"{t_last - sent:.3f} s after the signal"
    )
    assert code == 0 and "Traceback" not in log and f"stopped on {sig.name}: zero command sent" in log
    # the zero command goes out within tens of milliseconds; the exit (rclpy's teardown) takes 2-3 s on a busy
    # two-core machine
    assert (v_last, w_last) == (0.0, 0.0) and sent <= t_last < sent + 0.5 and took < 8.0


def test_scans_stop_and_the_node_stops_within_its_timeout(procs: Procs, listener: Listener, tmp_path: Path) -> None:
    procs.node(node_params(tmp_path, "straight-wall", use_sim_time=True, scan_timeout_s=0.5))
    rec = tmp_path / "live.npz"
    b = bridge(
        procs,
        "straight-wall",
        "--sim-time",
        "--rate",
        "2",
        "--duration",
        "25",
        "--scan-stop-at",
        "20",
        "--record",
        str(rec),
    )
    assert wait_exit(b, 60) == 0
    stops = [d for _, d in listener.status if str(d.get("reason", "")).startswith("no scan for")]
    assert stops, "no watchdog stop on the status topic"
    last_scan_s = 19.9  # the last scan went out at 19.9 s (dt 0.1 s)
    delay = stops[0]["stamp_s"] - last_scan_s
    r = np.load(rec)
    v = r["v_cmd_mps"]
    stopped_at = r["t_s"][np.flatnonzero((r["t_s"] > last_scan_s) & (v == 0.0))[0]]
    print(
        f"scan stop: zero command {delay:.2f} s (status stamp) after the last scan; applied from "
        f"{stopped_at - last_scan_s:.2f} s; v before {v[198]:.3f} m/s"
    )
    # within the node's scan_timeout_s (0.5 s), and not more than one watchdog period (0.1 s) early
    assert v[198] > 0.15 and 0.5 - 0.1 < delay <= 0.5 + 1e-6
    assert np.all(v[r["t_s"] >= last_scan_s + 0.8] == 0.0)  # and the robot stays stopped


@pytest.mark.parametrize(
    "fault, reason",
    [
        ("--odom-stop-at", "no odometry within 0.2 s of the scan"),
        ("--odom-jump-at", "odometry jumped 1.02 m between two messages"),
    ],
)
def test_odometry_faults_stop_with_the_reason(
    fault: str, reason: str, procs: Procs, listener: Listener, tmp_path: Path
) -> None:
    node = procs.node(node_params(tmp_path, "straight-wall", use_sim_time=True))
    b = bridge(procs, "straight-wall", "--sim-time", "--rate", "2", "--duration", "15", fault, "10")
    assert wait_exit(b, 60) == 0
    hits = [
        (d["stamp_s"], c)
        for (_, d), c in zip(listener.status, range(len(listener.status)), strict=True)
        if d.get("reason") == reason
    ]
    assert hits, f"no status with {reason!r}"
    delay = hits[0][0] - 10.0
    print(f"{fault}: stop with '{reason}' {delay:.2f} s after the fault")
    assert 0.0 <= delay <= 0.25
    assert node.poll() is None  # still up


def test_malformed_scans_are_logged_once_and_ignored(procs: Procs, tmp_path: Path, domain: int) -> None:
    import rclpy
    from sensor_msgs.msg import LaserScan

    node = procs.node(node_params(tmp_path, "straight-wall", use_sim_time=True))
    rec = tmp_path / "live.npz"
    b = bridge(procs, "straight-wall", "--sim-time", "--rate", "2", "--duration", "20", "--record", str(rec))
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    pub_node = rclpy.create_node("bad_scans", context=ctx)
    pub = pub_node.create_publisher(LaserScan, "/scan", 10)
    try:
        bad = []
        for k in range(3):
            m = LaserScan()
            m.angle_min, m.angle_increment, m.range_min, m.range_max = -1.5, 0.0175, 0.02, 8.0
            m.angle_max = m.angle_min + 0.0175 * 180
            m.ranges = [1.0] * 181
            if k == 0:
                m.ranges = [1.0] * 90  # wrong length
            elif k == 1:
                m.angle_increment = 0.0
            else:
                m.angle_min = math.nan
            bad.append(m)
        end = time.monotonic() + 8.0
        sent = 0
        while time.monotonic() < end:
            for m in bad:
                pub.publish(m)
                sent += 1
            time.sleep(0.05)
    finally:
        pub_node.destroy_node()
        rclpy.shutdown(context=ctx)
    assert wait_exit(b, 60) == 0
    live = json.loads(rec.with_suffix(".json").read_text())
    log = node.log_path.read_text()
    kinds = [line for line in log.splitlines() if "ignoring malformed LaserScans" in line]
    print(f"malformed: {sent} bad scans sent; {len(kinds)} log lines; live path {live['path_length_m']:.2f} m")
    assert node.poll() is None and "Traceback" not in log
    assert len(kinds) == 3 and {k.split("(")[1].split(";")[0] for k in kinds} == {
        "wrong number of ranges",
        "zero angle_increment",
        "non-finite angle or range limit",
    }
    assert live["collisions"] == 0 and live["path_length_m"] >= 0.95 * 0.2 * 20.0


def test_a_restarted_bridge_is_picked_up(procs: Procs, listener: Listener, tmp_path: Path) -> None:
    node = procs.node(node_params(tmp_path, "straight-wall"))  # real time: wall-clock stamps
    first = bridge(procs, "straight-wall", "--duration", "4", name="bridge1")
    assert wait_exit(first, 60) == 0
    ended = time.monotonic()
    assert listener.wait_for(lambda s: s.cmds and s.cmds[-1][1:] == (0.0, 0.0), 3), "no stop after the bridge went"
    stop_s = listener.cmds[-1][0] - ended
    n_before = len(listener.cmds)
    second = bridge(procs, "straight-wall", "--duration", "4", name="bridge2")
    started = time.monotonic()
    assert listener.wait_for(lambda s: any(v > 0.05 for _, v, _ in s.cmds[n_before:]), 30), "not picked up"
    resumed_s = next(t for t, v, _ in listener.cmds[n_before:] if v > 0.05) - started
    print(
        f"restart: stopped {stop_s:.2f} s after the first bridge ended; driving again {resumed_s:.2f} s after "
        "the second started"
    )
    assert stop_s <= 0.5 + 0.1 + 0.3 and node.poll() is None
    assert wait_exit(second, 60) == 0
