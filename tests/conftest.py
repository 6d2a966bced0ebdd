"""Shared test setup: make the closed-form geometry helpers in tests/ importable (``from helpers_wall import ...``)."""

from __future__ import annotations

import sys
from pathlib import Path

_TESTS = str(Path(__file__).resolve().parent)
if _TESTS not in sys.path:
    sys.path.insert(0, _TESTS)
