"""The :class:`RunResult` of one simulated run: per-step numpy arrays, events, and CSV/NPZ export."""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import IO, Any

import numpy as np

from contourfollow.errors import InputError

# (column name, RunResult attribute, column of a 2D attribute or None, printf format)
_CSV_COLUMNS: tuple[tuple[str, str, int | None, str], ...] = (
    ("t_s", "t_s", None, "%.6f"),
    ("x_true_m", "pose_true", 0, "%.6f"),
    ("y_true_m", "pose_true", 1, "%.6f"),
    ("theta_true_rad", "pose_true", 2, "%.6f"),
    ("x_odom_m", "pose_odom", 0, "%.6f"),
    ("y_odom_m", "pose_odom", 1, "%.6f"),
    ("theta_odom_rad", "pose_odom", 2, "%.6f"),
    ("v_cmd_mps", "v_cmd_mps", None, "%.6f"),
    ("omega_cmd_radps", "omega_cmd_radps", None, "%.6f"),
    ("v_applied_mps", "v_applied_mps", None, "%.6f"),
    ("omega_applied_radps", "omega_applied_radps", None, "%.6f"),
    ("mode", "mode", None, "%d"),
    ("side_sign", "side_sign", None, "%d"),
    ("d_wall_est_m", "d_wall_est_m", None, "%.6f"),
    ("theta_err_rad", "theta_err_rad", None, "%.6f"),
    ("d_err_m", "d_err_m", None, "%.6f"),
    ("theta_wall_rad", "theta_wall_rad", None, "%.6f"),
    ("true_distance_m", "true_distance_m", None, "%.6f"),
    ("clearance_m", "clearance_m", None, "%.6f"),
    ("saturated", "saturated", None, "%d"),
)

_SPLIT = ("collisions_robot_moving", "collisions_robot_stopped")  # absent from files written before the split


@dataclass(frozen=True, eq=False)
class RunResult:
    """Everything recorded in one run, one array row per control step (``t_s[i] = i * dt_s``).

    Row ``i`` holds the state at ``t_s[i]`` (true and odometry pose, clearance, true distance to the followed
    contour on the controller's side), what the controller asked at that time and what the robot applied over
    ``[t_s[i], t_s[i] + dt_s)``. Estimate columns are ``NaN`` when the controller had no wall estimate. When a run
    stops on a collision, the last row is the first pose in contact (its command is never executed).

    Switch events are parallel arrays: at ``switch_t_s[j]`` the mode went from ``switch_from[j]`` to
    ``switch_to[j]`` (``Mode`` values) for ``switch_reason[j]``. ``collision_t_s`` is the first contact time,
    refined inside the step by bisection (``NaN`` without a collision); ``collisions`` counts contact onsets, the
    sum of ``collisions_robot_moving`` (the robot's own move over the step brought it towards what it touched) and
    ``collisions_robot_stopped`` (an obstacle ran into a robot standing, turning on the spot or moving away).
    ``scan_points_xy`` holds world-frame laser end-points of every ``scan_points_every``-th scan (float32).
    """

    t_s: np.ndarray
    pose_true: np.ndarray
    pose_odom: np.ndarray
    v_cmd_mps: np.ndarray
    omega_cmd_radps: np.ndarray
    v_applied_mps: np.ndarray
    omega_applied_radps: np.ndarray
    mode: np.ndarray
    side_sign: np.ndarray
    d_wall_est_m: np.ndarray
    theta_err_rad: np.ndarray
    d_err_m: np.ndarray
    theta_wall_rad: np.ndarray
    true_distance_m: np.ndarray
    clearance_m: np.ndarray
    saturated: np.ndarray
    switch_t_s: np.ndarray
    switch_from: np.ndarray
    switch_to: np.ndarray
    switch_reason: tuple[str, ...]
    collided: bool
    collisions: int
    collisions_robot_moving: int
    collisions_robot_stopped: int
    collision_t_s: float
    scan_points_xy: np.ndarray
    dt_s: float
    radius_m: float
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        parts = (self.collisions_robot_moving, self.collisions_robot_stopped)
        if min(parts) < 0 or sum(parts) != self.collisions:
            raise InputError(
                f"collisions_robot_moving + collisions_robot_stopped of RunResult must be collisions "
                f"({self.collisions}), each >= 0; got {parts[0]} + {parts[1]}"
            )
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    @property
    def n_steps(self) -> int:
        """Number of recorded steps."""
        return int(self.t_s.size)

    @property
    def duration_s(self) -> float:
        """Simulated time covered by the rows (``n_steps * dt_s``)."""
        return float(self.n_steps * self.dt_s)

    def to_csv(self, path: str | Path | IO[str]) -> None:
        """Write one row per step with fixed ``%.6f`` formatting (same seed -> byte-identical file), to a path or
        a text stream."""
        cols = []
        for _, attr, col, _ in _CSV_COLUMNS:
            a = getattr(self, attr)
            cols.append(np.asarray(a[:, col] if col is not None else a, dtype=float))
        table = np.column_stack(cols) if cols else np.zeros((0, 0))
        header = ",".join(c[0] for c in _CSV_COLUMNS)
        np.savetxt(path, table, fmt=[c[3] for c in _CSV_COLUMNS], delimiter=",", header=header, comments="")

    def to_npz(self, path: str | Path) -> None:
        """Write all arrays (and the metadata as JSON) to a compressed ``.npz`` file."""
        data: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "metadata":
                data[f.name] = np.array(json.dumps(value, sort_keys=True, default=str))
            elif f.name == "switch_reason":
                data[f.name] = np.array(value, dtype=str)
            else:
                data[f.name] = np.asarray(value)
        np.savez_compressed(path, **data)

    @classmethod
    def from_npz(cls, path: str | Path) -> RunResult:
        """Read a file written by :meth:`to_npz`."""
        with np.load(path, allow_pickle=False) as z:
            kw: dict[str, Any] = {}
            for f in fields(cls):
                if f.name in _SPLIT and f.name not in z.files:  # written before the split: every contact the robot's
                    kw[f.name] = int(z["collisions"]) if f.name == "collisions_robot_moving" else 0
                    continue
                a = z[f.name]
                if f.name == "metadata":
                    kw[f.name] = json.loads(str(a))
                elif f.name == "switch_reason":
                    kw[f.name] = tuple(str(s) for s in a)
                elif f.name in ("collided",):
                    kw[f.name] = bool(a)
                elif f.name in ("collisions", *_SPLIT):
                    kw[f.name] = int(a)
                elif f.name in ("collision_t_s", "dt_s", "radius_m"):
                    kw[f.name] = float(a)
                else:
                    kw[f.name] = np.array(a)
        return cls(**kw)
