"""Running a sweep's runs: one run -> one row (:func:`run_one`), on local processes or a Dask cluster.

:func:`execute` hands each finished row to a callback in the calling process (the only writer of the store), in
completion order. Local execution uses a :class:`concurrent.futures.ProcessPoolExecutor` whose workers ignore
SIGINT (Ctrl-C reaches only the parent, which stops the workers) and exit by themselves when the parent is
killed; with a scheduler address the runs go to a
``dask.distributed`` cluster (the ``contourfollow[sweep]`` extra).
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from contourfollow.errors import InputError
from contourfollow.evaluation.sweep.campaign import RunSpec
from contourfollow.evaluation.sweep.store import flatten

Row = dict[str, Any]
CONNECT_TIMEOUT_S = 10.0  # to reach a Dask scheduler


def run_one(spec: RunSpec) -> Row:
    """Run one campaign run and return its store row (key fields, flattened metrics, what broke)."""
    from contourfollow.scenarios import load, runner

    t0 = time.perf_counter()
    out = runner.run(
        load(spec.scenario), spec.seed, duration_s=spec.duration_s, faults=spec.setting.faults, **spec.overrides
    )
    fails = runner.check_acceptance(out)
    judged = runner.judged_failures(out, spec.duration_s, fails)
    doc = out.metrics.to_dict()
    doc.pop("faults", None)
    hit = ""
    if out.result.collided:  # the first pose in contact: with the static world, or only with the moving obstacle
        last = out.result.pose_true[-1:, :2]
        hit = "world" if float(out.env.clearance(last)[0]) < out.result.radius_m else "moving obstacle"
    row: Row = {
        "key": spec.key,
        "scenario": out.scenario.name,
        "variant": spec.variant,
        "fault": spec.setting.fault,
        "fault_level": spec.setting.level,
        "is_default": int(spec.setting.is_default),
        "faults": spec.setting.label,
        "seed": spec.seed,
        "duration_s": float(out.result.duration_s),
        "broke": int(bool(judged)),
        "broke_by": ",".join(runner.failure_kinds(judged)),
        "fails": "; ".join(fails),
        "wall_s": time.perf_counter() - t0,
        "metrics_json": json.dumps(doc),
        "collided_with": hit,
    }
    for k, v in flatten(doc).items():
        row.setdefault(k, v)
    return row


def _quiet_worker(parent_pid: int) -> None:
    """Worker set-up: ignore Ctrl-C (the parent handles it) and exit when the parent is gone (killed)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _local(specs: Sequence[RunSpec], workers: int) -> Iterator[Row]:
    pool = cf.ProcessPoolExecutor(max_workers=workers, initializer=_quiet_worker, initargs=(os.getpid(),))
    futures = [pool.submit(run_one, s) for s in specs]
    try:
        for fut in cf.as_completed(futures):
            yield fut.result()
    finally:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:  # runs in flight are abandoned, not waited for
            proc.terminate()
        for proc in procs:
            proc.join(5.0)


def _dask(specs: Sequence[RunSpec], address: str) -> Iterator[Row]:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InputError(
            "--scheduler needs dask.distributed; install the extra: pip install 'contourfollow[sweep]'"
        ) from None
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot connect to the Dask scheduler at {address!r}: {exc}") from None
    futures = client.map(run_one, list(specs), pure=False)
    try:
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.cancel(futures)
        client.close()


def execute(
    specs: Sequence[RunSpec], on_row: Callable[[Row], None], *, workers: int = 1, scheduler: str | None = None
) -> None:
    """Run ``specs`` and call ``on_row`` with each row as it finishes (in this process).

    ``workers`` local processes (1: in this process, no pool), or the Dask cluster at ``scheduler``.
    """
    if not specs:
        return
    if scheduler is not None:
        rows: Iterator[Row] = _dask(specs, scheduler)
    elif workers <= 1:
        rows = (run_one(s) for s in specs)  # a generator, like the others
    else:
        rows = _local(specs, workers)
    # Ctrl-C must end the sweep even when the KeyboardInterrupt lands inside code that swallows it (a numba compile,
    # a retried SQLite call): the handler also sets a flag that is checked after every row.
    interrupted = threading.Event()
    previous = None
    if threading.current_thread() is threading.main_thread():

        def on_sigint(signum: int, frame: object) -> None:
            interrupted.set()
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        for row in rows:
            on_row(row)
            if interrupted.is_set():
                raise KeyboardInterrupt
    finally:
        rows.close()  # type: ignore[attr-defined]
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
