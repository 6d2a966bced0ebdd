"""ContourFollower: the switching contour-following controller, one compiled step per scan; and N robots
stepped from arrays.

The state of each controller is one row of a *bank* (parameter and state arrays, see
:mod:`contourfollow.controller.state`). A lone controller owns a bank of one row;
:meth:`ContourFollower.array_batch` moves several controllers into one shared bank, so that
:meth:`FollowerBatch.step_arrays` steps them all in one compiled call while each controller keeps working through
its own ``step()`` (both act on the same row). The step itself is :func:`contourfollow.controller.step.step`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from contourfollow.controller import perception, response
from contourfollow.controller import state as L
from contourfollow.controller import step as kernels
from contourfollow.controller.params import FollowerParams
from contourfollow.errors import InputError
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status, WallEstimate, WallObservation

_DEFAULT_CAPACITY = 1081  # beams of the last scan kept for the frozen-scan check; grown on demand


def check_params(params: object) -> FollowerParams:
    """``params`` if it is a FollowerParams, the defaults for None; InputError otherwise."""
    if params is None:
        return FollowerParams()
    if not isinstance(params, FollowerParams):
        raise InputError(f"params must be a contourfollow.FollowerParams; got {type(params).__name__}")
    return params


def check_time(t_s: object) -> float:
    """``t_s`` as a float when it is a finite real number of seconds; InputError otherwise."""
    if isinstance(t_s, bool) or not isinstance(t_s, (int, float, np.integer, np.floating)) or not math.isfinite(t_s):
        raise InputError(f"t_s must be a finite number of seconds; got {t_s!r}")
    return float(t_s)


def check_step_inputs(scan: object, odom_pose: object, t_s: object) -> None:
    """InputError unless ``scan`` is a :class:`Scan`, ``odom_pose`` a :class:`Pose2D` and ``t_s`` finite."""
    if not isinstance(scan, Scan):
        raise InputError(f"scan must be a contourfollow.Scan; got {type(scan).__name__}")
    if not isinstance(odom_pose, Pose2D):
        raise InputError(f"odom_pose must be a contourfollow.Pose2D; got {type(odom_pose).__name__}")
    check_time(t_s)


class _Bank:
    """Parameter rows ``pf, pi`` and state rows ``sf, si`` of N robots (one row each)."""

    def __init__(self, pf: np.ndarray, pi: np.ndarray, sf: np.ndarray, si: np.ndarray) -> None:
        self.pf, self.pi, self.sf, self.si = pf, pi, sf, si

    @property
    def capacity(self) -> int:
        """Longest scan (beams) a state row can remember."""
        return int(self.sf.shape[1]) - L.S_LAST_RANGES

    def ensure_capacity(self, n_beams: int) -> None:
        """Widen the state rows so that scans of ``n_beams`` fit (the rows keep their content)."""
        if n_beams > self.capacity:
            sf = np.full((self.sf.shape[0], L.S_LAST_RANGES + max(n_beams, 2 * self.capacity)), np.nan)
            sf[:, : self.sf.shape[1]] = self.sf
            self.sf = sf


@dataclass(frozen=True)
class BatchStep:
    """What :meth:`FollowerBatch.step_arrays` computed, one entry per stepped robot (views, overwritten by the
    next call). Estimates are NaN where the controller has none; ``mode`` holds :class:`Mode` values and
    ``side_sign`` +1 (right) or -1 (left)."""

    v_mps: np.ndarray
    omega_radps: np.ndarray
    mode: np.ndarray
    side_sign: np.ndarray
    saturated: np.ndarray
    d_wall_m: np.ndarray
    theta_err_rad: np.ndarray
    d_err_m: np.ndarray
    theta_wall_rad: np.ndarray
    reason_code: np.ndarray
    reason_arg: np.ndarray


class ContourFollower:
    """The switching contour-following controller of Toibero, Roberti and Carelli, with the corrections of
    docs/theory.md (errata) and the engineering rules of its parameters.

    Examples
    --------
    >>> from contourfollow.controller.params import preset
    >>> f = ContourFollower(preset("default"))
    >>> ranges = np.full(181, np.inf); ranges[:20] = 0.5 / np.cos(np.radians(np.arange(20)))
    >>> cmd, status = f.step(Scan(ranges, -np.pi / 2, np.pi / 180, 0.02, 8.0), Pose2D(0, 0, 0), 0.0)
    >>> status.mode.name, status.side.name, round(status.estimate.d_wall_m, 3)
    ('WALL_FOLLOWING', 'RIGHT', 0.5)
    """

    def __init__(self, params: FollowerParams | None = None) -> None:
        self.params = check_params(params)
        if self.params.side == "centre":
            raise InputError("side 'centre' is held by CentreFollower (contourfollow.follower_for(params) picks it)")
        pf, pi = L.pack_params(self.params)
        sf, si = L.fresh_state(_DEFAULT_CAPACITY)
        self._bank = _Bank(pf[None, :], pi[None, :], sf[None, :], si[None, :])
        self._row = 0
        self._of = np.empty(L.N_OF)
        self._oi = np.zeros(L.N_OI, np.int64)
        self._ob = np.empty((L.N_OB, L.NL_MAX))
        self._directions: tuple[tuple[int, float, float], np.ndarray] | None = None

    def reset(self) -> None:
        """Forget everything: the next step starts a new run (side selection included)."""
        sf, si = L.fresh_state(self._bank.capacity)
        self._bank.sf[self._row] = sf
        self._bank.si[self._row] = si

    def set_distance(self, d_des_m: float) -> None:
        """Follow at ``d_des_m`` from the next step on, keeping the state (the corridor centre's half width).

        A change under a millimetre is ignored (it is below what the law resolves, and repacking costs time).
        """
        if abs(d_des_m - self.params.d_des_m) < 1e-3:
            return
        self.params = dataclasses.replace(self.params, d_des_m=float(d_des_m))
        pf, _ = L.pack_params(self.params)
        self._bank.pf[self._row] = pf

    @property
    def side(self) -> Side | None:
        """The followed side, once chosen."""
        s = int(self._bank.si[self._row, L.T_SIDE])
        return None if s == 0 else (Side.RIGHT if s == L.RIGHT else Side.LEFT)

    @property
    def turn_response(self) -> float:
        """The measured fraction of a change of turn command the robot shows one step later (1: crisp; NaN
        until a few seconds of steps have measured it; :mod:`contourfollow.controller.response`)."""
        return float(response.fraction(self._bank.sf[self._row]))

    def warm_up(self) -> None:
        """Compile the step (or load it from numba's cache) now, on a made-up scan, and forget that scan.

        The first step of a process otherwise pays for it: a second or so from the cache, a minute or more on a
        fresh install. A robot's node calls this before it starts listening, so that no scan waits for it.
        """
        ranges = np.full(181, np.inf)
        ranges[:30] = self.params.d_des_m / np.cos(np.radians(np.arange(30)))
        self.step(Scan(ranges, -math.pi / 2, math.pi / 180, 0.02, 8.0), Pose2D(0.0, 0.0, 0.0), 0.0)
        self.reset()

    def step(self, scan: Scan, odom_pose: Pose2D, t_s: float) -> tuple[Command, Status]:
        """One control step: the command to apply until the next scan and what the controller did.

        Raises
        ------
        InputError
            If ``scan`` is not a :class:`Scan` or ``odom_pose`` not a :class:`Pose2D` or ``t_s`` not finite.
        """
        check_step_inputs(scan, odom_pose, t_s)
        bank, j = self._bank, self._row
        bank.ensure_capacity(scan.n_beams)
        of, oi, ob = self._of, self._oi, self._ob
        k = kernels
        layout = (scan.n_beams, scan.angle_min_rad, scan.angle_increment_rad)
        if self._directions is None or self._directions[0] != layout:  # a scanner keeps its layout: compute once
            self._directions = layout, perception.beam_directions(*layout, self.params.laser_mount.theta_rad)
        k.step(
            bank.pf[j],
            bank.pi[j],
            bank.sf[j],
            bank.si[j],
            scan.ranges_m,
            scan.angle_min_rad,
            scan.angle_increment_rad,
            scan.range_min_m,
            scan.range_max_m,
            scan.stamp_s,
            float(odom_pose.x_m),
            float(odom_pose.y_m),
            float(odom_pose.theta_rad),
            float(t_s),
            of,
            oi,
            ob,
            True,
            self._directions[1],
        )
        return self._unpack(of, oi, ob)

    def _unpack(self, of: np.ndarray, oi: np.ndarray, ob: np.ndarray) -> tuple[Command, Status]:
        """Command and Status objects from the kernel's output rows."""
        mode = Mode(int(oi[L.R_MODE]))
        side = Side.RIGHT if oi[L.R_SIDE] == L.RIGHT else Side.LEFT
        reason = L.reason_text(oi[L.R_REASON], oi[L.R_REASON_ARG], self.params)
        if mode is Mode.STOPPED and not oi[L.R_HAS_OBS]:  # the watchdog's stop: nothing seen this step
            return Command(0.0, 0.0), Status(Mode.STOPPED, side, None, None, reason, float(of[L.O_LAST_SWITCH]), False)
        est = None
        if oi[L.R_HAS_EST]:
            est = WallEstimate(
                float(of[L.O_THETA_WALL]),
                float(of[L.O_RATE]),
                float(of[L.O_D_WALL]),
                float(of[L.O_THETA_ERR]),
                float(of[L.O_D_ERR]),
                float(of[L.O_VARIANCE]),
            )
        nl = self.params.kalman.last_beam_deg + 1
        obs = WallObservation(
            side=side,
            d000_m=float(of[L.O_D000]),
            points_xy_m=np.column_stack((ob[L.B_PX, :nl], ob[L.B_PY, :nl])),
            chord_m=ob[L.B_CHORD, :nl].copy(),
            beam_angles_rad=ob[L.B_ANGLE, :nl].copy(),
            loss_statistic=float(of[L.O_LOSS_STAT]),
            wall_lost=bool(oi[L.R_WALL_LOST]),
            wall_found=bool(oi[L.R_WALL_FOUND]),
            guard_hit=bool(oi[L.R_GUARD_HIT]),
            impact_angle_rad=float(of[L.O_IMPACT_ANGLE]),
            impact_range_m=float(of[L.O_IMPACT_RANGE]),
        )
        cmd = Command(float(of[L.O_V]), float(of[L.O_OMEGA]))
        notes: tuple[str, ...] = ()
        if oi[L.R_PROTECT] == L.PROTECT_SLOW:
            notes = (f"protective zone: slowed for an obstacle {of[L.O_PROTECT_FREE]:.2f} m along the path",)
        return cmd, Status(
            mode,
            side,
            est,
            obs,
            reason,
            float(of[L.O_LAST_SWITCH]),
            bool(oi[L.R_SATURATED]),
            float(of[L.O_LYAP]),
            notes,
        )

    @classmethod
    def array_batch(cls, controllers: Sequence[Any]) -> FollowerBatch | None:
        """Join ``controllers`` (all ContourFollower, each once) into one :class:`FollowerBatch`; ``None``
        when they cannot be joined. Each controller keeps its state and goes on working through ``step()``."""
        if (
            not controllers
            or not all(type(c) is cls for c in controllers)
            or len({id(c) for c in controllers}) != len(controllers)
        ):
            return None
        return FollowerBatch(controllers)


class FollowerBatch:
    """Several :class:`ContourFollower` in one bank, stepped together from arrays (no objects per robot).

    Examples
    --------
    >>> from contourfollow.controller.params import preset
    >>> ctrls = [ContourFollower(preset("default")) for _ in range(3)]
    >>> batch = ContourFollower.array_batch(ctrls)
    >>> ranges = np.full((3, 181), np.inf); ranges[:, :20] = 0.5 / np.cos(np.radians(np.arange(20)))
    >>> out = batch.step_arrays(ranges, np.zeros((3, 3)), 0.0, angle_min_rad=-np.pi / 2,
    ...                         angle_increment_rad=np.pi / 180, range_min_m=0.02, range_max_m=8.0)
    >>> out.mode.tolist(), np.round(out.d_wall_m, 3).tolist()
    ([0, 0, 0], [0.5, 0.5, 0.5])
    """

    def __init__(self, controllers: Sequence[ContourFollower]) -> None:
        banks = [(c._bank, c._row) for c in controllers]
        width = max(b.sf.shape[1] for b, _ in banks)
        sf = np.full((len(banks), width), np.nan)
        for q, (b, r) in enumerate(banks):
            sf[q, : b.sf.shape[1]] = b.sf[r]
        self._bank = _Bank(
            np.stack([b.pf[r] for b, r in banks]),
            np.stack([b.pi[r] for b, r in banks]),
            sf,
            np.stack([b.si[r] for b, r in banks]),
        )
        for q, c in enumerate(controllers):
            c._bank, c._row = self._bank, q
        self.controllers = list(controllers)
        self._of = np.empty((len(banks), L.N_OF))
        self._oi = np.zeros((len(banks), L.N_OI), np.int64)
        self._all = np.arange(len(banks), dtype=np.int64)

    def __len__(self) -> int:
        return len(self.controllers)

    def step_arrays(
        self,
        ranges_m: np.ndarray,
        odom_poses: np.ndarray,
        t_s: float,
        *,
        angle_min_rad: float,
        angle_increment_rad: float,
        range_min_m: float,
        range_max_m: float,
        stamp_s: float = 0.0,
        robots: np.ndarray | None = None,
        parallel: bool = False,
    ) -> BatchStep:
        """One control step of robots ``robots`` (default all), as ``controllers[j].step`` would do.

        Parameters
        ----------
        ranges_m : (m, B) array
            Row q is the scan of robot ``robots[q]`` (one LaserScan layout for all: the keyword arguments).
        odom_poses : (m, 3) array
            Odometry poses ``[x_m, y_m, theta_rad]``.
        t_s : float
            Time of the step.
        parallel : bool
            Spread the robots over numba's threads (worth it for hundreds of robots on an idle machine).
        """
        rows = self._all if robots is None else np.ascontiguousarray(robots, dtype=np.int64)
        ranges = np.ascontiguousarray(ranges_m, dtype=np.float64)
        odom = np.ascontiguousarray(odom_poses, dtype=np.float64)
        m = rows.size
        if ranges.ndim != 2 or ranges.shape[0] != m or odom.shape != (m, 3):
            raise InputError(
                f"step_arrays needs ranges (m, B) and odom_poses (m, 3) for m = {m} robots; got "
                f"{ranges.shape} and {odom.shape}"
            )
        check_time(t_s)
        if m and not (0 <= rows.min() and rows.max() < len(self)):  # the kernel does not check indices
            raise InputError(f"robots of step_arrays must be in [0, {len(self)}); got {rows.min()}..{rows.max()}")
        meta = (float(angle_min_rad), float(angle_increment_rad), float(range_min_m), float(range_max_m))
        if not all(math.isfinite(x) for x in meta) or not 0.0 <= meta[2] < meta[3]:
            raise InputError(f"step_arrays needs a valid LaserScan layout; got {meta}")
        self._bank.ensure_capacity(ranges.shape[1])
        b, of, oi = self._bank, self._of[:m], self._oi[:m]
        kernel = kernels.step_rows_parallel if parallel else kernels.step_rows
        kernel(b.pf, b.pi, b.sf, b.si, rows, ranges, odom, *meta, float(stamp_s), float(t_s), of, oi)
        return BatchStep(
            of[:, L.O_V],
            of[:, L.O_OMEGA],
            oi[:, L.R_MODE],
            oi[:, L.R_SIDE],
            oi[:, L.R_SATURATED] != 0,
            of[:, L.O_D_WALL],
            of[:, L.O_THETA_ERR],
            of[:, L.O_D_ERR],
            of[:, L.O_THETA_WALL],
            oi[:, L.R_REASON],
            oi[:, L.R_REASON_ARG],
        )

    def reason(self, robot: int, code: int, arg: int) -> str:
        """The switch-reason text of a (code, argument) pair for robot ``robot`` (as its Status would say)."""
        return L.reason_text(code, arg, self.controllers[robot].params)
