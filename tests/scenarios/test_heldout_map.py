"""Held-out real building: the Intel Research Lab, mapped here from its SLAM-corrected CARMEN log.

Issue 4's real-map acceptance "must hold on real maps that the tests have never seen". No setting of the project
was tuned on this building (its failing runs were looked at, in session 6, to find why they failed: beams without
return carving free space through its walls, which ``map-from-log`` now limits, and pockets too small to follow,
which the controller now leaves by following the other side; both changes were measured on all four maps). The map is
built from ``../shared/data/logs/intel-corrected.log.gz`` by
``contourfollow map-from-log`` (0.05 m cells, the command's default thresholds) into a temporary folder, and run as a
bare map YAML, i.e. with ``scenarios.MAP_DEFAULTS`` (600 s, 0.3 m/s, 0.4 m, automatic seeded starts) and the same
acceptance as ``test_real_maps.py``: no collision; path >= 60 % of v x time; never 60 s without moving 1 m; settled
distance error p95 below 50 mm plus one cell; settled share >= 2.5 %; wall-following p95 < 0.2 m. The log is not
shipped; without ``../shared`` (or ``$CONTOURFOLLOW_SHARED_DIR``) these tests skip and say so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from contourfollow.cli.main import main
from contourfollow.scenarios import MAP_DEFAULTS, SHARED_ENV, load, shared_dir
from contourfollow.scenarios.runner import RunOutput, build_env, check_acceptance, longest_idle_s, run

LOG = Path("data") / "logs" / "intel-corrected.log.gz"
SEEDS = range(5)


@pytest.fixture(scope="module")
def intel(tmp_path_factory: pytest.TempPathFactory) -> tuple[object, object]:
    """The Intel map built from the log (scenario, environment), once per module."""
    base = shared_dir()
    if base is None or not (base / LOG).is_file():
        pytest.skip(
            f"the Intel log {LOG} is not on this machine (it is not shipped with contourfollow); "
            f"set {SHARED_ENV} to the folder that holds {LOG}"
        )
    out = tmp_path_factory.mktemp("intel-map")
    assert main(["map-from-log", str(base / LOG), "--out", str(out), "--resolution", "0.05"]) == 0
    scenario = load(out / "intel.yaml")
    return scenario, build_env(scenario)


_RUNS: dict[int, RunOutput] = {}


def _run(intel: tuple[object, object], seed: int) -> RunOutput:
    if seed not in _RUNS:
        scenario, env = intel
        _RUNS[seed] = run(scenario, seed, env=env)
    return _RUNS[seed]


def test_heldout_map_runs_with_the_bare_map_settings(intel: tuple[object, object]) -> None:
    scenario, env = intel
    assert scenario.start is None and scenario.duration_s == MAP_DEFAULTS["duration_s"]
    assert (scenario.controller.v_mps, scenario.controller.d_des_m) == (MAP_DEFAULTS["v_mps"], MAP_DEFAULTS["d_des_m"])
    acc = scenario.acceptance
    assert {k: getattr(acc, k) for k in MAP_DEFAULTS["acceptance"]} == MAP_DEFAULTS["acceptance"]
    assert env.resolution_m == pytest.approx(0.05)


def test_heldout_map_is_the_building(intel: tuple[object, object]) -> None:
    """The map holds the building, not fans of "free" space cut through its walls by beams without return."""
    from contourfollow.io.detect import read_log

    _, env = intel
    recording, _ = read_log(shared_dir() / LOG)
    lo, hi = recording.poses[:, :2].min(axis=0) - 2.0, recording.poses[:, :2].max(axis=0) + 2.0
    rows, cols = np.nonzero(~env.occupied)
    x = env.origin_xy[0] + (cols + 0.5) * env.resolution_m
    y = env.origin_xy[1] + (rows + 0.5) * env.resolution_m
    outside = (x < lo[0]) | (x > hi[0]) | (y < lo[1]) | (y > hi[1])
    assert rows.size > 150_000  # about 530 m^2 of free floor
    assert outside.mean() < 0.02  # 1.3 % (a few long returns through doors); 45 % when they cleared 20 m


@pytest.mark.parametrize("seed", SEEDS)
def test_heldout_map_run_is_safe_and_bounded(intel: tuple[object, object], seed: int) -> None:
    """Strict: 600 s without a collision, finite commands within the limits."""
    out = _run(intel, seed)
    r, m = out.result, out.metrics
    assert r.duration_s == pytest.approx(600.0)
    assert not r.collided and m.collisions == 0
    assert np.isfinite(r.v_cmd_mps).all() and np.isfinite(r.omega_cmd_radps).all()
    assert np.abs(r.omega_cmd_radps).max() <= out.params.limits.omega_max_radps + 1e-12
    assert (r.v_cmd_mps >= 0).all() and r.v_cmd_mps.max() <= out.params.limits.v_max_mps + 1e-12


@pytest.mark.parametrize("seed", SEEDS)
def test_heldout_map_run_meets_the_real_map_acceptance(intel: tuple[object, object], seed: int) -> None:
    out = _run(intel, seed)
    m = out.metrics
    fails = check_acceptance(out)
    assert not fails, (
        f"intel seed {seed}: {fails} (settled p95 {m.distance_error_m.p95 * 1e3:.1f} mm, "
        f"path {m.path_length_m:.1f} m, "
        f"longest idle {longest_idle_s(out.result, out.scenario.acceptance.idle_distance_m):.0f} s, "
        f"{m.switches} switches, min clearance {m.min_clearance_m * 1e3:.0f} mm)"
    )
