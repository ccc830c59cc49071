"""
pbd_tools: the ``pbd`` command line and the ROS 2 graph tools of the teaching graph.

Stand-ins for the parts of a full ROS 2 install that the PyPI wheels lack (ros2cli,
launch, rosbag2, rosidl_runtime_py), written against the public rclpy API so that they
work unchanged on a full Jazzy install, and the pieces every node of the graph shares.
One concept per module:

- :mod:`.cli`                 the ``pbd`` core: the ``pbd.commands`` extension point, tab
                              completion
- :mod:`.api`                 helpers the commands share
- :mod:`.commands`            the graph commands (nodes, topics, echo, param, record,
                              play, bag-info, launch, sessions)
- :mod:`.graph`               the names, types and QoS intent of the graph (no rclpy)
- :mod:`.qos`                 QoS profiles: the graph's own, and one matching any publisher
- :mod:`.health`              a node's status, on /diagnostics and /pbd/status
- :mod:`.discovery`           bounded waits for the DDS graph, node and topic listings
- :mod:`.interfaces`          type strings ("pbd_msgs/msg/Scene") <-> classes
- :mod:`.message_data`        messages <-> plain Python data and ``ros2 topic echo`` YAML
- :mod:`.message_definition`  rosbag2's ``ros2msg`` definition text and RIHS01 hashes
- :mod:`.bag`                 rosbag2 (MCAP) folders as Jazzy writes them, read back
- :mod:`.recorder`            recording topics of the graph into such a folder
- :mod:`.launch_file`         the YAML launch frontend subset, parsed to process specs
- :mod:`.process_group`       running those processes with prefixed output and shutdown
- :mod:`.stop_signal`         turning SIGINT/SIGTERM into a clean stop request
- :mod:`.spin`                the one ``main`` of every node of the graph
- :mod:`.parameters`          one policy for the parameters of every node
- :mod:`.protocol`            bounded blocking steps for nodes that follow a protocol
- :mod:`.session_folders`     teaching sessions: their folders, state files and listing
"""
