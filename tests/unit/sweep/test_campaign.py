"""Campaign files (validation with did-you-mean, expansion into unique run keys) and the SQLite store."""

from __future__ import annotations

import pytest

from contourfollow.errors import InputError
from contourfollow.evaluation.sweep import campaign
from contourfollow.evaluation.sweep.store import Store, flatten

BASE = {
    "scenarios": ["straight-wall", "box"],
    "seeds": 3,
    "duration_s": 5,
    "faults": {
        "dropout": {"default": 0.1, "ladder": [0.2, 0.3]},
        "frozen": {"default": 1.0, "fields": {"restamp": True}},
    },
    "variants": {"default": {}, "fast": {"speed_mps": 0.25}},
}


def test_expansion_counts_and_unique_keys() -> None:
    c = campaign.parse(BASE, "c.yaml")
    specs = campaign.expand(c)
    # 2 scenarios x 2 variants x (baseline + 3 dropout levels + 1 frozen) x 3 seeds
    assert len(specs) == 2 * 2 * 5 * 3
    assert len({s.key for s in specs}) == len(specs)
    defaults = {(s.setting.fault, s.setting.level) for s in specs if s.setting.is_default}
    assert defaults == {("", 0.0), ("dropout", 0.1), ("frozen", 1.0)}
    frozen = next(s for s in specs if s.setting.fault == "frozen")
    assert frozen.setting.faults.faults[0].restamp is True
    assert next(s for s in specs if s.variant == "fast").overrides == {"speed_mps": 0.25}
    stiff = campaign.parse({**BASE, "variants": {"stiff": {"params": {"turn": {"k_theta_per_rad": 6.0}}}}}, "c.yaml")
    assert campaign.expand(stiff)[0].overrides == {"params": {"turn": {"k_theta_per_rad": 6.0}}}
    small = campaign.expand(c, seeds=1, max_duration_s=2.0)
    assert len(small) == 2 * 2 * 5 and {s.duration_s for s in small} == {2.0}
    assert not {s.key for s in small} & {s.key for s in specs}  # shortened runs have their own keys
    fewer = campaign.expand(c, ladder_seeds=1)  # the ladder (dropout 0.2, 0.3) on seed 0 only
    assert len(fewer) == 2 * 2 * (3 * 3 + 2 * 1)
    assert {s.seed for s in fewer if not s.setting.is_default} == {0}
    assert {s.key for s in fewer} <= {s.key for s in specs}  # the same runs: a later full campaign resumes them


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"seed": 3}, "unknown key 'seed' in c.yaml (did you mean 'seeds'?)"),
        ({"faults": {"dropuot": 0.1}}, "unknown fault 'dropuot' in c.yaml: faults (did you mean 'dropout'?)"),
        (
            {"faults": {"dropout": {"defualt": 0.1}}},
            "unknown key 'defualt' in c.yaml: faults.dropout (did you mean 'default'?)",
        ),
        (
            {"faults": {"dropout": {"default": 2.0}}},
            "prob of Dropout (fault 'dropout') must be a number in [0, 1]; got 2.0",
        ),
        ({"faults": {"dropout": {"default": 0.1, "ladder": [0.1]}}}, "lists level 0.1 twice"),
        ({"faults": {"dropout": {"default": 0.1, "fields": {"prob": 0.2}}}}, "must not set the level 'prob'"),
        ({"faults": {"frozen": {"default": 1.0, "fields": {"restamp": "yes"}}}}, "restamp of FrozenScanner"),
        ({"variants": {"a": {"speed": 0.3}}}, "unknown key 'speed' in c.yaml: variants.a (did you mean 'speed_mps'?)"),
        (
            {"variants": {"a": {"params": {"trun": {}}}}},
            "unknown key 'trun' in c.yaml: variants.a.params (did you mean 'turn'?)",
        ),
        ({"variants": {"a": {"params": {"turn": {"k_theta_per_rad": -1.0}}}}}, "k_theta_per_rad of TurnLawParams"),
        ({"scenarios": ["straight-wal"]}, "unknown scenario 'straight-wal' (did you mean 'straight-wall'?)"),
        ({"seeds": 0}, "seeds in c.yaml must be >= 1"),
        ({"seeds": [1, -2]}, "seeds in c.yaml must be a count >= 1 or a list of ints >= 0"),
        ({"baseline": False, "faults": None}, "c.yaml runs nothing"),
        ({"duration_s": -1}, "duration_s in c.yaml must be a finite number >= 0.1; got -1"),
    ],
)
def test_bad_campaigns_raise_input_error(change: dict, message: str) -> None:
    with pytest.raises(InputError) as err:
        campaign.parse({**BASE, **change}, "c.yaml")
    assert message in str(err.value)


