"""Timing helpers of the benchmark: medians of repeated runs, numba thread control, machine description."""

from __future__ import annotations

import contextlib
import datetime as dt
import math
import os
import platform
import statistics
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from importlib import metadata
from typing import Any


@dataclass(frozen=True)
class Rate:
    """Items per second of a timed call: the median over repeats, and the spread."""

    median: float
    low: float
    high: float
    repeats: int
    items: int  # items handled by one repeat

    def as_dict(self) -> dict[str, float | int]:
        return {
            "median": self.median,
            "min": self.low,
            "max": self.high,
            "repeats": self.repeats,
            "items_per_repeat": self.items,
        }


def measure(fn: Callable[[], object], items_per_call: int, *, repeats: int, min_time_s: float) -> Rate:
    """Rate (items/s) of ``fn``: one warm-up call, then ``repeats`` timed repeats of at least ``min_time_s`` each.

    A repeat calls ``fn`` as many times as needed to last ``min_time_s`` (judged from the warm-up), so short calls
    are not dominated by timer resolution.
    """
    t0 = time.perf_counter()
    fn()
    first = max(time.perf_counter() - t0, 1e-7)
    calls = max(1, math.ceil(min_time_s / first))
    rates = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        rates.append(items_per_call * calls / (time.perf_counter() - t0))
    return Rate(statistics.median(rates), min(rates), max(rates), len(rates), items_per_call * calls)


def numba_threads_available() -> int:
    """Threads numba may use (1 without numba)."""
    try:
        import numba
    except ImportError:
        return 1
    return int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]  # set from the environment


@contextlib.contextmanager
def numba_threads(n: int) -> Iterator[int]:
    """Run the block with ``n`` numba threads (clipped to what is available); yields the number used."""
    try:
        import numba
    except ImportError:
        yield 1
        return
    old = numba.get_num_threads()
    use = max(1, min(int(n), int(numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    numba.set_num_threads(use)
    try:
        yield use
    finally:
        numba.set_num_threads(old)


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def machine_info() -> dict[str, Any]:
    """What the numbers were measured on: CPU, cores, load, Python and library versions, numba threads."""
    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    load = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    return {
        "date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "platform": platform.platform(),
        "cpu": cpu,
        "cpu_count": os.cpu_count(),
        "load_average_1_5_15": load,
        "python": platform.python_version(),
        "versions": {name: _version(name) for name in ("contourfollow", "numpy", "numba", "shapely", "ir-sim")},
        "numba_threads_available": numba_threads_available(),
    }
