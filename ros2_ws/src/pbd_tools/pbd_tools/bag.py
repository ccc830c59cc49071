"""
Rosbag2 folders (MCAP storage) as Jazzy's rosbag2 writes and reads them, with ``rosbags``.

Writing: :class:`Rosbag2Writer` is rosbags' writer with two differences that make a bag
one that Jazzy's ``ros2 bag`` treats as its own (rosbag2_storage_mcap, jazzy branch,
``MCAPStorage::create_topic`` and ``update_metadata``):

- every MCAP channel carries the metadata ``offered_qos_profiles`` *and*
  ``topic_type_hash`` (the ``RIHS01_<64 hex>`` type hash; rosbag2 reads the type hash
  only from there when a bag has no metadata.yaml);
- ``ros_distro`` is the distribution (``$ROS_DISTRO``, else ``jazzy``), not ``rosbags``,
  both in metadata.yaml and in the ``serialized_metadata`` of the MCAP ``rosbag2``
  metadata record.

Reading: :func:`open_bag` opens a bag with a clear :class:`BagError` for what cannot be
read, :func:`check_installed_type` refuses a topic recorded with a type definition
other than the installed one, and :func:`playback_qos` is the QoS rosbag2's player
offers for a recorded topic (:func:`to_rosbags_qos` the other way: a discovered QoS as
recorded).
"""
from __future__ import annotations

from io import BytesIO
import os
from pathlib import Path

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.errors import ReaderError
from rosbags.rosbag2.storage_mcap import Channel, McapWriter, write_channel, write_string
import yaml

from .interfaces import InterfaceError
from .message_definition import type_description_hash

DEFAULT_ROS_DISTRO = "jazzy"
# rclcpp's default history depth (rmw_qos_profile_default), which rosbag2's player uses
DEFAULT_DEPTH = 10


