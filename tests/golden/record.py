"""Record the golden traces in this folder: ``python tests/golden/record.py`` (rewrites every ``*.npz``).

Two kinds of file:

* ``open-<name>.npz``: the controller alone, open loop. The scans and odometry poses a closed-loop run fed its
  controller (ranges in whole millimetres, :func:`encode_ranges`), and what the controller answered to exactly
  the stored inputs: ``v``, ``omega``, ``mode``,
  ``side`` and the estimate ``d_wall``. ``tests/golden/test_golden.py`` feeds the same inputs to today's controller.
* ``closed-<name>.npz``: a whole scenario run (simulator, faults and controller): the true pose and the commands
  every ``EVERY`` steps, and the run's metrics.

Only record again when a change of behaviour is intended, and say so in the commit.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from contourfollow import scenarios
from contourfollow.controller.params import FollowerParams
from contourfollow.scenarios import build_dataclass
from contourfollow.scenarios.runner import controller_params, run
from contourfollow.sim.faults import FaultSet
from contourfollow.sim.robot import RobotParams
from contourfollow.types import Pose2D, Scan

HERE = Path(__file__).resolve().parent
EVERY = 5  # closed-loop traces keep one step in EVERY

#: open-loop inputs: (file name, scenario, seed, duration s, faults)
OPEN = [
    ("straight-wall", "straight-wall", 0, 60.0, {}),
    ("box", "box", 3, 120.0, {}),
    ("door-trap", "door-trap", 0, 90.0, {}),
    ("office-dropout", "office", 1, 90.0, {"dropout": 0.1}),
]
#: closed-loop runs: (file name, scenario, seed, duration s or None for the scenario's, faults, speed m/s or None)
CLOSED = [
    ("straight-wall", "straight-wall", 0, None, {}, None),
    ("box", "box", 3, None, {}, None),
    ("office", "office", 1, 120.0, {}, None),
    ("near-circle", "near-circle", 0, None, {}, None),
    ("willow", "willow", 2, 120.0, {}, None),
    ("box-spikes", "box", 3, 120.0, {"spikes": 0.01}, None),
    ("office-faults", "office", 1, 120.0, {"dropout": 0.1, "latency": 0.1, "lag": 0.1, "slip": 0.05}, None),
    ("corridor-disc", "corridor-obstacles", 2, 90.0, {"moving_obstacle": 0.2}, None),
    ("box-glass", "box", 1, 90.0, {"glass": 0.2, "mixed_pixels": 0.5, "blackout": 1.0, "frozen": 1.0}, None),
]


#: uint16 codes of the stored ranges that are not a distance in mm (REP-117)
NAN_CODE, POS_INF_CODE, NEG_INF_CODE = 65535, 65534, 65533


def encode_ranges(r: np.ndarray) -> np.ndarray:
    """Ranges (m) as uint16 millimetres, with codes for NaN, +inf and -inf (ranges under 65.5 m)."""
    out = np.round(np.nan_to_num(r, nan=0.0, posinf=0.0, neginf=0.0) * 1000.0).astype(np.uint16)
    out[np.isnan(r)], out[np.isposinf(r)], out[np.isneginf(r)] = NAN_CODE, POS_INF_CODE, NEG_INF_CODE
    return out


def decode_ranges(c: np.ndarray) -> np.ndarray:
    """The ranges (m) :func:`encode_ranges` stored."""
    r = c.astype(np.float64) / 1000.0
    r[c == NAN_CODE], r[c == POS_INF_CODE], r[c == NEG_INF_CODE] = np.nan, np.inf, -np.inf
    return r


class Recording:
    """A controller wrapper that keeps every scan, pose and answer."""

    def __init__(self, inner: object) -> None:
        self.inner = inner
        self.params = inner.params  # type: ignore[attr-defined]
        self.rows: list[tuple[np.ndarray, float, tuple[float, float, float], float, tuple[float, ...]]] = []
        self.scan_meta: tuple[float, ...] | None = None

    def reset(self) -> None:
        self.inner.reset()  # type: ignore[attr-defined]

    def step(self, scan: Scan, odom: Pose2D, t_s: float):  # noqa: ANN201
        cmd, st = self.inner.step(scan, odom, t_s)  # type: ignore[attr-defined]
        self.scan_meta = (scan.angle_min_rad, scan.angle_increment_rad, scan.range_min_m, scan.range_max_m)
        d = st.estimate.d_wall_m if st.estimate is not None else np.nan
        self.rows.append(
            (
                encode_ranges(scan.ranges_m),
                float(scan.stamp_s),
                (odom.x_m, odom.y_m, odom.theta_rad),
                float(t_s),
                (cmd.v_mps, cmd.omega_radps, int(st.mode), st.side.sign, d),
            )
        )
        return cmd, st


def scenario_params(scenario: str) -> FollowerParams:
    """The controller parameters a run of ``scenario`` uses (the robot's deceleration included)."""
    sc = scenarios.load(scenario)
    params = controller_params(sc)
    robot = build_dataclass(RobotParams, sc.robot, "robot")
    return dataclasses.replace(params, limits=dataclasses.replace(params.limits, accel_max_mps2=robot.accel_max_mps2))


def record_open(name: str, scenario: str, seed: int, duration_s: float, faults: dict) -> None:
    from contourfollow.controller.follower import ContourFollower as FastContourFollower

    sc = scenarios.load(scenario)
    params = scenario_params(scenario)
    rec = Recording(FastContourFollower(params))
    run(sc, seed, duration_s=duration_s, controller=rec, faults=FaultSet.parse(faults, "golden") if faults else None)
    # feed the stored (float32) ranges to a fresh controller: the answers to exactly the stored inputs
    check = FastContourFollower(params)
    out = []
    for ranges, stamp, odom, t, _ in rec.rows:
        cmd, st = check.step(Scan(decode_ranges(ranges), *rec.scan_meta, stamp), Pose2D(*odom), t)
        d = st.estimate.d_wall_m if st.estimate is not None else np.nan
        out.append((cmd.v_mps, cmd.omega_radps, int(st.mode), st.side.sign, d))
    a = np.array(out)
    np.savez_compressed(
        HERE / f"open-{name}.npz",
        ranges=np.stack([r[0] for r in rec.rows]),
        stamp=np.array([r[1] for r in rec.rows]),
        odom=np.array([r[2] for r in rec.rows]),
        t=np.array([r[3] for r in rec.rows]),
        scan_meta=np.array(rec.scan_meta),
        call=json.dumps({"scenario": scenario}),
        v=a[:, 0],
        omega=a[:, 1],
        mode=a[:, 2].astype(np.int8),
        side=a[:, 3].astype(np.int8),
        d_wall=a[:, 4],
    )


def record_closed(
    name: str, scenario: str, seed: int, duration_s: float | None, faults: dict, speed: float | None
) -> None:
    sc = scenarios.load(scenario)
    out = run(
        sc, seed, duration_s=duration_s, speed_mps=speed, faults=FaultSet.parse(faults, "golden") if faults else None
    )
    r = out.result
    m = json.loads(out.metrics.to_json())
    np.savez_compressed(
        HERE / f"closed-{name}.npz",
        pose_true=r.pose_true[::EVERY],
        v_cmd=r.v_cmd_mps[::EVERY],
        omega_cmd=r.omega_cmd_radps[::EVERY],
        mode=r.mode[::EVERY],
        n_steps=len(r.t_s),
        collisions=r.collisions,
        metrics=json.dumps(m, default=float),
        call=json.dumps(
            {"scenario": scenario, "seed": seed, "duration_s": duration_s, "faults": faults, "speed_mps": speed}
        ),
    )


def main() -> None:
    only = set(sys.argv[1:])
    for spec in OPEN:
        if not only or f"open-{spec[0]}" in only:
            record_open(*spec)
            print("open", spec[0])
    for spec in CLOSED:
        if not only or f"closed-{spec[0]}" in only:
            record_closed(*spec)
            print("closed", spec[0])


if __name__ == "__main__":
    main()
