"""How crisply the robot follows its turn command, measured online from odometry (compiled, in place on the
controller's state row).

Each step the controller knows the turn rate it commanded one period ago and measures, from the odometry heading,
the rate at which the robot turned since. A robot that follows its command within one control period shows all of
a change of command one step later; a drive with a first-order lag of time constant tau shows ``1 - exp(-dt/tau)``
of it (0.39 at tau = 0.2 s and dt = 0.1 s, 0.63 at 0.1 s, 0.86 at 0.05 s). The *response* is the least-squares
slope of the measured change of rate on the asked-for change (the command minus the last measured rate),
with exponential forgetting, over the steps that asked for a change between :data:`STEP_MIN_RADPS` (above
odometry noise) and :data:`STEP_MAX_RADPS` (what an angular-acceleration limit of 2 rad/s^2 lets through in 0.1 s,
so that a crisp robot is not mistaken for a slow one while it rate-limits a large step).

Noise in the measured rate enters both sides of the fit: it leaves a crisp robot's slope at 1 and pulls a lagging
robot's towards 1 only by the noise variance over the asked-for steps' (a few per cent with 5 % odometry noise).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contourfollow.controller.geometry import wrap_angle_scalar as wrap_angle
from contourfollow.controller.state import S_RESP_COMMAND, S_RESP_HEADING, S_RESP_RATE, S_RESP_SXX, S_RESP_SXY, S_RESP_T

STEP_MIN_RADPS = 0.03
STEP_MAX_RADPS = 0.2
FORGET = 0.995  # per sample: the fit remembers the last ~200 samples (20-60 s of following)
MIN_EVIDENCE_RAD2PS2 = 0.1  # sum of squared asked-for steps before the fit is trusted (a few seconds)


@njit(cache=True)
def measure(sf: np.ndarray, heading: float, t_s: float) -> None:
    """Take the odometry heading at ``t_s`` (in place on the state row ``sf``): the rate since the last step, and
    the sample it gives. The command is forgotten until :func:`commanded` records this step's. A non-finite
    heading or a time that does not advance breaks the chain: the next step measures no rate."""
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
    """The measured fraction of a change of turn command the robot shows one step later (1: crisp; NaN until
    :data:`MIN_EVIDENCE_RAD2PS2` of asked-for steps have been seen)."""
    return sf[S_RESP_SXY] / sf[S_RESP_SXX] if sf[S_RESP_SXX] >= MIN_EVIDENCE_RAD2PS2 else math.nan


@njit(cache=True)
def commanded(sf: np.ndarray, omega_radps: float) -> None:
    """Record the turn rate commanded at this step (in place on the state row ``sf``)."""
    sf[S_RESP_COMMAND] = omega_radps
