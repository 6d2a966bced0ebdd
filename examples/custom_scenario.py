"""Run a custom scenario YAML (examples/pillar.yaml) from Python and read its metrics and acceptance.

Run: python examples/custom_scenario.py [DURATION_S]
The same run from the command line: contourfollow run examples/pillar.yaml --seed 0
"""

from __future__ import annotations

import sys
from pathlib import Path

from contourfollow.scenarios import load, runner

duration_s = float(sys.argv[1]) if len(sys.argv) > 1 else None  # None: the scenario's own 60 s
scenario = load(Path(__file__).with_name("pillar.yaml"))
out = runner.run(scenario, seed=0, duration_s=duration_s)
m = out.metrics
failures = runner.judged_failures(out, duration_s)
print(f"scenario: {m.scenario}")
print(f"duration_s: {m.duration_s:.1f}")
print(f"collided: {m.collided}")
print(f"laps: {m.laps:.2f}")
print(f"settled_p95_mm: {1000 * m.distance_error_m.p95:.1f}")
print(f"min_clearance_m: {m.min_clearance_m:.3f}")
print(f"acceptance_passed: {not failures}")
for failure in failures:
    print(f"  failed: {failure}")
