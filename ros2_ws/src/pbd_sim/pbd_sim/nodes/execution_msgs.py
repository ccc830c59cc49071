"""
Between the executor's plain values and ``pbd_msgs`` messages.

A ``TaskModel`` as the score of :func:`pbd_sim.execution.plan_execution` and as its
:func:`~pbd_sim.execution_record.model_key`; a plan's :class:`~pbd_sim.execution.Decision`
and the world's move outcome as an ``ExecutedPlacement``; a ``Judge`` request or a
``Judgment`` as a :class:`~pbd_sim.execution_record.Verdict` and back; a correction record
(:func:`pbd_sim.matching_task.correction_record`) as a ``Demonstration``.
"""
from __future__ import annotations

from std_msgs.msg import Header

from pbd_learner.id3 import DecisionTree
from pbd_msgs.msg import Correction, Demonstration, ExecutedPlacement, Instance, Judgment

from ..execution import Decision
from ..execution_record import model_key, Verdict
from ..matching_task import ATTRIBUTES, FEATURE_NAMES


def tree_score(model):
    """``score(block, place)`` of a TaskModel: the positive fraction of the reached node."""
    tree = DecisionTree.from_nodes(model.tree, FEATURE_NAMES)

    def score(block, place) -> float:
        row = [block.attributes[a] for a in ATTRIBUTES] + [place.attributes[a] for a in ATTRIBUTES]
        return float(tree.predict_proba_values([row])[0])
    return score


def key_of(model) -> str:
    """Return the :func:`~pbd_sim.execution_record.model_key` of a TaskModel."""
    return model_key(model.strategy, model.last_demonstration_id, model.subset,
                     [a.features for a in model.alternatives])


def executed_placement(decision: Decision, outcome=None) -> ExecutedPlacement:
    """Return what became of a block: its decision and its move's ``MoveOutcome`` (if any)."""
    placed = ExecutedPlacement(block_id=decision.block_id, place_id=decision.place_id or "",
                               confidence=decision.confidence, decision=decision.kind)
    if outcome is not None:
        placed.moved = outcome.moved
        placed.error = "" if outcome.success else outcome.message
    return placed


def verdict_from_msg(msg, stamp) -> Verdict:
    """Return the verdict of a ``Judge`` request or a ``Judgment``, taken at ``stamp`` (a Time)."""
    return Verdict(msg.execution_id, msg.correct, msg.comment,
                   tuple((c.block_id, c.place_id) for c in msg.corrections),
                   (stamp.sec, stamp.nanosec))


def judgment_msg(verdict: Verdict, session_id: str = "") -> Judgment:
    """Return the ``Judgment`` of a verdict (stamped when it was taken), of ``session_id``."""
    header = Header()
    header.stamp.sec, header.stamp.nanosec = verdict.stamp
    return Judgment(
        header=header, execution_id=verdict.execution_id, correct=verdict.correct,
        comment=verdict.comment, session_id=session_id,
        corrections=[Correction(block_id=b, place_id=q) for b, q in verdict.corrections])


def correction_msg(record: dict, stamp, session_id: str = "") -> Demonstration:
    """Return a correction record as the partial ``Demonstration`` the learner learns from."""
    return Demonstration(
        session_id=session_id,
        header=Header(stamp=stamp), demonstration_id=record["demonstration_id"],
        scene_id=record["scene_id"], instructor="correction", feature_names=record["features"],
        instances=[Instance(block_id=b, place_id=q, values=v, label=y)
                   for b, q, v, y in zip(record["blocks"], record["places"],
                                         record["instances"], record["labels"])])
