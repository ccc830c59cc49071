"""
The paper's strategy: CMIM forward selection plus SU backward selection (Fig. 2).

After each demonstration:

* first demonstration, or testing accuracy below 100%: SFS adds CMIM's best features to
  the previous subset until the ID3 model reaches 100% training accuracy (or no feature
  is left); then, as the paper does after the first demonstration, SBS prunes it
  (``sbs_after_sfs=False`` skips that pruning);
* testing accuracy 100%: the model is refit on all demonstrations with the same subset and
  SBS removes redundant features that training accuracy does not need. (A subset whose
  model was right on every instance is consistent, so the refit stays at 100%; should it
  not, SFS runs first.)
"""
from __future__ import annotations

from ._base import Refinement, Strategy
from ..backward_selection import backward_select
from ..dataset import Dataset
from ..forward_selection import forward_select
from ..id3 import DecisionTree, training_accuracy
from ..steps import Step


class PaperStrategy(Strategy):
    """CMIM-SFS / SU-SBS refinement of Fig. 2 (``--strategy paper``)."""

    name = "paper"
    # The forward criterion; subclasses swap it and keep the rest of the loop.
    forward = staticmethod(forward_select)

    def __init__(self, sbs_after_sfs: bool = True):
        self.sbs_after_sfs = bool(sbs_after_sfs)

    def refine(self, data: Dataset, previous: Refinement | None,
               test_accuracy: float | None) -> Refinement:
        subset = tuple(previous.subset) if previous else ()
        scores = tuple(previous.scores) if previous else ()
        steps: list[Step] = []
        passed = test_accuracy == 1.0
        if previous is None:
            steps.append(Step("sfs", "info", "", "", float("nan"),
                              "first demonstration: forward selection from the empty subset"))
        elif passed:
            steps.append(Step("sbs", "info", "", "test_accuracy", 1.0,
                              "the previous model classified the new demonstration correctly: "
                              "backward selection"))
        else:
            steps.append(Step("sfs", "info", "", "test_accuracy", float(test_accuracy),
                              f"testing accuracy {test_accuracy:.3f} < 1: forward selection "
                              "from the previous subset"))
        accuracy = training_accuracy(data, subset)
        run_sbs = passed or self.sbs_after_sfs
        if accuracy < 1.0:
            fwd = self.forward(data, subset, scores)
            subset, scores, accuracy = fwd.subset, fwd.scores, fwd.train_accuracy
            steps.extend(fwd.steps)
        elif previous is None:
            steps.append(Step("sfs", "info", "", "train_accuracy", 1.0,
                              "every instance has the same label: the empty subset fits"))
        elif not passed:
            steps.append(Step("sfs", "info", "", "train_accuracy", 1.0,
                              "the refit on the previous subset already fits every "
                              "demonstration: nothing to add"))
        if run_sbs and accuracy == 1.0:
            bwd = backward_select(data, subset)
            score_of = dict(zip(subset, scores))
            subset = bwd.subset
            scores = tuple(score_of[f] for f in subset)
            steps.extend(bwd.steps)
        model = DecisionTree.fit(data, subset)   # the one tree grown per update
        return Refinement(subset=tuple(subset), scores=tuple(scores), model=model,
                          train_accuracy=accuracy, steps=tuple(steps))
