"""ROS 2: the rclpy node."""
