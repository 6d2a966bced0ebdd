"""Keep numba's on-disk cache of the compiled kernels consistent across files.

numba caches a compiled function under its own source file's stamp only: when a function it calls, defined in
another file, changes, the stale machine code is loaded again. The controller kernels call each other across
the controller's modules and the compiled loop calls them and the casters, so :func:`refresh` hashes all of those
sources and
deletes their cache entries when the hash differs from the one recorded with the cache (a changed kernel file
means one recompilation, about a minute). Where the cache directory is not writable nothing is done (an installed
package does not change).
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

KERNEL_MODULES = (
    "contourfollow.controller.geometry",
    "contourfollow.controller.perception",
    "contourfollow.controller.estimation",
    "contourfollow.controller.supervisor",
    "contourfollow.controller.laws",
    "contourfollow.controller.response",
    "contourfollow.controller.step",
    "contourfollow.controller.state",
    "contourfollow.types",
    "contourfollow.sim._gridjit",
    "contourfollow.sim._numba_kernels",
    "contourfollow.sim._kctrl",
    "contourfollow.sim._kstep",
    "contourfollow.sim._kfaults",
    "contourfollow.sim._kloop",
)
_STAMP = "contourfollow-kernels.stamp"


@functools.lru_cache(maxsize=1)
def refresh() -> None:
    """Delete the kernels' numba cache files if any kernel source changed since they were written (once a process)."""
    package = Path(__file__).resolve().parents[1]  # found without importing them (this runs while they import)
    files = [package / (name.removeprefix("contourfollow.").replace(".", "/") + ".py") for name in KERNEL_MODULES]
    if not all(f.is_file() for f in files):
        return
    refresh_files(files, files[0].parent / "__pycache__" / _STAMP)


def refresh_files(sources: list[Path], stamp: Path) -> bool:
    """Delete the numba cache files (``__pycache__/<stem>.*.nbi|nbc``) of ``sources`` unless ``stamp`` holds the
    hash of their contents; record the hash. True when the cache was dropped."""
    digest = hashlib.sha256(b"".join(f.read_bytes() for f in sources)).hexdigest()
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return False
        for f in sources:
            for cached in (f.parent / "__pycache__").glob(f"{f.stem}.*.nb[ic]"):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        return False
    return True
