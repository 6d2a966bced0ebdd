"""The controller reads every parameter from FollowerParams: packing into its parameter rows is complete."""

from __future__ import annotations

import dataclasses

import pytest

from contourfollow.controller import state as layout
from contourfollow.controller.params import CentreParams, FollowerParams, preset
from contourfollow.controller.saturation import scheduled_params


def test_every_parameter_field_is_packed() -> None:
    # the corridor-centre group is read above the step, by CentreFollower
    above = {f"centre.{f.name}" for f in dataclasses.fields(CentreParams)}
    assert set(layout.leaf_names(FollowerParams())) == layout.packed_names() | above
    assert not above & layout.packed_names()


@pytest.mark.parametrize("params", [preset("default"), preset("paper-wf"), preset("paper-cf")])
def test_packed_columns_hold_the_parameter_values(params: FollowerParams) -> None:
    pf, pi = layout.pack_params(params)
    run_with = scheduled_params(params)  # the wall law's gains for the top speed; the rest as given
    assert dataclasses.replace(run_with, wall=params.wall) == params
    for name, col in layout._FLOAT_FIELDS.items():
        assert pf[col] == layout._get(run_with, name), name
    for name, col in layout._INT_FIELDS.items():
        assert pi[col] == int(layout._get(run_with, name)), name  # type: ignore[call-overload]
    assert pf[layout.P_RADIUS] == params.radius_m
