"""
How long a new DDS participant takes to see a node that already runs.

A child process runs the node ``existing_one``; this process then creates ``COUNT`` new
participants one after the other (a fresh rclpy context and node each) and prints, for
each, the seconds until ``existing_one`` is in its node names (at most 10 s). What decided
the test sessions' Fast DDS profile (tests/fastdds-tests.xml), in a domain of its own::

    export ROS_DOMAIN_ID=79 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
    FASTRTPS_DEFAULT_PROFILES_FILE=$PWD/tests/fastdds-tests.xml \
        python benchmarks/discovery_probe.py 10
    FASTRTPS_DEFAULT_PROFILES_FILE=/a/profile/with/the/defaults.xml \
        python benchmarks/discovery_probe.py 10
"""
from __future__ import annotations

import statistics
import subprocess
import sys
import time

import rclpy
from rclpy.context import Context

NAME = "existing_one"
BOUND = 10.0


def serve(seconds: float = 200.0) -> None:
    """Run the node that the probes look for, for at most ``seconds``."""
    rclpy.init()
    node = rclpy.create_node(NAME)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.5)


def probe(i: int) -> float:
    """Return the seconds a new participant took to see the node (``BOUND`` if never)."""
    context = Context()
    rclpy.init(context=context)
    start = time.monotonic()
    node = rclpy.create_node(f"prober{i}", context=context)
    while NAME not in node.get_node_names() and time.monotonic() - start < BOUND:
        time.sleep(0.01)
    seconds = time.monotonic() - start
    node.destroy_node()
    context.try_shutdown()
    return seconds


def main(count: int) -> None:
    """Start the node, probe ``count`` times, print the times."""
    child = subprocess.Popen([sys.executable, __file__, "serve"])
    try:
        time.sleep(5)        # the node up and announced before the first probe
        times = [probe(i) for i in range(count)]
    finally:
        child.kill()
    print(f"median {statistics.median(times):.2f} s, mean {statistics.mean(times):.2f} s, "
          f"max {max(times):.2f} s:", [round(t, 2) for t in times])


if __name__ == "__main__":
    if sys.argv[1:] == ["serve"]:
        serve()
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
