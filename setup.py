"""Only for colcon (ament_python): the metadata is in pyproject.toml; this adds the ROS 2 share files."""

from setuptools import setup

setup(python_requires=">=3.11", data_files=[  # a string: colcon reads these back as literals
    ("share/ament_index/resource_index/packages", ["resource/contourfollow"]),
    ("share/contourfollow", ["package.xml"]),
    ("share/contourfollow/config", ["config/contourfollow.yaml"]),
    ("share/contourfollow/launch", ["launch/follow.launch.py"]),
])
