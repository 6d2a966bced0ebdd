"""A :class:`~contourfollow.sim.faults.FaultSet` made ready for one simulated batch.

:class:`FaultRuntime` turns the faults into what the compiled loop (:mod:`contourfollow.sim._kloop`) reads: the
fault parameters (:meth:`FaultRuntime.fault_params`), each robot's fault Generator (``rng``), the first episode of
a frozen scanner or a blackout (:meth:`FaultRuntime.episode_starts`), the laser's world (``sensor_env``: glass
removed) and the path of the moving obstacle (``disc_path``).

Parameter faults are applied once, on construction: ``runtime.lidar`` (noise), ``runtime.robot`` (rate limits),
``runtime.odometry`` (scale error). Robot ``j`` draws from its own Generator, child ``j`` of
``SeedSequence([seed, 0xFA17, 0])``; the glass panes from ``SeedSequence([seed, 0xFA17, 1])``: so robot 0 of a batch
sees the same faults as a single run with the same seed, and the lidar and odometry noise streams are untouched.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from contourfollow.errors import InputError
from contourfollow.sim import fault_env
from contourfollow.sim.environment import Environment
from contourfollow.sim.faults import (
    ActuatorLag,
    Blackout,
    Dropout,
    FaultSet,
    FrozenScanner,
    Glass,
    Latency,
    MixedPixels,
    MovingObstacle,
    OdometryScale,
    RangeNoise,
    RateLimit,
    Slip,
    Spikes,
)
from contourfollow.sim.lidar import LidarParams
from contourfollow.sim.robot import OdometryModel, RobotParams

_TAG = 0xFA17


class FaultRuntime:
    """The faults of one run made ready for the loop (see the module docstring); ``FaultSet()``: none."""

    def __init__(
        self,
        faults: FaultSet | None,
        env: Environment,
        starts: np.ndarray,
        *,
        seed: int,
        dt_s: float,
        robot: RobotParams,
        lidar: LidarParams,
        odometry: OdometryModel,
    ) -> None:
        fs = faults or FaultSet()
        self.faults = fs
        self.dt_s = float(dt_s)
        n = int(np.asarray(starts).reshape(-1, 3).shape[0])
        noise, rate, scale = fs.get(RangeNoise), fs.get(RateLimit), fs.get(OdometryScale)
        self.lidar = dataclasses.replace(lidar, sigma_m=noise.sigma_m) if noise else lidar
        self.robot = (
            robot
            if rate is None
            else dataclasses.replace(
                robot,
                accel_max_mps2=None if robot.accel_max_mps2 is None else robot.accel_max_mps2 * rate.scale,
                alpha_max_radps2=None if robot.alpha_max_radps2 is None else robot.alpha_max_radps2 * rate.scale,
            )
        )
        self.odometry = (
            odometry
            if scale is None
            else dataclasses.replace(
                odometry,
                v_scale=odometry.v_scale * (1.0 + scale.error),
                omega_scale=odometry.omega_scale * (1.0 + scale.error),
            )
        )
        self.rng = [np.random.default_rng(s) for s in np.random.SeedSequence([int(seed), _TAG, 0]).spawn(n)]
        glass: Glass | None = fs.get(Glass)
        panes = None
        if glass is not None:
            segs = getattr(env, "segments", None)
            if segs is None:
                raise InputError(f"fault 'glass' needs a segment world; got a {type(env).__name__}")
            panes = fault_env.glass_panes(
                segs, glass.fraction, glass.pane_m, np.random.default_rng(np.random.SeedSequence([int(seed), _TAG, 1]))
            )
        self.sensor_env = fault_env.sensor_world(env, panes)
        self.disc_path = None
        mov: MovingObstacle | None = fs.get(MovingObstacle)
        if mov is not None:
            self.disc_path = mov.path or _default_path(np.asarray(starts, float).reshape(-1, 3)[0], mov)
        self._episodes = {
            cls: [_first_episode(f, g) for g in self.rng]
            for cls in (FrozenScanner, Blackout)
            if (f := fs.get(cls)) is not None
        }
        lat = fs.get(Latency)
        self.latency_s = lat.latency_s if lat else 0.0

    def fault_params(self) -> np.ndarray:
        """The fault parameters as the compiled loop reads them (columns ``F_*`` of :mod:`._kfaults`)."""
        from contourfollow.sim import _kfaults as K

        fs, fp = self.faults, np.zeros(K.N_FP)
        fp[[K.F_MIXED_P, K.F_DROP_P, K.F_SPIKE_P, K.F_SLIP_P]] = -1.0
        fp[K.F_LAG] = math.nan
        if (f := fs.get(MixedPixels)) is not None:
            fp[K.F_MIXED_P], fp[K.F_MIXED_JUMP] = f.prob, f.jump_m
        if (f := fs.get(Dropout)) is not None:
            fp[K.F_DROP_P] = f.prob
            fp[K.F_DROP_VALUE] = {"inf": K.DROP_INF, "nan": K.DROP_NAN, "mixed": K.DROP_MIXED}[f.value]
        if (f := fs.get(Spikes)) is not None:
            fp[K.F_SPIKE_P] = f.prob
        for cls, on in ((Blackout, K.F_BLACK_ON), (FrozenScanner, K.F_FROZEN_ON)):
            if (f := fs.get(cls)) is not None:
                fp[on : on + 3] = 1.0, f.duration_s, math.nan if f.every_s is None else f.every_s
        if (f := fs.get(FrozenScanner)) is not None:
            fp[K.F_RESTAMP] = float(f.restamp)
        fp[K.F_LATENCY] = self.latency_s
        if (f := fs.get(ActuatorLag)) is not None:
            fp[K.F_LAG] = 1.0 if f.tau_s == 0.0 else -math.expm1(-self.dt_s / f.tau_s)
        if (f := fs.get(Slip)) is not None:
            fp[K.F_SLIP_P], fp[K.F_SLIP_FRAC] = f.prob, f.frac
        if (f := fs.get(MovingObstacle)) is not None:
            assert self.disc_path is not None  # set with the moving obstacle
            (x0, y0), (x1, y1) = self.disc_path
            fp[K.F_DISC_ON : K.F_DISC_Y1 + 1] = 1.0, f.radius_m, f.speed_mps, f.start_s, x0, y0, x1, y1
        return fp

    def episode_starts(self) -> np.ndarray:
        """``(n, 2)``: each robot's first frozen-scanner and first blackout episode (0 without the fault)."""
        out = np.zeros((len(self.rng), 2))
        for col, cls in enumerate((FrozenScanner, Blackout)):
            if cls in self._episodes:
                out[:, col] = self._episodes[cls]
        return out

    def history_rows(self) -> int:
        """Rows of the ring of past moves the latency needs (1 without latency)."""
        return 1 if self.latency_s == 0.0 else int(math.ceil(self.latency_s / self.dt_s)) + 8


def _default_path(start: np.ndarray, mov: MovingObstacle) -> tuple[tuple[float, float], tuple[float, float]]:
    """The line across the start heading, centred ``ahead_m`` ahead; from its left end to its right end."""
    x, y, th = (float(v) for v in start)
    cx, cy = x + mov.ahead_m * math.cos(th), y + mov.ahead_m * math.sin(th)
    nx, ny = -math.sin(th) * mov.span_m / 2, math.cos(th) * mov.span_m / 2
    return ((cx + nx, cy + ny), (cx - nx, cy - ny))


def _first_episode(f: FrozenScanner | Blackout, g: np.random.Generator) -> float:
    if f.start_s is not None:
        return f.start_s
    return float(g.uniform(0.0, f.every_s)) if f.every_s is not None else 0.0
