"""Writing files so that an interrupted run never leaves a half-written one."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def atomic_path(final: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``final`` (same suffix); on success it replaces ``final`` atomically.

    An exception (or Ctrl-C) while writing removes the temporary file and leaves any old ``final`` untouched.

    Examples
    --------
    >>> with atomic_path(Path("out/metrics.json")) as tmp:  # doctest: +SKIP
    ...     tmp.write_text("{}")
    """
    final = Path(final)
    tmp = final.with_name(f".{final.stem}.tmp-{os.getpid()}{final.suffix}")
    try:
        yield tmp
        os.replace(tmp, final)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
