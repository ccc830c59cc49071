"""
``exact``: the smallest feature subset consistent with every demonstration.

After each demonstration the strategy computes *all* minimum consistent subsets (the
MIN-FEATURES bias; :mod:`pbd_learner.min_features`), reports the first in lexicographic
column order as the subset, and every other one as ``Refinement.alternatives``: while
there are alternatives, the demonstrations do not determine the feature set yet. The
model is the ID3 tree on the reported subset (100% training accuracy by construction).

Each feature's score is the share of the minimum subsets that contain it (1.0: every
explanation of the demonstrations needs it).

Known answers of the instructor ("does feature F matter?") constrain the search: pass
``required``/``excluded`` feature names to the constructor, or call :meth:`tell` between
demonstrations. A required feature is in the subset even if a smaller one exists without
it; an excluded one is never used.

The search is incremental: its state (the pool of difference sets, or the MILP's constraints, and
the last answer) is kept between calls and reset when the data is not an extension of
the last data seen.
"""
from __future__ import annotations

from typing import Iterable

from ._base import every_allowed_feature, Refinement, Strategy
from ..dataset import Dataset
from ..focus import FocusSolver
from ..id3 import DecisionTree, training_accuracy
from ..milp import MilpSolver
from ..min_features import IncrementalMinFeatures, Known, NoConsistentSubset
from ..steps import Step


def feature_groups(names) -> list[str]:
    """
    Return the entity each feature describes.

    The part of its name before the first ``.`` (``object.size`` -> ``object``, ``place.size`` ->
    ``place``; no dot: one group).

    The grouping that makes the focus search fast (why: :mod:`pbd_learner.focus`).
    """
    return [n.split(".", 1)[0] if "." in n else "" for n in names]


class ExactStrategy(Strategy):
    """
    Minimum consistent subset with its ambiguity (``--strategy exact``).

    Parameters
    ----------
    method : {"auto", "focus", "milp"}
        The solver: "auto" and "focus" the grouped FOCUS search
        (:class:`~pbd_learner.focus.FocusSolver`, features grouped by
        :func:`feature_groups`), "milp" the lazy integer program
        (:class:`~pbd_learner.milp.MilpSolver`).
    max_alternatives : int
        Cap on the minimum subsets enumerated per update; a Step says when it was hit.
    required, excluded : iterables of feature names
        Instructor's answers: features known to matter / known to be irrelevant.

    """

    name = "exact"
    takes_feature_answers = True

    def __init__(self, method: str = "auto", max_alternatives: int = 100,
                 required: Iterable[str] = (), excluded: Iterable[str] = ()):
        if method not in ("auto", "focus", "milp"):
            raise ValueError(f"method must be 'auto', 'focus' or 'milp', not {method!r}")
        if int(max_alternatives) < 1:
            raise ValueError("max_alternatives must be at least 1")
        self.method = method
        self.max_alternatives = int(max_alternatives)
        self.known = Known(frozenset(required), frozenset(excluded))
        self._search: IncrementalMinFeatures | None = None
        self._names: tuple[str, ...] = ()

    def tell(self, feature: str, matters: bool) -> None:
        """Record the instructor's answer to "does ``feature`` matter?"."""
        self.known = self.known.told(feature, matters)

    def _solver(self, names: tuple[str, ...]) -> MilpSolver | FocusSolver:
        """Return a fresh solver of ``method`` for features ``names``."""
        return MilpSolver() if self.method == "milp" else FocusSolver(feature_groups(names))

    def refine(self, data: Dataset, previous: Refinement | None,
               test_accuracy: float | None) -> Refinement:
        if self._search is None or self._names != data.feature_names:
            self._search = IncrementalMinFeatures(self._solver(data.feature_names),
                                                  self.max_alternatives)
            self._names = data.feature_names
        names = data.feature_names
        try:
            result = self._search.update(
                data.X, data.y, required=data.index(sorted(self.known.required)),
                excluded=data.index(sorted(self.known.excluded)))
        except NoConsistentSubset as err:
            self._search = None
            return every_allowed_feature(data, self.known.excluded, Step(
                "exact", "info", "", "consistency", float("nan"), f"no consistent subset: {err}"))
        subsets = [tuple(names[j] for j in s) for s in result.subsets]
        subset = subsets[0]
        share = {f: sum(f in s for s in subsets) / len(subsets) for f in subset}
        steps = []
        for f in subset:
            known = " (instructor: matters)" if f in self.known.required else ""
            steps.append(Step("exact", "select", f, "min_features", share[f],
                              f"in {share[f]:.0%} of the {len(subsets)} smallest consistent "
                              f"subsets of size {result.size}{known}"))
        n_alt = len(subsets) - 1
        more = "" if result.complete else f" (enumeration capped at {self.max_alternatives}: " \
                                          "there may be more)"
        steps.append(Step("exact", "info", "", "alternatives", float(n_alt),
                          ("unique: no other subset of this size fits every demonstration"
                           if result.unique else
                           f"{n_alt} other subsets of size {result.size} fit every "
                           f"demonstration equally{more}") + f"; method {result.method}"))
        model = DecisionTree.fit(data, subset)
        return Refinement(subset=subset, scores=tuple(share[f] for f in subset), model=model,
                          train_accuracy=training_accuracy(data, subset), steps=tuple(steps),
                          alternatives=tuple(subsets[1:]))
