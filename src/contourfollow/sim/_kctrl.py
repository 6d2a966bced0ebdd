"""The simulator's one contact with the compiled controller: its step kernel, its layout and its bank.

Everything of the controller package that the simulator's compiled loop uses is imported here (and only here):
the step kernel (``step(pf, pi, sf, si, ranges, angle_min, inc, range_min, range_max, stamp, ox, oy, oth, t, of,
oi, ob, want_obs, directions)``), the column constants of its output rows, the beam-direction table and the angle
wrap. :func:`control` writes one step's answer into a row of the loop's command table (``C_*`` columns), the same
row a plain Python controller's ``(Command, Status)`` fills through :func:`command_row`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit

from contourfollow.controller.follower import FollowerBatch
from contourfollow.controller.geometry import wrap_angle_scalar as wrap_angle
from contourfollow.controller.state import (
    N_OB,
    N_OF,
    N_OI,
    O_D_ERR,
    O_D_WALL,
    O_OMEGA,
    O_THETA_ERR,
    O_THETA_WALL,
    O_V,
    R_MODE,
    R_REASON,
    R_REASON_ARG,
    R_SATURATED,
    R_SIDE,
)
from contourfollow.controller.step import shared_directions
from contourfollow.controller.step import step as _step

__all__ = [
    "C_D_ERR",
    "C_D_WALL",
    "C_MODE",
    "C_OMEGA",
    "C_SAT",
    "C_SIDE",
    "C_THETA_ERR",
    "C_THETA_WALL",
    "C_V",
    "N_CMD",
    "command_row",
    "compiled_batch",
    "control",
    "directions",
    "wrap_angle",
]

#: columns of the command table: requested (v, omega), the estimate, the side sign, saturation and the mode
C_V, C_OMEGA, C_D_WALL, C_THETA_ERR, C_D_ERR, C_THETA_WALL, C_SIDE, C_SAT, C_MODE = range(9)
N_CMD = 9


def compiled_batch(controllers: Sequence[Any]) -> FollowerBatch | None:
    """The controllers joined in one compiled bank when they are all compiled followers, else None."""
    join = getattr(type(controllers[0]), "array_batch", None)
    batch = join(controllers) if join is not None else None
    return batch if type(batch) is FollowerBatch else None


def bank(batch: FollowerBatch, n_beams: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The batch's parameter and state rows ``(pf, pi, sf, si)``, wide enough for scans of ``n_beams``."""
    batch._bank.ensure_capacity(n_beams)
    b = batch._bank
    return b.pf, b.pi, b.sf, b.si


@njit(cache=True)
def directions(pf: np.ndarray, n_beams: int, angle_min: float, inc: float) -> np.ndarray:
    """The beam-direction table shared by the bank's robots (empty when their mounts differ)."""
    return shared_directions(pf, np.arange(pf.shape[0]), n_beams, angle_min, inc)


@njit(cache=True)
def scratch(n_rob: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-robot output rows of the kernel: floats, ints and (unused) beam outputs."""
    return np.empty((n_rob, N_OF)), np.empty((n_rob, N_OI), np.int64), np.empty((n_rob, N_OB, 1))


@njit(cache=True)
def control(j, pf, pi, sf, si, ranges, lid, stamp, ox, oy, oth, t, of, oi, ob, dirs, cmd, codes, q):
    """One controller step of robot ``j``: its command-table row ``cmd[j]`` and reason codes ``codes[:, j, q]``."""
    _step(
        pf[j],
        pi[j],
        sf[j],
        si[j],
        ranges,
        lid[0],
        lid[1],
        lid[2],
        lid[3],
        stamp,
        ox,
        oy,
        oth,
        t,
        of[j],
        oi[j],
        ob[j],
        False,
        dirs,
    )
    f, k, c = of[j], oi[j], cmd[j]
    c[C_V], c[C_OMEGA], c[C_D_WALL], c[C_THETA_ERR] = f[O_V], f[O_OMEGA], f[O_D_WALL], f[O_THETA_ERR]
    c[C_D_ERR], c[C_THETA_WALL], c[C_SIDE] = f[O_D_ERR], f[O_THETA_WALL], float(k[R_SIDE])
    c[C_SAT], c[C_MODE] = 1.0 if k[R_SATURATED] != 0 else 0.0, float(k[R_MODE])
    codes[0, j, q], codes[1, j, q] = k[R_REASON], k[R_REASON_ARG]


def command_row(row: np.ndarray, command: Any, status: Any) -> None:
    """Fill a command-table row from a Python controller's ``(Command, Status)``."""
    e = status.estimate
    est = (math.nan,) * 4 if e is None else (e.d_wall_m, e.theta_err_rad, e.d_err_m, e.theta_wall_rad)
    row[:] = (
        command.v_mps,
        command.omega_radps,
        *est,
        status.side.sign,
        float(bool(status.saturated)),
        int(status.mode),
    )
