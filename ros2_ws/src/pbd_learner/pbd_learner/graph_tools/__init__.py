"""Reusable ROS 2 graph tools behind the ``pbd`` subcommands.

Stand-ins for the parts of a full ROS 2 install that the PyPI wheels lack (ros2cli,
launch, rosbag2, rosidl_runtime_py), written against the public rclpy API so that they
work unchanged on a full Jazzy install. One concept per module:

- :mod:`.interfaces`     type strings ("pbd_msgs/msg/Scene") <-> classes, package listings
- :mod:`.message_data`   messages <-> plain Python data and ``ros2 topic echo`` YAML
- :mod:`.discovery`      bounded waits for the DDS graph, node and topic listings
- :mod:`.qos`            a subscription QoS that matches the publishers of a topic
- :mod:`.message_definition`  rosbag2's ``ros2msg`` definition text and RIHS01 hashes
- :mod:`.recorder`       writing a rosbag2 (MCAP) folder with ``rosbags``
- :mod:`.launch_file`    the YAML launch frontend subset, parsed to process specs
- :mod:`.process_group`  running those processes with prefixed output and shutdown
- :mod:`.stop_signal`    turning SIGINT/SIGTERM into a clean stop request
"""
