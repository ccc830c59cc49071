"""
Print the messages of a topic as YAML (like ros2 topic echo).

    pbd echo /pbd/model                          the type from the graph
    pbd echo /pbd/model pbd_msgs/msg/TaskModel   the type given (or --type TYPE)
    pbd echo /pbd/model --field subset           one field (a.b for a nested one)

The type is taken from the graph (the first publisher discovered within --wait seconds)
unless it is given, as ros2 topic echo takes it (after the topic, or with --type).
--field prints one field of each message, as ros2 topic echo --field does.
The subscription's QoS matches the publishers: transient_local
if all of them are, so latched topics (/pbd/scene, /pbd/model, ...) print at once;
reliable if all of them are. Each message is printed as block YAML followed by ``---``.

As in ``ros2 topic echo``, arrays, sequences, strings and bytes longer than
--truncate-length (default 128) are cut to that many items followed by '...';
--full-length prints them whole, --no-arr prints only the type and length of array
fields, --no-str only the length of strings.

A large binary message (an Image, a CompressedImage, any message whose ``data`` holds
more than 4096 bytes) is printed as one summary line instead (type, size, encoding or
format, bytes, stamp, frame), not as hundreds of thousands of numbers; --full-length or
--field prints its fields as usual.
"""
from __future__ import annotations

import os
import sys
import time

import rclpy
from rosidl_parser.definition import NamespacedType

from ..api import cli_node, UsageError
from ..discovery import DEFAULT_SPIN_TIME, wait_for_topic_type, wait_until
from ..interfaces import get_interface_class, InterfaceError
from ..message_data import field_slots, field_to_yaml, message_to_yaml
from ..qos import DURABILITY_CHOICES, matching_qos, RELIABILITY_CHOICES
from ..stop_signal import StopSignal

# ros2 topic echo's default (ros2topic/verb/echo.py, Jazzy).
DEFAULT_TRUNCATE_LENGTH = 128
# A message whose ``data`` field holds more bytes than this is summed up in one line.
LARGE_DATA = 4096


def non_negative_int(text: str) -> int:
    """Parse an integer 0 or more (an argparse type)."""
    value = int(text)
    if value < 0:
        raise ValueError(text)
    return value


def add_arguments(parser) -> None:
    parser.add_argument("topic", help="topic name, e.g. /pbd/model")
    parser.add_argument("type_given", nargs="?", metavar="TYPE",
                        help="message type (default: from the graph), e.g. pbd_msgs/msg/TaskModel")
    parser.add_argument("--type", dest="msg_type", metavar="TYPE",
                        help="the message type, as an option")
    parser.add_argument("--field", metavar="FIELD",
                        help="print only this field of each message; '.' selects a field "
                             "of a nested message, e.g. header.stamp")
    parser.add_argument("--once", action="store_true", help="print the first message and exit")
    parser.add_argument("--count", type=int, default=0, metavar="N",
                        help="exit after N messages (default: run until Ctrl-C)")
    parser.add_argument("--qos-durability", choices=DURABILITY_CHOICES, default="auto",
                        help="default auto: transient_local if every publisher is")
    parser.add_argument("--qos-reliability", choices=RELIABILITY_CHOICES, default="auto",
                        help="default auto: reliable if every publisher is")
    parser.add_argument("--qos-depth", type=int, default=10, metavar="N",
                        help="history depth: how many latched samples can arrive at once")
    parser.add_argument("--wait", type=float, default=10.0, metavar="SECONDS",
                        help="how long to wait for a publisher to discover the type "
                             "(default 10)")
    parser.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                        help="give up (exit 1) if no message arrived within this time")
    parser.add_argument("--full-length", "-f", action="store_true",
                        help="print arrays, bytes and strings whole (default: cut after "
                             "--truncate-length items, followed by '...')")
    parser.add_argument("--truncate-length", "-l", type=non_negative_int,
                        default=DEFAULT_TRUNCATE_LENGTH, metavar="N",
                        help="cut arrays, bytes and strings after N items (default "
                             f"{DEFAULT_TRUNCATE_LENGTH})")
    parser.add_argument("--no-arr", action="store_true",
                        help="print array fields as their type and length only")
    parser.add_argument("--no-str", action="store_true",
                        help="print string fields as their length only")


def field_path(msg_class, field: str) -> list[tuple[str, object]]:
    """
    Check ``field`` ("a.b") against ``msg_class``: its ``(name, rosidl type)`` steps.

    UsageError naming the fields there are, for a name that is not one.
    """
    steps, cls, where = [], msg_class, msg_class.__name__
    for name in field.split("."):
        slots = dict(field_slots(cls)) if cls is not None else {}
        if name not in slots:
            known = f"fields: {', '.join(slots)}" if slots else "not a message"
            raise UsageError(f"--field {field[:100]}: {where} has no field {name[:40]!r} "
                             f"({known})")
        slot = slots[name]
        steps.append((name, slot))
        where = ".".join(n for n, _ in steps)
        cls = (get_interface_class("/".join((*slot.namespaces, slot.name)))
               if isinstance(slot, NamespacedType) else None)
    return steps


