"""contourfollow: stable contour-following control of wheeled mobile robots with a 2D laser scanner."""

from contourfollow.errors import InputError
from contourfollow.types import Command, Mode, Pose2D, Scan, Side, Status

__all__ = ["Command", "InputError", "Mode", "Pose2D", "Scan", "Side", "Status"]
__version__ = "0.1.0"