def test_campaign_file_errors(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError, match="campaign file not found"):
        campaign.load(tmp_path / "none.yaml")
    p = tmp_path / "bad.yaml"
    p.write_text("scenarios: [box\n")
    with pytest.raises(InputError, match="malformed YAML in .*bad.yaml at line"):
        campaign.load(p)


def test_shipped_robustness_campaign_covers_every_fault_and_paper_scenario() -> None:
    from pathlib import Path

    from contourfollow.scenarios import builtin_names, load
    from contourfollow.sim.faults import FAULTS

    c = campaign.load(Path(__file__).resolve().parents[3] / "campaigns" / "robustness.yaml")
    # the paper's experiments: the built-in worlds whose description names the paper's figure
    paper = [n for n in builtin_names() if load(n).map_path is None and load(n).description.startswith("Fig.")]
    assert sorted(c.scenarios) == paper and len(paper) == 8 and len(c.seeds) == 20
    assert {s.fault for s in c.settings if s.fault} == set(FAULTS)
    dflt = {s.fault: s.level for s in c.settings if s.is_default and s.fault}
    assert {k: dflt[k] for k in ("noise", "dropout", "spikes", "latency", "odom_scale")} == {
        "noise": 0.01,
        "dropout": 0.1,
        "spikes": 0.05,
        "latency": 0.1,
        "odom_scale": 0.05,
    }
    assert all(sum(1 for s in c.settings if s.fault == f) >= 3 for f in FAULTS)  # a ladder for each


def test_shipped_maps_campaign_runs_the_shipped_maps_without_faults() -> None:
    from pathlib import Path

    from contourfollow.scenarios import load

    c = campaign.load(Path(__file__).resolve().parents[3] / "campaigns" / "maps.yaml")
    specs = campaign.expand(c)
    assert len(specs) == 2 * 20 and {s.setting.fault for s in specs} == {""}
    assert all(load(s).map_path is not None and load(s).duration_s == 600 for s in c.scenarios)


def test_store_records_each_key_once_and_flattens_metrics(tmp_path) -> None:  # type: ignore[no-untyped-def]
    assert flatten({"a": {"b": 1.5, "c": None}, "ok": True, "l": [1]}) == {
        "a__b": 1.5,
        "a__c": None,
        "ok": 1,
        "l": "[1]",
    }
    path = tmp_path / "r.sqlite"
    with Store(path) as s:
        assert s.add({"key": "k1", "seed": 1, "x__p95": 0.5})
        assert not s.add({"key": "k1", "seed": 1, "x__p95": 0.7})
        assert s.add({"key": "k2", "seed": 2, "new_col": "t"})
    with Store(path) as s:  # reopened: everything committed
        assert s.done_keys() == {"k1", "k2"} and s.count() == 2
        rows = {r["key"]: r for r in s.rows()}
        assert rows["k1"]["x__p95"] == 0.5 and rows["k2"]["new_col"] == "t" and rows["k1"]["new_col"] is None
    (tmp_path / "bad.sqlite").write_text("not a database")
    with pytest.raises(InputError, match="cannot open the results store"):
        Store(tmp_path / "bad.sqlite")


def test_break_levels_count_only_runs_the_fault_broke() -> None:
    from contourfollow.evaluation.sweep.report import break_levels, fault_broke, group

    def row(fault: str, level: float, seed: int, broke: bool, scen: str = "s") -> dict:
        return {
            "key": f"{scen}{fault}{level}{seed}",
            "scenario": scen,
            "variant": "default",
            "fault": fault,
            "fault_level": level,
            "seed": seed,
            "broke": int(broke),
            "collided": 0,
            "broke_by": "accuracy" if broke else "",
            "distance_error_m__p95": 0.01 * (1 + seed),
        }

    rows = [
        row("", 0.0, 0, True),
        row("", 0.0, 1, False),  # seed 0 breaks with no fault at all
        row("dropout", 0.1, 0, True),
        row("dropout", 0.1, 1, False),
        row("dropout", 0.3, 0, True),
        row("dropout", 0.3, 1, True),
        row("latency", 0.1, 0, True),
        row("latency", 0.1, 1, False),
    ]
    assert {r["key"] for r in fault_broke(rows)} == {"sdropout0.31"}
    assert break_levels(rows) == {"dropout": {"s": (0.3, 0.3)}, "latency": {"s": (None, 0.1)}}
    g = group([r for r in rows if r["fault"] == "dropout"])
    assert (g.runs, g.broke, g.accuracy_fail, g.p95_median_mm) == (4, 3, 3, 15.0)


