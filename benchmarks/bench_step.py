"""The controller's cost, reference (ContourFollower) against compiled (FastContourFollower), side by side.

A script, not a test: ``python benchmarks/bench_step.py [--quick] [--json FILE]``. Three measurements, each
repeated and reported as the median (the machine is shared: wall time and this process's CPU time are both
given):

1. one ``step()`` on a 181-beam scan of a straight wall (the scan changes on every call, so nothing is cached and
   the watchdog sees no frozen scanner);
2. one robot in closed loop on the shipped Willow map (``simulate``: scan cast, controller, robot, recording), in
   simulated seconds per wall second;
3. a batch of 1000 robots on Willow (``simulate_batch``) in robot-steps per second, with one thread and with
   numba's threads (``parallel=True``).

The loops are run three ways: the reference controller (a Python controller, one Scan object per robot and step
between the loop's compiled sensing and actuation), FastContourFollower stepped the same way (``fast-per-scan``),
and FastContourFollower as the simulator runs it (the whole loop compiled, ``sim/_kloop.py``).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from collections.abc import Callable

import numpy as np

from contourfollow.controller.compiled import FastContourFollower, has_numba
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams, preset
from contourfollow.types import Pose2D, Scan

DEG = math.pi / 180.0


def straight_wall_scans(count: int, d_m: float = 0.5) -> tuple[list[Scan], list[Pose2D]]:
    """Scans of the wall y = 0 from a robot driving along it at a slowly varying distance (right wall)."""
    angles = -math.pi / 2 + DEG * np.arange(181)
    scans, poses = [], []
    for k in range(count):
        y = d_m + 0.02 * math.sin(0.05 * k)
        th = 0.03 * math.cos(0.05 * k)
        phi = th + angles
        with np.errstate(divide="ignore"):
            r = np.where(np.sin(phi) < 0, -y / np.sin(phi), np.inf)
        r[r > 8.0] = np.inf
        scans.append(Scan(r, -math.pi / 2, DEG, 0.02, 8.0, 0.1 * (k + 1)))
        poses.append(Pose2D(0.02 * k, y, th))
    return scans, poses


class PerScan:
    """A FastContourFollower stepped one Scan object at a time (no ``array_batch``: stepped as a Python controller)."""

    def __init__(self, params: FollowerParams) -> None:
        self.inner = FastContourFollower(params)
        self.params = params

    def reset(self) -> None:
        self.inner.reset()

    def step(self, scan: Scan, odom: Pose2D, t_s: float) -> object:
        return self.inner.step(scan, odom, t_s)


def step_times_us(make: Callable[[], object], scans: list[Scan], poses: list[Pose2D], warmup: int) -> np.ndarray:
    """Per-call wall time (us) of ``step`` after ``warmup`` calls."""
    f = make()
    times = np.empty(len(scans) - warmup)
    for k, (scan, pose) in enumerate(zip(scans, poses)):
        t0 = time.perf_counter_ns()
        _, status = f.step(scan, pose, 0.1 * (k + 1))  # type: ignore[attr-defined]
        if k >= warmup:
            times[k - warmup] = (time.perf_counter_ns() - t0) / 1000.0
    assert status.mode.name == "WALL_FOLLOWING", status.switch_reason  # benchmark the path that matters
    return times


def timed(fn: Callable[[], int], repeats: int) -> tuple[float, float, int]:
    """Median wall and CPU seconds of ``fn()`` over ``repeats`` runs, and the count it returns."""
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        count = fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)), float(np.median(cpu)), count


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000, help="step() calls per controller")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of each closed-loop measurement")
    ap.add_argument("--quick", action="store_true", help="fewer calls and repeats (a smoke run)")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args()
    if not has_numba():
        raise SystemExit("bench_step needs numba: pip install contourfollow[sim]")
    calls, repeats = (2000, 2) if args.quick else (args.calls, args.repeats)
    from numba import get_num_threads

    from contourfollow.sim.autostart import auto_start
    from contourfollow.sim.grid import load_map, shipped_map
    from contourfollow.sim.simulator import simulate, simulate_batch

    results: dict[str, object] = {
        "machine": f"{platform.node()} {platform.processor() or platform.machine()}",
        "python": platform.python_version(),
        "numba_threads": get_num_threads(),
    }
    kinds: dict[str, Callable[[FollowerParams], object]] = {"reference": ContourFollower, "fast": FastContourFollower}
    loops = {"reference": ContourFollower, "fast-per-scan": PerScan, "fast": FastContourFollower}

    # 1. step()
    p = preset("default").with_overrides(v_mps=0.2, d_des_m=0.5, side="right")
    scans, poses = straight_wall_scans(calls + 500)
    print(f"1. step(), 181 beams, straight wall, {calls} calls after 500 warm-up (us):")
    for kind, make in kinds.items():
        us = step_times_us(lambda: make(p), scans, poses, 500)
        results[f"step_{kind}_us"] = {"median": float(np.median(us)), "p90": float(np.percentile(us, 90))}
        print(f"   {kind:9s} median {np.median(us):7.1f}   p90 {np.percentile(us, 90):7.1f}")
    ratio = results["step_reference_us"]["median"] / results["step_fast_us"]["median"]  # type: ignore[index]
    print(f"   ratio reference / fast: {ratio:.1f}")

    # 2. one robot in closed loop on Willow
    env = load_map(shipped_map("willow"))
    p = preset("default").with_overrides(v_mps=0.3, d_des_m=0.4, side="right")
    rng = np.random.default_rng(0)
    starts = [auto_start(env, rng, p.d_des_m, "right", 0.25) for _ in range(20)]
    duration = 30.0 if args.quick else 120.0
    print(f"2. one robot on Willow, {duration:.0f} s simulated, median of {repeats} (sim-s per wall-s):")
    for kind, make in loops.items():
        simulate(env, make(p), starts[0], duration_s=1.0, seed=0)  # warm-up (compilation)

        def one(make=make) -> int:  # type: ignore[no-untyped-def]
            return len(simulate(env, make(p), starts[0], duration_s=duration, seed=1).t_s)

        wall, cpu, n = timed(one, repeats)
        results[f"single_{kind}"] = {
            "sim_s_per_wall_s": n * p.dt_s / wall,
            "sim_s_per_cpu_s": n * p.dt_s / cpu,
            "steps": n,
        }
        print(f"   {kind:13s} {n * p.dt_s / wall:8.0f} per wall-s   {n * p.dt_s / cpu:8.0f} per CPU-s   ({n} steps)")

    # 3. a batch of 1000 robots on Willow
    n_rob = 1000
    batch_starts = [starts[j % len(starts)] for j in range(n_rob)]
    print(f"3. {n_rob} robots on Willow, median of {repeats} (robot-steps per second):")
    for kind, make in loops.items():
        for parallel in (False, True):
            seconds = (10.0 if kind == "fast" else 1.0) * (0.4 if args.quick else 1.0)

            def batch(make=make, seconds=seconds, parallel=parallel) -> int:  # type: ignore[no-untyped-def]
                rs = simulate_batch(
                    env, [make(p) for _ in range(n_rob)], batch_starts, duration_s=seconds, seed=2, parallel=parallel
                )
                return sum(len(r.t_s) for r in rs)

            simulate_batch(
                env, [make(p) for _ in range(4)], batch_starts[:4], duration_s=0.3, seed=0, parallel=parallel
            )
            wall, cpu, n = timed(batch, repeats if kind == "fast" else 1)
            label = f"batch_{kind}_{'threads' if parallel else '1thread'}"
            results[label] = {"robot_steps_per_wall_s": n / wall, "robot_steps_per_cpu_s": n / cpu}
            print(
                f"   {kind:13s} {'threads' if parallel else '1 thread':8s} {n / wall:9.0f} per wall-s "
                f"{n / cpu:9.0f} per CPU-s"
            )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(results, fh, indent=2)


if __name__ == "__main__":
    main()
