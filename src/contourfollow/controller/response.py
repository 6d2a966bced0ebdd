"""How crisply the robot follows its turn command, measured online from odometry (pure functions, one per step).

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
from dataclasses import dataclass, replace

from contourfollow.controller.geometry import wrap_angle

STEP_MIN_RADPS = 0.03
STEP_MAX_RADPS = 0.2
FORGET = 0.995  # per sample: the fit remembers the last ~200 samples (20-60 s of following)
MIN_EVIDENCE_RAD2PS2 = 0.1  # sum of squared asked-for steps before the fit is trusted (a few seconds)


@dataclass(frozen=True)
class ResponseState:
    """The last heading and command, and the forgetting least-squares sums."""

    t_s: float = math.nan
    heading_rad: float = math.nan
    rate_radps: float = math.nan  # measured over the last period
    command_radps: float = math.nan  # commanded at the last step
    sxy: float = 0.0
    sxx: float = 0.0


def measure(state: ResponseState, heading_rad: float, t_s: float) -> ResponseState:
    """The state after the odometry heading at ``t_s``: the rate since the last step, and the sample it gives.

    The command is forgotten until :func:`commanded` records this step's. A non-finite heading or a time that does
    not advance breaks the chain: the next step measures no rate.
    """
    if not (math.isfinite(state.heading_rad) and math.isfinite(heading_rad) and t_s > state.t_s):
        return replace(state, t_s=t_s, heading_rad=heading_rad, rate_radps=math.nan, command_radps=math.nan)
    rate = float(wrap_angle(heading_rad - state.heading_rad)) / (t_s - state.t_s)
    asked = state.command_radps - state.rate_radps  # NaN when either is unknown: no sample
    sxy, sxx = state.sxy, state.sxx
    if STEP_MIN_RADPS <= abs(asked) <= STEP_MAX_RADPS:
        sxy = FORGET * sxy + asked * (rate - state.rate_radps)
        sxx = FORGET * sxx + asked * asked
    return ResponseState(t_s, heading_rad, rate, math.nan, sxy, sxx)


def commanded(state: ResponseState, omega_radps: float) -> ResponseState:
    """Record the turn rate commanded at this step."""
    return replace(state, command_radps=omega_radps)


def fraction(state: ResponseState) -> float:
    """The fraction of a change of turn command the robot shows one step later (1 crisp); NaN without evidence."""
    return state.sxy / state.sxx if state.sxx >= MIN_EVIDENCE_RAD2PS2 else math.nan