def test_report_of_a_campaign_without_faults_lists_the_broken_runs_and_no_fault_tables() -> None:
    from contourfollow.evaluation.sweep.report import markdown

    rows = [
        {
            "key": f"m{seed}",
            "scenario": "mymap",
            "variant": "default",
            "fault": "",
            "fault_level": 0.0,
            "is_default": 1,
            "seed": seed,
            "broke": int(seed == 2),
            "collided": 0,
            "duration_s": 600.0,
            "broke_by": "progress" if seed == 2 else "",
            "distance_error_m__p95": 0.03,
        }
        for seed in range(4)
    ]
    text = markdown(rows, title="t", command="c", notes=[], plots=[])
    assert "| mymap | 600 | 1/4 | 2: progress |" in text
    assert "## Ladders" not in text and "default fault levels" not in text
    with_fault = rows + [{**rows[0], "key": "f0", "fault": "dropout", "fault_level": 0.1}]
    assert "## Ladders" in markdown(with_fault, title="t", command="c", notes=[], plots=[])


def test_a_run_that_never_settles_fails_on_accuracy_with_a_message_that_says_so() -> None:
    from contourfollow.scenarios import load
    from contourfollow.scenarios.runner import check_acceptance, failure_kinds, judged_failures, run

    out = run(load("straight-wall"), 0, duration_s=2.0)  # shorter than the settling time: no settled sample
    assert out.metrics.distance_error_m.n == 0
    fails = check_acceptance(out)
    assert fails[0] == (
        "settled distance error p95 undefined: no settled sample (the robot never settled on a wall; limit 0.0200 m)"
    )
    assert fails[1] == "settled share 0.0000 < 0.3 (0 of 20 steps settled wall following; 0 mode switches)"
    assert fails[2].startswith("wall-following distance error p95 (transients included) 0.29")
    assert failure_kinds(fails) == ["accuracy", "progress"]  # progress: 2 s does not reach the end of the wall
    assert failure_kinds(fails[1:3]) == ["accuracy"]
    assert judged_failures(out, 2.0) == fails[:1]  # asked for 2 s: progress and the whole-run criteria are not judged
    assert judged_failures(out, None) == fails


def test_the_idle_failure_prints_its_numbers_alike_from_an_integer_or_a_float() -> None:
    import dataclasses

    from contourfollow.scenarios import load
    from contourfollow.scenarios.runner import check_acceptance, run

    sc = load("straight-wall")
    for idle_s, dist_m in ((1, 5), (1.0, 5.0)):  # as YAML gives them: 1 or 1.0
        acc = dataclasses.replace(sc.acceptance, max_idle_s=idle_s, idle_distance_m=dist_m)
        out = run(dataclasses.replace(sc, acceptance=acc), 0, duration_s=10.0)  # 10 s at 0.15 m/s: 1.5 m
        assert [f for f in check_acceptance(out) if "without moving" in f] == ["10 s without moving 5 m (limit 1 s)"]


def test_the_report_and_the_summary_split_the_collisions_by_who_moved() -> None:
    from contourfollow.evaluation.sweep.report import group, markdown, summary_table

    def row(seed: int, moving: int | None, stopped: int | None) -> dict:
        r = {
            "key": f"k{seed}",
            "scenario": "s",
            "variant": "default",
            "fault": "moving_obstacle",
            "fault_level": 0.2,
            "is_default": 1,
            "faults": "moving_obstacle=0.2",
            "seed": seed,
            "broke": int(bool(moving)),
            "collided": int(bool(moving or stopped)),
            "collisions": (moving or 0) + (stopped or 0),
            "duration_s": 100.0,
            "broke_by": "collision" if moving else "",
            "distance_error_m__p95": 0.02,
            "collided_with": "moving obstacle" if moving or stopped else "",
        }
        if moving is not None:  # a row recorded before the split has neither key
            r.update(collisions_robot_moving=moving, collisions_robot_stopped=stopped)
        return r

    rows = [row(0, 0, 1), row(1, 1, 0), row(2, 0, 0), {**row(3, None, None), "collisions": 2, "collided": 1}]
    g = group(rows)
    assert (g.runs, g.collided, g.collisions_robot_moving, g.collisions_robot_stopped) == (4, 3, 3, 1)
    header, lines = summary_table(rows)
    assert header[4:6] == ["collisions", "moving/stopped"] and lines[0][4:6] == ["75 %", "3/1"]
    text = markdown(rows, title="t", command="c", notes=[], plots=[])
    assert "contacts: 3 with the robot moving, 1 with the robot stopped." in text
    assert "| moving_obstacle | 0.2 | 4 | 3 | 3/1 | 1 | 0 | 0 | 20 | 20 |" in text  # broke: seed 1 only
