"""
The incremental learning loop of Fig. 2: one update per demonstration.

For demonstration n the loop

1. checks the demonstration against the earlier ones (same feature names, rows of the
   right length, labels 0/1) -- a rejected demonstration changes nothing;
2. for n > 1, measures the *testing accuracy*: the previous model's accuracy on the new
   demonstration alone, before learning from it (values never seen before fall back to
   the reached node's majority label);
3. adds it to the data and asks the strategy for the refined subset and model;
4. reports ``converged`` when the testing and training accuracies are both 100%.

What happens in step 3 is the strategy's business (:mod:`pbd_learner.strategies`); the paper's
method is ``paper`` (:mod:`pbd_learner.strategies.paper`). Nothing here is random, so
replaying the same demonstrations (:meth:`IncrementalLearner.replay`) rebuilds the
identical model -- which is how the learner node restores itself from its stored
demonstrations.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Hashable, Iterable, Mapping, Sequence

import numpy as np

from .dataset import Dataset, DatasetError
from .id3 import DecisionTree
from .steps import Step
from .strategies import make_strategy, Refinement, Strategy, Suspect

__all__ = ["Update", "IncrementalLearner"]


@dataclass(frozen=True)
class Update:
    """The learner's state after one demonstration (mirrors ``pbd_msgs/TaskModel``)."""

    demonstration: int                  # 1-based count of demonstrations learnt
    subset: tuple[str, ...]
    scores: tuple[float, ...]
    train_accuracy: float
    test_accuracy: float | None         # None for the first demonstration
    converged: bool
    steps: tuple[Step, ...]
    alternatives: tuple[tuple[str, ...], ...]
    model: DecisionTree
    suspects: tuple[Suspect, ...] = ()
    certain: bool = True                # False: stopped at a deadline (see Refinement)
    cost: float = float("nan")
    cost_lower_bound: float = float("nan")

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON line ``./pbd learn`` prints for this demonstration."""
        return {"demonstration": self.demonstration, "subset": list(self.subset),
                "train_accuracy": self.train_accuracy, "test_accuracy": self.test_accuracy,
                "converged": self.converged, "steps": [s.to_dict() for s in self.steps],
                "alternatives": [list(a) for a in self.alternatives],
                "suspects": [s.to_dict() for s in self.suspects]}


class IncrementalLearner:
    """
    Feeds demonstrations one by one to a refinement strategy.

    Parameters
    ----------
    strategy : str or Strategy
        A registered strategy name (``"paper"``, ...) or an instance.
    **params
        Passed to the strategy's constructor when ``strategy`` is a name.

    """

    def __init__(self, strategy: str | Strategy = "paper", **params: Any):
        if isinstance(strategy, Strategy):
            if params:
                raise TypeError("strategy parameters need a strategy name, not an instance")
            self.strategy = strategy
        else:
            self.strategy = make_strategy(strategy, **params)
        self.data: Dataset | None = None
        self.refinement: Refinement | None = None
        # Only the newest update and a count: the data are in ``data``, and a session's
        # record is its store's. Keeping every update (with its tree) and a copy of every
        # demonstration's rows grew a learner by about 100 objects a demonstration, and
        # Python's full garbage collections with it.
        self.last: Update | None = None
        self.demonstrations = 0

    @property
    def strategy_name(self) -> str:
        return self.strategy.name

    @property
    def model(self) -> DecisionTree | None:
        return self.refinement.model if self.refinement else None

    def add_demonstration(self, feature_names: Sequence[str],
                          rows: Sequence[Sequence[Hashable]],
                          labels: Sequence[int], *, demonstration_id: str | None = None,
                          blocks: Sequence[str] | None = None,
                          places: Sequence[str] | None = None) -> Update:
        """
        Learn from one demonstration.

        ``blocks`` and ``places`` name each instance's block and place (the placements a noise-
        aware strategy may suspect).

        Raises :class:`~pbd_learner.dataset.DatasetError`, changing nothing, if invalid.
        """
        data = self.data if self.data is not None else Dataset.empty(feature_names)
        y = data.validate(feature_names, rows, labels, blocks, places)
        seen = data.code_counts()
        mark = data.mark()
        codes = data.append(feature_names, rows, labels, demonstration_id=demonstration_id,
                            blocks=blocks, places=places)
        try:
            test_accuracy = None
            if self.refinement is not None:
                # the new rows as the previous model sees them: values new to a column
                # (codes given by this append) are -1, as data.encode(rows) would say
                test_accuracy = self.refinement.model.accuracy(np.where(codes < seen, codes, -1),
                                                               y)
            refinement = self.strategy.refine(data, self.refinement, test_accuracy)
        except Exception:
            data.rollback(mark)   # leave the learner as it was
            raise
        # Code books only grow, so extra codes from a failed call are harmless.
        self.data, self.refinement = data, refinement
        self.demonstrations += 1
        return self._record(refinement, self.demonstrations,
                            None if test_accuracy is None else float(test_accuracy))

    def tell(self, feature: str, matters: bool) -> Update:
        """
        Take the instructor's answer to "does ``feature`` matter?"; relearn and return the update.

        Only strategies with ``takes_feature_answers`` take answers (``exact``). The new
        update keeps the demonstration count and the testing accuracy of the last one;
        ValueError (nothing changed) for a strategy without answers, an unknown feature
        or no demonstration yet.
        """
        if not self.strategy.takes_feature_answers:
            raise ValueError(f"strategy {self.strategy_name!r} does not take feature answers")
        if self.data is None or self.last is None:
            raise ValueError("no demonstration yet: nothing to relearn")
        if feature not in self.data.feature_names:
            raise ValueError(f"unknown feature {feature!r}")
        self.strategy.tell(feature, bool(matters))
        self.refinement = self.strategy.refine(self.data, self.refinement,
                                               self.last.test_accuracy)
        return self._record(self.refinement, self.last.demonstration, self.last.test_accuracy)

    def tell_placement(self, demonstration_id: str, block_id: str, mistake: bool) -> Update:
        """
        Take the instructor's answer about a placement; relearn and return the update.

        The answer is ``mistake`` (leave it out) or not (intended: keep it as hard evidence), as
        :meth:`tell` does. ValueError (nothing changed) for a strategy without placement answers,
        an unknown placement or no demonstration yet.
        """
        if not self.strategy.takes_placement_answers:
            raise ValueError(f"strategy {self.strategy_name!r} does not take answers about "
                             f"placements")
        if self.data is None or self.last is None:
            raise ValueError("no demonstration yet: nothing to relearn")
        if self.data.unit_of(demonstration_id, block_id) is None:
            raise ValueError(f"no block {block_id!r} in demonstration {demonstration_id!r}")
        self.strategy.tell_placement(demonstration_id, block_id, bool(mistake))
        self.refinement = self.strategy.refine(self.data, self.refinement,
                                               self.last.test_accuracy)
        return self._record(self.refinement, self.last.demonstration, self.last.test_accuracy)

    def _record(self, refinement: Refinement, demonstration: int,
                test_accuracy: float | None) -> Update:
        """Build an :class:`Update` from the strategy's refinement (the one place one is built)."""
        update = Update(
            demonstration=demonstration, subset=tuple(refinement.subset),
            scores=tuple(refinement.scores), train_accuracy=float(refinement.train_accuracy),
            test_accuracy=test_accuracy,
            converged=(test_accuracy == 1.0 and refinement.train_accuracy == 1.0),
            steps=tuple(refinement.steps), alternatives=tuple(refinement.alternatives),
            model=refinement.model, suspects=tuple(refinement.suspects),
            certain=refinement.certain, cost=float(refinement.cost),
            cost_lower_bound=float(refinement.cost_lower_bound))
        self.last = update
        return update

    def add_record(self, record: Mapping[str, Any]) -> Update:
        """
        Learn from a ``{"features", "instances", "labels"}`` mapping (``add_demonstration``).

        Optional keys: ``"demonstration_id"``, ``"blocks"`` and ``"places"``.
        """
        try:
            return self.add_demonstration(record["features"], record["instances"],
                                          record["labels"],
                                          demonstration_id=record.get("demonstration_id"),
                                          blocks=record.get("blocks"),
                                          places=record.get("places"))
        except KeyError as err:
            raise DatasetError(f"missing key {err.args[0]!r}") from None

    @classmethod
    def replay(cls, demonstrations: Iterable[Mapping[str, Any] | tuple],
               strategy: str | Strategy = "paper", **params: Any) -> "IncrementalLearner":
        """Return a learner fed ``demonstrations`` in order: records or (names, rows, labels)."""
        learner = cls(strategy, **params)
        for demo in demonstrations:
            if isinstance(demo, Mapping):
                learner.add_record(demo)
            else:
                learner.add_demonstration(*demo)
        return learner
