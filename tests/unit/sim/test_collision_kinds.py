"""Who moved into a contact: the robot (``collisions_robot_moving``) or an obstacle that ran into it
(``collisions_robot_stopped``), in the compiled loop, the result, the metrics and the acceptance."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.evaluation.metrics import compute
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import check_acceptance, failure_kinds, run
from contourfollow.sim import PERFECT_ODOMETRY, RobotParams, RunResult, Segment, build_world, simulate
from contourfollow.sim.faults import FaultSet
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status

NO_LIMITS = RobotParams(accel_max_mps2=None, alpha_max_radps2=None)  # radius 0.25 m
FAR_WALL = build_world([Segment((-20.0, 10.0), (20.0, 10.0))])  # out of the way: only the disc is hit


class Constant:
    """The same command at every step."""

    def __init__(self, v_mps: float, omega_radps: float = 0.0) -> None:
        self.v_mps, self.omega_radps = v_mps, omega_radps

    def reset(self) -> None:
        pass

    def step(self, scan: Scan, odom: Pose2D, t: float) -> tuple[Command, Status]:
        status = Status(Mode.WALL_FOLLOWING, Side.RIGHT, None, None, "", 0.0, False)
        return Command(self.v_mps, self.omega_radps), status


def _disc(speed_mps: float, path: list[list[float]]) -> FaultSet:
    """A disc of radius 0.2 m going from the first end of ``path`` to the other at ``speed_mps``."""
    return FaultSet.parse({"moving_obstacle": {"speed_mps": speed_mps, "radius_m": 0.2, "path": path}})


def test_a_robot_driving_into_a_wall_counts_one_collision_with_the_robot_moving() -> None:
    w = build_world([Segment((2.02, -5.0), (2.02, 5.0))])
    r = simulate(w, Constant(0.5), Pose2D(0, 0, 0), duration_s=10, seed=0, robot=NO_LIMITS, odometry=PERFECT_ODOMETRY)
    assert (r.collisions, r.collisions_robot_moving, r.collisions_robot_stopped) == (1, 1, 0)
    m = compute(r, scenario="wall", seed=0, d_des_m=0.5)
    assert (m.collisions, m.collisions_robot_moving, m.collisions_robot_stopped) == (1, 1, 0)


def test_every_contact_onset_of_a_robot_driving_through_two_walls_is_its_own() -> None:
    walls = build_world([Segment((2.0, -5.0), (2.0, 5.0)), Segment((5.0, -5.0), (5.0, 5.0))])
    r = simulate(walls, Constant(1.0), Pose2D(0, 0, 0), duration_s=8, seed=0, robot=NO_LIMITS, stop_on_collision=False)
    assert (r.collisions, r.collisions_robot_moving, r.collisions_robot_stopped) == (2, 2, 0)


@pytest.mark.parametrize(("v_mps", "moving", "stopped"), [(0.5, 1, 0), (0.0, 0, 1)])
def test_on_an_occupancy_grid_too(v_mps: float, moving: int, stopped: int) -> None:
    from contourfollow.sim.grid import OccupancyGrid

    occupied = np.zeros((100, 100), bool)  # 5 x 5 m of 0.05 m cells, walled by the outside
    occupied[:, 80] = True  # a wall at x = 4.0 .. 4.05 m
    grid = OccupancyGrid(occupied, 0.05)
    disc = _disc(0.5, [[1.0, 4.5], [1.0, 0.5]])  # down x = 1 m, across where the robot stands when v = 0
    r = simulate(grid, Constant(v_mps), Pose2D(1.0, 2.5, 0.0), duration_s=20, seed=0, robot=NO_LIMITS, faults=disc)
    assert (r.collisions, r.collisions_robot_moving, r.collisions_robot_stopped) == (1, moving, stopped)
    assert r.collision_t_s == pytest.approx(5.5 if v_mps else 3.1, abs=0.1)


@pytest.mark.parametrize(
    ("v_mps", "omega_radps", "heading_rad", "moving", "stopped"),
    [
        (0.0, 0.0, 0.0, 0, 1),  # standing still: the disc runs into it
        (0.0, 1.0, 0.0, 0, 1),  # turning on the spot: a disc-shaped robot cannot hit anything
        (0.2, 0.0, np.pi, 0, 1),  # driving away, slower than the disc that catches up
        (0.3, 0.0, 0.0, 1, 0),  # driving towards the oncoming disc: both moved, the robot too
    ],
)
def test_a_disc_running_into_the_robot_is_counted_by_what_the_robot_did(
    v_mps: float, omega_radps: float, heading_rad: float, moving: int, stopped: int
) -> None:
    # the disc (r = 0.2 m) comes from x = 3 along y = 0 at 0.5 m/s; contact at a centre distance of 0.45 m
    r = simulate(
        FAR_WALL,
        Constant(v_mps, omega_radps),
        Pose2D(0.0, 0.0, heading_rad),
        duration_s=20,
        seed=0,
        robot=NO_LIMITS,
        faults=_disc(0.5, [[3.0, 0.0], [-10.0, 0.0]]),
    )
    assert (r.collisions, r.collisions_robot_moving, r.collisions_robot_stopped) == (1, moving, stopped)
    if v_mps == 0.0:  # the disc travels 3 - 0.45 m: contact at 5.1 s, seen at the first step from then on
        assert 5.0 <= r.collision_t_s <= r.t_s[-1] <= 5.2 + 1e-9


def test_the_compiled_follower_rear_ended_by_a_faster_disc_is_counted_as_stopped() -> None:
    sc = load("straight-wall")  # the robot follows y = 0 at 0.5 m, heading +x at 0.2 m/s
    disc = _disc(1.0, [[-4.0, 0.5], [40.0, 0.5]])  # from behind, out of the laser's view, at 1 m/s
    out = run(sc, 0, duration_s=30.0, faults=disc)
    r, m = out.result, out.metrics
    assert (r.collisions, r.collisions_robot_moving, r.collisions_robot_stopped) == (1, 0, 1)
    assert 4.0 < r.collision_t_s < 8.0 and r.v_applied_mps[-2] > 0.1  # caught up while driving on
    assert (m.collisions, m.collisions_robot_moving, m.collisions_robot_stopped) == (1, 0, 1)
    assert "collision" not in failure_kinds(check_acceptance(out))  # hit from behind: not the controller's failure


@pytest.mark.parametrize(
    ("disc_mps", "moving", "stopped", "collision_fails"),
    [
        # slow: the robot sees it, stops and turns on the spot; the disc runs into the robot standing
        (0.3, 0, 1, []),
        # fast: the robot is still braking (0.1 m/s over the last step) when they meet; its own collision
        (
            1.0,
            1,
            0,
            ["collisions with the robot moving 1 > 0 (and 0 with the robot stopped, hit by a moving obstacle)"],
        ),
    ],
)
def test_only_a_collision_the_robot_drove_into_fails_the_acceptance(
    disc_mps: float, moving: int, stopped: int, collision_fails: list[str]
) -> None:
    disc = _disc(disc_mps, [[6.0, 0.5], [-40.0, 0.5]])  # head-on along the robot's line
    out = run(load("straight-wall"), 0, duration_s=30.0, faults=disc)
    m = out.metrics
    assert (m.collisions, m.collisions_robot_moving, m.collisions_robot_stopped) == (1, moving, stopped)
    assert [f for f in check_acceptance(out) if f.startswith("collisions")] == collision_fails


def test_the_split_must_add_up_to_the_collisions(tmp_path) -> None:  # type: ignore[no-untyped-def]
    w = build_world([Segment((2.02, -5.0), (2.02, 5.0))])
    r = simulate(w, Constant(0.5), Pose2D(0, 0, 0), duration_s=10, seed=0, robot=NO_LIMITS)
    with pytest.raises(InputError, match=r"collisions_robot_moving \+ collisions_robot_stopped .* got 1 \+ 1"):
        dataclasses.replace(r, collisions_robot_stopped=1)
    r.to_npz(tmp_path / "run.npz")
    q = RunResult.from_npz(tmp_path / "run.npz")
    assert (q.collisions_robot_moving, q.collisions_robot_stopped) == (1, 0)
    # a file written before the split: every contact is counted as the robot's
    with np.load(tmp_path / "run.npz") as z:
        old = {k: z[k] for k in z.files if k not in ("collisions_robot_moving", "collisions_robot_stopped")}
    np.savez_compressed(tmp_path / "old.npz", **old)
    q = RunResult.from_npz(tmp_path / "old.npz")
    assert (q.collisions, q.collisions_robot_moving, q.collisions_robot_stopped) == (1, 1, 0)


@pytest.mark.parametrize("parallel", [False, True])
def test_the_compiled_batch_counts_each_robot_alone(parallel: bool) -> None:
    from contourfollow.controller.follower import ContourFollower
    from contourfollow.scenarios.runner import build_env, controller_params
    from contourfollow.sim import simulate_batch

    sc = load("straight-wall")
    params = controller_params(sc)
    starts = [Pose2D(0.0, 0.8, -0.17), Pose2D(0.0, 0.8, -0.17), Pose2D(20.0, 3.0, 0.0)]
    rs = simulate_batch(
        build_env(sc),
        [ContourFollower(params) for _ in starts],
        starts,
        duration_s=30.0,
        seed=0,
        faults=_disc(1.0, [[-4.0, 0.5], [40.0, 0.5]]),  # rear-ends the two robots on its line, not the third
        parallel=parallel,
    )
    got = [(r.collisions, r.collisions_robot_moving, r.collisions_robot_stopped) for r in rs]
    assert got == [(1, 0, 1), (1, 0, 1), (0, 0, 0)]


def test_a_protective_stop_for_an_approaching_disc_holds_while_the_disc_still_comes_nearer() -> None:
    """The office, seed 7, the crossing disc at 0.2 m/s: it comes at the robot from the side. The protective zone
    stops the robot at 182.7 s; near the robot the disc's nearest points come nearer by less than the 0.1 m/s that
    starts a stop, and a stop released there (as it once was, after 0.2 s) drove the robot on into the disc: a
    collision with the robot moving. Held while the points still come nearer, the robot stands (then turns on the
    spot) when the disc reaches it."""
    out = run(load("office"), 7, faults=FaultSet.parse({"moving_obstacle": 0.2}))
    r, m = out.result, out.metrics
    assert (m.collisions_robot_moving, m.collisions_robot_stopped) == (0, 1)
    stop = int(np.flatnonzero((r.switch_to == int(Mode.STOPPED)) & (r.switch_t_s > 180.0))[0])
    assert r.switch_t_s[stop] == pytest.approx(182.7) and "protective stop" in r.switch_reason[stop]
    i = int(round(r.collision_t_s / r.dt_s))
    assert 182.7 < r.collision_t_s < 183.5
    assert np.all(r.v_applied_mps[int(round(182.9 / r.dt_s)) : i + 1] == 0.0)  # standing from 182.9 s to the contact
