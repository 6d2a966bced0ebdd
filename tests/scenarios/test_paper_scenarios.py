"""Every shipped scenario, 10 seeds each, against its own acceptance thresholds (from its YAML)."""

from __future__ import annotations

import numpy as np
import pytest

from contourfollow.scenarios import builtin_names, load
from contourfollow.scenarios.runner import check_acceptance, run

PAPER = [
    "straight-wall",
    "smooth-wall",
    "near-circle",
    "box",
    "office",
    "door-trap",
    "corridor-obstacles",
    "blocked-corridor",
]
SEEDS = range(10)


def test_the_eight_paper_experiments_are_registered() -> None:
    assert set(PAPER) <= set(builtin_names())


@pytest.mark.parametrize("name", PAPER)
def test_scenario_meets_its_acceptance_over_ten_seeds(name: str) -> None:
    scenario = load(name)
    failures, p95 = {}, []
    for seed in SEEDS:
        out = run(scenario, seed)
        r = out.result
        # the same checks for every registered behaviour: finite, bounded commands
        assert np.isfinite(r.v_cmd_mps).all() and np.isfinite(r.omega_cmd_radps).all()
        assert np.abs(r.omega_cmd_radps).max() <= out.params.limits.omega_max_radps + 1e-12
        assert (r.v_cmd_mps >= 0).all() and r.v_cmd_mps.max() <= out.params.limits.v_max_mps + 1e-12
        assert not out.metrics.collided
        p95.append(out.metrics.distance_error_m.p95)
        fails = check_acceptance(out)
        if fails:
            failures[seed] = fails
    assert not failures, failures
    # the paper's first three experiments: settled error p95 below 20 mm (the paper reports below 50 mm)
    if name in ("straight-wall", "smooth-wall", "near-circle"):
        assert max(p95) < 0.020


def test_same_seed_same_run_different_seed_different_noise() -> None:
    scenario = load("box")
    a, b, c = (run(scenario, s, duration_s=20.0).result for s in (3, 3, 4))
    np.testing.assert_array_equal(a.pose_true, b.pose_true)
    assert not np.array_equal(a.pose_true, c.pose_true)
