"""
pbd_sim: the matching-task domain, a pybullet tabletop world with a Panda arm, and nodes.

Plain-Python modules (no rclpy): ``matching_task`` (Table I, rules, instructors, judging;
numpy only), ``layout`` (table geometry), ``execution`` (the robot's decision rule and
execution), ``perception`` (every block and place from a camera frame's pixels and the
calibration; OpenCV, no pybullet), and the pybullet side: ``bodies``, ``arm``, ``world``,
``camera``, ``demonstration``, ``render``. Importing this package imports neither pybullet
nor rclpy; ROS 2 nodes live under ``pbd_sim.nodes``. See docs/simulator.md.
"""
