"""numba's ``njit`` and ``prange``, or, without numba, stand-ins that leave the functions plain Python.

The simulator's kernels are written once, for numba; without it (no ``sim`` extra) the same functions run
interpreted: the same loop, only slower.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

try:
    from numba import njit, prange

    from numba.typed import List as typed_list

    HAVE_NUMBA = True
except ImportError:
    HAVE_NUMBA = False
    prange = range
    typed_list = list

    def njit(*args: Any, **_options: Any) -> Any:  # type: ignore[no-redef]
        """The function itself (``@njit`` or ``@njit(...)``)."""
        if args and callable(args[0]):
            return args[0]

        def keep(f: Callable[..., Any]) -> Callable[..., Any]:
            return f

        return keep

__all__ = ["HAVE_NUMBA", "njit", "prange", "typed_list"]
