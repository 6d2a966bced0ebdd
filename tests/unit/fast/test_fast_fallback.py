"""Without numba the package still imports, FastContourFollower is the reference controller, and a scenario runs."""

from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import sys
sys.modules["numba"] = None  # `import numba` raises ImportError
import numpy as np
from contourfollow.controller.compiled import FastContourFollower, has_numba
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import preset
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import run
assert not has_numba()
f = FastContourFollower(preset("default"))
assert type(f) is ContourFollower, type(f)
out = run(load("straight-wall"), 0, duration_s=3.0)
assert out.result.n_steps == 30 and np.isfinite(out.result.omega_cmd_radps).all()
print("ok")
"""


def test_without_numba_fast_controller_is_the_reference_and_runs() -> None:
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "ok"
