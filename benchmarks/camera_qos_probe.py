"""
How many camera frames arrive over DDS here, best effort against reliable.

A publisher process sends 20 frames of 640x480 rgb8 (921,600 bytes) at 5 Hz, volatile,
keep last 2; this process reads them with the given reliability and prints how many
arrived. What decided the camera stream's QoS (pbd_tools/graph.py, "sensor")::

    python benchmarks/camera_qos_probe.py best_effort best_effort
    python benchmarks/camera_qos_probe.py reliable reliable
    python benchmarks/camera_qos_probe.py best_effort reliable    # reader, then publisher
"""
from __future__ import annotations

import subprocess
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image

FRAMES = 20
POLICY = {"best_effort": ReliabilityPolicy.BEST_EFFORT, "reliable": ReliabilityPolicy.RELIABLE}


def qos(name: str) -> QoSProfile:
    return QoSProfile(depth=2, reliability=POLICY[name], durability=DurabilityPolicy.VOLATILE)


def publish(reliability: str) -> None:
    node = rclpy.create_node("camera_qos_publisher")
    pub = node.create_publisher(Image, "/camera_qos_probe", qos(reliability))
    while pub.get_subscription_count() == 0:
        rclpy.spin_once(node, timeout_sec=0.1)
    time.sleep(1.0)    # the reader's side of discovery
    msg = Image(width=640, height=480, encoding="rgb8", step=1920, data=bytes(921_600))
    for i in range(FRAMES):
        msg.header.stamp.sec = i
        pub.publish(msg)
        time.sleep(0.2)
    time.sleep(2.0)


def read(reliability: str, publisher: str) -> int:
    node = rclpy.create_node("camera_qos_reader")
    got: list[int] = []
    node.create_subscription(Image, "/camera_qos_probe", lambda m: got.append(m.header.stamp.sec),
                             qos(reliability))
    child = subprocess.Popen([sys.executable, __file__, "--publish", publisher])
    end = time.monotonic() + 60
    while child.poll() is None and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    return len(got)


def main(argv) -> int:
    rclpy.init()
    if argv[0] == "--publish":
        publish(argv[1])
        return 0
    reader, publisher = argv[0], argv[1] if len(argv) > 1 else argv[0]
    print(f"reader {reader}, publisher {publisher}: {read(reader, publisher)} of {FRAMES} "
          f"frames arrived")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
