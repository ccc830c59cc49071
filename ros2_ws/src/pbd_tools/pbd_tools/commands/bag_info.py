"""
Summarize a rosbag2 folder (like ros2 bag info), read back with rosbags.

Prints the storage, duration, time range and per-topic type, count, size (the serialized
bytes of its messages: the camera's topics are most of a bag recorded with --images) and
offered QoS.
With --check every message is also decoded, with the types taken from the definitions
embedded in the bag; a message that does not decode makes the exit status 1.
"""
from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path
import sys

from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
import yaml


def add_arguments(parser) -> None:
    parser.add_argument("bag", metavar="BAG", help="bag folder (with metadata.yaml)")
    parser.add_argument("--check", action="store_true",
                        help="decode every message with the bag's embedded definitions")


def typestore_from_bag(reader):
    """Return a rosbags typestore knowing every type of the bag, from its embedded definitions."""
    store = get_typestore(Stores.EMPTY)
    types = {}
    for connection in reader.connections:
        types.update(get_types_from_msg(connection.msgdef.data, connection.msgtype))
    store.register(types)
    return store


def _stamp(ns: int) -> str:
    when = datetime.fromtimestamp(ns / 1e9, tz=timezone.utc)
    return f"{when:%b %d %Y %H:%M:%S.%f}"[:-3] + f" UTC ({ns / 1e9:.9f})"


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024
    return f"{n} B"


def topic_sizes(reader) -> dict[int, int]:
    """Return the serialized bytes of every connection's messages, by connection id."""
    sizes: dict[int, int] = {}
    for connection, _, raw in reader.messages():
        sizes[connection.id] = sizes.get(connection.id, 0) + len(raw)
    return sizes


def main(args) -> int:
    try:
        reader = Reader(args.bag)
        reader.open()
    except (ReaderError, FileNotFoundError, OSError) as err:
        print(f"pbd bag-info: cannot read {args.bag}: {err}", file=sys.stderr)
        return 2
    try:
        info = yaml.safe_load(
            (Path(args.bag) / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        files = sorted(p.name for p in Path(args.bag).iterdir() if p.name != "metadata.yaml")
        size = sum(p.stat().st_size for p in Path(args.bag).iterdir() if p.is_file())
        print(f"Files:             {', '.join(files)}")
        print(f"Bag size:          {_size(size)}")
        print(f"Storage id:        {info['storage_identifier']} "
              f"(metadata version {info['version']})")
        print(f"ROS Distro:        {reader.ros_distro or 'unknown'}")
        print(f"Duration:          {reader.duration / 1e9:.9f}s")
        if reader.message_count:
            print(f"Start:             {_stamp(reader.start_time)}")
            print(f"End:               {_stamp(reader.end_time)}")
        print(f"Messages:          {reader.message_count}")
        print(f"Topic information: {len(reader.connections)} topics")
        sizes = topic_sizes(reader)
        for c in reader.connections:
            qos = ", ".join(f"{q.reliability.name.lower()} {q.durability.name.lower()}"
                            for q in c.ext.offered_qos_profiles) or "unknown"
            print(f"  Topic: {c.topic} | Type: {c.msgtype} | Count: {c.msgcount} | "
                  f"Size: {_size(sizes.get(c.id, 0))} | "
                  f"Serialization Format: {c.ext.serialization_format} | QoS: {qos}")
        if not args.check:
            return 0
        store = typestore_from_bag(reader)
        failures = 0
        for connection, _, raw in reader.messages():
            try:
                store.deserialize_cdr(raw, connection.msgtype)
            except Exception as err:  # any decoding failure is reported, not raised
                failures += 1
                print(f"  cannot decode a {connection.msgtype} on {connection.topic}: {err}")
        print(f"Check:             {reader.message_count - failures} of "
              f"{reader.message_count} messages decoded")
        return 1 if failures else 0
    finally:
        reader.close()
