"""numba's cache is dropped for all kernel files when any of them changes (numba itself only checks each function's
own file, so a kernel calling a changed kernel in another file would run stale code)."""

from __future__ import annotations

from pathlib import Path

from contourfollow.controller import jitcache


def test_a_changed_source_drops_the_cache_of_every_kernel_file(tmp_path: Path) -> None:
    a, b = tmp_path / "_ka.py", tmp_path / "_kb.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    stamp = cache / "kernels.stamp"

    def cached() -> set[str]:
        return {p.name for p in cache.glob("*.nb[ic]")}

    def fill() -> None:
        for name in ("_ka.f-3.py311.nbi", "_ka.f-3.py311.1.nbc", "_kb.g-9.py311.nbi", "other.h-1.py311.nbi"):
            (cache / name).write_text("")

    fill()
    assert jitcache.refresh_files([a, b], stamp)  # no stamp yet: dropped
    assert cached() == {"other.h-1.py311.nbi"}
    fill()
    assert not jitcache.refresh_files([a, b], stamp)  # unchanged sources: kept
    assert len(cached()) == 4
    a.write_text("x = 3\n")
    assert jitcache.refresh_files([a, b], stamp)  # one file changed: both files' entries dropped
    assert cached() == {"other.h-1.py311.nbi"}


def test_the_kernel_list_names_importable_modules() -> None:
    import importlib.util

    assert all(importlib.util.find_spec(m) is not None for m in jitcache.KERNEL_MODULES)
