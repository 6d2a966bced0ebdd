"""Reading what users write: YAML files and mappings whose unknown keys are errors with a did-you-mean suggestion.

Every failure is an :class:`~contourfollow.errors.InputError` with a one-line message.

Examples
--------
>>> did_you_mean("durration_s", ["name", "duration_s"])
" (did you mean 'duration_s'?)"
>>> check_keys({"sedes": 3}, ("seeds", "faults"), "campaign.yaml")
Traceback (most recent call last):
    ...
contourfollow.errors.InputError: unknown key 'sedes' in campaign.yaml (did you mean 'seeds'?)
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml

from contourfollow.errors import InputError


def did_you_mean(key: object, known: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the known name closest to ``key``, or '' when none is close."""
    close = difflib.get_close_matches(str(key), list(known), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_keys(data: Iterable[Any], known: Iterable[str], where: str, *, list_known: bool = False) -> None:
    """Raise ``unknown key 'k' in WHERE (did you mean ...?)`` for the first key of ``data`` not in ``known``
    (followed by ``; known: a, b`` with ``list_known``)."""
    known = list(known)
    for key in data:
        if key not in known:
            listed = f"; known: {', '.join(known)}" if list_known else ""
            raise InputError(f"unknown key {key!r} in {where}{did_you_mean(key, known)}{listed}")


def read_yaml(path: Path) -> Any:
    """The YAML document in ``path``; malformed YAML (with its line) or an unreadable file is an InputError."""
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise InputError(f"malformed YAML in {path}{where}: {getattr(exc, 'problem', exc)}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {path}: {exc}") from None
