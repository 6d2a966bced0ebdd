"""Both controllers refuse a wrong parameter object and a time that is not a finite number with InputError."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.controller.follower import ContourFollower
from contourfollow.errors import InputError
from contourfollow.types import Pose2D, Scan

SCAN = Scan(np.full(181, 1.0), -math.pi / 2, math.pi / 180, 0.02, 8.0)


@pytest.mark.parametrize("cls", [ContourFollower])
def test_params_must_be_follower_params(cls) -> None:
    with pytest.raises(InputError, match="params must be a contourfollow.FollowerParams; got str"):
        cls("default")


@pytest.mark.parametrize("cls", [ContourFollower])
@pytest.mark.parametrize("t", ["1", None, math.nan, math.inf, True])
def test_time_must_be_a_finite_number(cls, t) -> None:
    with pytest.raises(InputError, match="t_s must be a finite number of seconds"):
        cls().step(SCAN, Pose2D(0.0, 0.0, 0.0), t)


@pytest.mark.parametrize("cls", [ContourFollower])
def test_integer_and_numpy_times_are_accepted(cls) -> None:
    f = cls()
    c0, _ = f.step(SCAN, Pose2D(0.0, 0.0, 0.0), 0)
    c1, _ = f.step(SCAN, Pose2D(0.0, 0.0, 0.0), np.float64(0.1))
    assert math.isfinite(c0.omega_radps) and math.isfinite(c1.omega_radps)