def to_rosbags_qos(profile):
    """Convert an rclpy QoSProfile (as discovered for a publisher) to a ``rosbags`` Qos."""
    from rosbags.interfaces import (
        Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime)

    def duration(d) -> QosTime:
        ns = d.nanoseconds
        return QosTime(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)

    return Qos(
        history=QosHistory[profile.history.name],
        depth=profile.depth,
        reliability=QosReliability[profile.reliability.name],
        durability=QosDurability[profile.durability.name],
        deadline=duration(profile.deadline),
        lifespan=duration(profile.lifespan),
        liveliness=QosLiveliness[profile.liveliness.name],
        liveliness_lease_duration=duration(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


class BagError(ValueError):
    """A bag folder that cannot be read (the message says why)."""


def ros_distro() -> str:
    """Name the distribution a bag is written for: ``$ROS_DISTRO``, else ``jazzy``."""
    return os.environ.get("ROS_DISTRO") or DEFAULT_ROS_DISTRO


def _with_ros_distro(metadata_text: str, key: str | None = None) -> str:
    """Set ``ros_distro`` in the bag metadata YAML ``metadata_text`` (under ``key``)."""
    data = yaml.safe_load(metadata_text)
    (data[key] if key else data)["ros_distro"] = ros_distro()
    return yaml.safe_dump(data, default_flow_style=False, sort_keys=False)


class _JazzyMcapStorage(McapWriter):
    """rosbags' MCAP storage with the channel metadata and ros_distro of Jazzy's rosbag2."""

    def add_connection(self, connection, offered_qos_profiles: str) -> None:
        """Add a channel with ``offered_qos_profiles`` and ``topic_type_hash`` metadata."""
        metadata = BytesIO()
        for key, value in (("offered_qos_profiles", offered_qos_profiles),
                           ("topic_type_hash", connection.digest)):
            write_string(metadata, key)
            write_string(metadata, value)
        self.channels.append(Channel(connection.id, connection.msgtype, connection.topic,
                                     connection.ext.serialization_format,
                                     metadata.getvalue()))
        self.channel_stats[connection.id] = 0
        write_channel(self.chunk.bio, self.channels[-1], self.schemas)

    def close(self, version: int, metadata: str) -> None:
        """Finish the file; its ``serialized_metadata`` names the ROS distribution."""
        super().close(version, _with_ros_distro(metadata).strip())


class Rosbag2Writer(Writer):
    """
    A rosbags ``Writer`` (MCAP, version 9) writing bags as Jazzy's rosbag2 does.

    Use it as rosbags' ``Writer``; ``add_connection`` needs ``rihs01`` (the type hash).
    """

    STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: _JazzyMcapStorage}

    def __init__(self, path: str | Path):
        super().__init__(path, version=9, storage_plugin=StoragePlugin.MCAP)

    def close(self) -> None:
        """Close the storage and write metadata.yaml with the ROS distribution."""
        super().close()
        text = self.metapath.read_text(encoding="utf-8")
        tmp = self.metapath.with_suffix(".yaml.tmp")
        tmp.write_text(_with_ros_distro(text, "rosbag2_bagfile_information"), encoding="utf-8")
        tmp.replace(self.metapath)


def open_bag(path: str | Path) -> Reader:
    """Open a rosbags ``Reader`` of the bag folder ``path``; BagError if it cannot be."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"no bag {path}")
    if not (path / "metadata.yaml").is_file():
        raise BagError(f"{path} is not a rosbag2 folder (no metadata.yaml)")
    reader = Reader(path)
    try:
        reader.open()
    except (ReaderError, OSError, KeyError, ValueError) as err:
        raise BagError(f"cannot read {path}: {err}") from None
    return reader


def check_installed_type(connection) -> None:
    """
    Refuse a recorded topic whose type is not installed, or installed differently.

    The recorded type hash (when the bag has one) must be the installed type's: CDR bytes
    of another definition would be republished or decoded as garbage. InterfaceError
    says which.
    """
    installed = type_description_hash(connection.msgtype)   # InterfaceError if missing
    if connection.digest and connection.digest != installed:
        raise InterfaceError(f"{connection.msgtype} was recorded with another definition "
                             f"(type hash {connection.digest}, installed {installed})")


def playback_qos(offered_profiles, depth: int = DEFAULT_DEPTH):
    """
    Choose the rclpy ``QoSProfile`` to republish a topic with, from its recorded offers.

    As rosbag2's player (``Rosbag2QoS::adapt_offer_to_recorded_offers``): the recorded
    reliability, durability, deadline, lifespan and liveliness when every publisher
    offered the same; rclcpp's default (reliable, volatile) when none was recorded or the
    offers differ. The history is keep-last ``depth`` (discovery does not announce a
    publisher's depth, so none is recorded). A latched topic stays latched.
    """
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)

    profiles = list(offered_profiles)
    keys = {(p.reliability.name, p.durability.name, p.liveliness.name, p.deadline,
             p.lifespan) for p in profiles}
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth)
    if len(keys) != 1:
        return qos

    def duration(t) -> Duration:
        return Duration(seconds=t.sec, nanoseconds=t.nsec)

    first = profiles[0]
    policy = {"SYSTEM_DEFAULT": "SYSTEM_DEFAULT", "UNKNOWN": "SYSTEM_DEFAULT"}
    qos.reliability = ReliabilityPolicy[policy.get(first.reliability.name,
                                                   first.reliability.name)]
    qos.durability = DurabilityPolicy[policy.get(first.durability.name, first.durability.name)]
    qos.liveliness = LivelinessPolicy[policy.get(first.liveliness.name, first.liveliness.name)]
    # rosbags stores "infinite" as the largest time; rclpy wants 0 there (its default).
    for name in ("deadline", "lifespan"):
        t = getattr(first, name)
        if 0 < t.sec < 2**31 - 1:
            setattr(qos, name, duration(t))
    return qos
