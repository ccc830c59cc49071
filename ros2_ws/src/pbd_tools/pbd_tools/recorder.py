"""
Record topics into a rosbag2 folder (MCAP storage), written with ``rosbags``.

What makes the folder one that ``ros2 bag info`` / ``ros2 bag play`` on a full Jazzy
install read like their own:

- metadata.yaml version 9 (Jazzy's), storage_identifier ``mcap``, ``ros_distro`` the
  distribution, and every MCAP channel with ``offered_qos_profiles`` and
  ``topic_type_hash`` metadata (see :mod:`.bag`);
- each topic's ``offered_qos_profiles`` are the QoS of its publishers as discovered,
  so a latched topic is stored as ``durability: transient_local`` and replayed latched;
- each topic's message definition is rosbag2's ``ros2msg`` text built from the
  installed .msg files (see :mod:`.message_definition`), and its type hash
  (``type_description_hash``, ``topic_type_hash``) the RIHS01 hash its publishers
  announce in discovery, as rosbag2 records it; the installed type description's hash
  when they announce none;
- messages are stored as the serialized CDR bytes as received (``raw=True``
  subscriptions), stamped with the receive time, as rosbag2 does.

Topics are subscribed as soon as a publisher of them is discovered (the graph is
polled while recording), with a QoS matching those publishers and a history deep
enough (``depth``) for a late subscription to receive a latched topic's backlog. A
topic with several types, or of a type not installed here, is skipped with a notice.

Each publisher of a recorded topic is announced once, when discovery first shows it
("publisher of /pbd/status: /pbd/observer"): a node that restarts is a new publisher,
and discovering a newly started process takes DDS seconds (its participant learns of
the running ones at their next announcement), so the line tells when the bag can hold
what the new process publishes.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterable

from .bag import Rosbag2Writer, to_rosbags_qos
from .graph import NAMESPACE
from .interfaces import get_interface_class, InterfaceError
from .message_definition import ros2msg_definition, type_description_hash
from .qos import matching_qos

DEFAULT_PREFIX = f"/{NAMESPACE}/"
# Left out of the default selection: the world's pictures are ~0.8 MB each and a teaching
# session would be mostly images. Naming the topic records it.
DEFAULT_EXCLUDED_TYPES = ("sensor_msgs/msg/Image",)


def announced_type_hash(publishers) -> str:
    """
    Give the ``RIHS01_...`` type hash all ``publishers`` announce in discovery.

    "" if they do not agree or announce none (a distribution before Iron, an invalid hash).
    """
    hashes = {str(getattr(p, "topic_type_hash", "")) for p in publishers}
    if len(hashes) != 1:
        return ""
    (found,) = hashes
    return found if found.startswith("RIHS") else ""


class BagRecorder:
    """
    Subscribes to the chosen topics of ``node``'s graph and writes them to a bag.

    ``topics`` None records every topic under ``/pbd/`` except those of
    ``DEFAULT_EXCLUDED_TYPES`` (pictures); otherwise exactly those
    topics, each as soon as it has a publisher. Use as a context manager, call
    :meth:`poll_graph` now and then while spinning ``node``; leaving the context closes
    the bag (metadata.yaml written) even after an exception.
    """

    def __init__(self, node, output_dir: str | Path, topics: Iterable[str] | None = None,
                 depth: int = 100, log: Callable[[str], None] = print):
        self.node = node
        self.topics = None if topics is None else [node.resolve_topic_name(t) for t in topics]
        self.depth = depth
        self.log = log
        self.path = Path(output_dir)
        self.writer = Rosbag2Writer(self.path)
        self.connections: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        self._publishers: set[tuple[str, bytes]] = set()   # (topic, endpoint gid) announced
        self._subscriptions = []

    def __enter__(self) -> "BagRecorder":
        self.writer.open()
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False

    def close(self) -> None:
        """Stop receiving and finish the bag; safe to call twice."""
        for sub in self._subscriptions:
            self.node.destroy_subscription(sub)
        self._subscriptions.clear()
        if self.writer is not None:
            writer, self.writer = self.writer, None
            writer.close()

    def wanted(self, topic: str) -> bool:
        if self.topics is None:
            return topic.startswith(DEFAULT_PREFIX)
        return topic in self.topics

    def poll_graph(self) -> list[str]:
        """Subscribe to wanted topics that gained a publisher; returns the new ones."""
        added = []
        for topic, types in self.node.get_topic_names_and_types():
            if not self.wanted(topic) or self.connections.get(topic, False) is None:
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            if topic in self.connections:
                self._announce(topic, publishers)
                continue
            if len(types) != 1:
                self.log(f"skipping {topic}: more than one type ({', '.join(types)})")
                self.connections[topic] = None
                continue
            type_string = types[0]
            if self.topics is None and type_string in DEFAULT_EXCLUDED_TYPES:
                self.log(f"skipping {topic} [{type_string}]: left out by default; "
                         f"name it to record it")
                self.connections[topic] = None
                continue
            profiles = [p.qos_profile for p in publishers]
            try:
                msg_class = get_interface_class(type_string)
                msgdef = ros2msg_definition(type_string)
                rihs01 = announced_type_hash(publishers) or type_description_hash(type_string)
            except InterfaceError as err:  # e.g. a type whose package is not installed here
                self.log(f"skipping {topic}: {err}")
                self.connections[topic] = None
                continue
            connection = self.writer.add_connection(
                topic, type_string, msgdef=msgdef, rihs01=rihs01,
                offered_qos_profiles=[to_rosbags_qos(p) for p in profiles])
            self.connections[topic] = connection
            self.counts[topic] = 0
            qos = matching_qos(profiles, depth=self.depth)
            self._subscriptions.append(self.node.create_subscription(
                msg_class, topic,
                lambda data, topic=topic: self._write(topic, data), qos, raw=True))
            self.log(f"recording {topic} [{type_string}] "
                     f"({qos.reliability.name.lower()}, {qos.durability.name.lower()})")
            self._announce(topic, publishers)
            added.append(topic)
        return added

    def _announce(self, topic: str, publishers) -> None:
        """Log each publisher of ``topic`` not seen before (by its endpoint gid)."""
        for info in publishers:
            key = (topic, bytes(info.endpoint_gid))
            if key not in self._publishers:
                self._publishers.add(key)
                node = f"{info.node_namespace.rstrip('/')}/{info.node_name}"
                self.log(f"publisher of {topic}: {node}")

    def _write(self, topic: str, data: bytes) -> None:
        if self.writer is None:
            return
        stamp = self.node.get_clock().now().nanoseconds
        self.writer.write(self.connections[topic], stamp, data)
        self.counts[topic] += 1
        if self.counts[topic] == 1:
            self.log(f"first message on {topic}")
