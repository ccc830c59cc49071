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

Which topics: by default the graph's (every topic under ``/pbd/``, or ``/NAME/pbd/`` with
``pbd --namespace NAME``, its actions' feedback and status topics among them, and ROS's
``/diagnostics``) but the camera's stream and
pictures (:data:`IMAGE_TYPES`: about 2.1 MB a frame); ``images`` adds them;
``all_topics`` every topic, as ``ros2 bag record -a``; or exactly the named ones.

When: a topic the graph declares (:mod:`.graph`: its type and QoS are known) is
subscribed when recording starts, before any publisher of it exists, so that DDS
matches the recorder in the same discovery exchange as every other subscriber; a
latched topic keeps only its newest samples (``/pbd/model`` one), so a subscription
made only after its publisher was discovered can miss what a fast publisher sent in
between. Other topics are subscribed as soon as the graph (polled every
:data:`POLL_PERIOD` s) shows a publisher, with a QoS matching those publishers; a
declared topic whose publishers offer another QoS (a volatile ``ros2 topic pub``) is
subscribed again with theirs. A subscription's history is deep enough (``depth``) for
a latched topic's backlog. A topic with several types, or of a type not installed
here, is skipped with a notice.

What was missed: every message carries its writer's sequence number (1, 2, ...), so a
topic with one publisher shows a gap, such as a first message numbered 3. The recorder
says so on the console ("missed 2 messages of /pbd/model ...") and in the bag's
metadata (``custom_data``, key ``pbd.missed.<topic>``: how many), so a bag that lacks
the start of a session says that it does.

Stopping: :meth:`BagRecorder.drain` takes in what is still on its way before the bag
is closed. A SIGINT that follows a burst of messages (a learner publishing three
revisions at once) comes before the last of them has been received; they were sent,
so they belong in the bag. The recording goes on until nothing has arrived for
:data:`DRAIN_QUIET` seconds, or for :data:`DRAIN_LIMIT` seconds at most (a graph
that keeps publishing, /diagnostics every second, is cut there).

