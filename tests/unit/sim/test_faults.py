"""Simulator faults: parsing and validation, what each fault does to scans, motion and geometry (with numbers)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contourfollow.errors import InputError
from contourfollow.sim import LidarParams, RobotParams, Segment, build_world, rectangle, simulate, world_from_dict
from contourfollow.sim.fault_env import WithDisc, disc_centre, glass_panes, sensor_world
from contourfollow.sim.faults import FAULTS, Dropout, FaultSet, FrozenScanner, Latency, MovingObstacle
from contourfollow.sim.robot import PERFECT_ODOMETRY
from contourfollow.types import Command, Mode, Pose2D, Side, Status

WALL = build_world([Segment((-50.0, -0.5), (50.0, -0.5))])  # a wall 0.5 m to the right of the x axis
QUIET = LidarParams(sigma_m=0.0)
FREE = RobotParams(accel_max_mps2=None, alpha_max_radps2=None)


class Constant:
    """Drives (v, omega) and keeps every scan it is given."""

    def __init__(self, v: float = 0.0, w: float = 0.0) -> None:
        self.v, self.w, self.scans = v, w, []

    def reset(self) -> None:
        self.scans = []

    def step(self, scan, odom, t):  # type: ignore[no-untyped-def]
        self.scans.append(scan)
        return Command(self.v, self.w), Status(Mode.WALL_FOLLOWING, Side.RIGHT, None, None, "", 0.0, False)


def _run(
    faults: dict | None,
    v: float = 0.0,
    w: float = 0.0,
    env=WALL,
    duration: float = 3.0,
    seed: int = 1,
    start: Pose2D = Pose2D(0.0, 0.0, 0.0),
    lidar: LidarParams = QUIET,
    **kw,
):  # type: ignore[no-untyped-def]
    c = Constant(v, w)
    r = simulate(
        env,
        c,
        start,
        duration_s=duration,
        seed=seed,
        robot=kw.pop("robot", FREE),
        lidar=lidar,
        odometry=kw.pop("odometry", PERFECT_ODOMETRY),
        faults=FaultSet.parse(faults),
        **kw,
    )
    return r, np.array([s.ranges_m for s in c.scans]), np.array([s.stamp_s for s in c.scans])


# ---------------------------------------------------------------- parsing


def test_parse_levels_fields_and_cli_forms_agree() -> None:
    a = FaultSet.parse({"dropout": 0.2, "frozen": {"duration_s": 2.0, "restamp": True}, "glass": None})
    b = FaultSet.from_cli(["dropout=0.2", "frozen=2", "frozen.restamp=true", "glass"])
    assert a == b
    assert a.label() == "dropout=0.2 frozen=2 glass=0.1"
    assert FaultSet.parse(a.to_dict()) == a
    assert FaultSet.parse({"latency": 0.1}).merged(FaultSet.parse({"latency": 0.3})).get(Latency).latency_s == 0.3


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"dropuot": 0.1}, "unknown fault 'dropuot' in t (did you mean 'dropout'?)"),
        ({"dropout": {"porb": 0.1}}, "unknown key 'porb' in t: dropout (did you mean 'prob'?)"),
        ({"dropout": 1.5}, "prob of Dropout (fault 'dropout') must be a number in [0, 1]; got 1.5"),
        ({"dropout": {"value": "zero"}}, "value of Dropout (fault 'dropout') must be 'inf', 'nan' or 'mixed'"),
        ({"latency": float("nan")}, "latency_s of Latency (fault 'latency') must be a number in [0, 10]; got nan"),
        ({"rate_limit": 0.0}, "scale of RateLimit (fault 'rate_limit') must be a number in (0, 1]; got 0.0"),
        ({"frozen": {"duration_s": 5, "every_s": 2}}, "duration_s of FrozenScanner (fault 'frozen') must be < every_s"),
        ({"moving_obstacle": {"path": [[0, 0], [0, 0]]}}, "path of MovingObstacle"),
        ({"spikes": "many"}, "prob of Spikes (fault 'spikes') must be a number in [0, 1]; got 'many'"),
        ([1, 2], "t must be a mapping of fault name to level or fields; got list"),
    ],
)
def test_bad_fault_specs_raise_input_error_naming_the_field(spec: object, message: str) -> None:
    with pytest.raises(InputError) as err:
        FaultSet.parse(spec, "t")  # type: ignore[arg-type]
    assert message in str(err.value)


def test_cli_form_errors() -> None:
    with pytest.raises(InputError, match="--fault must be NAME=LEVEL"):
        FaultSet.from_cli(["=0.1"])
    with pytest.raises(InputError, match="did you mean 'latency'"):
        FaultSet.from_cli(["latncy=0.1"])


def test_every_fault_has_a_valid_default_and_a_level_field() -> None:
    for name, cls in FAULTS.items():
        f = cls()
        assert f.NAME == name and math.isfinite(f.level)


# ---------------------------------------------------------------- scans


def test_no_faults_change_nothing_and_faults_are_reproducible() -> None:
    r0, s0, _ = _run(None, v=0.3, lidar=LidarParams())
    r1, s1, _ = _run({}, v=0.3, lidar=LidarParams())
    np.testing.assert_array_equal(s0, s1)
    spec = {"dropout": 0.2, "spikes": 0.05, "slip": 0.3}
    _, a, _ = _run(spec, v=0.3, lidar=LidarParams())
    _, b, _ = _run(spec, v=0.3, lidar=LidarParams())
    _, c, _ = _run(spec, v=0.3, lidar=LidarParams(), seed=2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c, equal_nan=True)


@pytest.mark.parametrize(("value", "share_nan"), [("nan", 1.0), ("inf", 0.0), ("mixed", 0.5)])
def test_dropout_share_and_value(value: str, share_nan: float) -> None:
    _, base, _ = _run(None, duration=5.0)
    _, s, _ = _run({"dropout": {"prob": 0.3, "value": value}}, duration=5.0)
    had = np.isfinite(base)
    lost = had & ~np.isfinite(s)
    assert lost.sum() / had.sum() == pytest.approx(0.3, abs=0.03)
    assert np.isnan(s[lost]).mean() == pytest.approx(share_nan, abs=0.05)
    np.testing.assert_array_equal(s[had & ~lost], base[had & ~lost])


def test_spikes_are_short_false_echoes_in_front_of_the_surface() -> None:
    _, base, _ = _run(None, duration=5.0)
    _, s, _ = _run({"spikes": 0.1}, duration=5.0)
    changed = s != base
    assert changed.mean() == pytest.approx(0.1, abs=0.02)
    with np.errstate(invalid="ignore"):
        assert np.all(s[changed] >= QUIET.range_min_m) and np.all(s[changed] <= np.minimum(base[changed], 8.0))


def test_mixed_pixels_fall_between_the_two_surfaces_at_an_edge() -> None:
    # a box in front of a far wall: two range edges per scan
    env = build_world([Segment((-50.0, 5.0), (50.0, 5.0)), rectangle((0.0, 2.0), (0.5, 0.5))])
    start = Pose2D(0.0, 0.0, math.pi / 2)
    _, base, _ = _run(None, env=env, start=start, duration=1.0)
    _, s, _ = _run({"mixed_pixels": {"prob": 1.0, "jump_m": 0.5}}, env=env, start=start, duration=1.0)
    diff = np.flatnonzero(s[0] != base[0])
    assert diff.size == 2  # one beam per edge, each on the far side
    for k in diff:
        near = min(base[0][k - 1], base[0][k + 1])
        assert near < s[0][k] < base[0][k]


def test_latency_delivers_the_scan_of_the_pose_and_time_of_then() -> None:
    lat = 0.25
    _, now, stamps_now = _run(None, v=0.4, env=build_world([Segment((3.0, -5.0), (3.0, 5.0))]), duration=2.0)
    _, late, stamps = _run({"latency": lat}, v=0.4, env=build_world([Segment((3.0, -5.0), (3.0, 5.0))]), duration=2.0)
    np.testing.assert_allclose(stamps, stamps_now - lat)
    # ahead beam: 3 m minus the distance driven by the stamp time (at rest before t = 0)
    np.testing.assert_allclose(late[:, 90], 3.0 - 0.4 * np.maximum(stamps, 0.0), atol=1e-9)


def test_frozen_scanner_repeats_the_last_scan_and_stamp_during_episodes() -> None:
    _, s, st = _run({"frozen": {"duration_s": 0.5, "every_s": 2.0, "start_s": 1.0}}, v=0.3, duration=4.0)
    t = 0.1 * np.arange(s.shape[0])
    frozen = ((t >= 1.0 - 1e-9) & (t < 1.5 - 1e-9)) | ((t >= 3.0 - 1e-9) & (t < 3.5 - 1e-9))
    for i in np.flatnonzero(frozen):
        np.testing.assert_array_equal(s[i], s[i - 1])
        assert st[i] == st[i - 1]
    assert np.all(st[~frozen] == t[~frozen])
    _, _, st2 = _run({"frozen": {"duration_s": 0.5, "start_s": 1.0, "every_s": None, "restamp": True}}, duration=2.0)
    np.testing.assert_allclose(st2, 0.1 * np.arange(st2.size))


def test_blackout_returns_nothing_during_episodes() -> None:
    _, s, _ = _run({"blackout": {"duration_s": 0.3, "start_s": 0.5, "every_s": None}}, duration=2.0)
    dead = np.all(np.isnan(s), axis=1)
    assert np.flatnonzero(dead).tolist() == [5, 6, 7]


# ---------------------------------------------------------------- robot


def test_odometry_scale_slip_lag_and_rate_limit() -> None:
    r, _, _ = _run({"odom_scale": 0.1}, v=0.5, duration=4.0)
    assert r.pose_odom[-1, 0] == pytest.approx(1.1 * r.pose_true[-1, 0], rel=1e-9)
    r, _, _ = _run({"slip": {"prob": 0.5, "frac": 1.0}}, v=0.5, duration=10.0)
    share_moved = r.pose_true[-1, 0] / r.pose_odom[-1, 0]
    assert share_moved == pytest.approx(0.5, abs=0.12)  # half the steps did not move the robot
    r, _, _ = _run({"lag": 0.5}, v=0.5, duration=3.0)
    a = -math.expm1(-0.1 / 0.5)
    np.testing.assert_allclose(r.v_applied_mps, 0.5 * (1.0 - (1.0 - a) ** np.arange(1, r.n_steps + 1)))
    robot = RobotParams(accel_max_mps2=0.5, alpha_max_radps2=2.0)
    r, _, _ = _run({"rate_limit": 0.2}, v=0.5, w=1.0, duration=1.0, robot=robot)
    assert r.v_applied_mps[0] == pytest.approx(0.01) and r.omega_applied_radps[0] == pytest.approx(0.04)


# ---------------------------------------------------------------- geometry


def test_disc_cast_clearance_and_side_distance_against_brute_force() -> None:
    env = WithDisc(WALL, (2.0, 0.3), 0.4)
    a = np.linspace(-math.pi, math.pi, 181)
    r = env.cast(np.zeros((1, 2)), a[None, :], 8.0)[0]
    # brute force: march along each ray
    s = np.linspace(0.0, 8.0, 16001)  # 0.5 mm steps
    px, py = np.cos(a)[:, None] * s, np.sin(a)[:, None] * s
    inside = (np.hypot(px - 2.0, py - 0.3) <= 0.4) | (py <= -0.5)
    first = np.where(inside.any(axis=1), s[np.argmax(inside, axis=1)], np.inf)
    np.testing.assert_allclose(r, first, atol=6e-4)
    pts = np.array([[2.0, 1.0], [0.0, 0.0], [2.0, 0.3]])
    np.testing.assert_allclose(env.clearance(pts), [0.3, 0.5, 0.0])
    # side distance: the nearest disc or wall point in the right (y <= 0) / left half-plane, brute force
    ang = np.linspace(0, 2 * math.pi, 20001)
    disc = np.column_stack((2.0 + 0.4 * np.cos(ang), 0.3 + 0.4 * np.sin(ang)))
    for pose in ([0.0, 0.0, 0.0], [2.0, -0.2, 0.0], [1.5, 0.9, -0.4], [2.5, 0.3, 1.2]):
        for sgn in (1.0, -1.0):
            p = np.array([pose])
            got = env.side_distance(p, np.array([sgn]), 8.0)[0]
            c, sn = math.cos(pose[2]), math.sin(pose[2])
            dx, dy = disc[:, 0] - pose[0], disc[:, 1] - pose[1]
            ly = sgn * (c * dy - sn * dx)
            d_disc = np.hypot(dx, dy)[ly <= 0].min() if np.any(ly <= 0) else np.inf
            inside = math.hypot(pose[0] - 2.0, pose[1] - 0.3) <= 0.4
            want = min(WALL.side_distance(p, np.array([sgn]), 8.0)[0], 0.0 if inside else d_disc)
            assert got == pytest.approx(want, abs=2e-3), (pose, sgn)


def test_moving_obstacle_goes_back_and_forth_and_is_seen_and_hit() -> None:
    path = ((0.0, 0.0), (2.0, 0.0))
    assert disc_centre(path, 0.5, 1.0) == (0.5, 0.0)
    assert disc_centre(path, 0.5, 6.0) == pytest.approx((1.0, 0.0))
    # the disc comes down the line x = 1.5 towards a robot standing at the origin facing it
    spec = {"moving_obstacle": {"speed_mps": 0.5, "radius_m": 0.2, "path": [[3.0, 0.0], [0.0, 0.0]]}}
    r, s, _ = _run(
        spec, env=build_world([Segment((-50.0, -3.0), (50.0, -3.0))]), duration=8.0, robot=RobotParams(radius_m=0.25)
    )
    np.testing.assert_allclose(s[:10, 90], 3.0 - 0.2 - 0.5 * 0.1 * np.arange(10), atol=1e-9)
    # contact when the gap 3 - 0.5 t - 0.2 reaches the robot radius (t = 5.1 s); the contact time is refined for the
    # robot's motion only, so with a moving obstacle it is exact to one step
    assert r.collided and abs(r.collision_t_s - (3.0 - 0.45) / 0.5) <= 0.1 + 1e-9
    mov = FaultSet.parse({"moving_obstacle": None}).get(MovingObstacle)
    r, s, _ = _run({"moving_obstacle": None}, env=WALL, duration=1.0)  # default: across the start heading
    # default: across the start heading, 2.5 m ahead, from its left end (2.5, 1.5): beam 31 deg left sees it
    assert (mov.ahead_m, mov.span_m) == (2.5, 3.0)
    assert s[0][90 + 31] == pytest.approx(math.hypot(2.5, 1.5) - 0.2, abs=0.005)


def test_glass_is_seen_through_but_collides() -> None:
    world = world_from_dict(
        {
            "obstacles": [
                {"type": "segment", "points": [[2.0, -5.0], [2.0, 5.0]], "glass": True},
                {"type": "segment", "points": [[4.0, -5.0], [4.0, 5.0]]},
            ]
        },
        "t",
    )
    assert world.glass.tolist() == [True, False]
    r, s, _ = _run(None, v=0.5, env=world, duration=6.0)
    assert s[0, 90] == pytest.approx(4.0)  # the laser sees the wall behind the glass
    assert r.collided and r.collision_t_s == pytest.approx(1.75 / 0.5, abs=0.02)
    with pytest.raises(
        InputError, match="glass of t: obstacles\\[0\\].glass must be true or false|obstacles\\[0\\].glass"
    ):
        world_from_dict({"obstacles": [{"type": "segment", "points": [[0, 0], [1, 0]], "glass": "yes"}]}, "t")


def test_glass_fault_cuts_panes_and_removes_the_chosen_share() -> None:
    segs = np.array([[0.0, 0.0, 10.0, 0.0], [0.0, 1.0, 0.0, 1.5]])
    panes, flags, owner = glass_panes(segs, 0.3, 1.0, np.random.default_rng(0))
    assert panes.shape == (11, 4) and owner.tolist() == [0] * 10 + [1]
    np.testing.assert_allclose(np.hypot(panes[:10, 2] - panes[:10, 0], panes[:10, 3] - panes[:10, 1]), 1.0)
    long = build_world([Segment((0.0, -0.5), (1000.0, -0.5))])
    _, flags, _ = glass_panes(long.segments, 0.3, 1.0, np.random.default_rng(0))
    assert flags.mean() == pytest.approx(0.3, abs=0.05)
    seen = sensor_world(long, glass_panes(long.segments, 0.3, 1.0, np.random.default_rng(0)))
    assert seen.n_segments == int((~flags).sum())


def test_glass_on_a_grid_map_is_refused() -> None:
    from contourfollow.sim.fault_runtime import FaultRuntime

    class Grid:
        pass

    with pytest.raises(InputError, match="fault 'glass' needs a segment world"):
        FaultRuntime(
            FaultSet.parse({"glass": 0.1}),
            Grid(),
            np.zeros((1, 3)),
            seed=0,
            dt_s=0.1,  # type: ignore[arg-type]
            robot=FREE,
            lidar=QUIET,
            odometry=PERFECT_ODOMETRY,
        )


def test_scenario_yaml_faults_section_is_validated(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from contourfollow.scenarios import load

    p = tmp_path / "s.yaml"
    p.write_text(
        "world: {obstacles: [{type: segment, points: [[0, -0.5], [9, -0.5]]}]}\nstart: [0, 0, 0]\n"
        "faults: {dropout: 0.1, latency: {latency_s: 0.2}}\n"
    )
    sc = load(p)
    assert sc.faults.get(Dropout).prob == 0.1 and sc.faults.get(Latency).latency_s == 0.2
    p.write_text("world: {obstacles: []}\nfaults: {frozn: 1}\n")
    with pytest.raises(InputError, match="unknown fault 'frozn' in .*s.yaml: faults \\(did you mean 'frozen'\\?\\)"):
        load(p)
    p.write_text("world: {obstacles: []}\nfaults: {frozen: {restamp: 3}}\n")
    with pytest.raises(InputError, match="restamp of FrozenScanner"):
        load(p)
    assert FrozenScanner().restamp is False
