"""
Test helper process: publish one message on a topic and keep it available.

    python latched_publisher.py TOPIC TYPE FIELDS_YAML [--volatile] [--period S] [--ros-args ...]

FIELDS_YAML is plain data for set_message_fields. With the default transient_local
durability the message is latched; with --volatile it is republished every --period
seconds instead. Prints "ready /NS/NODE" once the publisher exists, runs until SIGINT/SIGTERM
(rclpy's own handlers shut the context down on either).
"""
import argparse
import sys

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
import yaml

from pbd_tools.interfaces import get_interface_class
from pbd_tools.message_data import set_message_fields
from peer_process import serve


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("topic")
    parser.add_argument("type")
    parser.add_argument("fields")
    parser.add_argument("--volatile", action="store_true")
    parser.add_argument("--period", type=float, default=0.1)
    # Node remappings (--ros-args -r __node:=NAME) are for rclpy, not for argparse.
    args = parser.parse_args(remove_ros_args(sys.argv)[1:])
    rclpy.init()
    node = rclpy.create_node("latched_publisher")
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=(DurabilityPolicy.VOLATILE if args.volatile
                                 else DurabilityPolicy.TRANSIENT_LOCAL))
    cls = get_interface_class(args.type)
    msg = set_message_fields(cls(), yaml.safe_load(args.fields) or {})
    pub = node.create_publisher(cls, args.topic, qos)
    pub.publish(msg)
    if args.volatile:
        node.create_timer(args.period, lambda: pub.publish(msg))
    return serve(node, f"ready {node.get_fully_qualified_name()}")


if __name__ == "__main__":
    sys.exit(main())
