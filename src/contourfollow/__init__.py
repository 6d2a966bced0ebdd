"""contourfollow: stable contour-following control of wheeled mobile robots with a 2D laser scanner.

The public API::

    from contourfollow import ContourFollower, FollowerParams, preset, Scan, Pose2D, Command, Status, Mode, Side

``ContourFollower`` (and the parameters) load the compiled controller on first use, so that importing the package
for its types alone stays quick.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from contourfollow.errors import InputError
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status

if TYPE_CHECKING:
    from contourfollow.controller.follower import ContourFollower
    from contourfollow.controller.params import FollowerParams, preset

__all__ = [
    "Command",
    "ContourFollower",
    "FollowerParams",
    "InputError",
    "Mode",
    "Pose2D",
    "Scan",
    "Side",
    "Status",
    "preset",
]
__version__ = "0.2.0"

_LAZY = {
    "ContourFollower": "contourfollow.controller.follower",
    "FollowerParams": "contourfollow.controller.params",
    "preset": "contourfollow.controller.params",
}


def __getattr__(name: str) -> Any:
    """The names that import the controller, on first use."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'contourfollow' has no attribute {name!r}")
