"""The one exception type that public entry points raise for bad input."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: a parameter out of range, a malformed file, an impossible request.

    The message is one line that names the field, the allowed range and the value got; the command line prints it
    and exits with code 2.
    """
