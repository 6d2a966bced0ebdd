"""The test session's NumPy computes float64 sin, cos and arctan2 exactly as the C library does.

The compiled controller and loop (numba) call the C library; the reference controller and the numpy helpers call
NumPy. Bit-for-bit comparisons of the two (tests/unit/fast/test_fast_simulator.py, tests/helpers_fast.py) hold only
when both compute the same numbers; on CPUs with AVX-512, NumPy's own kernels differ by an ulp or a few, and
tests/conftest.py turns them off. This test fails if that did not take effect.
"""

from __future__ import annotations

import math

import numpy as np


def _angles(n: int = 20_000) -> np.ndarray:
    rng = np.random.default_rng(7)
    return np.concatenate([rng.uniform(-4 * math.pi, 4 * math.pi, n), rng.uniform(-1e-3, 1e-3, n // 10)])


def test_sin_and_cos_equal_the_c_library() -> None:
    x = _angles()
    assert np.array_equal(np.sin(x), [math.sin(v) for v in x])
    assert np.array_equal(np.cos(x), [math.cos(v) for v in x])


def test_arctan2_equals_the_c_library() -> None:
    rng = np.random.default_rng(8)
    y, x = rng.normal(0.0, 3.0, (2, 20_000))
    assert np.array_equal(np.arctan2(y, x), [math.atan2(a, b) for a, b in zip(y, x, strict=True)])
