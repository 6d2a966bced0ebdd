"""The results store of a sweep: one SQLite row per finished run, committed as it arrives.

The run's key is the primary key, so a run is recorded at most once (``INSERT OR IGNORE``); a campaign killed at
any point keeps every row committed before, and ``--resume`` runs only the keys that are missing. Columns are the
run key fields plus the flattened ``metrics.json`` keys (``distance_error_m.p95`` -> ``distance_error_m__p95``),
added as they first appear; the whole metrics document is kept too (``metrics_json``).
"""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from contourfollow.errors import InputError

_BASE = (
    "key TEXT PRIMARY KEY",
    "scenario TEXT",
    "variant TEXT",
    "fault TEXT",
    "fault_level REAL",
    "is_default INTEGER",
    "faults TEXT",
    "seed INTEGER",
    "duration_s REAL",
    "broke INTEGER",
    "broke_by TEXT",
    "fails TEXT",
    "wall_s REAL",
    "metrics_json TEXT",
    "collided_with TEXT",
)


def flatten(doc: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a__b": 1}``; lists and other values as JSON text; bools as 0/1."""
    out: dict[str, Any] = {}
    for k, v in doc.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, f"{name}__"))
        elif isinstance(v, bool):
            out[name] = int(v)
        elif v is None or isinstance(v, (int, float, str)):
            out[name] = None if isinstance(v, float) and not math.isfinite(v) else v
        else:
            out[name] = json.dumps(v)
    return out


class Store:
    """A SQLite file of run rows (see the module docstring). Use as a context manager."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(str(self.path), timeout=30.0, isolation_level=None)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            self.db.execute(f"CREATE TABLE IF NOT EXISTS runs ({', '.join(_BASE)})")
        except (sqlite3.DatabaseError, OSError) as exc:
            raise InputError(f"cannot open the results store {self.path}: {exc}") from None
        self._columns = self._read_columns()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self.db.close()

    def _read_columns(self) -> set[str]:
        return {row[1] for row in self.db.execute("PRAGMA table_info(runs)")}

    def done_keys(self) -> set[str]:
        """Keys of the runs recorded so far."""
        return {row[0] for row in self.db.execute("SELECT key FROM runs")}

    def count(self) -> int:
        return int(self.db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])

    def add(self, row: Mapping[str, Any]) -> bool:
        """Record one run (one transaction); False when its key was already there."""
        cols = list(row)
        for c in cols:
            if c not in self._columns:
                if not c.replace("_", "").isalnum():
                    raise InputError(f"bad column name {c!r} for the results store")
                kind = "REAL" if isinstance(row[c], float) else "INTEGER" if isinstance(row[c], int) else "TEXT"
                self.db.execute(f'ALTER TABLE runs ADD COLUMN "{c}" {kind}')
                self._columns.add(c)
        names = ", ".join(f'"{c}"' for c in cols)
        marks = ", ".join("?" for _ in cols)
        cur = self.db.execute(f"INSERT OR IGNORE INTO runs ({names}) VALUES ({marks})", [row[c] for c in cols])
        return cur.rowcount == 1

    def rows(self, keys: Iterable[str] | None = None) -> list[dict[str, Any]]:
        """All rows (or those with the given keys) as dicts."""
        cur = self.db.execute("SELECT * FROM runs ORDER BY rowid")
        names = [d[0] for d in cur.description]
        out = [dict(zip(names, r, strict=True)) for r in cur.fetchall()]
        if keys is None:
            return out
        wanted = set(keys)
        return [r for r in out if r["key"] in wanted]