def main(args) -> int:
    if args.type_given and args.msg_type and args.type_given != args.msg_type:
        raise UsageError(f"two types given: {args.type_given[:100]} and "
                         f"--type {args.msg_type[:100]}")
    args.msg_type = args.msg_type or args.type_given
    limit = 1 if args.once else args.count
    shown = {"truncate_length": None if args.full_length else args.truncate_length,
             "no_arr": args.no_arr, "no_str": args.no_str}
    with StopSignal() as stop, cli_node("echo", own_signals=True) as node:
        topic = node.resolve_topic_name(args.topic)
        type_string = args.msg_type
        if type_string is None:
            try:
                type_string = wait_for_topic_type(node, topic, args.wait, stop.is_set)
            except ValueError as err:
                print(f"pbd echo: {err}; pass --type", file=sys.stderr)
                return 2
            if type_string is None:
                if stop.is_set():
                    return 130
                print(f"pbd echo: no publisher of {topic} discovered within {args.wait} s; "
                      f"pass --type to subscribe anyway", file=sys.stderr)
                return 2
        else:
            # Give discovery a bounded chance so the QoS can match the publishers.
            wait_until(node, lambda: node.get_publishers_info_by_topic(topic),
                       min(args.wait, DEFAULT_SPIN_TIME), stop.is_set)
        try:
            msg_class = get_interface_class(type_string)
        except InterfaceError as err:
            print(f"pbd echo: {err}", file=sys.stderr)
            return 2
        steps = field_path(msg_class, args.field) if args.field else []
        publishers = node.get_publishers_info_by_topic(topic)
        qos = matching_qos((p.qos_profile for p in publishers), depth=args.qos_depth,
                           durability=args.qos_durability, reliability=args.qos_reliability)
        received = 0
        reader_gone = False

        def on_message(msg):
            nonlocal received, reader_gone
            if (limit and received >= limit) or reader_gone:
                return
            received += 1
            try:
                sys.stdout.write(formatted(msg, steps, shown) + "---\n")
                sys.stdout.flush()
            except BrokenPipeError:  # e.g. `pbd echo ... | head`: stop quietly
                reader_gone = True
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())

        node.create_subscription(msg_class, topic, on_message, qos)
        deadline = None if args.timeout is None else time.monotonic() + args.timeout
        while not stop.is_set() and not reader_gone and not (limit and received >= limit):
            if deadline is not None and time.monotonic() >= deadline:
                print(f"pbd echo: no message on {topic} within {args.timeout} s"
                      if not received else f"pbd echo: timeout after {received} messages",
                      file=sys.stderr)
                return 1
            rclpy.spin_once(node, timeout_sec=0.1)
    return 0


def summary_line(msg) -> str | None:
    """
    Return one line that sums up a large binary message, or None for any other.

    ``sensor_msgs/msg/Image 640x480 rgb8, 921600 bytes, stamp 12.000000001, frame cam``:
    for a message whose ``data`` field holds more than :data:`LARGE_DATA` bytes, with
    whichever of ``width``/``height``, ``encoding``, ``format`` and ``header`` it has.
    """
    data = getattr(msg, "data", None)
    if not isinstance(data, (bytes, bytearray, memoryview)) and \
            getattr(data, "typecode", None) not in ("B", "b"):
        return None
    if len(data) <= LARGE_DATA:
        return None
    module = type(msg).__module__.split(".")
    words = ["/".join((module[0], "msg", type(msg).__name__))]
    if hasattr(msg, "width") and hasattr(msg, "height"):
        words.append(f"{msg.width}x{msg.height}")
    for name in ("encoding", "format"):
        if getattr(msg, name, ""):
            words.append(str(getattr(msg, name))[:40])
    line = " ".join(words) + f", {len(data)} bytes"
    header = getattr(msg, "header", None)
    if header is not None and hasattr(header, "stamp"):
        line += f", stamp {header.stamp.sec}.{header.stamp.nanosec:09d}"
        line += f", frame {header.frame_id[:80] or '(none)'}"
    return line


def formatted(msg, steps: list, shown: dict) -> str:
    """Return ``msg`` (or its field at ``steps``, see :func:`field_path`) as echo prints it."""
    if not steps and shown["truncate_length"] is not None and \
            (line := summary_line(msg)) is not None:
        return line + "\n"
    if not steps:
        return message_to_yaml(msg, **shown)
    for name, _ in steps:
        msg = getattr(msg, name)
    return field_to_yaml(msg, steps[-1][1], **shown)
