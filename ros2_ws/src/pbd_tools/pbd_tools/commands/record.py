"""
Record topics into a rosbag2 folder with MCAP storage (like ros2 bag record).

With no TOPICS, every topic under /pbd/ is recorded except the world's pictures
(sensor_msgs/Image; name /pbd/scene_image to record them). Topics are picked up as soon as a
publisher appears, with a QoS matching it (latched topics are stored with their
transient_local QoS and their backlog is recorded). Messages are stored as received
(serialized CDR). Recording stops on Ctrl-C (SIGINT), SIGTERM, or after --duration
seconds, and always closes the bag so that metadata.yaml is written.
"""
from __future__ import annotations

import os
import sys
import time

import rclpy

from ..api import cli_node
from ..recorder import BagRecorder
from ..stop_signal import StopSignal


def add_arguments(parser) -> None:
    parser.add_argument("output", metavar="OUTPUT_DIR",
                        help="bag folder to create (must not exist)")
    parser.add_argument("topics", nargs="*", metavar="TOPIC",
                        help="topics to record (default: all /pbd/ topics but pictures)")
    parser.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                        help="stop after this many seconds (default: until Ctrl-C)")
    parser.add_argument("--qos-depth", type=int, default=100, metavar="N",
                        help="subscription history depth: how many latched samples a "
                             "late subscription can take in (default 100)")


def main(args) -> int:
    if os.path.exists(args.output):
        print(f"pbd record: {args.output} exists already; choose a new folder", file=sys.stderr)
        return 2

    def log(text: str) -> None:
        print(f"[pbd record] {text}", file=sys.stderr, flush=True)

    with StopSignal() as stop, cli_node("record", own_signals=True) as node:
        end = None if args.duration is None else time.monotonic() + args.duration
        next_poll = 0.0
        with BagRecorder(node, args.output, args.topics or None, depth=args.qos_depth,
                         log=log) as recorder:
            log(f"writing {args.output} (stop with Ctrl-C"
                + (f", or after {args.duration} s)" if end else ")"))
            while not stop.is_set() and (end is None or time.monotonic() < end):
                if time.monotonic() >= next_poll:
                    recorder.poll_graph()
                    next_poll = time.monotonic() + 0.2
                rclpy.spin_once(node, timeout_sec=0.05)
            counts = dict(recorder.counts)
    why = {2: "SIGINT", 15: "SIGTERM"}.get(stop.received, "duration reached")
    total = sum(counts.values())
    log(f"stopped ({why}): {total} messages on {len(counts)} topics in {args.output}")
    for topic, count in sorted(counts.items()):
        log(f"  {topic}: {count}")
    return 0
