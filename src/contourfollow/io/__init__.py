"""Data in and out: CARMEN logs, ROS messages and bags, all converted once into :class:`Recording` and our types.

``rosbags`` (the ``contourfollow[ros]`` extra) is imported only inside the functions that need it.
"""

from contourfollow.io.carmen import carmen_beam_angles, read_carmen
from contourfollow.io.recording import Recording, poses_at

__all__ = ["Recording", "carmen_beam_angles", "poses_at", "read_carmen"]
