"""Every public entry point refuses bad input with InputError (one documented exception type), naming what was
wrong, instead of a TypeError, ValueError or AttributeError from deep inside."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import FollowerParams, from_dict, preset
from contourfollow.errors import InputError
from contourfollow.io.carmen import read_carmen
from contourfollow.scenarios import load, parse_start
from contourfollow.scenarios.runner import run
from contourfollow.sim import (
    LidarParams,
    OdometryModel,
    RobotParams,
    Segment,
    build_world,
    simulate,
    simulate_scan,
    world_from_dict,
)
from contourfollow.sim.grid import load_map
from contourfollow.types import Pose2D, Scan, Side

W = build_world([Segment((0.0, -1.0), (5.0, -1.0))])
P0 = Pose2D(0.0, 0.0, 0.0)


def _sim(**kw):  # type: ignore[no-untyped-def]
    args = {"env": W, "controller": ContourFollower(), "start": P0, "duration_s": 1.0, "seed": 0, **kw}
    return simulate(args.pop("env"), args.pop("controller"), args.pop("start"), **args)


CASES: dict[str, tuple[Callable[[], object], str]] = {
    "Scan ranges of text": (lambda: Scan(["a"], 0.0, 0.1, 0.0, 1.0), "Scan.ranges_m must be an array of numbers"),
    "Scan complex ranges": (lambda: Scan(np.ones(2) * 1j, 0.0, 0.1, 0.0, 1.0), "Scan.ranges_m must hold real"),
    "Scan 2-D ranges": (lambda: Scan(np.ones((2, 2)), 0.0, 0.1, 0.0, 1.0), "one-dimensional"),
    "Scan angle text": (lambda: Scan(np.ones(2), "a", 0.1, 0.0, 1.0), "Scan.angle_min_rad must be a real number"),
    "Scan angle None": (lambda: Scan(np.ones(2), None, 0.1, 0.0, 1.0), "Scan.angle_min_rad must be a real number"),
    "Scan stamp nan": (lambda: Scan(np.ones(2), 0.0, 0.1, 0.0, 1.0, math.nan), "Scan.stamp_s must be finite"),
    "Pose2D text": (lambda: Pose2D("a", 0.0, 0.0), "Pose2D.x_m must be a real number; got 'a'"),
    "Pose2D None": (lambda: Pose2D(0.0, None, 0.0), "Pose2D.y_m must be a real number; got None"),
    "Side number": (lambda: Side.parse(3), "side must be 'right' or 'left'; got 3"),
    "params int field": (
        lambda: FollowerParams(frozen_scan_count="a"),
        "frozen_scan_count of FollowerParams must be an int",
    ),
    "params bool field": (
        lambda: FollowerParams(curvature_correction="yes"),
        "curvature_correction of FollowerParams must be true or false",
    ),
    "params nested": (lambda: FollowerParams(wall=3), "wall of FollowerParams must be a WallLawParams; got 3"),
    "params bool as number": (lambda: FollowerParams(d_des_m=True), "d_des_m of FollowerParams must be a number"),
    "params from_dict text": (
        lambda: from_dict({"wall": {"k1_per_m2": "x"}}),
        "k1_per_m2 of WallLawParams must be a number",
    ),
    "preset number": (lambda: preset(3), "preset name must be a string"),
    "simulate env": (lambda: _sim(env=None), "env of simulate must be an Environment"),
    "simulate controller": (lambda: _sim(controller=None), "controllers of simulate need step() and reset()"),
    "simulate start": (lambda: _sim(start=None), "start of simulate must be a Pose2D"),
    "simulate robot": (lambda: _sim(robot="x"), "robot of simulate must be a RobotParams"),
    "simulate lidar": (lambda: _sim(lidar="x"), "lidar of simulate must be a LidarParams"),
    "simulate odometry": (lambda: _sim(odometry="x"), "odometry of simulate must be a OdometryModel"),
    "simulate huge": (lambda: _sim(duration_s=1e300), "must give at most 10000000 steps"),
    "simulate faults": (lambda: _sim(faults={"dropout": 0.1}), "faults of simulate must be a FaultSet"),
    "simulate_scan pose": (
        lambda: simulate_scan(W, "x", LidarParams(), None),
        "pose of simulate_scan must be a Pose2D",
    ),
    "build_world shape": (lambda: build_world([1]), "shapes[0] of build_world must be a Segment"),
    "world radius": (
        lambda: world_from_dict({"obstacles": [{"type": "circle", "center": [0, 0], "radius": "a"}]}),
        "radius must be a finite number",
    ),
    "robot params": (lambda: RobotParams(v_max_mps="a"), "v_max_mps of RobotParams must be > 0"),
    "odometry params": (lambda: OdometryModel(v_scale="a"), "v_scale of OdometryModel must be in [0.5, 1.5]"),
    "load_map missing": (lambda: load_map("/nonexistent/map.yaml"), "cannot read the map YAML (No such file"),
    "read_carmen missing": (lambda: read_carmen("/nonexistent/log.gz"), "cannot read CARMEN log"),
    "scenario missing": (lambda: load("/nonexistent/s.yaml"), "scenario file not found"),
    "start text": (lambda: parse_start("a,b"), "start in start must be a list of 3 numbers"),
    "run duration text": (lambda: run(load("box"), 0, duration_s="a"), "duration_s of run must be a number"),
    "run speed text": (lambda: run(load("box"), 0, duration_s=1.0, speed_mps="a"), "speed_mps of run must be a number"),
    "run side": (lambda: run(load("box"), 0, duration_s=1.0, side="up"), "side"),
    "run faults": (
        lambda: run(load("box"), 0, duration_s=1.0, faults={"dropout": 0.1}),
        "faults of run must be a FaultSet",
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_raises_input_error(name: str) -> None:
    fn, needle = CASES[name]
    with pytest.raises(InputError) as err:
        fn()
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_files_that_are_not_what_they_claim(tmp_path: Path) -> None:
    junk = tmp_path / "junk.yaml"
    junk.write_bytes(b"\x00\xff\x10 not yaml")
    for fn in (load_map, read_carmen, load):
        with pytest.raises(InputError):
            fn(junk)
    with pytest.raises(InputError):
        load_map(tmp_path)
    with pytest.raises(InputError):
        read_carmen(tmp_path)
