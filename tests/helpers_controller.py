"""Comparing two controllers' answers: step outputs field by field, and a recording wrapper."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from contourfollow.types import Command, Pose2D, Scan, Status

TOL = 1e-9
ANGLE_FIELDS = {"theta_wall_rad", "theta_err_rad", "impact_angle_rad", "beam_angles_rad"}


def _close(a: Any, b: Any, angle: bool) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return False
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    if not np.array_equal(nan_a, nan_b):
        return False
    x, y = a[~nan_a], b[~nan_b]
    same_inf = (x == y) | (np.isfinite(x) & np.isfinite(y))
    if not same_inf.all():
        return False
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    # beyond 1e250 (adversarial 1e300 ranges) the order of a sum decides where it overflows: no physical value is there
    huge = (np.abs(x) > 1e250) & (np.abs(y) > 1e250) & (np.sign(x) == np.sign(y))
    x, y = x[~huge], y[~huge]
    d = np.abs(x - y)
    if angle:  # -pi + eps and pi - eps are the same direction
        d = np.minimum(d, 2 * math.pi - d)
    return bool((d <= TOL * (1.0 + np.abs(y))).all())


def differences(fast: tuple[Command, Status], ref: tuple[Command, Status]) -> list[str]:
    """Fields in which two (Command, Status) pairs differ: discrete fields exactly, numbers within TOL."""
    out = []
    (cf, sf), (cr, sr) = fast, ref
    for name in ("v_mps", "omega_radps"):
        if not _close(getattr(cf, name), getattr(cr, name), False):
            out.append(f"command.{name}: {getattr(cf, name)!r} != {getattr(cr, name)!r}")
    for name in ("mode", "side", "switch_reason", "saturated", "notes"):
        if getattr(sf, name) != getattr(sr, name):
            out.append(f"{name}: {getattr(sf, name)!r} != {getattr(sr, name)!r}")
    for name in ("last_switch_s", "lyapunov"):
        if not _close(getattr(sf, name), getattr(sr, name), False):
            out.append(f"{name}: {getattr(sf, name)!r} != {getattr(sr, name)!r}")
    for part in ("estimate", "observation"):
        a, b = getattr(sf, part), getattr(sr, part)
        if (a is None) != (b is None):
            out.append(f"{part}: {a!r} != {b!r}")
            continue
        if a is None:
            continue
        for name in a.__dataclass_fields__:
            x, y = getattr(a, name), getattr(b, name)
            if isinstance(y, (bool, np.bool_)) or not isinstance(y, (float, int, np.ndarray, np.floating)):
                if x != y:
                    out.append(f"{part}.{name}: {x!r} != {y!r}")
            elif not _close(x, y, name in ANGLE_FIELDS):
                out.append(f"{part}.{name}: {x!r} != {y!r}")
    return out


class Recorder:
    """A controller wrapper that keeps every (scan, odometry, time) it was given and what it answered."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.params = inner.params
        self.log: list[tuple[Scan, Pose2D, float, tuple[Command, Status]]] = []

    def reset(self) -> None:
        self.inner.reset()
        self.log = []

    def step(self, scan: Scan, odom: Pose2D, t_s: float) -> tuple[Command, Status]:
        out = self.inner.step(scan, odom, t_s)
        self.log.append((scan, odom, t_s, out))
        return out


def replay_differences(fast: Any, log: list[tuple[Scan, Pose2D, float, tuple[Command, Status]]]) -> list[str]:
    """Feed ``fast`` the recorded inputs one by one; the first differing step's differences (empty: all equal)."""
    for k, (scan, odom, t, ref) in enumerate(log):
        diff = differences(fast.step(scan, odom, t), ref)
        if diff:
            return [f"step {k} (t = {t}): {d}" for d in diff]
    return []


# ---------------------------------------------------------------------------------------------------------------
def stepwise_differences(a: Any, b: Any, inputs: list[tuple[Scan, Pose2D, float]]) -> list[str]:
    """Step two controllers on the same inputs; the first step whose outputs differ (empty: none)."""
    for k, (scan, odom, t) in enumerate(inputs):
        diff = differences(a.step(scan, odom, t), b.step(scan, odom, t))
        if diff:
            return [f"step {k} (t = {t}): {d}" for d in diff]
    return []
