"""The real-map scenarios (willow, aces, sri-kwing): 600 s of contour following from 5 automatic starts each.

Acceptance, from each scenario's YAML, which holds the same settings as any bare map YAML
(``scenarios.MAP_DEFAULTS``, nothing tuned to these maps): no collision; path length >= 60 % of v x time; never
60 s without moving 1 m; settled distance error p95 below 50 mm plus one cell of the map; at least 2.5 % of the
steps settled wall following; the p95 over all wall-following samples below 0.2 m.
sri-kwing (GPL-2.0) is not shipped: it is read from ../shared (or $CONTOURFOLLOW_SHARED_DIR) and skipped without it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from contourfollow.cli.main import main
from contourfollow.scenarios import MAP_DEFAULTS, SHARED_ENV, load
from contourfollow.scenarios.runner import build_env, check_acceptance, run, settled_p95_limit_m
from contourfollow.sim.grid import shipped_map

MAPS = ("willow", "aces", "sri-kwing")
SEEDS = range(5)
_ENVS: dict[str, object] = {}


def _scenario_and_env(name: str) -> tuple[object, object]:
    scenario = load(name)
    if scenario.unavailable is not None:
        pytest.skip(f"{name}: {scenario.unavailable}")
    if name not in _ENVS:
        _ENVS[name] = build_env(scenario)
    return scenario, _ENVS[name]


_RUNS: dict[tuple[str, int], object] = {}


def _run(name: str, seed: int):
    if (name, seed) not in _RUNS:
        scenario, env = _scenario_and_env(name)
        _RUNS[(name, seed)] = run(scenario, seed, env=env)
    return _RUNS[(name, seed)]


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", MAPS)
def test_real_map_run_is_safe_and_bounded(name: str, seed: int) -> None:
    """What holds on every seed today: 600 s without a collision, finite commands within the limits."""
    out = _run(name, seed)
    r, m = out.result, out.metrics
    assert r.duration_s == pytest.approx(600.0)
    assert not r.collided and m.collisions == 0
    assert np.isfinite(r.v_cmd_mps).all() and np.isfinite(r.omega_cmd_radps).all()
    assert np.abs(r.omega_cmd_radps).max() <= out.params.limits.omega_max_radps + 1e-12
    assert (r.v_cmd_mps >= 0).all() and r.v_cmd_mps.max() <= out.params.limits.v_max_mps + 1e-12


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", MAPS)
def test_real_map_run_meets_its_acceptance(name: str, seed: int) -> None:
    out = _run(name, seed)
    m = out.metrics
    fails = check_acceptance(out)
    assert not fails, (
        f"{name} seed {seed}: {fails} (settled p95 {m.distance_error_m.p95 * 1e3:.1f} mm, "
        f"path {m.path_length_m:.1f} m, {m.switches} switches)"
    )


@pytest.mark.parametrize("name", MAPS)
def test_real_map_scenarios_use_the_bare_map_settings(name: str) -> None:
    scenario = load(name)
    assert scenario.start is None and scenario.duration_s == MAP_DEFAULTS["duration_s"]
    assert scenario.seeds == 5
    assert (scenario.controller.v_mps, scenario.controller.d_des_m) == (MAP_DEFAULTS["v_mps"], MAP_DEFAULTS["d_des_m"])
    acc = scenario.acceptance
    assert {k: getattr(acc, k) for k in MAP_DEFAULTS["acceptance"]} == MAP_DEFAULTS["acceptance"]
    if name != "sri-kwing":
        bare = load(shipped_map(name))
        assert bare.controller == scenario.controller and bare.acceptance == acc


@pytest.mark.parametrize(("name", "limit_m"), [("willow", 0.15), ("aces", 0.10)])
def test_settled_threshold_is_50_mm_plus_one_cell(name: str, limit_m: float) -> None:
    scenario = load(name)
    out = run(scenario, 0, duration_s=1.0)
    assert settled_p95_limit_m(out) == pytest.approx(limit_m)


def test_sri_kwing_is_not_shipped_and_says_so_when_absent(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    package = Path(load("willow").source).resolve().parents[1]
    assert not [p for p in package.rglob("*") if "kwing" in p.name.lower() and p.suffix != ".yaml"]
    monkeypatch.setenv(SHARED_ENV, str(tmp_path))
    scenario = load("sri-kwing")
    assert scenario.unavailable is not None and SHARED_ENV in scenario.unavailable
    assert main(["list"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("sri-kwing"))
    assert "unavailable" in line and SHARED_ENV in line
    assert main(["run", "sri-kwing", "--out", str(tmp_path / "out"), "--no-plot"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "sri-kwing cannot run" in err and "not shipped" in err
    assert not (tmp_path / "out").exists()


def test_sri_kwing_is_read_from_the_shared_folder_named_by_the_variable(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "data" / "maps" / "sri-kwing"
    folder.mkdir(parents=True)
    (folder / "SRI-AIC-kwing.yaml").write_text(
        (Path(shipped_map("willow")))
        .read_text()
        .replace("willow-2010-02-18-0.10.pgm", str(Path(shipped_map("willow")).parent / "willow-2010-02-18-0.10.pgm"))
    )
    monkeypatch.setenv(SHARED_ENV, str(tmp_path))
    scenario = load("sri-kwing")
    assert scenario.unavailable is None and scenario.map_path == (folder / "SRI-AIC-kwing.yaml").resolve()
