"""The watchdog in closed loop, with the simulator's scanner faults: a frozen scanner (same stamp, or new stamps
and the same ranges while turning) and a blackout (no usable scan for longer than the timeout) give a zero command
within one control period of the watchdog's condition, Status says why, and following resumes when valid scans
return."""

from __future__ import annotations

import numpy as np
import pytest

from contourfollow.scenarios import load
from contourfollow.scenarios.runner import run
from contourfollow.sim.faults import FaultSet
from contourfollow.types import Mode

DT = 0.1


def _steps(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    return (t >= t0 - 1e-9) & (t < t1 - 1e-9)


def _check(out, t_fresh_last: float, t_stop: float, t_back: float, reason: str) -> None:  # type: ignore[no-untyped-def]
    r = out.result
    t = r.t_s
    assert not r.collided
    # following right up to the stop, stopped with a zero command from then until valid scans return
    assert np.all(r.mode[_steps(t, t_fresh_last - 1.0, t_stop)] != int(Mode.STOPPED))
    stopped = _steps(t, t_stop, t_back)
    assert np.all(r.mode[stopped] == int(Mode.STOPPED))
    assert np.all(r.v_cmd_mps[stopped] == 0.0) and np.all(r.omega_cmd_radps[stopped] == 0.0)
    k = int(np.flatnonzero(r.switch_to == int(Mode.STOPPED))[0])
    assert r.switch_t_s[k] == pytest.approx(t_stop) and reason in r.switch_reason[k]
    # valid scans again: following resumes on the first of them and the robot moves on
    back = int(np.flatnonzero(r.switch_t_s >= t_back - 1e-9)[0])
    assert r.switch_t_s[back] == pytest.approx(t_back) and r.switch_from[back] == int(Mode.STOPPED)
    assert r.switch_to[back] == int(Mode.WALL_FOLLOWING)
    after = t >= t_back + 3.0
    assert np.all(r.mode[after] == int(Mode.WALL_FOLLOWING)) and np.all(r.v_cmd_mps[after] > 0.15)


def test_frozen_scanner_same_stamp_stops_and_resumes() -> None:
    fs = FaultSet.parse({"frozen": {"duration_s": 2.0, "start_s": 20.0, "every_s": None}})
    out = run(load("straight-wall"), 0, duration_s=30.0, faults=fs)
    n = out.params.frozen_scan_count  # the last fresh scan (t = 19.9) and n - 1 copies of it: stop at 20.3
    _check(out, 19.9, 19.9 + (n - 1) * DT, 22.0, f"scanner frozen: {n} scans with the same stamp")
    # the robot came to rest while stopped (rate limits) and stayed on its side of the wall
    r = out.result
    assert r.v_applied_mps[int(round(21.9 / DT))] == 0.0
    assert np.nanmin(r.clearance_m) > 0.3


def test_frozen_scanner_new_stamps_while_turning_stops_and_resumes() -> None:
    """Identical ranges with new stamps are frozen only while the robot turns (a straight drive may not change a
    real scan): on the near-circle contour the robot turns nearly all the time (here at 0.11 rad/s when the
    scanner freezes; where its turn rate passes near 0, the copies keep it driving straight and nothing is
    found out, as designed)."""
    start = 39.0
    fs = FaultSet.parse({"frozen": {"duration_s": 3.0, "start_s": start, "every_s": None, "restamp": True}})
    out = run(load("near-circle"), 0, duration_s=50.0, faults=fs)
    r = out.result
    k = int(np.flatnonzero(r.switch_to == int(Mode.STOPPED))[0])
    n = out.params.frozen_scan_count
    # the watchdog's condition: n identical scans (the last fresh one and n - 1 copies) and an odometry turn of
    # more than 2 deg since the last fresh one; the stop comes on the first step where both hold
    i0 = int(round(start / DT)) - 1
    assert abs(r.omega_cmd_radps[i0]) > 0.1
    turned = np.abs(np.angle(np.exp(1j * (r.pose_odom[:, 2] - r.pose_odom[i0, 2])))) > np.radians(2.0)
    cond = (np.arange(r.n_steps) >= i0 + n - 1) & turned
    assert r.switch_t_s[k] == pytest.approx(r.t_s[np.flatnonzero(cond)[0]])
    assert r.switch_t_s[k] < start + 2.0  # the copies keep the robot turning: it is found out within 2 s
    assert "identical scans while turning" in r.switch_reason[k]
    _check(out, r.t_s[i0], float(r.switch_t_s[k]), start + 3.0, "scanner frozen")


def test_blackout_stops_after_the_scan_timeout_and_resumes() -> None:
    fs = FaultSet.parse({"blackout": {"duration_s": 2.0, "start_s": 20.0, "every_s": None}})
    out = run(load("straight-wall"), 0, duration_s=30.0, faults=fs)
    timeout = out.params.scan_timeout_s  # 0.5 s after the last usable scan (19.9): the first step past it
    _check(out, 19.9, 19.9 + timeout + DT, 22.0, f"no usable scan for more than {timeout} s")
