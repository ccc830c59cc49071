"""
Between the executor's plain values and ``pbd_msgs`` messages.

A ``TaskModel`` as the score of :func:`pbd_sim.execution.plan_execution` and as its
:func:`~pbd_sim.execution_record.model_key`; a plan's :class:`~pbd_sim.execution.Decision`
and the world's move outcome as an ``ExecutedPlacement``; a ``Judge`` request or a
``Judgment`` as a :class:`~pbd_sim.execution_record.Verdict` and back; a correction record
(:func:`pbd_sim.matching_task.correction_record`) as a ``Demonstration``; a plan's
:class:`~pbd_sim.seen_execution.Move` as the poses of a ``PlaceBlocks`` goal; the world's
truth after an execution, and the robot's belief, in the ``ExecutedPlacement`` fields; the
world's ``PlaceBlocks`` result checked.
"""
from __future__ import annotations

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Point
from std_msgs.msg import Header

from pbd_learner.id3 import DecisionTree
from pbd_msgs.action import ExecuteModel
from pbd_msgs.msg import (Correction, Demonstration, ExecutedPlacement, ExecutionReport, Instance,
                          Judgment)
from pbd_tools.protocol import ProtocolError

from .scene_msgs import pose_msg
from ..execution import Decision
from ..execution_record import model_key, Verdict
from ..matching_task import ATTRIBUTES, FEATURE_NAMES
from ..seen_execution import Belief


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


def move_poses(moves, block_ids) -> tuple[list, list]:
    """Return the pick and place poses of a PlaceBlocks goal (empty lists without ``moves``)."""
    if not moves:
        return [], []
    return ([pose_msg(moves[b].pick) for b in block_ids],
            [pose_msg(moves[b].release) for b in block_ids])


def world_truth(scene_msg, outcomes) -> dict[str, tuple[str | None, Point]]:
    """
    Return block id -> (place it rests on or None, position) by the world, after ``outcomes``.

    ``scene_msg`` is the refreshed scene (every block at home, on no place); each
    ``MoveOutcome`` tells which block its move moved (its placement), where that block
    came to rest and on which place (``rests_on``).
    """
    truth = {b.id: (None, b.pose.position) for b in scene_msg.blocks}
    for outcome in outcomes:
        moved = outcome.placement.block_id
        if outcome.moved and moved in truth:
            truth[moved] = (outcome.rests_on or None, outcome.placement.final_pose.position)
    return truth


def add_beliefs(placements, truth, beliefs: list[Belief] | None = None) -> int:
    """
    Fill each placement's believed and true fields; return how many disagree.

    ``beliefs`` None (``source:=truth``): the robot takes the world's word.
    """
    believed = {b.block_id: b for b in beliefs} if beliefs is not None else None
    disagreements = 0
    for p in placements:
        place, position = truth.get(p.block_id, (None, Point()))
        p.true_place_id, p.true_position = place or "", position
        if believed is None:
            p.believed_place_id, p.believed_seen, p.believed_position = (
                p.true_place_id, True, position)
            continue
        b = believed.get(p.block_id) or Belief(p.block_id, None, None, place,
                                               f"no belief about {p.block_id}")
        p.believed_place_id = b.believed_place or ""
        p.believed_seen = b.believed_position is not None
        if b.believed_position is not None:
            p.believed_position = Point(x=b.believed_position[0], y=b.believed_position[1],
                                        z=b.believed_position[2])
        p.disagreement = b.disagreement[:512]
        disagreements += bool(b.disagreement)
    return disagreements


def check_world_result(status: int, result, moves: int) -> None:
    """
    Raise ProtocolError unless the world's ``place_blocks`` goal ended as one may.

    Succeeded, aborted (a move failed: its outcome says how) or canceled; and with all
    ``moves`` made unless canceled.
    """
    if status not in (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_ABORTED,
                      GoalStatus.STATUS_CANCELED):
        raise ProtocolError(f"place the blocks: the world ended the goal with status "
                            f"{status}: {result.message}")
    if len(result.moves) < moves and status != GoalStatus.STATUS_CANCELED:
        raise ProtocolError(f"place the blocks: the world made {len(result.moves)} "
                            f"of {moves} moves: {result.message}")


def ended(end, revision: int, message: str) -> ExecuteModel.Result:
    """End a goal that moved nothing by ``end`` (its handle's abort or canceled)."""
    end()
    return ExecuteModel.Result(report=ExecutionReport(model_revision=revision, success=False,
                                                      message=message))
