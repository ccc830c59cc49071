"""
Record topics into a rosbag2 folder with MCAP storage (like ros2 bag record).

    pbd record -o BAG                  the graph's topics, into the folder BAG
    pbd record -o BAG /pbd/model ...   only these topics
    pbd record -a -o BAG               every topic (ros2 bag record -a)
    pbd record BAG [TOPIC ...]         the short form: the folder first

Without -o the first argument is the folder; without either, the folder is named
rosbag2_YYYY_MM_DD-HH_MM_SS, as rosbag2 names it. With no TOPICS the graph's topics are
recorded: every topic under /pbd/ (its actions' feedback and status too) and
/diagnostics, except the camera's stream and the world's pictures (sensor_msgs/Image and
CameraInfo: /pbd/camera/image_raw, depth, camera_info, /pbd/scene_image; about 2.1 MB a
frame): --images records them too, or name them.
The topics the graph declares are subscribed at once, before their
publishers appear, others as soon as a publisher appears, each with a QoS matching
its publishers (latched topics are stored with their transient_local QoS and their
backlog is recorded). Messages a publisher sent before the recording could receive
them (a gap in its sequence numbers) are named on the console and in metadata.yaml.
Messages are stored as received
(serialized CDR). Recording stops on Ctrl-C (SIGINT), SIGTERM, or after --duration
seconds: what was sent before the stop is still taken in (until nothing has come for a
quarter of a second, one second at most), and the bag is always closed so that
metadata.yaml is written.
"""
from __future__ import annotations

import datetime
import os
import sys
import time

import rclpy

from ..api import cli_node, UsageError
from ..recorder import BagRecorder, POLL_PERIOD
from ..stop_signal import StopSignal


def add_arguments(parser) -> None:
    parser.add_argument("topics", nargs="*", metavar="TOPIC",
                        help="topics to record (default: the graph's, /pbd/ and /diagnostics, "
                             "but the camera and pictures); without -o the first is the bag "
                             "folder")
    parser.add_argument("-o", "--output", metavar="BAG",
                        help="bag folder to create (must not exist; default "
                             "rosbag2_YYYY_MM_DD-HH_MM_SS)")
    parser.add_argument("--images", action="store_true",
                        help="with the graph's topics, record the camera's stream and the "
                             "pictures too (large: about 2.1 MB a frame)")
    parser.add_argument("-a", "--all", dest="all_topics", action="store_true",
                        help="record every topic of the graph, pictures and /rosout too")
    parser.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                        help="stop after this many seconds (default: until Ctrl-C)")
    parser.add_argument("--qos-depth", type=int, default=100, metavar="N",
                        help="subscription history depth: how many latched samples a "
                             "late subscription can take in (default 100)")


def main(args) -> int:
    if args.output is None:
        args.output = (args.topics.pop(0) if args.topics else
                       datetime.datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S"))
    if args.all_topics and args.topics:
        raise UsageError("-a records every topic: name no topics with it")
    if args.images and args.topics:
        raise UsageError("--images adds the camera to the graph's topics: name no topics "
                         "with it (or name the camera's topics among them)")
    if os.path.exists(args.output):
        print(f"pbd record: {args.output} exists already; choose a new folder", file=sys.stderr)
        return 2

    def log(text: str) -> None:
        print(f"[pbd record] {text}", file=sys.stderr, flush=True)

    with StopSignal() as stop, cli_node("record", own_signals=True) as node:
        end = None if args.duration is None else time.monotonic() + args.duration
        next_poll = 0.0
        with BagRecorder(node, args.output, args.topics or None, depth=args.qos_depth,
                         log=log, all_topics=args.all_topics,
                         images=args.images) as recorder:
            log(f"writing {args.output} (stop with Ctrl-C"
                + (f", or after {args.duration} s)" if end else ")"))
            while not stop.is_set() and (end is None or time.monotonic() < end):
                if time.monotonic() >= next_poll:
                    recorder.poll_graph()
                    next_poll = time.monotonic() + POLL_PERIOD
                rclpy.spin_once(node, timeout_sec=POLL_PERIOD)
            late = recorder.drain(lambda timeout: rclpy.spin_once(node, timeout_sec=timeout))
            counts, missed = dict(recorder.counts), dict(recorder.missed)
    why = {2: "SIGINT", 15: "SIGTERM"}.get(stop.received, "duration reached")
    total = sum(counts.values())
    log(f"stopped ({why}): {total} messages on {len(counts)} topics in {args.output}"
        + (f" ({late} of them taken in after the stop)" if late else ""))
    for topic, count in sorted(counts.items()):
        log(f"  {topic}: {count}" + (f" ({missed[topic]} missed before)" if topic in missed
                                     else ""))
    return 0
