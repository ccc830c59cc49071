"""``jmi``: interaction-aware forward selection plus the paper's backward selection.

The loop of Fig. 2 is unchanged (see :mod:`pbd_learner.strategies.paper`): the subset is
grown when the previous model failed on the new demonstration (or on the first one) and
pruned by the paper's SU/Markov-blanket SBS while training accuracy stays at 100%. Only
the forward criterion differs: :func:`~pbd_learner.interaction_selection.interaction_forward_select`
adds complementary *pairs* that CMIM cannot see.
"""
from __future__ import annotations

from ..backward_selection import backward_select
from ..dataset import Dataset
from ..id3 import DecisionTree, training_accuracy
from ..interaction_selection import interaction_forward_select
from ..strategy import Refinement, Step, Strategy, register


@register
class JMIStrategy(Strategy):
    """Pair-aware SFS / SU-SBS refinement (``--strategy jmi``)."""

    name = "jmi"

    def refine(self, data: Dataset, previous: Refinement | None,
               test_accuracy: float | None) -> Refinement:
        subset = tuple(previous.subset) if previous else ()
        scores = tuple(previous.scores) if previous else ()
        steps: list[Step] = []
        accuracy = training_accuracy(data, subset)
        if accuracy < 1.0:
            fwd = interaction_forward_select(data, subset, scores)
            subset, scores, accuracy = fwd.subset, fwd.scores, fwd.train_accuracy
            steps.extend(fwd.steps)
        else:
            steps.append(Step("jmi", "info", "", "train_accuracy", 1.0,
                              "the previous subset still fits every demonstration"))
        if accuracy == 1.0:
            bwd = backward_select(data, subset)
            score_of = dict(zip(subset, scores))
            subset = bwd.subset
            scores = tuple(score_of[f] for f in subset)
            steps.extend(bwd.steps)
        model = DecisionTree.fit(data, subset)
        return Refinement(subset=tuple(subset), scores=tuple(scores), model=model,
                          train_accuracy=accuracy, steps=tuple(steps))
