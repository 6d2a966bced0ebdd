"""What a real laser does to the follower, in a closed loop stepped here: an obstacle that appears ahead, false echoes,
dropped beams, a blackout, and the protective stop with its resumption.

The loop is the test's own: a unicycle whose speed follows the command within the controller's own deceleration
(``limits.accel_max_mps2``, 0.5 m/s^2) at a 0.1 s control period, and a 181-beam 1 degree scanner ray-cast in closed
form onto segments and discs. The robot follows the wall y = 0 on its right at d_des = 0.4 m, heading +x. Each test
says in a comment what was measured when it was written.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np
import pytest

from contourfollow import ContourFollower, FollowerParams, Mode, Pose2D, Scan
from contourfollow.controller import perception
from contourfollow.controller.params import EngineeringRules, GuardZoneParams
from contourfollow.controller.perception import guard_front_m
from contourfollow.types import Command, Status

DT = 0.1
SUBSTEPS = 10
INC = math.radians(1.0)
N_BEAMS = 181
ANGLES = -math.pi / 2 + INC * np.arange(N_BEAMS)  # beam 0 points to the right: the perpendicular beam
RANGE_MIN, RANGE_MAX = 0.02, 8.0
D_DES = 0.4
V = 0.3
RADIUS = FollowerParams().protect.footprint_radius_m  # 0.25 m: the robot's disc
WALL = ((-50.0, 0.0), (300.0, 0.0))  # the followed wall
EPS = 1e-9

Segment = tuple[tuple[float, float], tuple[float, float]]
Box = tuple[float, float, float, float]  # x0, y0, x1, y1 (axis-aligned)
Disc = tuple[float, float, float]  # cx, cy, radius
Fault = Callable[[np.ndarray, np.random.Generator], np.ndarray]


def _params(v_mps: float = V, **changes: object) -> FollowerParams:
    return dataclasses.replace(FollowerParams(d_des_m=D_DES, v_mps=v_mps, side="right"), **changes)


def _rules(*off: str) -> EngineeringRules:
    return EngineeringRules(**{name: False for name in off})


def _box_segments(box: Box) -> list[Segment]:
    x0, y0, x1, y1 = box
    return [((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))]


def _ranges(pose: np.ndarray, segments: Sequence[Segment], discs: Sequence[Disc]) -> np.ndarray:
    """Exact ranges from the robot centre (the laser sits there) to segments and discs; inf where nothing is hit."""
    phi = pose[2] + ANGLES
    ux, uy = np.cos(phi), np.sin(phi)
    best = np.full(N_BEAMS, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for (ax, ay), (bx, by) in segments:
            ex, ey = bx - ax, by - ay
            wx, wy = ax - pose[0], ay - pose[1]
            den = ux * ey - uy * ex  # o + t u = a + s e
            t = (wx * ey - wy * ex) / den
            s = (wx * uy - wy * ux) / den
            hit = (np.abs(den) > 1e-12) & (t > 0) & (s >= 0) & (s <= 1) & (t < best)
            best = np.where(hit, t, best)
        for cx, cy, rad in discs:
            fx, fy = pose[0] - cx, pose[1] - cy
            b = fx * ux + fy * uy
            disc = b * b - (fx * fx + fy * fy - rad * rad)
            t = -b - np.sqrt(disc)
            best = np.where((disc >= 0) & (t > 0) & (t < best), t, best)
    best[best > RANGE_MAX] = np.inf
    return best


def _clearance(pose: np.ndarray, boxes: Sequence[Box], discs: Sequence[Disc]) -> float:
    """Distance from the robot centre to the nearest obstacle (0 inside a box); the robot touches below RADIUS."""
    d = math.inf
    for x0, y0, x1, y1 in boxes:
        dx = max(x0 - pose[0], 0.0, pose[0] - x1)
        dy = max(y0 - pose[1], 0.0, pose[1] - y1)
        d = min(d, math.hypot(dx, dy))
    for cx, cy, rad in discs:
        d = min(d, math.hypot(pose[0] - cx, pose[1] - cy) - rad)
    return d


class Loop:
    """The follower on a unicycle: the speed follows the command within ``accel_max_mps2``, the turn rate at once."""

    def __init__(self, params: FollowerParams, noise_m: float = 0.0, seed: int = 0) -> None:
        self.f = ContourFollower(params)
        self.accel = params.limits.accel_max_mps2
        self.pose = np.array([0.0, D_DES, 0.0])
        self.v = params.v_mps  # already at speed
        self.t = 0.0
        self.k = 0
        self.noise = noise_m
        self.rng = np.random.default_rng(seed)
        self.min_clearance = math.inf

    def scan(self, boxes: Sequence[Box] = (), discs: Sequence[Disc] = ()) -> np.ndarray:
        segments = [WALL] + [s for b in boxes for s in _box_segments(b)]
        r = _ranges(self.pose, segments, discs)
        if self.noise:
            r = np.where(np.isfinite(r), r + self.rng.normal(0.0, self.noise, N_BEAMS), r)
        return r

    def step(self, ranges: np.ndarray, boxes: Sequence[Box] = (), discs: Sequence[Disc] = ()) -> tuple[Command, Status]:
        """One control step on ``ranges``; the robot then drives DT with ``boxes`` and ``discs`` in the world."""
        scan = Scan(ranges, -math.pi / 2, INC, RANGE_MIN, RANGE_MAX, self.t)
        cmd, st = self.f.step(scan, Pose2D(*(float(q) for q in self.pose)), self.t)
        h = DT / SUBSTEPS
        for _ in range(SUBSTEPS):
            self.v = min(max(cmd.v_mps, self.v - self.accel * h), self.v + self.accel * h)
            self.pose += (self.v * h * math.cos(self.pose[2]), self.v * h * math.sin(self.pose[2]), cmd.omega_radps * h)
            self.min_clearance = min(self.min_clearance, _clearance(self.pose, boxes, discs))
        self.k += 1
        self.t = round(self.k * DT, 9)
        return cmd, st

    def follow(self, steps: int) -> Status:
        """``steps`` clean scans, all of them wall following at full speed; the last status."""
        for _ in range(steps):
            cmd, st = self.step(self.scan())
            assert st.mode is Mode.WALL_FOLLOWING and cmd.v_mps == pytest.approx(self.f.params.v_mps)
        return st


# --------------------------------------------------------------------------------------- an obstacle that appears


def _appearing_box(params: FollowerParams, ahead_m: float, steps: int = 30) -> dict[str, float]:
    """A 0.4 m wide, 0.3 m deep box appears, its face across the path ``ahead_m`` ahead of the robot centre, while
    the robot follows the wall. Returns the times (from the appearance) of the first scan with more than two
    returns on the box, of the first with more than two of them in the guard zone, and of the first reaction
    (v = 0 or REORIENTATION or STOPPED), and the least centre-to-box distance over the run."""
    loop = Loop(params)
    loop.follow(30)  # settled, at full speed
    x0, y = loop.pose[0] + ahead_m, loop.pose[1]
    box = (x0, y - 0.2, x0 + 0.3, y + 0.2)
    front, lat = guard_front_m(params), params.guard.d_lat_m
    t0 = loop.t
    out = {"seen": math.nan, "in_zone": math.nan, "react": math.nan}
    for _ in range(steps):
        r = loop.scan([box])
        pose = loop.pose.copy()
        cmd, st = loop.step(r, [box])
        ok = np.isfinite(r)
        phi = pose[2] + ANGLES[ok]
        wx, wy = pose[0] + r[ok] * np.cos(phi), pose[1] + r[ok] * np.sin(phi)
        on_box = (wx >= box[0] - EPS) & (wx <= box[2] + EPS) & (wy >= box[1] - EPS) & (wy <= box[3] + EPS)
        fx = r[ok] * np.cos(ANGLES[ok])  # robot frame (the robot's heading is the laser's)
        fy = r[ok] * np.sin(ANGLES[ok])
        in_zone = on_box & (fx > 0) & (fx <= front) & (np.abs(fy) <= lat)
        t = round(loop.t - DT - t0, 9)
        if on_box.sum() > 2 and math.isnan(out["seen"]):
            out["seen"] = t
        if in_zone.sum() > 2 and math.isnan(out["in_zone"]):
            out["in_zone"] = t
        reacted = cmd.v_mps == 0.0 or st.mode in (Mode.REORIENTATION, Mode.STOPPED)
        if reacted and math.isnan(out["react"]):
            out["react"] = t
    out["clearance"] = loop.min_clearance
    return out


@pytest.mark.parametrize(
    ("v_mps", "ahead_m", "react_s", "clearance_m"),
    [
        # measured (appearance at 0 s; reaction, least centre-to-face distance):
        (0.3, 0.6, 0.7, 0.304),  # a door closing ahead: the robot drives on until the face enters the 0.40 m zone
        (0.15, 0.6, 1.4, 0.366),
        (0.3, 0.38, 0.0, 0.294),  # a person stepping in inside the zone: acted on in the scan that shows it
        (0.15, 0.38, 0.0, 0.350),
    ],
)
def test_an_obstacle_that_appears_is_acted_on_in_the_scan_that_puts_three_points_in_the_guard_zone(
    v_mps: float, ahead_m: float, react_s: float, clearance_m: float
) -> None:
    params = _params(v_mps)
    assert guard_front_m(params) == pytest.approx(0.4)  # d_des; d_lat + the stopping distance at 0.3 m/s: 0.40 too
    got = _appearing_box(params, ahead_m)
    # the scanner sees the box (37 beams at 0.6 m) in the first scan after it appears
    assert got["seen"] == 0.0, got
    # the reaction comes in the very scan with three or more of its points in the guard zone: zero delay, within
    # the one scan period allowed; the guard zone's persistence does not hold back a real obstacle
    assert got["react"] - got["in_zone"] <= DT + EPS, got
    assert got["react"] == got["in_zone"] == pytest.approx(react_s, abs=EPS), got
    # the robot stops short of the box: its disc (0.25 m) never reaches it, with some margin
    assert got["clearance"] > RADIUS + 0.02, got
    assert got["clearance"] == pytest.approx(clearance_m, abs=0.01), got
    # the same with the guard zone's persistence off: the rule costs a real obstacle nothing
    assert _appearing_box(_params(v_mps, rules=_rules("guard_persistence")), ahead_m) == got


def test_the_reaction_measure_sees_a_one_scan_delay_when_every_invasion_needs_two_scans() -> None:
    """The check above can fail: with ``instant_points`` out of reach, three points wait for the next scan."""
    slow = _params(guard=GuardZoneParams(instant_points=1000))
    got = _appearing_box(slow, 0.38)
    assert got["in_zone"] == 0.0 and got["react"] == pytest.approx(DT), got


# ----------------------------------------------------------------------------------- false echoes, dropped beams


def _switches(params: FollowerParams, fault: Fault, seed: int, noise_m: float, scans: int = 200) -> int:
    """Times the robot switches out of wall following over ``scans`` faulty scans (after ten clean ones)."""
    loop = Loop(params, noise_m=noise_m, seed=seed)
    loop.follow(10)
    rng = np.random.default_rng(1000 + seed)
    count, before = 0, Mode.WALL_FOLLOWING
    for _ in range(scans):
        _, st = loop.step(fault(loop.scan(), rng))
        count += before is Mode.WALL_FOLLOWING and st.mode is not Mode.WALL_FOLLOWING
        before = st.mode
    return count


def _spikes(r: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One or two false short returns at random beams, at 5-100 % of the true range (of 3 m where there is none)."""
    out = r.copy()
    k = int(rng.integers(1, 3))
    beams = rng.choice(N_BEAMS, size=k, replace=False)
    out[beams] = rng.uniform(0.05, 1.0, k) * np.minimum(r[beams], 3.0)
    return out


