"""The strategy interface: how the incremental loop asks for a refined feature subset.

The loop (:mod:`pbd_learner.refinement`) owns the demonstrations and the bookkeeping of
Fig. 2 of the paper (test accuracy of the previous model on each new demonstration,
convergence). A strategy owns only the choice of the next subset and model, in
:meth:`Strategy.refine`.

Answering is a declared capability: a strategy that can use the instructor's answer to
"does feature F matter?" sets ``takes_feature_answers`` and implements :meth:`Strategy.tell`.
Callers (the loop, the learner node's question policy) read the flag, never probe for
methods.
"""
from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

from ..steps import Step

if TYPE_CHECKING:  # imported for annotations only, to keep this module dependency-free
    from ..dataset import Dataset
    from ..id3 import DecisionTree


@dataclass(frozen=True)
class Refinement:
    """What a strategy returns after one demonstration."""

    subset: tuple[str, ...]
    scores: tuple[float, ...]          # one per subset entry
    model: "DecisionTree"              # ID3 (or other) classifier over ``subset``
    train_accuracy: float
    steps: tuple[Step, ...] = ()
    # Other subsets of the same size that fit every demonstration equally well
    # (reported by strategies that can know it, such as ``exact``).
    alternatives: tuple[tuple[str, ...], ...] = field(default=())


class Strategy(abc.ABC):
    """Chooses the promising subset and model from all demonstrations so far."""

    name: ClassVar[str]
    #: Whether :meth:`tell` takes the instructor's answers to feature questions.
    takes_feature_answers: ClassVar[bool] = False

    @abc.abstractmethod
    def refine(self, data: "Dataset", previous: Refinement | None,
               test_accuracy: float | None) -> Refinement:
        """Return the refined subset and model.

        Parameters
        ----------
        data : Dataset
            Every instance seen so far, the newest demonstration included.
        previous : Refinement or None
            The result of the previous call, None on the first demonstration.
        test_accuracy : float or None
            ``previous.model``'s accuracy on the newest demonstration alone, before
            it was learnt from; None on the first demonstration.
        """

    def tell(self, feature: str, matters: bool) -> None:
        """Record the instructor's answer to "does ``feature`` matter?" (strategies with
        ``takes_feature_answers``); the next :meth:`refine` uses it."""
        raise ValueError(f"strategy {self.name!r} does not take feature answers")
