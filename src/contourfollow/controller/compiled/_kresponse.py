"""Compiled counterpart of :mod:`contourfollow.controller.response` (imports numba): the turn-response fit in the state row
``sf`` (columns ``S_RESP_*``)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contourfollow.controller.compiled._kgeom import wrap_angle
from contourfollow.controller.compiled.layout import S_RESP_COMMAND, S_RESP_HEADING, S_RESP_RATE, S_RESP_SXX, S_RESP_SXY, S_RESP_T
from contourfollow.controller.response import FORGET, MIN_EVIDENCE_RAD2PS2, STEP_MAX_RADPS, STEP_MIN_RADPS


@njit(cache=True)
def measure(sf: np.ndarray, heading: float, t_s: float) -> None:
    """response.measure in place."""
    if not (math.isfinite(sf[S_RESP_HEADING]) and math.isfinite(heading) and t_s > sf[S_RESP_T]):
        sf[S_RESP_RATE] = math.nan
    else:
        rate = wrap_angle(heading - sf[S_RESP_HEADING]) / (t_s - sf[S_RESP_T])
        asked = sf[S_RESP_COMMAND] - sf[S_RESP_RATE]
        if STEP_MIN_RADPS <= abs(asked) <= STEP_MAX_RADPS:
            sf[S_RESP_SXY] = FORGET * sf[S_RESP_SXY] + asked * (rate - sf[S_RESP_RATE])
            sf[S_RESP_SXX] = FORGET * sf[S_RESP_SXX] + asked * asked
        sf[S_RESP_RATE] = rate
    sf[S_RESP_T], sf[S_RESP_HEADING], sf[S_RESP_COMMAND] = t_s, heading, math.nan


@njit(cache=True)
def fraction(sf: np.ndarray) -> float:
    """response.fraction."""
    return sf[S_RESP_SXY] / sf[S_RESP_SXX] if sf[S_RESP_SXX] >= MIN_EVIDENCE_RAD2PS2 else math.nan
