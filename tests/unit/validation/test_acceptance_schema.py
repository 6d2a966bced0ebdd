"""The acceptance section of a scenario: the whole-run criteria's defaults, overrides, bad values, and verdicts."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from contourfollow.errors import InputError
from contourfollow.scenarios import MAP_DEFAULTS, Acceptance, builtin_names, load
from contourfollow.scenarios.runner import acceptance_failures, check_acceptance, failure_kinds, run


def _scenario(tmp_path: Path, acceptance: str) -> Path:
    f = tmp_path / "s.yaml"
    f.write_text(
        "world: {obstacles: [{type: segment, points: [[-2.0, 0.0], [40.0, 0.0]]}]}\n"
        "start: [0.0, 0.5, 0.0]\n"
        "controller: {d_des_m: 0.5, v_mps: 0.2, side: right}\n"
        f"acceptance: {acceptance}\n"
    )
    return f


def test_every_scenario_gets_the_whole_run_criteria_and_the_maps_their_own_share() -> None:
    assert (Acceptance().min_settled_fraction, Acceptance().all_p95_max_m) == (0.3, 0.2)
    assert MAP_DEFAULTS["acceptance"]["min_settled_fraction"] == 0.025
    kinds = {"world": 0, "map": 0}
    for name in builtin_names():
        sc = load(name)
        share = 0.025 if sc.map_path is not None else 0.3  # a building map as a bare map YAML would run it
        assert (sc.acceptance.min_settled_fraction, sc.acceptance.all_p95_max_m) == (share, 0.2), name
        kinds["map" if sc.map_path is not None else "world"] += 1
    assert kinds == {"world": 10, "map": 3}  # the paper's eight, the closed room of `navigate`, the corridor centre


def test_a_scenario_may_override_the_whole_run_criteria(tmp_path: Path) -> None:
    acc = load(_scenario(tmp_path, "{min_settled_fraction: 0.5, all_p95_max_m: null}")).acceptance
    assert (acc.min_settled_fraction, acc.all_p95_max_m) == (0.5, None)
    acc = load(_scenario(tmp_path, "{min_settled_fraction: 0, all_p95_max_m: 1}")).acceptance
    assert (acc.min_settled_fraction, acc.all_p95_max_m) == (0, 1)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{min_settled_fraction: 1.5}", "min_settled_fraction of acceptance must be a number in [0, 1]; got 1.5"),
        ("{min_settled_fraction: -0.1}", "min_settled_fraction of acceptance must be a number in [0, 1]; got -0.1"),
        ("{min_settled_fraction: lots}", "min_settled_fraction of acceptance must be a number in [0, 1]; got 'lots'"),
        ("{min_settled_fraction: true}", "min_settled_fraction of acceptance must be a number in [0, 1]; got True"),
        ("{min_settled_fraction: null}", "min_settled_fraction of acceptance must be a number in [0, 1]; got None"),
        ("{all_p95_max_m: -0.2}", "all_p95_max_m of acceptance must be a number >= 0 or null; got -0.2"),
        ("{all_p95_max_m: .nan}", "all_p95_max_m of acceptance must be a number >= 0 or null; got nan"),
        ("{collisions_max: -1}", "collisions_max of acceptance must be an integer >= 0; got -1"),
        ("{collisions_max: 0.5}", "collisions_max of acceptance must be an integer >= 0; got 0.5"),
        ("{min_setled_fraction: 0.2}", "did you mean 'min_settled_fraction'?"),
    ],
)
def test_a_bad_acceptance_value_is_a_one_line_error_naming_file_and_field(
    tmp_path: Path, text: str, message: str
) -> None:
    f = _scenario(tmp_path, text)
    with pytest.raises(InputError) as err:
        load(f)
    line = str(err.value)
    assert "\n" not in line and str(f) in line and message in line


@pytest.fixture(scope="module")
def straight_wall_run():  # type: ignore[no-untyped-def]
    # the first 60 s: the approach from 0.3 m off (about 7 s) is an eighth of the steps; the scenario's goal
    # 28 m along the wall is out of reach in that time and not what these tests judge
    out = run(load("straight-wall"), 0, duration_s=60.0)
    acc = dataclasses.replace(out.scenario.acceptance, reach=None)
    return dataclasses.replace(out, scenario=dataclasses.replace(out.scenario, acceptance=acc))


def test_the_settled_share_is_judged_against_its_threshold(straight_wall_run) -> None:  # type: ignore[no-untyped-def]
    out = straight_wall_run
    share = out.metrics.settled_fraction
    assert 0.85 < share < 0.95 and check_acceptance(out) == []  # the start is 0.3 m off: ~12 % are the approach
    strict = dataclasses.replace(out.scenario.acceptance, min_settled_fraction=0.97)
    fails = acceptance_failures(dataclasses.replace(out, scenario=dataclasses.replace(out.scenario, acceptance=strict)))
    n = round(share * 600)
    assert fails == [
        (
            "min_settled_fraction",
            f"settled share {share:.4f} < 0.97 ({n} of 600 steps settled wall following; "
            f"{out.metrics.switches} mode switches)",
        )
    ]
    assert failure_kinds([fails[0][1]]) == ["accuracy"]


def test_the_wall_following_p95_with_transients_is_judged_against_its_bound(straight_wall_run) -> None:  # type: ignore[no-untyped-def]
    out = straight_wall_run
    p95 = out.metrics.distance_error_all_m.p95
    assert 0.05 < p95 < 0.2 and p95 > 3 * out.metrics.distance_error_m.p95  # the approach from 0.3 m off counts

    def judged(bound: float | None) -> list[str]:
        acc = dataclasses.replace(out.scenario.acceptance, all_p95_max_m=bound)
        return check_acceptance(dataclasses.replace(out, scenario=dataclasses.replace(out.scenario, acceptance=acc)))

    assert judged(0.05) == [f"wall-following distance error p95 (transients included) {p95:.4f} m > 0.0500 m"]
    assert failure_kinds(judged(0.05)) == ["accuracy"]
    assert judged(None) == [] and judged(round(p95 + 0.001, 3)) == []