SEEDS = (0, 1, 2)
SPIKE_RULES = ("inside_footprint", "lone_returns", "guard_persistence", "loss_persistence")


def test_false_echoes_do_not_switch_the_behaviour() -> None:
    # 200 scans with sigma = 10 mm (the simulator's default noise); measured: 0 switches with the rules for every
    # seed, 10, 6 and 11 with the four rules off (of the 27: 24 guard zones invaded by two spikes at once, 2
    # protective stops, whose zone takes its evidence as the guard zone does, 1 wall lost)
    on = [_switches(_params(), _spikes, s, 0.01) for s in SEEDS]
    off = [_switches(_params(rules=_rules(*SPIKE_RULES)), _spikes, s, 0.01) for s in SEEDS]
    assert on == [0, 0, 0], (on, off)
    assert min(off) >= 4 and sum(off) >= 18, (on, off)


def test_returns_inside_the_footprint_are_missing() -> None:
    """A laser 0.1 m ahead of the centre of a robot of 0.25 m radius: a return 0.1 m straight ahead ends 0.2 m from
    the centre, inside the footprint (less 2 cm) and so missing; 0.14 m ahead ends at 0.24 m, outside it; 0.2 m
    straight back ends 0.1 m behind the centre, inside; the invalid ones stay as they are."""
    directions = perception.beam_directions(4, 0.0, math.pi / 2, 0.0)  # ahead, left, back, right
    ranges = np.array([0.1, 0.3, 0.2, math.inf])
    out = perception.drop_inside_footprint(ranges, 0.02, 10.0, directions, 0.1, 0.0, 0.25)
    assert np.isnan(out[0]) and out[1] == 0.3 and np.isnan(out[2]) and out[3] == math.inf
    out = perception.drop_inside_footprint(np.array([0.14, 0.3, 0.4, 0.01]), 0.02, 10.0, directions, 0.1, 0.0, 0.25)
    assert out[0] == 0.14 and out[1] == 0.3 and out[2] == 0.4 and out[3] == 0.01


