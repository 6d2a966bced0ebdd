"""The corridor-centre scenario: the middle of a corridor past doors on both sides and a side corridor."""

from __future__ import annotations

import numpy as np
import pytest

from contourfollow.evaluation.metrics import centre_offset_m
from contourfollow.scenarios import load, runner


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_corridor_centre_holds_the_middle(seed: int) -> None:
    # measured when written (seeds 0-2): settled |offset| p95 4-5 mm, no side switch of the mode, no collision
    out = runner.run(load("corridor-centre"), seed)
    m = out.metrics
    assert runner.check_acceptance(out) == []
    assert m.side == "centre" and m.collisions == 0
    assert m.distance_error_m.p95 <= 0.03 and m.distance_error_m.n > 600
    offset = centre_offset_m(out.result, out.env)
    judged = np.isfinite(offset)
    assert 0.6 < judged.mean() < 0.95  # beside the doors and the side corridor the offset is not judged
    # both walls were followed in turn: a door on the right hands over to the left wall
    assert {-1, 1} <= set(np.unique(out.result.side_sign).tolist())
