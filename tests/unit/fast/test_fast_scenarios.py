"""The compiled controller against the reference on the inputs of closed-loop runs of the eight paper scenarios.

The reference drives each run; its scans, odometry and times are recorded and fed to both controllers, which must
answer the same (modes, switch reasons and sides exactly; numbers within 1e-9) and remember the same. Before each
step the reference's state is loaded into the fast controller: the reference's own filter amplifies last-bit
differences in some circles (measured in door-trap: a 1e-12 change of theta_wall grows about x2 per step, up to
x954 in 10 steps, through the curvature correction; with curvature_correction=False it shrinks), so comparing
free-running copies there would compare rounding noise, not the step function. Where the loop contracts (wall
following) the free-running replay is compared too.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import pytest
from helpers_fast import Recorder, replay_differences, stepwise_differences

from contourfollow.controller.compiled import FastContourFollower, has_numba
from contourfollow.controller.follower import ContourFollower
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import controller_params, run
from contourfollow.sim.faults import FaultSet
from contourfollow.types import Mode

pytestmark = pytest.mark.skipif(not has_numba(), reason="numba (the sim extra) is not installed")

PAPER = ["straight-wall", "smooth-wall", "near-circle", "box", "office", "door-trap", "corridor-obstacles",
         "blocked-corridor"]
DURATION_S = {"straight-wall": 30.0, "smooth-wall": 40.0, "near-circle": 40.0, "box": 70.0, "office": 80.0,
              "door-trap": 70.0, "corridor-obstacles": 70.0, "blocked-corridor": 70.0}
SEEDS = (0, 1)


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
def test_fast_step_equals_the_reference_step_on_every_input_of_a_scenario_run(recorded_run, name: str,
                                                                            seed: int) -> None:
    params, log = recorded_run(name, seed)
    assert len(log) >= 0.9 * 10 * DURATION_S[name]  # the run went (nearly) the whole way: no early collision
    inputs = [(scan, odom, t) for scan, odom, t, _ in log]
    assert stepwise_differences(FastContourFollower(params), ContourFollower(params), inputs) == []


@pytest.mark.parametrize("name", ["straight-wall", "smooth-wall", "near-circle"])
def test_free_running_fast_controller_repeats_a_wall_following_run(name: str) -> None:
    params, log = _recorded_run(name, 2)
    assert replay_differences(FastContourFollower(params), log) == []


def test_the_scenario_runs_exercised_every_behaviour_and_switch(recorded_run) -> None:
    """Guards the comparisons above against passing on runs that never left wall following."""
    statuses = [st for name in PAPER for seed in SEEDS for *_, (_, st) in recorded_run(name, seed)[1]]
    assert {Mode.WALL_FOLLOWING, Mode.REORIENTATION, Mode.CIRCLE} <= {st.mode for st in statuses}
    assert {"guard zone invaded from wall_following: possible crash", "guard zone clear: following the wall",
            "wall lost: performing the circle", "wall found again with d~ close to d~_lost"} <= {
        st.switch_reason for st in statuses}


def test_fast_step_equals_the_reference_step_on_a_lagging_robot() -> None:
    # with a 0.2 s actuator lag the robot is not crisp: re-orientation re-targets retarget_rad short of theta_d
    scenario = load("door-trap")
    params = controller_params(scenario)
    rec = Recorder(ContourFollower(params))
    run(scenario, 0, duration_s=70.0, controller=rec, faults=FaultSet.parse({"lag": {}}))
    inputs = [(scan, odom, t) for scan, odom, t, _ in rec.log]
    assert sum(st.mode is Mode.REORIENTATION for *_, (_, st) in rec.log) >= 20  # it did re-orient
    assert rec.inner.turn_response < 0.5
    fast, ref = FastContourFollower(params), ContourFollower(params)
    assert stepwise_differences(fast, ref, inputs) == []
    assert fast.turn_response == pytest.approx(ref.turn_response, abs=1e-12)


def test_crisp_robot_sustains_the_reorientation_turn_and_a_lagging_one_does_not() -> None:
    # measured on the door trap, 120 s, seed 0: 7.7 s re-orienting when re-targeting 0.05 rad short of each
    # theta_d, 6.7 s 0.35 rad short (retarget_crisp_rad, taken once the robot is measured crisp)
    scenario = load("door-trap")
    slow = {"supervisor": {"retarget_crisp_rad": 0.05}}
    ctrl = FastContourFollower(controller_params(scenario))
    outs = {"default": run(scenario, 0, duration_s=120.0, controller=ctrl),
            "slow": run(scenario, 0, duration_s=120.0, params=slow)}
    assert ctrl.turn_response == pytest.approx(1.0, abs=0.05)
    ro_s = {k: float((out.result.mode == int(Mode.REORIENTATION)).sum()) * 0.1 for k, out in outs.items()}
    assert ro_s["slow"] > 3.0
    assert ro_s["default"] < 0.93 * ro_s["slow"], ro_s
    assert outs["default"].metrics.path_length_m > outs["slow"].metrics.path_length_m
    assert outs["default"].metrics.distance_error_m.p95 < 0.05
    # with a 0.2 s lag the robot never counts as crisp: the run is the one that never sustains the turn
    lag = FaultSet.parse({"lag": {}})
    lagged = [run(scenario, 0, duration_s=120.0, params=pr, faults=lag).result for pr in (None, slow)]
    assert np.array_equal(lagged[0].pose_true, lagged[1].pose_true)
