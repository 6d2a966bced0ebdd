"""Run a small campaign (examples/small_campaign.yaml) from Python and summarise its runs.

Run: python examples/campaign.py [MAX_DURATION_S]
`contourfollow sweep` does the same with a results store, resume, processes or a Dask cluster, plots and a report.
"""

from __future__ import annotations

import sys
from pathlib import Path

from contourfollow.evaluation.sweep import campaign
from contourfollow.evaluation.sweep.execute import execute

max_duration_s = float(sys.argv[1]) if len(sys.argv) > 1 else None

plan = campaign.load(Path(__file__).with_name("small_campaign.yaml"))
specs = campaign.expand(plan, max_duration_s=max_duration_s)
rows: list[dict] = []
execute(specs, rows.append, workers=1)

print(f"runs: {len(rows)}")
for row in sorted(rows, key=lambda r: (r["variant"], r["fault"], r["seed"])):
    p95_mm = 1000 * row["distance_error_m__p95"]  # the metrics, flattened: a nested key joined by "__"
    fault = row["fault"] or "none"
    print(f"{row['variant']} {fault} seed {row['seed']}: settled p95 {p95_mm:.1f} mm, collided {bool(row['collided'])}")
