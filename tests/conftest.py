"""Shared test setup: make the closed-form geometry helpers in tests/ importable (``from helpers_wall import ...``),
and run NumPy on the same maths as the compiled code.

On a CPU with AVX-512, NumPy runs its own AVX-512 kernels, whose float64 results may differ from the C library's
by an ulp (NumPy 2.4.6: ``arctan2`` on 7 % of random arguments; ``sin`` and ``cos`` agree); the compiled
controller and loop call the C library. The tests that hold them to the reference bit for bit, or over a long
closed-loop run within 1e-6 (where one ulp grows like any other perturbation), therefore run NumPy without those
kernels. Nothing changes on CPUs without AVX-512, and outside the tests NumPy keeps them: there the reference and
the compiled controller agree to about 1e-16 a step, not bit for bit. The list names the features of NumPy 1.x and
2.x; a name this NumPy does not dispatch is skipped with an ImportWarning (ignored by default).
"""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

_AVX512 = "AVX512F AVX512CD AVX512_KNL AVX512_KNM AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR X86_V4"
if "numpy" in sys.modules:
    warnings.warn(
        "numpy was imported before tests/conftest.py: on an AVX-512 CPU the bit-for-bit comparisons of "
        "the compiled code with the reference may fail",
        RuntimeWarning,
        stacklevel=1,
    )
os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", _AVX512)

_TESTS = str(Path(__file__).resolve().parent)
if _TESTS not in sys.path:
    sys.path.insert(0, _TESTS)
