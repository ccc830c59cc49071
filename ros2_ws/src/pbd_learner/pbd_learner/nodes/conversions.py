"""Between pbd_msgs messages and the plain-Python learning library."""
from __future__ import annotations

import math

from pbd_msgs.msg import (DecisionNode, Demonstration, FeatureSubset, LearningStep,
                          TaskModel)

from ..id3 import DecisionTree
from ..refinement import Update
from ..steps import Step


def demonstration_arrays(msg: Demonstration) -> tuple[list[str], list[list[str]], list[int]]:
    """(feature names, rows of values, labels) of a Demonstration message."""
    return (list(msg.feature_names), [list(inst.values) for inst in msg.instances],
            [int(inst.label) for inst in msg.instances])


def step_to_msg(step: Step) -> LearningStep:
    return LearningStep(phase=step.phase, action=step.action, feature=step.feature,
                        criterion=step.criterion, score=float(step.score), reason=step.reason)


def update_to_msg(update: Update, *, strategy: str, revision: int,
                  last_demonstration_id: str) -> TaskModel:
    """The TaskModel message describing a learner update."""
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
    msg.last_demonstration_id = last_demonstration_id
    return msg


def tree_from_msg(msg: TaskModel, feature_names) -> DecisionTree:
    """Rebuild the model's decision tree to evaluate rows ordered like ``feature_names``."""
    return DecisionTree.from_nodes(msg.tree, feature_names)