def _drop_perpendicular(r: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    out = r.copy()
    out[0] = np.nan
    return out


def _drop_three_at_perpendicular(r: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    out = r.copy()
    out[0:3] = np.nan  # the perpendicular beam and the next two: more than the side sampling bridges
    return out


def _drop_30_percent(r: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    out = r.copy()
    out[rng.random(N_BEAMS) < 0.3] = np.nan
    return out


DROP_RULES = ("fill_perpendicular", "loss_persistence")


def test_a_dropped_perpendicular_beam_is_not_a_lost_wall() -> None:
    # every scan without its perpendicular beam, sigma = 10 mm: measured 0 switches with the rules. (With them off
    # too, 0-1: the side sampling reads the missing beam on the chord of the beams next to it, up to two missing.)
    on = [_switches(_params(), _drop_perpendicular, s, 0.01) for s in SEEDS]
    assert on == [0, 0, 0], on


def test_three_dropped_beams_at_the_perpendicular_are_not_a_lost_wall() -> None:
    # beams 0-2 missing in every scan, sigma = 3 mm: measured 0 switches with the rules and 26, 25, 26 with
    # fill_perpendicular and loss_persistence off (a missing d_000 is a loss, every scan). At sigma = 10 mm the
    # rules still switch 9-19 times in 200 scans: the fill extrapolates the line of the three returns left in the
    # loss window, 2 degrees of wall, and with that noise d_000 comes out wrong by more than 0.1 m in one scan of
    # eight (not pinned here)
    on = [_switches(_params(), _drop_three_at_perpendicular, s, 0.003) for s in SEEDS]
    off = [_switches(_params(rules=_rules(*DROP_RULES)), _drop_three_at_perpendicular, s, 0.003) for s in SEEDS]
    assert on == [0, 0, 0], (on, off)
    assert min(off) >= 15, (on, off)


def test_thirty_percent_dropped_beams_switch_far_less_often_with_the_rules() -> None:
    # 30 % of the beams missing at random, sigma = 10 mm: measured 0, 1, 3 switches with the rules and 8, 8, 9
    # with fill_perpendicular and loss_persistence off (six-fold). The rules' remaining switches (all "wall
    # lost"): a scan whose loss window (beams 0-5) keeps fewer than three returns has an infinite loss
    # statistic, taken as a line breaking up (no second scan awaited), or a missing d_000 after a half-empty
    # window (an open corner at once)
    on = [_switches(_params(), _drop_30_percent, s, 0.01) for s in SEEDS]
    off = [_switches(_params(rules=_rules(*DROP_RULES)), _drop_30_percent, s, 0.01) for s in SEEDS]
    assert sum(off) >= 15 and 3 * sum(on) <= sum(off), (on, off)


# ------------------------------------------------------------------------------------------------------ blackout


def test_a_blackout_shorter_than_the_timeout_holds_wall_following_and_ramps_the_speed_down() -> None:
    params = _params()
    loop = Loop(params)
    before = loop.follow(20)
    t_last_valid = loop.t - DT
    nan = np.full(N_BEAMS, np.nan)
    vs = []
    for _ in range(4):  # 0.4 s < scan_timeout_s = 0.5 s
        cmd, st = loop.step(nan)
        assert st.mode is Mode.WALL_FOLLOWING, st
        assert (st.switch_reason, st.last_switch_s) == (before.switch_reason, before.last_switch_s), st
        expected = params.v_mps * (1.0 - (loop.t - DT - t_last_valid) / params.scan_timeout_s)
        assert cmd.v_mps == pytest.approx(expected, abs=1e-9)
        vs.append(cmd.v_mps)
    # measured: 0.24, 0.18, 0.12, 0.06 m/s
    assert vs == pytest.approx([0.24, 0.18, 0.12, 0.06], abs=1e-9)
    # scans again: following goes on at once, with no switch
    for k in range(20):
        cmd, st = loop.step(loop.scan())
        assert st.mode is Mode.WALL_FOLLOWING and st.switch_reason == before.switch_reason, (k, st)
        assert st.last_switch_s == before.last_switch_s, (k, st)
        assert cmd.v_mps == pytest.approx(params.v_mps)
    assert abs(loop.pose[1] - D_DES) < 0.02


def test_a_blackout_longer_than_the_timeout_stops_and_following_resumes() -> None:
    params = _params()
    loop = Loop(params)
    before = loop.follow(20)
    nan = np.full(N_BEAMS, np.nan)
    got = [loop.step(nan) for _ in range(6)]
    # measured: 0.24 .. 0.06, then 0 at 0.5 s still following, then the watchdog's stop at 0.6 s
    assert [c.v_mps for c, _ in got[:5]] == pytest.approx([0.24, 0.18, 0.12, 0.06, 0.0], abs=1e-9)
    assert all(st.mode is Mode.WALL_FOLLOWING for _, st in got[:5])
    cmd, st = got[5]
    assert st.mode is Mode.STOPPED and (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0)
    assert "no usable scan" in st.switch_reason, st.switch_reason
    # scans again: the behaviour from before goes on (the watchdog's stop paused it)
    for k in range(20):
        cmd, st = loop.step(loop.scan())
        assert st.mode is Mode.WALL_FOLLOWING and st.switch_reason == before.switch_reason, (k, st)
        assert cmd.v_mps == pytest.approx(params.v_mps)
    assert abs(loop.pose[1] - D_DES) < 0.02


def test_without_blind_hold_a_blackout_reads_as_a_lost_wall() -> None:
    loop = Loop(_params(rules=_rules("blind_hold")))
    loop.follow(20)
    got = [loop.step(np.full(N_BEAMS, np.nan)) for _ in range(4)]
    # measured: the second all-NaN scan confirms the missing d_000 as a loss, and the robot circles blind at 0.3 m/s
    assert [st.mode for _, st in got] == [Mode.WALL_FOLLOWING] + [Mode.CIRCLE] * 3, got
    assert got[1][1].switch_reason.startswith("wall lost"), got[1][1].switch_reason


# ---------------------------------------------------------------------------------------------- protective stop

# only the protective zone acts: the guard zone 0.05 m deep (and not stretched to the stopping distance)
PROTECT_ONLY = _params(guard=GuardZoneParams(d_front_min_m=0.05, d_front_max_m=0.05), rules=_rules("speed_governor"))


def _protective_run(params: FollowerParams, held_steps: int = 20) -> tuple[list[tuple[Command, Status]], float, float]:
    """A disc (r = 0.1 m) appears in the swept path, 0.12 m left of the robot's line, its nearest point 0.6 m from
    the robot centre (0.35 m ahead of the footprint); it stays ``held_steps`` steps after the robot has stopped,
    or 30 steps in all if it never stops; then it is gone for one step. Returns the steps, the least
    centre-to-disc distance and the robot's speed when the disc goes."""
    loop = Loop(params)
    loop.follow(30)
    lat, rad, gap = 0.12, 0.1, 0.6
    disc = (loop.pose[0] + math.sqrt((gap + rad) ** 2 - lat**2), loop.pose[1] + lat, rad)
    log: list[tuple[Command, Status]] = []
    end = 30
    while len(log) < end:
        log.append(loop.step(loop.scan(discs=[disc]), discs=[disc]))
        if end == 30 and log[-1][1].mode is Mode.STOPPED:
            end = len(log) + held_steps
    v_then = loop.v
    log.append(loop.step(loop.scan()))  # the disc is gone
    return log, loop.min_clearance, v_then


def test_the_protective_zone_slows_then_stops_and_following_resumes_when_it_is_clear() -> None:
    log, clearance, v_then = _protective_run(PROTECT_ONLY)
    v = [c.v_mps for c, _ in log[:-1]]
    modes = [st.mode for _, st in log[:-1]]
    first_stop = modes.index(Mode.STOPPED)
    slowed = [k for k in range(first_stop) if 0.0 < v[k] < V - 1e-9]
    # measured: 0.3 m/s for 0.6 s after the appearance, then 0.285, 0.239, 0.190, 0.141, 0.092, 0.044; stopped at 1.2 s
    assert len(slowed) >= 3 and slowed == list(range(slowed[0], first_stop)), v
    assert all(a > b for a, b in zip(v[slowed[0] : first_stop], v[slowed[0] + 1 : first_stop], strict=False)), v
    assert all(st.notes and st.notes[0].startswith("protective zone: slowed") for _, st in log[slowed[0] : first_stop])
    assert all(m is Mode.WALL_FOLLOWING for m in modes[:first_stop])
    # stopped, with the reason, for as long as the disc is there; the robot at rest
    for cmd, st in log[first_stop:-1]:
        assert st.mode is Mode.STOPPED and (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0), st
        assert st.switch_reason.startswith("protective stop"), st.switch_reason
    assert v_then == 0.0
    # measured: 0.316 m from the centre to the disc (the footprint 0.066 m short of it; the margin is 0.05 m)
    assert clearance > RADIUS + PROTECT_ONLY.protect.margin_m - 0.01, clearance
    # the disc gone: the behaviour from before the stop goes on at the next step
    cmd, st = log[-1]
    assert st.mode is Mode.WALL_FOLLOWING and cmd.v_mps > 0.0, st
    assert st.switch_reason == log[first_stop - 1][1].switch_reason


def test_without_the_protective_stop_the_robot_runs_into_the_obstacle() -> None:
    log, clearance, _ = _protective_run(
        dataclasses.replace(PROTECT_ONLY, rules=_rules("speed_governor", "protective_stop"))
    )
    assert all(st.mode is not Mode.STOPPED for _, st in log), [st.mode for _, st in log]
    # measured: the centre comes within 0.02 m of the disc (the robot deep inside it: no collision in this loop)
    assert clearance < RADIUS, clearance
