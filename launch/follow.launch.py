"""``ros2 launch contourfollow follow.launch.py``: contourfollow-ros with the parameter file and the usual overrides.

A thin wrapper: every parameter lives in ``config/contourfollow.yaml``; the arguments override the few that are
set per robot. Arguments: ``params_file``, ``side``, ``d_des_m``, ``v_mps``, ``cmd_vel_stamped``,
``use_sim_time``, ``scan_topic``, ``odom_topic``, ``cmd_vel_topic``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

OVERRIDES = {"side": "auto", "d_des_m": "0.0", "v_mps": "0.0", "cmd_vel_stamped": "false", "use_sim_time": "false",
             "scan_topic": "/scan", "odom_topic": "/odom", "cmd_vel_topic": "/cmd_vel"}


def generate_launch_description() -> LaunchDescription:
    default_file = os.path.join(get_package_share_directory("contourfollow"), "config", "contourfollow.yaml")
    args = [DeclareLaunchArgument("params_file", default_value=default_file, description="parameter file")]
    args += [DeclareLaunchArgument(name, default_value=value) for name, value in OVERRIDES.items()]
    node = Node(package="contourfollow", executable="contourfollow-ros", name="contourfollow", output="screen",
                parameters=[LaunchConfiguration("params_file"),
                            {name: LaunchConfiguration(name) for name in OVERRIDES}])
    return LaunchDescription([*args, node])
