"""
The strategy interface: how the incremental loop asks for a refined feature subset.

The loop (:mod:`pbd_learner.refinement`) owns the demonstrations and the bookkeeping of
Fig. 2 of the paper (test accuracy of the previous model on each new demonstration,
convergence). A strategy owns only the choice of the next subset and model, in
:meth:`Strategy.refine`.

Answering is a declared capability: a strategy that can use the instructor's answer to
"does feature F matter?" sets ``takes_feature_answers`` and implements :meth:`Strategy.tell`;
one that suspects placements of being mistakes (and so can be told "that was a mistake"
or "that was intended") sets ``takes_placement_answers`` and implements
:meth:`Strategy.tell_placement`. Callers (the loop, the question policy) read the flags,
never probe for methods.
"""
from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import ClassVar, Iterable, TYPE_CHECKING

from ..id3 import DecisionTree, training_accuracy
from ..steps import Step

if TYPE_CHECKING:  # imported for annotations only
    from ..dataset import Dataset


@dataclass(frozen=True)
class Suspect:
    """
    A placement the strategy believes was a mistake.

    ``place_id`` is where the instructor put the block, ``suggested_place_id`` where the
    rest of the evidence points ("" when the model names no place), ``confidence`` the
    strategy's probability that it was a mistake. ``rivals`` are the placements
    (demonstration id, block id) that equally cheap explanations suspect instead: one of
    them, or this one, is wrong, and the demonstrations cannot tell which yet.
    """

    demonstration_id: str
    block_id: str
    place_id: str
    suggested_place_id: str
    confidence: float
    rivals: tuple[tuple[str, str], ...] = ()

    def to_dict(self) -> dict:
        return {"demonstration_id": self.demonstration_id, "block_id": self.block_id,
                "place_id": self.place_id, "suggested_place_id": self.suggested_place_id,
                "confidence": self.confidence, "rivals": [list(r) for r in self.rivals]}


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
    # Placements believed to be mistakes, most confident first (``robust``).
    suspects: tuple[Suspect, ...] = field(default=())
    # False when the search stopped at its deadline: the subset is the best one found,
    # not proven best; ``cost`` (bits) is its cost and ``cost_lower_bound`` a proven lower
    # bound on the least cost (``robust``; NaN for strategies without costs).
    certain: bool = True
    cost: float = float("nan")
    cost_lower_bound: float = float("nan")


class Strategy(abc.ABC):
    """Chooses the promising subset and model from all demonstrations so far."""

    name: ClassVar[str]
    #: Whether :meth:`tell` takes the instructor's answers to feature questions.
    takes_feature_answers: ClassVar[bool] = False
    #: Whether :meth:`tell_placement` takes answers about suspected placements.
    takes_placement_answers: ClassVar[bool] = False
    #: Whether the constructor takes ``deadline`` (seconds per update, None: no limit),
    #: and the attribute of that name may be changed between updates.
    takes_deadline: ClassVar[bool] = False

    @abc.abstractmethod
    def refine(self, data: "Dataset", previous: Refinement | None,
               test_accuracy: float | None) -> Refinement:
        """
        Return the refined subset and model.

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
        """
        Record the instructor's answer to "does ``feature`` matter?".

        For strategies with ``takes_feature_answers``; the next :meth:`refine` uses it.
        """
        raise ValueError(f"strategy {self.name!r} does not take feature answers")

    def tell_placement(self, demonstration_id: str, block_id: str, mistake: bool) -> None:
        """
        Record the instructor's answer about a placement.

        A mistake (leave it out) or intended (keep it as hard evidence); strategies with
        ``takes_placement_answers``.
        """
        raise ValueError(f"strategy {self.name!r} does not take answers about placements")


def every_allowed_feature(data: "Dataset", excluded: Iterable[str], step: Step) -> Refinement:
    """
    Return the refinement for demonstrations that nothing explains: every allowed feature.

    Contradictory demonstrations (the same instance positive and negative, say): no subset
    is consistent, so the subset is every feature not ``excluded`` and the model the ID3
    tree on it, as faithful to them as a tree can be. The scores are NaN (there are no
    subsets to count a feature in); ``step`` says why.
    """
    excluded = set(excluded)
    subset = tuple(f for f in data.feature_names if f not in excluded)
    return Refinement(subset=subset, scores=tuple(float("nan") for _ in subset),
                      model=DecisionTree.fit(data, subset),
                      train_accuracy=training_accuracy(data, subset), steps=(step,))
