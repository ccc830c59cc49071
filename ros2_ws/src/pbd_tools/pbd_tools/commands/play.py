"""
Play a rosbag2 folder back: republish its messages (like ros2 bag play).

Every topic of the bag (or only --topics) gets a publisher with the QoS its recorded
publishers offered, as rosbag2's player chooses it: their reliability and durability
when they all offered the same (so a latched topic is republished latched, and a
subscriber that joins during playback still receives its history), else the default
(reliable, volatile). The history depth is the graph's for its own topics
(pbd_tools.graph), else 10. Messages are published as recorded (serialized CDR), in
the order and at the pace they were received, scaled by --rate (2: twice as fast).
With --loop playback starts again at the end, until Ctrl-C.

--wait-for-subscribers waits (bounded) before the first message until something
subscribes to a played topic and then until every played topic that the graph shows a
subscription of has matched it, so that nothing is published before its listeners
listen; a topic nobody subscribes to (/pbd/status, /diagnostics, ...) is not waited for;
--delay waits a fixed time instead. Playback stops on Ctrl-C (SIGINT) or SIGTERM, then
waits (at most --wait-acked seconds) until reliable subscribers have acknowledged what
was published. A missing or unreadable bag, or a topic the bag does not have, is refused
with exit status 2; a topic whose type is not installed here, or was recorded with
another definition of it (its type hash differs), is skipped with a notice (refused when
named in --topics).
"""
from __future__ import annotations

import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.qos import ReliabilityPolicy

from ..api import cli_node, UsageError
from ..bag import BagError, check_installed_type, DEFAULT_DEPTH, open_bag, playback_qos
from ..discovery import DEFAULT_QUIET
from ..graph import TOPICS
from ..interfaces import get_interface_class, InterfaceError
from ..qos import describe_qos
from ..stop_signal import StopSignal


def add_arguments(parser) -> None:
    parser.add_argument("bag", metavar="BAG", help="bag folder (with metadata.yaml)")
    parser.add_argument("--rate", "-r", type=float, default=1.0, metavar="R",
                        help="playback speed factor (default 1: as recorded; 2: twice as fast)")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC",
                        help="play only these topics (default: all of the bag)")
    parser.add_argument("--loop", "-l", action="store_true",
                        help="start again at the end, until Ctrl-C")
    parser.add_argument("--delay", "-d", type=float, default=0.0, metavar="SECONDS",
                        help="wait this long after creating the publishers, before the first "
                             "message, so that subscribers can discover them (default 0)")
    parser.add_argument("--wait-for-subscribers", type=float, default=0.0, metavar="SECONDS",
                        help="before the first message, wait at most this long until the "
                             "played topics that have subscribers in the graph have matched "
                             "them (default 0: do not wait)")
    parser.add_argument("--wait-acked", type=float, default=5.0, metavar="SECONDS",
                        help="at the end, wait at most this long for reliable subscribers "
                             "to acknowledge every message (default 5)")


def chosen_connections(reader, topics: list[str] | None) -> list:
    """
    Pick the bag's connections of ``topics`` (all of them for None).

    UsageError, naming the bag's topics, for a topic it does not have.
    """
    if topics is None:
        return list(reader.connections)
    wanted = {t if t.startswith("/") else "/" + t for t in topics}
    known = {c.topic for c in reader.connections}
    missing = sorted(wanted - known)
    if missing:
        raise UsageError(f"the bag has no topic {', '.join(missing)} "
                         f"(it has: {', '.join(sorted(known)) or 'none'})")
    return [c for c in reader.connections if c.topic in wanted]


def graph_depth(topic: str) -> int:
    """Give the history depth the graph declares for ``topic``; the default for others."""
    return next((t.depth for t in TOPICS if t.path == topic), DEFAULT_DEPTH)


