"""Between pbd_msgs messages and the plain-Python learning library."""
from __future__ import annotations

import math

from pbd_msgs.msg import (DecisionNode, Demonstration, DemonstrationHistory,
                          DemonstrationRecord, FeatureSubset, LearningStep, PlacementRecord,
                          Question as QuestionMsg, Suspect as SuspectMsg, TaskModel)

from ..learning_session import DemonstrationView
from ..questions import FEATURE, PLACEMENT, Question
from ..refinement import Update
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


def demonstration_scores(msg: Demonstration) -> dict[str, dict[str, float]]:
    """
    Return object id -> {attribute: score} of a Demonstration's optional ``scores``.

    Unchecked (:func:`pbd_learner.reading_scores.check_scores` checks); an entry whose
    attributes and scores differ in length keeps the pairs both have.
    """
    return {entry.object_id: {a: float(s) for a, s in zip(entry.attributes, entry.scores)}
            for entry in msg.scores}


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
    msg.certain = bool(update.certain)
    msg.cost = float(update.cost)
    msg.cost_lower_bound = float(update.cost_lower_bound)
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
