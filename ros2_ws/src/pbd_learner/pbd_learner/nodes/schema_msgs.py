"""
Between the schema and demonstration messages and :mod:`pbd_learner.schema`.

Light on purpose (pbd_msgs and the schema checks only, none of the learners): the
observer imports it to declare its schema, and every millisecond of its start-up is
time the instructor may already be demonstrating in.

:func:`read_demonstration` is the intake of every node that takes demonstrations as
the learner does (the learner, the proposer): from the raw bytes of a subscription,
a demonstration too large counted and refused before it is built.
"""
from __future__ import annotations

from collections.abc import Container
import struct

from rclpy.serialization import deserialize_message

from pbd_msgs.msg import Demonstration, FeatureDomain, FeatureSchema as FeatureSchemaMsg
from pbd_tools.bounded import quote

from ..schema import check_size, DemonstrationInput, FeatureSchema, SchemaError


def demonstration_input(msg: Demonstration) -> DemonstrationInput:
    """
    Return all of a Demonstration message, unchecked, as plain Python.

    ``blocks`` (``places``) is None when no instance names one (then each instance is a
    placement of its own), as :func:`.conversions.demonstration_placements` has it.
    """
    blocks = tuple(inst.block_id for inst in msg.instances)
    places = tuple(inst.place_id for inst in msg.instances)
    return DemonstrationInput(
        demonstration_id=msg.demonstration_id, feature_names=tuple(msg.feature_names),
        rows=tuple(tuple(inst.values) for inst in msg.instances),
        labels=tuple(int(inst.label) for inst in msg.instances),
        blocks=blocks if any(blocks) else None, places=places if any(places) else None,
        instructor=msg.instructor, scene_id=msg.scene_id, session_id=msg.session_id)


def peek_demonstration(raw: bytes) -> tuple[str, int]:
    """
    Return (demonstration id, number of instances) of a serialized Demonstration.

    Read from the CDR bytes as a raw subscription delivers them, without building the
    message: turning 100,000 instances into Python objects takes seconds and hundreds
    of MB, only to refuse them. The fields before ``instances`` are the header (stamp,
    frame id), three strings and ``feature_names``; every length is a 4-byte-aligned
    uint32 (alignment counts from after the 4-byte encapsulation header, whose second
    byte says the byte order). ValueError for bytes that are not such a message.
    """
    order = "<" if raw[1:2] == b"\x01" else ">"
    pos = 4

    def u32() -> int:
        nonlocal pos
        pos = 4 + ((pos - 4 + 3) & ~3)
        try:
            (value,) = struct.unpack_from(order + "I", raw, pos)
        except struct.error as err:
            raise ValueError(f"not a serialized Demonstration: {err}") from None
        pos += 4
        return value

    def string() -> bytes:
        nonlocal pos
        n = u32()               # with its terminating NUL
        text, pos = raw[pos:pos + max(n - 1, 0)], pos + n
        return text

    u32(), u32(), string()      # header: stamp (sec, nanosec), frame_id
    demonstration_id = string()
    string(), string()          # scene_id, instructor
    for _ in range(u32()):
        string()                # feature_names
    return demonstration_id.decode("utf-8", "replace"), u32()


def read_demonstration(raw: bytes, max_instances: int, known: Container[str] = ()
                       ) -> tuple[DemonstrationInput, str] | None:
    """
    Return a serialized Demonstration as plain Python, and why it is refused ("": not yet).

    Counted first (:func:`peek_demonstration`): one of more than ``max_instances``
    instances is refused at once, as an empty demonstration of its id, without being
    built. None when its id is in ``known`` (taken already: sent again, not built
    again). ValueError for bytes that are no Demonstration (from a raw writer: for
    every other publisher DDS checks the type).
    """
    demo_id, instances = peek_demonstration(raw)
    if demo_id in known:
        return None
    try:
        check_size(instances, max_instances)
    except SchemaError as err:
        return DemonstrationInput(demo_id, (), (), ()), str(err)
    return demonstration_input(deserialize_message(raw, Demonstration)), ""


def schema_to_msg(schema: FeatureSchema) -> FeatureSchemaMsg:
    """Return the FeatureSchema message declaring ``schema`` (with its content hash)."""
    return FeatureSchemaMsg(
        schema_id=schema.schema_id, feature_names=list(schema.feature_names),
        domains=[FeatureDomain(name=n, values=list(d))
                 for n, d in zip(schema.feature_names, schema.domains)],
        one_positive_per_block=schema.one_positive_per_block,
        perceived_features=list(schema.perceived))


def schema_from_msg(msg: FeatureSchemaMsg) -> FeatureSchema:
    """
    Return the schema a FeatureSchema message declares; SchemaError for a bad one.

    Every domain must name its feature, in order; a ``schema_id`` that is set must be
    the hash of the content (an empty one is computed).
    """
    names = list(msg.feature_names)
    if len(msg.domains) != len(names):
        raise SchemaError(f"schema has {len(names)} feature names but {len(msg.domains)} "
                          "domains (one per feature)")
    for j, (name, domain) in enumerate(zip(names, msg.domains)):
        if domain.name != name:
            raise SchemaError(f"schema: domain {j} is named {quote(domain.name)}, not "
                              f"{quote(name)}")
    schema = FeatureSchema.make(names, [list(d.values) for d in msg.domains],
                                msg.one_positive_per_block, list(msg.perceived_features))
    if msg.schema_id and msg.schema_id != schema.schema_id:
        raise SchemaError(f"schema id {quote(msg.schema_id)} is not the hash of its content "
                          f"({schema.schema_id})")
    return schema