def main(args) -> int:
    if not args.rate > 0:
        raise UsageError(f"--rate must be more than 0, not {args.rate:g}")
    if min(args.delay, args.wait_acked, args.wait_for_subscribers) < 0:
        raise UsageError("--delay, --wait-for-subscribers and --wait-acked must not be negative")
    try:
        reader = open_bag(args.bag)
    except BagError as err:
        raise UsageError(str(err)) from None

    def log(text: str) -> None:
        print(f"[pbd play] {text}", file=sys.stderr, flush=True)

    try:
        connections = chosen_connections(reader, args.topics)
        classes = {}
        for c in connections:
            try:
                check_installed_type(c)
                classes[c.topic] = get_interface_class(c.msgtype)
            except InterfaceError as err:
                if args.topics is not None:
                    raise UsageError(f"cannot play {c.topic}: {err}") from None
                log(f"skipping {c.topic}: {err}")
        connections = [c for c in connections if c.topic in classes]
        with StopSignal() as stop, cli_node("play", own_signals=True) as node:
            publishers = {}
            for c in connections:
                qos = playback_qos(c.ext.offered_qos_profiles, depth=graph_depth(c.topic))
                publishers[c.topic] = node.create_publisher(classes[c.topic], c.topic, qos)
                log(f"playing {c.topic} [{c.msgtype}] ({describe_qos(qos)}), "
                    f"{c.msgcount} messages")
            missing = wait_for_subscribers(node, publishers, args.wait_for_subscribers, stop)
            if missing:
                log(f"no subscriber of {', '.join(missing)} within "
                    f"{args.wait_for_subscribers:g} s; playing anyway")
            stop.wait(args.delay)
            counts = play(reader, connections, publishers, args.rate, args.loop, stop)
            reliable = [p for p in publishers.values()
                        if p.qos_profile.reliability == ReliabilityPolicy.RELIABLE]
            # each waited for (a list, not all()'s short cut), up to --wait-acked in all
            end = time.monotonic() + args.wait_acked
            acked = all([p.wait_for_all_acked(Duration(  # noqa: C419 (wait for each)
                seconds=max(0.0, end - time.monotonic()))) for p in reliable])
            for p in publishers.values():
                node.destroy_publisher(p)
        why = {2: "SIGINT", 15: "SIGTERM"}.get(stop.received, "end of the bag")
    finally:
        reader.close()
    log(f"stopped ({why}): {sum(counts.values())} messages on {len(counts)} topics"
        + ("" if acked else f"; not every message acknowledged within {args.wait_acked} s"))
    for topic, count in sorted(counts.items()):
        log(f"  {topic}: {count}")
    return 0


def wait_for_subscribers(node, publishers: dict, timeout: float, stop,
                         quiet: float = DEFAULT_QUIET) -> list[str]:
    """
    Wait (at most ``timeout`` s) until the played topics' subscribers are matched.

    First until any publisher has a matched subscription (someone is there), then until
    every topic the graph shows a subscription of has one matched and the graph has
    not changed for ``quiet`` s (one process's endpoints are discovered together). A
    topic that nobody subscribes to is not waited for. Returns the topics still waited
    for: those with a subscription not yet matched, or all while none is (none when
    ``timeout`` is 0: no wait).
    """
    def subscribed(topic: str) -> bool:
        return bool(node.get_subscriptions_info_by_topic(topic))

    def missing() -> list[str]:
        matched = [t for t, p in publishers.items() if p.get_subscription_count()]
        if not matched:
            return sorted(publishers)
        return sorted(t for t, p in publishers.items()
                      if subscribed(t) and not p.get_subscription_count())

    if timeout <= 0:
        return []
    end = time.monotonic() + timeout
    graph, since = None, time.monotonic()
    while not stop.is_set() and time.monotonic() < end:
        now = [t for t in sorted(publishers) if subscribed(t)]
        if now != graph:
            graph, since = now, time.monotonic()
        if not missing() and time.monotonic() - since >= quiet:
            break
        rclpy.spin_once(node, timeout_sec=0.05)
    return missing()


def play(reader, connections, publishers, rate: float, loop: bool, stop) -> dict[str, int]:
    """
    Publish the messages of ``connections`` in time order; the number per topic.

    ``rate`` times as fast as recorded, once or (``loop``) until ``stop``.
    """
    counts = {c.topic: 0 for c in connections}
    if not connections:
        return counts
    while not stop.is_set():
        start, first = time.monotonic(), None
        for connection, stamp, raw in reader.messages(connections=connections):
            first = stamp if first is None else first
            due = start + (stamp - first) / 1e9 / rate
            while not stop.is_set() and time.monotonic() < due:
                stop.wait(min(due - time.monotonic(), 0.1))
            if stop.is_set():
                break
            publishers[connection.topic].publish(bytes(raw))
            counts[connection.topic] += 1
        if not loop or first is None:
            break
    return counts
