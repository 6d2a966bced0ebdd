"""The compiled controller reads every parameter from FollowerParams: packing is complete, and a parameter set
with every value moved off its default still gives the reference's answers."""

from __future__ import annotations

import dataclasses

import pytest
from helpers_fast import Recorder, stepwise_differences

from contourfollow.controller.compiled import FastContourFollower, has_numba, layout
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams, preset
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import run
from contourfollow.types import Pose2D


def test_every_parameter_field_is_packed() -> None:
    assert set(layout.leaf_names(FollowerParams())) == layout.packed_names()


@pytest.mark.parametrize("params", [preset("default"), preset("paper-wf"), preset("paper-cf")])
def test_packed_columns_hold_the_parameter_values(params: FollowerParams) -> None:
    pf, pi = layout.pack_params(params)
    for name, col in layout._FLOAT_FIELDS.items():
        assert pf[col] == layout._get(params, name), name
    for name, col in layout._INT_FIELDS.items():
        assert pi[col] == int(layout._get(params, name)), name  # type: ignore[call-overload]
    assert pf[layout.P_RADIUS] == params.radius_m


def _moved(obj: object) -> object:
    """Every numeric field of a parameter dataclass moved off its default (staying valid)."""
    changes = {}
    for f in dataclasses.fields(obj):  # type: ignore[arg-type]
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v) and not isinstance(v, Pose2D):
            changes[f.name] = _moved(v)
        elif isinstance(v, float):
            changes[f.name] = v * 1.07
    return dataclasses.replace(obj, **changes)  # type: ignore[type-var]


@pytest.mark.skipif(not has_numba(), reason="numba (the sim extra) is not installed")
def test_parameters_off_their_defaults_give_the_references_answers() -> None:
    base = load("box").controller
    p = _moved(base)
    assert isinstance(p, FollowerParams)
    p = dataclasses.replace(
        p, laser_mount=Pose2D(0.05, 0.01, 0.02), circle_radius_m=0.45, frozen_scan_count=4,
        kalman=dataclasses.replace(p.kalman, first_beam_deg=8, last_beam_deg=27, max_rejected_steps=4),
        loss=dataclasses.replace(p.loss, lost_window_deg=6, min_valid_beams=11),
        guard=dataclasses.replace(p.guard, min_points=3),
        limits=dataclasses.replace(p.limits, v_max_mps=max(p.limits.v_max_mps, p.v_mps)))
    changed = [n for n in layout.leaf_names(p) if layout._get(p, n) != layout._get(base, n)]
    assert len(changed) >= len(layout.leaf_names(p)) - 4  # side, estimator, curvature, predict_rate stay
    rec = Recorder(ContourFollower(p))
    run(load("box"), 0, duration_s=40.0, controller=rec)
    inputs = [(scan, odom, t) for scan, odom, t, _ in rec.log]
    assert stepwise_differences(FastContourFollower(p), ContourFollower(p), inputs) == []