Each publisher of a recorded topic is announced once, when discovery first shows it
("publisher of /pbd/status: /pbd/observer"): a node that restarts is a new publisher,
and discovering a newly started process takes DDS seconds (its participant learns of
the running ones at their next announcement), so the line tells when the bag can hold
what the new process publishes.
"""
from __future__ import annotations

import copy
from pathlib import Path
import time
from typing import Callable, Iterable

from .bag import Rosbag2Writer, to_rosbags_qos
from .graph import ACTIONS, CAMERA_STREAM, DIAGNOSTICS, root, TOPICS
from .interfaces import get_interface_class, InterfaceError
from .message_definition import ros2msg_definition, type_description_hash
from .qos import action_feedback_profile, action_status_profile, matching_qos, profile

# Outside /pbd/ and recorded by default: ROS's standard health topic, which every node
# of the graph publishes.
DEFAULT_EXTRA = (DIAGNOSTICS.path,)
# How often the graph is read for new topics and publishers (seconds).
POLL_PERIOD = 0.05
# On a stop, what was sent before it is still taken in: the recording goes on until
# nothing has come for DRAIN_QUIET seconds, DRAIN_LIMIT seconds at most (see drain()).
DRAIN_QUIET = 0.25
DRAIN_LIMIT = 1.0
STATUS_TYPE = "action_msgs/msg/GoalStatusArray"
# Left out of the default selection (``images`` adds them): a camera frame is 2.1 MB of
# colour and depth, a picture 0.8 MB, and a teaching session would be mostly images.
# Naming the topic records it.
IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage",
               "sensor_msgs/msg/CameraInfo")
#: The camera's topics, left out by default with the images.
IMAGE_TOPICS = tuple(t.path for t in CAMERA_STREAM)


def declared_topics() -> dict[str, tuple[str, object]]:
    """
    Give every topic the graph declares: ``{path: (type string, QoSProfile)}``.

    Its topics with the QoS of :func:`.qos.profile`, and each action's feedback and
    status topics with rclpy's action QoS.
    """
    declared = {t.path: (t.type, profile(t)) for t in TOPICS}
    for action in ACTIONS:
        declared[action.feedback_topic] = (f"{action.type}_FeedbackMessage",
                                           action_feedback_profile())
        declared[action.status_topic] = (STATUS_TYPE, action_status_profile())
    return declared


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

    ``topics`` None records the graph's topics (see the module docstring) except those
    of :data:`IMAGE_TYPES` and :data:`IMAGE_TOPICS` (pictures, the camera) unless
    ``images``, every topic with ``all_topics``; otherwise exactly those topics.
    Use as a context manager, call :meth:`poll_graph` every
    :data:`POLL_PERIOD` s while spinning ``node``; leaving the context closes the bag
    (metadata.yaml written, with what was missed) even after an exception.
    """

    def __init__(self, node, output_dir: str | Path, topics: Iterable[str] | None = None,
                 depth: int = 100, log: Callable[[str], None] = print,
                 all_topics: bool = False, images: bool = False):
        self.node = node
        self.images = images
        self.topics = None if topics is None else [node.resolve_topic_name(t) for t in topics]
        self.all_topics = all_topics and self.topics is None
        self.depth = depth
        self.log = log
        self.path = Path(output_dir)
        self.writer = Rosbag2Writer(self.path)
        self.connections: dict[str, object] = {}   # topic -> connection (None: skipped)
        self.counts: dict[str, int] = {}
        self.missed: dict[str, int] = {}           # topic -> messages known missed
        self._types: dict[str, str] = {}           # topic -> type string, subscribed
        self._subscriptions: dict[str, object] = {}
        self._qos: dict[str, object] = {}          # topic -> the subscription's QoS
        self._sequence: dict[str, int | None] = {}   # topic -> last writer sequence number
        self._publishers: set[tuple[str, bytes]] = set()   # (topic, endpoint gid) announced

    def __enter__(self) -> "BagRecorder":
        self.writer.open()
        early = [topic for topic, (type_string, qos) in sorted(declared_topics().items())
                 if self.wanted(topic) and not self._excluded(topic, type_string)
                 and self._subscribe(topic, type_string, qos)]
        if early:
            self.log(f"subscribed to the {len(early)} topics the graph declares, before "
                     f"their publishers appear")
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False

    def close(self) -> None:
        """Stop receiving and finish the bag; safe to call twice."""
        for sub in self._subscriptions.values():
            self.node.destroy_subscription(sub)
        self._subscriptions.clear()
        if self.writer is not None:
            writer, self.writer = self.writer, None
            for topic, count in sorted(self.missed.items()):
                writer.set_custom_data(f"pbd.missed.{topic}", str(count))
            writer.close()

    def wanted(self, topic: str) -> bool:
        if self.topics is not None:
            return topic in self.topics
        return self.all_topics or topic.startswith(root() + "/") or topic in DEFAULT_EXTRA

    def _excluded(self, topic: str, type_string: str) -> bool:
        return self.topics is None and not self.all_topics and not self.images and \
            (type_string in IMAGE_TYPES or topic in IMAGE_TOPICS)

    def _subscribe(self, topic: str, type_string: str, qos) -> bool:
        """Subscribe ``topic`` with ``qos`` (again, if it was); False if its type is not here."""
        try:
            msg_class = get_interface_class(type_string)
        except InterfaceError as err:  # e.g. a type whose package is not installed here
            self.log(f"skipping {topic}: {err}")
            self.connections[topic] = None
            return False
        old = self._subscriptions.pop(topic, None)
        if old is not None:
            self.node.destroy_subscription(old)
        qos = copy.copy(qos)   # the action status profile is rclpy's shared one
        qos.depth = self.depth
        self._types[topic], self._qos[topic] = type_string, qos
        self._subscriptions[topic] = self.node.create_subscription(
            msg_class, topic, lambda data, info, topic=topic: self._write(topic, data, info),
            qos, raw=True)
        return True

    def received(self) -> int:
        """Return how many messages were written so far, on every topic."""
        return sum(self.counts.values())

    def drain(self, spin_once: Callable[[float], None], quiet: float = DRAIN_QUIET,
              limit: float = DRAIN_LIMIT, clock: Callable[[], float] = time.monotonic) -> int:
        """
        Take in what is still arriving, before a stop closes the bag; returns how many.

        ``spin_once(timeout)`` handles what the node has received (``rclpy.spin_once``
        of the recorder's node). The graph is still polled: a publisher discovered now
        is recorded too. Ends once nothing has come for ``quiet`` seconds, or after
        ``limit`` seconds.
        """
        start = clock()
        before = last = self.received()
        quiet_since = start
        while clock() - quiet_since < quiet and clock() - start < limit:
            self.poll_graph()
            spin_once(min(quiet, POLL_PERIOD))
            if self.received() != last:
                last, quiet_since = self.received(), clock()
        return self.received() - before

    def poll_graph(self) -> list[str]:
        """Record wanted topics that gained a publisher; returns the new ones."""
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
            if self._excluded(topic, type_string):
                self.log(f"skipping {topic} [{type_string}]: left out by default; "
                         f"name it (or pass --images) to record it")
                self.connections[topic] = None
                continue
            qos = matching_qos([p.qos_profile for p in publishers], depth=self.depth)
            early = self._qos.get(topic)
            if (self._types.get(topic) != type_string or early is None
                    or (early.durability, early.reliability) != (qos.durability,
                                                                 qos.reliability)):
                if not self._subscribe(topic, type_string, qos):
                    continue
            if self._connect(topic, publishers) is None:
                continue
            self._announce(topic, publishers)
            added.append(topic)
        return added

    def _connect(self, topic: str, publishers):
        """Add ``topic``'s connection to the bag, with its publishers' offered QoS."""
        type_string = self._types[topic]
        profiles = [p.qos_profile for p in publishers] or [self._qos[topic]]
        try:
            msgdef = ros2msg_definition(type_string)
            rihs01 = announced_type_hash(publishers) or type_description_hash(type_string)
        except InterfaceError as err:
            self.log(f"skipping {topic}: {err}")
            self.connections[topic] = None
            return None
        self.connections[topic] = self.writer.add_connection(
            topic, type_string, msgdef=msgdef, rihs01=rihs01,
            offered_qos_profiles=[to_rosbags_qos(p) for p in profiles])
        self.counts[topic] = 0
        qos = self._qos[topic]
        self.log(f"recording {topic} [{type_string}] "
                 f"({qos.reliability.name.lower()}, {qos.durability.name.lower()})")
        return self.connections[topic]

    def _announce(self, topic: str, publishers) -> None:
        """Log each publisher of ``topic`` not seen before (by its endpoint gid)."""
        for info in publishers:
            key = (topic, bytes(info.endpoint_gid))
            if key not in self._publishers:
                self._publishers.add(key)
                node = f"{info.node_namespace.rstrip('/')}/{info.node_name}"
                self.log(f"publisher of {topic}: {node}")

    def _write(self, topic: str, data: bytes, info) -> None:
        if self.writer is None:
            return
        if self.connections.get(topic) is None:
            # a message before discovery showed its publisher (a declared topic)
            if topic in self.connections or self._connect(
                    topic, self.node.get_publishers_info_by_topic(topic)) is None:
                return
        stamp = self.node.get_clock().now().nanoseconds
        self.writer.write(self.connections[topic], stamp, data)
        self.counts[topic] += 1
        if self.counts[topic] == 1:
            self.log(f"first message on {topic}")
        self._check_sequence(topic, info.get("publication_sequence_number"))

    def _check_sequence(self, topic: str, number: int | None) -> None:
        """
        Count the messages that a gap in the writer's sequence numbers shows were missed.

        A writer numbers its messages 1, 2, ...; the first one received here numbered 3
        means two were sent before. Only while discovery has shown one publisher of the
        topic (the numbers of several writers interleave; an rmw that gives no numbers
        gives nothing to check); a number not above the last is a new writer (its
        process restarted before discovery showed it), counted again from 1.
        """
        if number is None or self._sequence.get(topic, 0) is None:
            return
        if len({key for key in self._publishers if key[0] == topic}) > 1:
            self._sequence[topic] = None   # from now on, nothing to check on this topic
            return
        last = self._sequence.get(topic, 0)
        gap = number - 1 if number <= last else number - last - 1
        self._sequence[topic] = number
        if gap > 0:
            self.missed[topic] = self.missed.get(topic, 0) + gap
            self.log(f"missed {gap} message{'s' * (gap != 1)} of {topic}: its publisher sent "
                     f"{'them' if gap != 1 else 'it'} before this recording received any "
                     f"from it (a latched topic keeps only its newest), or a gap in its "
                     f"sequence numbers")
