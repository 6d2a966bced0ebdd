"""The controller and the simulator against traces recorded before their restructuring (``record.py``).

Open loop, the controller must answer the stored scans and poses as it did: the same mode and side at every step,
commands within ``CMD_TOL`` and the distance estimate within ``D_TOL`` (both far below anything a robot feels; the
arithmetic is the same, so today they agree to rounding). Closed loop, a whole run must retrace its stored path:
the true pose within ``POSE_TOL_M`` at every kept step, the same modes, and the same metrics.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from contourfollow import scenarios
from contourfollow.scenarios.runner import run
from contourfollow.sim.faults import FaultSet
from contourfollow.types import Pose2D, Scan

HERE = Path(__file__).resolve().parent
CMD_TOL = 1e-9  # m/s and rad/s
D_TOL = 1e-9  # m
POSE_TOL_M = 1e-6

OPEN = sorted(p.name for p in HERE.glob("open-*.npz"))
CLOSED = sorted(p.name for p in HERE.glob("closed-*.npz"))


@pytest.mark.parametrize("name", OPEN)
def test_controller_answers_the_stored_scans_as_recorded(name: str) -> None:
    from golden.record import decode_ranges, scenario_params

    from contourfollow.controller.follower import ContourFollower as FastContourFollower

    g = np.load(HERE / name)
    params = scenario_params(json.loads(str(g["call"]))["scenario"])
    ctrl = FastContourFollower(params)
    meta = tuple(float(x) for x in g["scan_meta"])
    ranges = decode_ranges(g["ranges"])
    out = np.empty((len(g["t"]), 5))
    for i in range(len(g["t"])):
        cmd, st = ctrl.step(Scan(ranges[i], *meta, float(g["stamp"][i])), Pose2D(*g["odom"][i]), float(g["t"][i]))
        out[i] = (
            cmd.v_mps,
            cmd.omega_radps,
            int(st.mode),
            st.side.sign,
            st.estimate.d_wall_m if st.estimate is not None else np.nan,
        )
    assert np.array_equal(out[:, 2], g["mode"]), f"first mode difference at step {np.argmax(out[:, 2] != g['mode'])}"
    assert np.array_equal(out[:, 3], g["side"])
    np.testing.assert_allclose(out[:, 0], g["v"], rtol=0, atol=CMD_TOL)
    np.testing.assert_allclose(out[:, 1], g["omega"], rtol=0, atol=CMD_TOL)
    np.testing.assert_allclose(out[:, 4], g["d_wall"], rtol=0, atol=D_TOL, equal_nan=True)
    assert len(set(g["mode"].tolist())) >= 2 or "straight" in name  # the trace exercises the switching


def _metrics_equal(got: object, want: object, where: str = "") -> None:
    if isinstance(want, dict):
        assert isinstance(got, dict)
        for k, v in want.items():
            assert k in got, f"metrics key {where}{k} missing"
            _metrics_equal(got[k], v, f"{where}{k}.")
    elif isinstance(want, float) and not isinstance(want, bool):
        assert got == pytest.approx(want, rel=1e-9, abs=1e-9, nan_ok=True), where
    else:
        assert got == want, where


@pytest.mark.parametrize("name", CLOSED)
def test_scenario_run_retraces_the_stored_path(name: str) -> None:
    g = np.load(HERE / name)
    call = json.loads(str(g["call"]))
    faults = FaultSet.parse(call["faults"], "golden") if call["faults"] else None
    out = run(
        scenarios.load(call["scenario"]),
        call["seed"],
        duration_s=call["duration_s"],
        speed_mps=call["speed_mps"],
        faults=faults,
    )
    r = out.result
    assert len(r.t_s) == int(g["n_steps"])
    keep = slice(None, None, 5)
    np.testing.assert_allclose(r.pose_true[keep], g["pose_true"], rtol=0, atol=POSE_TOL_M)
    assert np.array_equal(r.mode[keep], g["mode"])
    np.testing.assert_allclose(r.v_cmd_mps[keep], g["v_cmd"], rtol=0, atol=1e-6)
    assert r.collisions == int(g["collisions"])
    _metrics_equal(json.loads(out.metrics.to_json()), json.loads(str(g["metrics"])))
