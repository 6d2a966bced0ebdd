"""The controller on the inputs of closed-loop runs of the eight paper scenarios: a fresh controller fed a run's
recorded scans, odometry and times answers as the live one did (modes, switch reasons and sides exactly; numbers
within 1e-9), the runs exercise every behaviour and switch, and the re-orientation turn follows the measured turn
response.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import pytest
from helpers_controller import Recorder, replay_differences

from contourfollow.controller.follower import ContourFollower
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import controller_params, run
from contourfollow.sim.faults import FaultSet
from contourfollow.types import Mode

PAPER = [
    "straight-wall",
    "smooth-wall",
    "near-circle",
    "box",
    "office",
    "door-trap",
    "corridor-obstacles",
    "blocked-corridor",
]
DURATION_S = {
    "straight-wall": 30.0,
    "smooth-wall": 40.0,
    "near-circle": 40.0,
    "box": 70.0,
    "office": 80.0,
    "door-trap": 70.0,
    "corridor-obstacles": 70.0,
    "blocked-corridor": 70.0,
}
SEEDS = (0,)


def _recorded_run(name: str, seed: int) -> tuple[object, list]:
    scenario = load(name)
    params = controller_params(scenario)
    rec = Recorder(ContourFollower(params))
    run(scenario, seed, duration_s=DURATION_S[name], controller=rec)
    return params, rec.log


@pytest.fixture(scope="module")
def recorded_run() -> Callable[[str, int], tuple[object, list]]:
    """:func:`_recorded_run`, each (scenario, seed) run once per module whichever tests ask for it, in any order."""
    return functools.cache(_recorded_run)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", PAPER)
def test_a_fresh_controller_answers_a_recorded_run_as_the_live_one_did(recorded_run, name: str, seed: int) -> None:
    """The controller is a function of its inputs and what it remembers of them: nothing else (no state shared
    between controllers, nothing uninitialised) changes its answers."""
    params, log = recorded_run(name, seed)
    assert len(log) >= 0.9 * 10 * DURATION_S[name]  # the run went (nearly) the whole way: no early collision
    assert replay_differences(ContourFollower(params), log) == []


def test_the_scenario_runs_exercised_every_behaviour_and_switch(recorded_run) -> None:
    """Guards the comparisons above against passing on runs that never left wall following."""
    statuses = [st for name in PAPER for seed in SEEDS for *_, (_, st) in recorded_run(name, seed)[1]]
    assert {Mode.WALL_FOLLOWING, Mode.REORIENTATION, Mode.CIRCLE} <= {st.mode for st in statuses}
    assert {
        "guard zone invaded from wall_following: possible crash",
        "guard zone clear: following the wall",
        "wall lost: performing the circle",
        "wall found again with d~ close to d~_lost",
    } <= {st.switch_reason for st in statuses}


def test_a_fresh_controller_answers_a_lagging_robots_run_as_the_live_one_did() -> None:
    # with a 0.2 s actuator lag the robot is not crisp: re-orientation re-targets retarget_rad short of theta_d
    scenario = load("door-trap")
    params = controller_params(scenario)
    rec = Recorder(ContourFollower(params))
    run(scenario, 0, duration_s=70.0, controller=rec, faults=FaultSet.parse({"lag": {}}))
    assert sum(st.mode is Mode.REORIENTATION for *_, (_, st) in rec.log) >= 20  # it did re-orient
    assert rec.inner.turn_response < 0.5
    fresh = ContourFollower(params)
    assert replay_differences(fresh, rec.log) == []
    assert fresh.turn_response == rec.inner.turn_response


def test_crisp_robot_sustains_the_reorientation_turn_and_a_lagging_one_does_not() -> None:
    # measured on the door trap, 120 s, seed 0: 7.1 s re-orienting when re-targeting 0.05 rad short of each
    # theta_d, 6.6 s 0.35 rad short (retarget_crisp_rad, taken once the robot is measured crisp)
    scenario = load("door-trap")
    slow = {"supervisor": {"retarget_crisp_rad": 0.05}}
    ctrl = ContourFollower(controller_params(scenario))
    outs = {
        "default": run(scenario, 0, duration_s=120.0, controller=ctrl),
        "slow": run(scenario, 0, duration_s=120.0, params=slow),
    }
    assert ctrl.turn_response == pytest.approx(1.0, abs=0.05)
    ro_s = {k: float((out.result.mode == int(Mode.REORIENTATION)).sum()) * 0.1 for k, out in outs.items()}
    assert ro_s["slow"] > 3.0
    assert ro_s["default"] < 0.96 * ro_s["slow"], ro_s
    assert outs["default"].metrics.path_length_m > outs["slow"].metrics.path_length_m
    assert outs["default"].metrics.distance_error_m.p95 < 0.05
    # with a 0.2 s lag the robot never counts as crisp: the run is the one that never sustains the turn
    lag = FaultSet.parse({"lag": {}})
    lagged = [run(scenario, 0, duration_s=120.0, params=pr, faults=lag).result for pr in (None, slow)]
    assert np.array_equal(lagged[0].pose_true, lagged[1].pose_true)
