"""
Incremental feature set refinement for programming by demonstration.

The learning core is plain Python (numpy, scipy): nothing here imports rclpy except
the modules under ``pbd_learner.nodes``, which are thin ROS 2 adapters.
"""
