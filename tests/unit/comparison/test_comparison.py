"""The comparison's pieces: speed scaling, scenario names, completion, the whole-run error and the aggregation."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from contourfollow.errors import InputError
from contourfollow.evaluation.compare import runs, table
from contourfollow.scenarios import builtin_names, load
from contourfollow.scenarios.runner import run
from contourfollow.sim.grid import shipped_map


def test_at_speed_scales_limits_and_duration_keeps_distance_and_gains() -> None:
    sc = load("box")  # 0.15 m/s, 200 s, d_des 0.38
    fast = runs.at_speed(sc, "0.6")
    k = 0.6 / 0.15
    p, q = sc.controller, fast.controller
    assert q.v_mps == 0.6 and q.limits.v_max_mps == 0.6
    assert q.limits.omega_max_radps == pytest.approx(k * p.limits.omega_max_radps)
    assert (q.d_des_m, q.wall, q.turn, q.dt_s) == (p.d_des_m, p.wall, p.turn, p.dt_s)
    assert fast.duration_s == pytest.approx(200.0 / k)
    assert fast.robot["omega_max_radps"] == pytest.approx(k * 5.2)
    assert fast.robot["accel_max_mps2"] == pytest.approx(k * 0.5)
    assert q.limits.accel_max_mps2 == pytest.approx(k * 0.5)  # the governor knows the robot it drives
    assert fast.robot["alpha_max_radps2"] == pytest.approx(k * 2.0)
    assert fast.robot["v_max_mps"] == 1.2  # already above 0.6
    same = runs.at_speed(sc, runs.PAPER, duration_s=50.0)
    assert same.controller == p and same.duration_s == 50.0
    mapped = runs.at_speed(load(str(shipped_map("aces"))), "0.6")  # 0.3 m/s on a bare map, 60 s idle limit
    assert mapped.acceptance.max_idle_s == pytest.approx(30.0)


def test_scenario_names_maps_and_paths(tmp_path: Path) -> None:
    assert runs.resolve_scenario("box") == runs.ScenarioRef("box", "box", "box")
    # willow is a registered scenario (on the shipped map); a shipped map without a scenario resolves to its YAML
    assert runs.resolve_scenario("willow") == runs.ScenarioRef("willow", "willow", "willow")
    assert load("willow").map_path.resolve() == shipped_map("willow").resolve()
    f = tmp_path / "mine.yaml"
    f.write_text("name: mine\nworld: {obstacles: [{type: segment, points: [[0, 0], [5, 0]]}]}\n")
    assert runs.resolve_scenario(str(f)) == runs.ScenarioRef("mine", str(f), str(f))
    with pytest.raises(InputError, match="did you mean 'aces'"):
        runs.resolve_scenario("acse")
    names = [r.name for r in runs.default_scenarios()]
    assert names == [n for n in builtin_names() if load(n).unavailable is None and load(n).controller.side != "centre"]
    assert "corridor-centre" in builtin_names() and "corridor-centre" not in names
    assert {"willow", "aces"} <= set(names) and len(names) == len(set(names))


@pytest.mark.parametrize(("text", "label"), [("paper", "paper"), (" PAPER ", "paper"), ("1.0", "1"), ("0.50", "0.5")])
def test_speed_labels(text: str, label: str) -> None:
    assert runs.parse_speed(text) == label


def test_progress_is_the_acceptance_without_error_and_collision_thresholds() -> None:
    out = run(load("box"), 0, duration_s=30.0)  # the follower does not collide; 30 s is far from two laps
    assert runs.progress_failures(out) == [f"laps {out.metrics.laps:.2f} < 2.0"]
    assert math.isfinite(runs.track_p95_m(out)) and runs.track_p95_m(out) < 0.05


def _rec(controller: str, seed: int, p95: float | None, collided: bool = False, fails: tuple[str, ...] = ()) -> dict:
    half, double = (None, None) if p95 is None else (p95 / 2, 2 * p95)  # None: a run that never settled
    return {
        "controller": controller,
        "scenario": "box",
        "speed": "paper",
        "v_mps": 0.15,
        "seed": seed,
        "collided": collided,
        "collisions": int(collided),
        "settled_mean_m": half,
        "settled_p95_m": p95,
        "settled_max_m": double,
        "track_p95_m": p95,
        "progress_failures": list(fails),
        "mode_fraction": {
            "wall_following": 0.5 + 0.1 * seed,
            "reorientation": 0.0,
            "circle": 0.5 - 0.1 * seed,
            "stopped": 0.0,
        },
        "max_abs_omega_radps": 0.1 * (seed + 1),
        "omega_max_radps": 1.0,
        "saturated_fraction": 0.1 * seed,
        "mean_abs_domega_dt_radps2": 1.0 + seed,
    }


def test_the_table_splits_the_collisions_by_who_moved() -> None:
    hit = {**_rec("a", 0, None, collided=True), "collisions_robot_moving": 0, "collisions_robot_stopped": 1}
    own = {**_rec("a", 1, None, collided=True), "collisions_robot_moving": 1, "collisions_robot_stopped": 0}
    (row,) = table.aggregate([hit, own, _rec("a", 2, 0.01)], ["box"], ["paper"], ["a"])
    assert (row.collisions, row.collisions_robot_moving, row.collisions_robot_stopped) == (2, 1, 1)
    assert table.HEADERS[3:5] == ("collided", "collisions moving/stopped")
    assert table.cells(row)[3:5] == ["2/3", "1/1"]


def test_aggregate_takes_the_worst_seed_and_the_means() -> None:
    recs = [
        _rec("a", 0, 0.010),
        _rec("a", 1, 0.030),
        _rec("a", 2, None, collided=True),
        _rec("b", 0, 0.02, fails=("laps 1.00 < 2.0",)),
    ]
    rows = table.aggregate(recs, ["box"], ["paper"], ["a", "b"])
    a, b = rows
    assert (a.runs, a.collided_runs, a.completed_runs, a.works) == (3, 1, 2, False)
    assert a.settled_p95_m == pytest.approx(0.030) and a.settled_mean_m == pytest.approx(0.010)
    assert a.settled_max_m == pytest.approx(0.060) and a.peak_omega_radps == pytest.approx(0.3)
    assert a.mode_fraction["wall_following"] == pytest.approx(0.6)
    assert a.saturated_fraction == pytest.approx(0.1) and a.domega_dt_radps2 == pytest.approx(2.0)
    assert a.failures == ("seed 2: collided",)
    assert table.cells(a)[3:7] == ["1/3", "1/0", "2/3", "10.0"]  # a record without the split: the robot's
    lines = table.where_it_stops(rows, ["paper"], ["a", "b"])
    assert lines[0] == "- **a** does not complete at the paper's speeds: box (1/3: collided 1)."
    assert lines[1] == "- **b** does not complete at the paper's speeds: box (1/1: laps 1.00 < 2.0)."
    good = table.aggregate([_rec("c", 0, 0.01), _rec("c", 1, 0.01)], ["box"], ["paper"], ["c"])
    assert table.where_it_stops(good, ["paper"], ["c"]) == [
        "- **c**: completes every scenario at every speed run, on every seed."
    ]
