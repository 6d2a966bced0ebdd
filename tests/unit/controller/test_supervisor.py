"""Every supervisor transition (Fig. 14, theory.md E10) with its reason, and no chattering at a threshold."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers_kernel import (
    Supervisor,
    SupervisorInputs,
    loss_statistic_of,
    supervisor_state,
    transition,
    with_fields,
)
from helpers_wall import make_scan, scan_of_lines

from contourfollow.controller import perception, supervisor
from contourfollow.controller import state as L
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import SupervisorParams, preset
from contourfollow.types import Mode, Pose2D, Side

P = SupervisorParams()  # min_dwell 0.5 s, reacquire_tol 0.08 m, guard_exit_margin 0.03 m, min_reorient 0.2 s
WF, RE, CI = Mode.WALL_FOLLOWING, Mode.REORIENTATION, Mode.CIRCLE


def inp(
    t: float = 10.0,
    heading: float = 0.0,
    guard: bool = False,
    grown: bool | None = None,
    impact: float = math.nan,
    lost: bool = False,
    found: bool = False,
    d_err: float = math.nan,
) -> SupervisorInputs:
    return SupervisorInputs(t, heading, guard, guard if grown is None else grown, impact, lost, found, d_err)


# states as rows (helpers_kernel.supervisor_state); transition() works on a copy, so they can be shared
S_WF = supervisor_state(WF, 9.0, L.W_START_WALL)
S_CI = supervisor_state(CI, 9.0, L.W_WALL_LOST, d_err_lost_m=0.05, circle_theta0_rad=0.3)
S_CI_SEARCH = supervisor_state(CI, 9.0, L.W_START_NO_WALL, circle_theta0_rad=0.0, searching=True)
S_RE = supervisor_state(RE, 9.0, L.W_GUARD_INVADED, int(WF), theta_target_rad=1.0)


# (id, state, inputs, side_sign, last_d_err, expected mode, switched, reason fragment or None)
TABLE = [
    ("wf-guard-hit", S_WF, inp(guard=True, impact=0.3), +1, 0.0, RE, True, "guard zone invaded from wall_following"),
    (
        "wf-guard-hit-beats-loss",
        S_WF,
        inp(guard=True, impact=0.3, lost=True),
        +1,
        0.0,
        RE,
        True,
        "guard zone invaded from wall_following",
    ),
    ("circle-guard-hit", S_CI, inp(guard=True, impact=0.3), +1, 0.0, RE, True, "guard zone invaded from circle"),
    ("search-guard-hit", S_CI_SEARCH, inp(guard=True, impact=0.3), -1, 0.0, RE, True, "guard zone invaded from circle"),
    # re-orientation: clear (grown zone) but too early -> stay
    ("re-clear-too-early", S_RE, inp(t=9.1), +1, 0.0, RE, False, None),
    # dwell passed but the grown zone still has a point (normal zone clear) -> stay
    ("re-grown-hit", S_RE, inp(t=9.5, guard=False, grown=True), +1, 0.0, RE, False, None),
    ("re-still-hit", S_RE, inp(t=9.5, guard=True, impact=0.2), +1, 0.0, RE, False, None),
    ("re-clear-and-dwell", S_RE, inp(t=9.25), +1, 0.0, WF, True, "guard zone clear"),
    ("re-clear-and-long-dwell", S_RE, inp(t=30.0), -1, 0.0, WF, True, "guard zone clear"),
    ("wf-lost", S_WF, inp(lost=True), +1, 0.07, CI, True, "wall lost"),
    ("wf-nothing", S_WF, inp(d_err=0.01), +1, 0.01, WF, False, None),
    ("wf-found-is-no-event", S_WF, inp(found=True, d_err=0.3), +1, 0.01, WF, False, None),
    (
        "circle-found-close-after-dwell",
        S_CI,
        inp(t=9.6, found=True, d_err=0.12),
        +1,
        0.0,
        WF,
        True,
        "wall found again with d~ close to d~_lost",
    ),
    (
        "circle-found-close-negative-side",
        S_CI,
        inp(t=9.6, found=True, d_err=-0.02),
        +1,
        0.0,
        WF,
        True,
        "wall found again",
    ),
    # the robot must also be nearly parallel to the wall it finds (reacquire_angle_rad, 0.35 rad)
    (
        "circle-found-close-not-parallel",
        S_CI,
        dataclasses.replace(inp(t=9.6, found=True, d_err=0.05), theta_err_raw_rad=0.5),
        +1,
        0.0,
        CI,
        False,
        None,
    ),
    (
        "circle-found-close-parallel-enough",
        S_CI,
        dataclasses.replace(inp(t=9.6, found=True, d_err=0.05), theta_err_raw_rad=-0.3),
        +1,
        0.0,
        WF,
        True,
        "wall found again",
    ),
    (
        "circle-found-close-angle-unknown",
        S_CI,
        dataclasses.replace(inp(t=9.6, found=True, d_err=0.05), theta_err_raw_rad=math.nan),
        +1,
        0.0,
        CI,
        False,
        None,
    ),
    (
        "search-found-not-parallel",
        S_CI_SEARCH,
        dataclasses.replace(inp(t=9.6, found=True, d_err=0.0), theta_err_raw_rad=-1.0),
        +1,
        0.0,
        CI,
        False,
        None,
    ),
    ("circle-found-far-d", S_CI, inp(t=9.6, found=True, d_err=0.25), +1, 0.0, CI, False, None),
    ("circle-found-beyond-tol", S_CI, inp(t=9.6, found=True, d_err=0.14), +1, 0.0, CI, False, None),
    ("circle-found-close-too-early", S_CI, inp(t=9.4, found=True, d_err=0.05), +1, 0.0, CI, False, None),
    ("circle-found-no-distance", S_CI, inp(t=9.6, found=True, d_err=math.nan), +1, 0.0, CI, False, None),
    ("circle-not-found", S_CI, inp(t=20.0, found=False, d_err=0.05), +1, 0.0, CI, False, None),
    ("circle-lost-again", S_CI, inp(t=20.0, lost=True, d_err=0.05), +1, 0.0, CI, False, None),
    ("search-found", S_CI_SEARCH, inp(t=9.6, found=True, d_err=0.4), +1, 0.0, WF, True, "wall found: following it"),
    ("search-found-too-early", S_CI_SEARCH, inp(t=9.2, found=True, d_err=0.0), +1, 0.0, CI, False, None),
    ("search-nothing", S_CI_SEARCH, inp(t=30.0), +1, 0.0, CI, False, None),
]


@pytest.mark.parametrize(
    ("state", "i", "sign", "last_d", "mode", "switched", "reason"), [c[1:] for c in TABLE], ids=[c[0] for c in TABLE]
)
def test_transition_table(
    state: Supervisor, i: SupervisorInputs, sign: int, last_d: float, mode: Mode, switched: bool, reason: str | None
) -> None:
    new, did = transition(state, i, sign, last_d, P)
    assert new.mode is mode
    assert did is switched
    if switched:
        assert reason is not None and reason in new.reason
        assert new.entered_s == i.t_s
    else:
        assert new.reason == state.reason
        assert new.entered_s == state.entered_s


@pytest.mark.parametrize(("sign", "target"), [(+1, 0.3 + math.pi / 2), (-1, 0.3 - math.pi / 2)])
def test_guard_hit_sets_reorientation_target(sign: int, target: float) -> None:
    new, _ = transition(S_WF, inp(guard=True, impact=0.3), sign, 0.0, P)
    assert new.theta_target_rad == pytest.approx(target)


def test_loss_stores_d_err_lost_and_switch_heading() -> None:
    new, _ = transition(S_WF, inp(heading=-1.1, lost=True), +1, 0.07, P)
    assert new.d_err_lost_m == 0.07
    assert new.circle_theta0_rad == -1.1
    assert new.searching is False
    # no valid d~ seen before the loss: d~_lost = 0 (back at the desired distance)
    new, _ = transition(S_WF, inp(lost=True), +1, math.nan, P)
    assert new.d_err_lost_m == 0.0


def test_reacquire_tolerance_is_inclusive() -> None:
    p = dataclasses.replace(P, reacquire_tol_m=0.125)
    s = with_fields(S_CI, d_err_lost_m=0.0)
    assert transition(s, inp(t=9.6, found=True, d_err=0.125), +1, 0.0, p)[0].mode is WF
    assert transition(s, inp(t=9.6, found=True, d_err=0.125 + 1e-9), +1, 0.0, p)[0].mode is CI


def test_reorientation_updates_target_when_reached_but_zone_still_occupied() -> None:
    s = with_fields(S_RE, theta_target_rad=1.0)
    new, did = transition(s, inp(t=9.5, heading=1.02, guard=True, impact=0.8), +1, 0.0, P)
    assert did is False and new.mode is RE
    assert new.theta_target_rad == pytest.approx(0.8 + math.pi / 2)
    # not yet at the target: the target is kept
    new, _ = transition(s, inp(t=9.5, heading=0.5, guard=True, impact=0.8), +1, 0.0, P)
    assert new.theta_target_rad == 1.0


@pytest.mark.parametrize("retarget, heading, expect_new", [(0.05, 0.7, False), (0.35, 0.7, True), (0.35, 0.6, False)])
def test_retarget_rad_sets_how_near_theta_d_a_blocked_turn_takes_a_new_one(
    retarget: float, heading: float, expect_new: bool
) -> None:
    # theta_d = 1.0 and the zone still occupied: 0.3 rad short of it (heading 0.7) is near enough with 0.35,
    # not with the default 0.05; 0.4 short (heading 0.6) is not near enough with either
    p = dataclasses.replace(P, retarget_rad=retarget)
    s = with_fields(S_RE, theta_target_rad=1.0)
    new, did = transition(s, inp(t=9.5, heading=heading, guard=True, impact=0.8), +1, 0.0, p)
    assert did is False and new.mode is RE
    # impact + 90 deg = 2.37, more than min_turn (0.35) beyond the heading
    assert new.theta_target_rad == (pytest.approx(0.8 + math.pi / 2) if expect_new else 1.0)


@pytest.mark.parametrize("crisp, heading, expect_new", [(False, 0.7, False), (True, 0.7, True), (True, 0.6, False)])
def test_a_crisp_robot_re_targets_retarget_crisp_rad_short_of_theta_d(
    crisp: bool, heading: float, expect_new: bool
) -> None:
    # the defaults: retarget_rad 0.05 for a robot not measured crisp, retarget_crisp_rad 0.35 for a crisp one
    s = with_fields(S_RE, theta_target_rad=1.0)
    got = dataclasses.replace(inp(t=9.5, heading=heading, guard=True, impact=0.8), crisp=crisp)
    new, did = transition(s, got, +1, 0.0, P)
    assert did is False and new.mode is RE
    assert new.theta_target_rad == (pytest.approx(0.8 + math.pi / 2) if expect_new else 1.0)


def test_retarget_rad_must_be_positive() -> None:
    from contourfollow.errors import InputError

    with pytest.raises(InputError, match="retarget_rad"):
        SupervisorParams(retarget_rad=0.0)
    with pytest.raises(InputError, match="retarget_crisp_rad"):
        SupervisorParams(retarget_crisp_rad=-0.1)
    with pytest.raises(InputError, match="plain_zone_after_rad of SupervisorParams must be > 0"):
        SupervisorParams(plain_zone_after_rad=0.0)
    for bad in (0.0, 1.5):
        with pytest.raises(InputError, match=r"crisp_response of SupervisorParams must be in \(0, 1\]"):
            SupervisorParams(crisp_response=bad)


def _initial(visible: bool) -> Supervisor:
    sf, si = L.fresh_state(0)
    supervisor.initial_state(sf, si, 2.0, visible, 0.4)
    return Supervisor(sf, si)


def test_initial_state() -> None:
    s = _initial(True)
    assert (s.mode, s.entered_s, s.searching) == (WF, 2.0, False)
    s = _initial(False)
    assert (s.mode, s.searching, s.circle_theta0_rad) == (CI, True, 0.4)


# --------------------------------------------------------------------------- no chattering at a threshold
DEG = math.pi / 180.0
ANG181 = -math.pi / 2 + DEG * np.arange(181)
POSE = Pose2D(0.0, 0.5, 0.0)
BASE = scan_of_lines(POSE, [(0.0, 1.0, 0.0)], ANG181)  # right wall at 0.5 m
PARAMS = preset("default").with_overrides(v_mps=0.2, d_des_m=0.5, side="right")
LAST = PARAMS.kalman.last_beam_deg  # the 'found' statistic uses all wall beams 0..LAST
ALPHAS = perception.side_alphas_rad(Side.RIGHT, LAST)


def _with(beams: list[int], far_m: float) -> np.ndarray:
    r = BASE.copy()
    r[beams] = far_m  # those beams see through a gap to something far away
    return r


def _solve(beams: list[int], window: int, target: float) -> float:
    """The far range that puts the loss statistic over beams 0..window exactly at ``target`` (bisection)."""
    lo, hi = 0.6, 7.9
    f = lambda R: loss_statistic_of(_with(beams, R)[: LAST + 1], ALPHAS, window) - target  # noqa: E731
    assert f(lo) < 0 < f(hi)
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def _count_switches(
    f: ContourFollower, beams: list[int], far_m: float, t0: float, steps: int, window: int, target: float
) -> tuple[int, int, int, list[Mode]]:
    rng = np.random.default_rng(42)
    modes, above, below = [], 0, 0
    for k in range(steps):
        t = t0 + 0.1 * k
        r = _with(beams, far_m * (1.0 + 1e-9 * rng.standard_normal()))
        _, st = f.step(make_scan(r, -math.pi / 2, DEG, stamp_s=t), POSE, t)
        modes.append(st.mode)
        assert st.observation is not None
        # a 1-deg scan from the robot centre samples the paper angles exactly: beams 0..LAST are r[:LAST + 1]
        s = loss_statistic_of(r[: LAST + 1], ALPHAS, window)
        above += s > target
        below += s <= target
    switches = sum(a is not b for a, b in zip(modes, modes[1:], strict=False))
    return switches, above, below, modes


def test_no_chattering_at_the_loss_threshold() -> None:
    beams = [3, 4, 5]
    far = _solve(beams, PARAMS.loss.lost_window_deg, PARAMS.loss.threshold_high)
    f = ContourFollower(PARAMS)
    _, st = f.step(make_scan(BASE, -math.pi / 2, DEG, stamp_s=0.0), POSE, 0.0)  # start on a clean wall
    assert st.mode is WF
    switches, above, below, modes = _count_switches(
        f, beams, far, 0.1, 200, PARAMS.loss.lost_window_deg, PARAMS.loss.threshold_high
    )
    assert above > 20 and below > 20, "the statistic must really sit on the threshold"
    assert switches <= 1, [m.name for m in modes]


def test_no_chattering_at_the_found_threshold() -> None:
    beams = list(range(LAST - 4, LAST + 1))  # outside the loss window: only the 'found' statistic sees them
    far = _solve(beams, LAST, PARAMS.loss.threshold_low)
    f = ContourFollower(PARAMS)
    f.step(make_scan(BASE, -math.pi / 2, DEG, stamp_s=0.0), POSE, 0.0)
    lost = BASE.copy()
    lost[:6] = np.inf  # the near beams see nothing: a second scan confirms it, wall lost -> circle, d~_lost = 0
    _, st = f.step(make_scan(lost, -math.pi / 2, DEG, stamp_s=0.1), POSE, 0.1)
    assert st.mode is WF
    _, st = f.step(make_scan(lost, -math.pi / 2, DEG, stamp_s=0.2), POSE, 0.2)
    assert st.mode is CI and "wall lost" in st.switch_reason
    switches, above, below, modes = _count_switches(f, beams, far, 0.3, 200, LAST, PARAMS.loss.threshold_low)
    assert above > 20 and below > 20, "the statistic must really sit on the threshold"
    assert switches <= 1, [m.name for m in modes]


def _turn_in_place(step_rad: float, steps: int, guard_at: float) -> list[tuple[float, Mode]]:
    """Re-orientation turning by ``step_rad`` a step (0.1 s) with the grown zone always occupied and the zone
    without the margin empty from heading ``guard_at`` on: (heading, mode) after each step."""
    state, out = with_fields(S_RE, theta_target_rad=math.pi), []
    for k in range(1, steps + 1):
        h = k * step_rad
        i = inp(
            t=9.0 + 0.1 * k, heading=float(np.angle(np.exp(1j * h))), guard=h < guard_at, grown=True, impact=h - 0.5
        )
        state, _ = transition(state, i, +1, 0.0, P)
        out.append((h, state.mode))
        if state.mode is not RE:
            break
    return out


def test_reorientation_after_half_a_turn_ends_on_the_zone_without_its_margin() -> None:
    # a notch: every heading has a point within d_lat + margin, some none within d_lat; the zone without the
    # margin is empty from 1 rad on, but the grown zone decides until the robot has turned plain_zone_after_rad
    assert P.plain_zone_after_rad == pytest.approx(math.pi)
    log = _turn_in_place(0.1, 200, guard_at=1.0)
    h_exit, mode = log[-1]
    assert mode is WF
    assert h_exit == pytest.approx(math.pi, abs=0.2)
    assert all(m is RE for _, m in log[:-1])
    # an empty zone is not enough before half a turn: the grown one is occupied, the robot keeps turning
    assert all(m is RE for h, m in log if 1.0 <= h < math.pi - 0.1)


@pytest.mark.parametrize("after_rad", [1.0, 2 * math.pi])
def test_plain_zone_after_rad_sets_the_turn_after_which_the_plain_zone_decides(after_rad: float) -> None:
    p = dataclasses.replace(P, plain_zone_after_rad=after_rad)
    state, h = with_fields(S_RE, theta_target_rad=math.pi), 0.0
    for k in range(1, 200):
        h = k * 0.1
        i = inp(t=9.0 + 0.1 * k, heading=float(np.angle(np.exp(1j * h))), guard=False, grown=True, impact=h - 0.5)
        state, _ = transition(state, i, +1, 0.0, p)
        if state.mode is not RE:
            break
    assert state.mode is WF and h == pytest.approx(after_rad, abs=0.2)


def test_turn_is_summed_whichever_way_the_robot_turns() -> None:
    log = _turn_in_place(-0.1, 200, guard_at=-math.inf)  # the plain zone empty all the time
    assert log[-1][1] is WF and abs(log[-1][0]) == pytest.approx(math.pi, abs=0.2)
