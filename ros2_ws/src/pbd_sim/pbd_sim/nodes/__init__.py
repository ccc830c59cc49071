"""ROS 2 nodes of the simulation package: thin rclpy adapters over the plain-Python library."""
