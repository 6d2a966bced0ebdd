"""Data in and out: CARMEN logs, ROS messages and bags, all converted once into :class:`Recording` and our types.

``rosbags`` (the ``contourfollow[ros]`` extra) is imported only inside the functions that need it, so importing
this package needs numpy alone. Conversions between ROS messages and our types live in :mod:`.rosmsg`.
"""

from contourfollow.io.carmen import carmen_beam_angles, read_carmen
from contourfollow.io.recording import Recording, poses_at
from contourfollow.io.rosbag import BagStep, BagTopics, read_bag, write_bag

__all__ = [
    "BagStep",
    "BagTopics",
    "Recording",
    "carmen_beam_angles",
    "poses_at",
    "read_bag",
    "read_carmen",
    "write_bag",
]
