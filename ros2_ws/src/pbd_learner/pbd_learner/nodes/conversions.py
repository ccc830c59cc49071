"""Between pbd_msgs messages and the plain-Python learning library."""
from __future__ import annotations

import math
import struct

from pbd_msgs.msg import (DecisionNode, Demonstration, DemonstrationHistory,
                          DemonstrationRecord, FeatureDomain, FeatureSchema as FeatureSchemaMsg,
                          FeatureSubset, LearningStep, PlacementRecord,
                          Question as QuestionMsg, Suspect as SuspectMsg, TaskModel)

from ..id3 import DecisionTree
from ..questions import FEATURE, PLACEMENT, Question
from ..refinement import Update
from ..schema import DemonstrationInput, FeatureSchema, SchemaError
from ..session import DemonstrationView
from ..steps import Step


def demonstration_arrays(msg: Demonstration) -> tuple[list[str], list[list[str]], list[int]]:
    """(feature names, rows of values, labels) of a Demonstration message."""
    return (list(msg.feature_names), [list(inst.values) for inst in msg.instances],
            [int(inst.label) for inst in msg.instances])


def demonstration_placements(msg: Demonstration) -> tuple[list[str] | None, list[str] | None]:
    """
    (each instance's block, each instance's place) of a Demonstration message.

    None for a list the message leaves empty (then each instance is a placement of its own).
    """
    blocks = [inst.block_id for inst in msg.instances]
    places = [inst.place_id for inst in msg.instances]
    return (blocks if any(blocks) else None), (places if any(places) else None)


def demonstration_input(msg: Demonstration) -> DemonstrationInput:
    """
    Return all of a Demonstration message, unchecked, as plain Python.

    ``blocks`` (``places``) is None when no instance names one, as
    :func:`demonstration_placements` has it.
    """
    blocks, places = demonstration_placements(msg)
    return DemonstrationInput(
        demonstration_id=msg.demonstration_id, feature_names=tuple(msg.feature_names),
        rows=tuple(tuple(inst.values) for inst in msg.instances),
        labels=tuple(int(inst.label) for inst in msg.instances),
        blocks=None if blocks is None else tuple(blocks),
        places=None if places is None else tuple(places),
        instructor=msg.instructor, scene_id=msg.scene_id)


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


def schema_to_msg(schema: FeatureSchema) -> FeatureSchemaMsg:
    """Return the FeatureSchema message declaring ``schema`` (with its content hash)."""
    return FeatureSchemaMsg(
        schema_id=schema.schema_id, feature_names=list(schema.feature_names),
        domains=[FeatureDomain(name=n, values=list(d))
                 for n, d in zip(schema.feature_names, schema.domains)],
        one_positive_per_block=schema.one_positive_per_block)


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
            raise SchemaError(f"schema: domain {j} is named {domain.name[:40]!r}, not "
                              f"{name[:40]!r}")
    schema = FeatureSchema.make(names, [list(d.values) for d in msg.domains],
                                msg.one_positive_per_block)
    if msg.schema_id and msg.schema_id != schema.schema_id:
        raise SchemaError(f"schema id {msg.schema_id[:40]!r} is not the hash of its content "
                          f"({schema.schema_id})")
    return schema


def step_to_msg(step: Step) -> LearningStep:
    return LearningStep(phase=step.phase, action=step.action, feature=step.feature,
                        criterion=step.criterion, score=float(step.score), reason=step.reason)


def update_to_msg(update: Update, *, strategy: str, revision: int,
                  last_demonstration_id: str) -> TaskModel:
    """Return the TaskModel message describing a learner update."""
    msg = TaskModel()
    msg.revision = revision
    msg.strategy = strategy
    msg.subset = list(update.subset)
    msg.scores = [float(s) for s in update.scores]
    msg.train_accuracy = float(update.train_accuracy)
    msg.has_test_accuracy = update.test_accuracy is not None
    msg.test_accuracy = math.nan if update.test_accuracy is None else float(update.test_accuracy)
    msg.demonstrations = update.demonstration
    msg.converged = bool(update.converged)
    msg.tree = [DecisionNode(**node) for node in update.model.to_nodes()]
    msg.steps = [step_to_msg(s) for s in update.steps]
    msg.alternatives = [FeatureSubset(features=list(a)) for a in update.alternatives]
    msg.suspects = [SuspectMsg(demonstration_id=s.demonstration_id, block_id=s.block_id,
                               place_id=s.place_id, suggested_place_id=s.suggested_place_id,
                               confidence=float(s.confidence)) for s in update.suspects]
    msg.last_demonstration_id = last_demonstration_id
    return msg


def question_to_msg(question: Question | None) -> QuestionMsg:
    """Return the Question message of the open question (an empty id for none)."""
    if question is None:
        return QuestionMsg(kind=QuestionMsg.KIND_NONE, reason="no open question")
    kind = {FEATURE: QuestionMsg.KIND_FEATURE, PLACEMENT: QuestionMsg.KIND_PLACEMENT}
    return QuestionMsg(question_id=question.question_id, kind=kind[question.kind],
                       text=question.text, reason=question.reason, feature=question.feature,
                       demonstration_id=question.demonstration_id, block_id=question.block_id,
                       place_id=question.place_id,
                       suggested_place_id=question.suggested_place_id,
                       confidence=float(question.confidence))


def history_to_msg(history: list[DemonstrationView]) -> DemonstrationHistory:
    """Return the DemonstrationHistory message of the session's history."""
    return DemonstrationHistory(demonstrations=[
        DemonstrationRecord(
            demonstration_id=d.demonstration_id, instructor=d.instructor,
            scene_id=d.scene_id, retracted=d.retracted,
            placements=[PlacementRecord(block_id=p.block_id, place_id=p.place_id,
                                        retracted=p.retracted, suspected=p.suspected,
                                        suggested_place_id=p.suggested_place_id,
                                        confidence=float(p.confidence), answer=p.answer)
                        for p in d.placements])
        for d in history])


def tree_from_msg(msg: TaskModel, feature_names) -> DecisionTree:
    """Rebuild the model's decision tree to evaluate rows ordered like ``feature_names``."""
    return DecisionTree.from_nodes(msg.tree, feature_names)
