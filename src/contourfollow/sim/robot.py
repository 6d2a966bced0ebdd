"""Differential-drive robot model: exact unicycle integration, actuator limits and odometry noise.

All functions are pure and vectorised over robots (first axis); poses are ``(n, 3)`` arrays ``[x_m, y_m, theta_rad]``.
They run the compiled building blocks of the simulator's loop (:mod:`contourfollow.sim._kstep`: one unicycle step,
one command limiter, one odometry input), so a pose integrated here is the pose the loop integrates.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from contourfollow.errors import InputError


def _bad(owner: object, name: str, allowed: str) -> InputError:
    return InputError(f"{name} of {type(owner).__name__} must be {allowed}; got {getattr(owner, name)!r}")


def _is_num(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class RobotParams:
    """Physical limits of the simulated robot (defaults: Pioneer 3-DX).

    Parameters
    ----------
    v_max_mps : float
        Largest |v|.
    omega_max_radps : float
        Largest |omega|.
    accel_max_mps2, alpha_max_radps2 : float or None
        Largest |dv/dt| and |domega/dt|; ``None`` means no rate limit.
    radius_m : float
        Radius of the robot disc used for collisions.
    """

    v_max_mps: float = 1.2
    omega_max_radps: float = 5.2
    accel_max_mps2: float | None = 0.5
    alpha_max_radps2: float | None = 2.0
    radius_m: float = 0.25

    def __post_init__(self) -> None:
        for name in ("v_max_mps", "omega_max_radps", "radius_m"):
            v = getattr(self, name)
            if not (_is_num(v) and v > 0):
                raise _bad(self, name, "> 0")
        for name in ("accel_max_mps2", "alpha_max_radps2"):
            v = getattr(self, name)
            if v is not None and not (_is_num(v) and v > 0):
                raise _bad(self, name, "> 0 or None")


def integrate_unicycle(pose: np.ndarray, v_mps: np.ndarray, omega_radps: np.ndarray, dt_s: float) -> np.ndarray:
    """Advance poses by a constant ``(v, omega)`` held for ``dt_s``, exactly (arc of a circle).

    Uses the chord form ``d = v dt sinc(omega dt / 2)`` along heading ``theta + omega dt / 2``, which is exact for
    every omega and reduces smoothly to the straight line when omega is 0.

    Examples
    --------
    >>> p = integrate_unicycle(np.zeros((1, 3)), np.array([1.0]), np.array([np.pi]), 1.0)
    >>> np.round(p, 6).tolist()  # half a circle of radius 1/pi
    [[0.0, 0.63662, 3.141593]]
    """
    p = np.ascontiguousarray(np.asarray(pose, dtype=float).reshape(-1, 3))
    out = np.empty_like(p)
    _kernels().unicycle_rows(p, _flat(v_mps, p.shape[0]), _flat(omega_radps, p.shape[0]), float(dt_s), out)
    return out


def limit_command(
    v_req_mps: np.ndarray,
    omega_req_radps: np.ndarray,
    v_prev_mps: np.ndarray,
    omega_prev_radps: np.ndarray,
    dt_s: float,
    params: RobotParams,
) -> tuple[np.ndarray, np.ndarray]:
    """The command the robot actually applies: saturated in magnitude and in rate.

    Non-finite requests are treated as 0 (a stopped robot), so a bad controller output cannot poison the state.

    Returns
    -------
    v_mps, omega_radps : arrays
        ``|v| <= v_max``, ``|v - v_prev| <= accel_max dt`` (same for omega), as close to the request as allowed.
    """
    args = (v_req_mps, omega_req_radps, v_prev_mps, omega_prev_radps)
    shape = np.broadcast_shapes(*(np.shape(a) for a in args))
    n = math.prod(shape)
    v_out, w_out = np.empty(n), np.empty(n)
    _kernels().limit_rows(*(_flat(a, shape) for a in args), float(dt_s), _limits(params), v_out, w_out)
    return v_out.reshape(shape), w_out.reshape(shape)


def _limits(params: RobotParams) -> np.ndarray:
    """``[v_max, omega_max, accel_max or NaN, alpha_max or NaN, radius]``: the limits as the kernels read them."""
    return np.array(
        [
            params.v_max_mps,
            params.omega_max_radps,
            math.nan if params.accel_max_mps2 is None else params.accel_max_mps2,
            math.nan if params.alpha_max_radps2 is None else params.alpha_max_radps2,
            params.radius_m,
        ]
    )


@dataclass(frozen=True)
class OdometryModel:
    """Wheel-odometry error model.

    The odometry integrates ``v_meas = v_scale * v * (1 + v_noise_frac * N(0,1))`` and likewise for omega, with an
    independent draw per step: a scale error (systematic drift) plus multiplicative noise (random walk).
    """

    v_noise_frac: float = 0.02
    omega_noise_frac: float = 0.05
    v_scale: float = 1.0
    omega_scale: float = 1.0

    def __post_init__(self) -> None:
        for name in ("v_noise_frac", "omega_noise_frac"):
            v = getattr(self, name)
            if not (_is_num(v) and 0 <= v <= 1):
                raise _bad(self, name, "in [0, 1]")
        for name in ("v_scale", "omega_scale"):
            v = getattr(self, name)
            if not (_is_num(v) and 0.5 <= v <= 1.5):
                raise _bad(self, name, "in [0.5, 1.5]")


PERFECT_ODOMETRY = OdometryModel(0.0, 0.0, 1.0, 1.0)


def advance_odometry(
    pose_odom: np.ndarray,
    v_mps: np.ndarray,
    omega_radps: np.ndarray,
    dt_s: float,
    model: OdometryModel,
    rng: np.random.Generator | Sequence[np.random.Generator],
) -> np.ndarray:
    """Advance odometry poses ``(n, 3)`` from the applied command with noise drawn from ``rng``.

    ``rng`` is one Generator (draws a ``(2, n)`` block: v noise then omega noise) or a sequence of ``n`` Generators,
    one per robot (two draws each), so that a robot's noise does not depend on the batch it runs in. The draws are
    made whatever the model, so streams stay aligned when parameters change.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> p = advance_odometry(np.zeros((1, 3)), np.array([1.0]), np.array([0.0]), 1.0, PERFECT_ODOMETRY, rng)
    >>> p.tolist()
    [[1.0, 0.0, 0.0]]
    """
    v = np.asarray(v_mps, dtype=float).reshape(-1)
    w = np.asarray(omega_radps, dtype=float).reshape(-1)
    if isinstance(rng, np.random.Generator):
        z = rng.standard_normal((2, v.size))
    else:
        z = np.array([g.standard_normal(2) for g in rng]).reshape(-1, 2).T
    p = np.ascontiguousarray(np.asarray(pose_odom, dtype=float).reshape(-1, 3))
    out = np.empty_like(p)
    odo = np.array([model.v_noise_frac, model.omega_noise_frac, model.v_scale, model.omega_scale])
    _kernels().odometry_rows(
        p, _flat(v, v.size), _flat(w, w.size), _flat(z[0], v.size), _flat(z[1], v.size), odo, float(dt_s), out
    )
    return out


def _kernels() -> ModuleType:
    """The compiled building blocks (imports numba)."""
    from contourfollow.sim import loop

    loop.kernels()  # numba present, its cache consistent
    from contourfollow.sim import _kstep

    return _kstep


def _flat(a: object, shape: int | tuple[int, ...]) -> np.ndarray:
    """``a`` broadcast to ``shape``, as a contiguous flat float64 array."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=np.float64), shape)).reshape(-1)
