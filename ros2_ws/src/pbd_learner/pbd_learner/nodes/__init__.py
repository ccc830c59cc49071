"""ROS 2 nodes of the learner package: thin rclpy adapters over the plain-Python library."""
