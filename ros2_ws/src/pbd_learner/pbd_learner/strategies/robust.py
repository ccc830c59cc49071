"""
``robust``: the cheapest explanation of the demonstrations, mistaken placements included.

People misclick and misplace blocks. After each demonstration this strategy explains all
demonstrations as a small feature subset plus a few *suspected placements* (one block of
one demonstration: its positive instance and its negatives), by the objective of
:mod:`pbd_learner.explanations`:

    cost(S, M) = |S| * c_f + |M| * c_m  bits,
    c_f = log2((1 - pi) / pi),  c_m = log2((1 - eps) / eps)

the negative log posterior of "each feature matters with probability pi, each placement
is a mistake with probability eps", with every placement outside ``M`` consistent with
``S``. It finds every explanation of minimum cost, exactly; ties are reported as ties.
The defaults (``error_rate`` eps = 0.05, ``feature_prior`` pi = 0.005) make one feature
cost 7.64 bits and one suspect 4.25: a placement is suspected when that saves a
feature, and never two suspects where one feature would do. Explaining a mistake away
instead, with extra features that carve an exception for it, takes one feature or more
per mistake once the demonstrations hold a few examples of each type, so it costs more.
With no mistake, no placement's removal saves a feature and the answer is ``exact``'s:
the smallest consistent subsets, the first in column order reported, the others as
``alternatives``.

The search is that of :mod:`pbd_learner.explanations` (the clean minimum, then levels of
increasing cost), with a deadline (``deadline``; the learner node's default is 0.2 s)
over all of it: an update that reaches it reports the best explanation known (the clean
minimum, or the last update's subsets with the suspects the new data need), not
``certain``, with a proven lower bound on the least cost (the cost of the level being
searched, every cheaper one empty; or, stopped in the clean search, the cheapest level
not ruled out), and the next update carries on from that bound. ``search_steps`` sets
that limit in steps of the search instead (a node of either search), the same on every
machine (sweeps use it: ``pbd compare --search-steps``). ``solver="milp"`` runs the same
objective as an integer program (:mod:`pbd_learner.explanation_milp`; the same answers,
slower on the measured updates).

The model is the ID3 tree on the reported subset, fit to the placements not suspected
(its training accuracy, on those, is 100%). Each suspect carries where the block was
put, where the model puts it (``suggested_place_id``) and a confidence (the posterior
odds against keeping it, see :mod:`pbd_learner.explanations`).

The instructor's answers are knowledge: features that matter or not (``tell``), and
placements that were mistakes (left out) or intended (kept as hard evidence, never
suspected: ``tell_placement``).
"""
from __future__ import annotations

from typing import Iterable

import numpy as np

from ._base import every_allowed_feature, Refinement, Strategy, Suspect
from .exact import feature_groups
from ..dataset import Dataset
from ..explanations import ExplanationSearch, NoExplanation, Prices
from ..id3 import DecisionTree, training_accuracy
from ..min_features import Known
from ..search_budget import Budget, SolveBudget
from ..steps import Step


class RobustStrategy(Strategy):
    """
    Minimum-cost explanation with suspected placements (``--strategy robust``).

    Parameters
    ----------
    error_rate : float
        Prior probability that a placement is a mistake (eps).
    feature_prior : float
        Prior probability that a feature matters (pi).
    max_suspects : int
        Explanations with more suspected placements are not considered.
    max_alternatives : int
        Cap on the optimal explanations enumerated per update.
    required, excluded : iterables of feature names
        Features known to matter / known to be irrelevant.
    deadline : float or None
        Seconds an update may search (None, the default here: no limit, so that runs are
        reproducible; the learner node's ``deadline_ms`` is 200). At the deadline the
        update reports the cheapest explanation found, marked not certain, with a proven
        lower bound on the least cost; the next update carries on from there.
    search_steps : int or None
        The same limit counted in search steps instead of seconds (nodes of the clean
        search and of the search by levels, solves of the integer program): it stops at
        the same point on every machine, so a sweep keeps its results and no single run
        holds it up. Give it or ``deadline``, not both.
    solver : str
        ``"levels"`` (the search of :mod:`pbd_learner.explanations`, the default) or
        ``"milp"`` (the integer program of :mod:`pbd_learner.explanation_milp`: the same
        answers, measured slower, see results/speed/explanations.md).
    clock : callable, optional
        The deadline's clock (seconds); a test may pass its own.

    """

    name = "robust"
    takes_feature_answers = True
    takes_placement_answers = True
    takes_deadline = True

    def __init__(self, error_rate: float = 0.05, feature_prior: float = 0.005,
                 max_suspects: int = 16, max_alternatives: int = 100,
                 required: Iterable[str] = (), excluded: Iterable[str] = (),
                 deadline: float | None = None, solver: str = "levels", clock=None,
                 search_steps: int | None = None):
        self.prices = Prices.from_rates(feature_prior, error_rate)
        if deadline is not None and not deadline > 0:
            raise ValueError(f"deadline must be positive seconds or None, got {deadline}")
        if search_steps is not None and (isinstance(search_steps, bool)
                                         or not isinstance(search_steps, int)
                                         or search_steps < 1):
            raise ValueError(f"search_steps must be a whole number of at least 1 or None, "
                             f"got {str(search_steps)[:40]}")
        if deadline is not None and search_steps is not None:
            raise ValueError("give deadline (seconds) or search_steps, not both")
        self.deadline = None if deadline is None else float(deadline)
        self.search_steps = search_steps
        self.solver = solver
        self.clock = clock
        self.max_suspects = int(max_suspects)
        self.max_alternatives = int(max_alternatives)
        if self.max_alternatives < 1:
            raise ValueError("max_alternatives must be at least 1")
        self.known = Known(frozenset(required), frozenset(excluded))
        self.kept: set[tuple[str, str]] = set()       # (demonstration id, block id)
        self.mistakes: set[tuple[str, str]] = set()
        self._search: ExplanationSearch | None = None
        self._names: tuple[str, ...] = ()

    def tell(self, feature: str, matters: bool) -> None:
        self.known = self.known.told(feature, matters)

    def tell_placement(self, demonstration_id: str, block_id: str, mistake: bool) -> None:
        key = (demonstration_id, block_id)
        (self.mistakes if mistake else self.kept).add(key)
        (self.kept if mistake else self.mistakes).discard(key)

    def refine(self, data: Dataset, previous: Refinement | None,
               test_accuracy: float | None) -> Refinement:
        names = data.feature_names
        if self._search is None or self._names != names:
            groups = feature_groups(names)
            ids = {g: i for i, g in enumerate(dict.fromkeys(groups))}
            self._search = ExplanationSearch([ids[g] for g in groups], self.prices,
                                             self.max_suspects, self.max_alternatives,
                                             solver=self.solver)
            self._names = names
        units = {(p.demonstration_id, p.block_id): u for u, p in enumerate(data.placements)}
        kept = frozenset(units[k] for k in self.kept if k in units)
        gone = frozenset(units[k] for k in self.mistakes if k in units)
        known = self.known.columns({n: j for j, n in enumerate(names)})
        try:
            result = self._search.update(data.X, data.y, data.unit, data.demo, known=known,
                                         kept=kept, excluded=gone, budget=self._budget())
        except NoExplanation as err:
            self._search = None
            return every_allowed_feature(data, self.known.excluded, Step(
                "robust", "info", "", "explanation", float("nan"), f"no explanation: {err}"))
        subsets = list(dict.fromkeys(tuple(names[j] for j in e.subset)
                                     for e in result.explanations))
        subset = subsets[0]
        best = result.best
        share = {f: sum(f in s for s in subsets) / len(subsets) for f in subset}
        believed = ~np.isin(data.unit, np.fromiter(set(best.suspects) | gone, dtype=np.int64))
        kept_data = data.subset_rows(believed)
        model = DecisionTree.fit(kept_data, subset)
        confidence = self._search.confidences(data.X, data.y, data.unit, result, kept=kept,
                                              excluded=gone)
        suspects = sorted(self._suspects(data, result, gone, confidence),
                          key=lambda s: (-s.confidence, s.demonstration_id, s.block_id))
        steps = [Step("robust", "select", f, "explanation", share[f],
                      f"in {share[f]:.0%} of the {len(result.explanations)} cheapest "
                      f"explanations ({result.cost:.1f} bits)"
                      + (" (instructor: matters)" if f in self.known.required else ""))
                 for f in subset]
        for s in suspects:
            steps.append(Step("robust", "info", "", "suspect", s.confidence,
                              f"{s.block_id} of {s.demonstration_id} on {s.place_id}: the rest "
                              f"of the evidence says {s.suggested_place_id or 'no place'} "
                              f"(confidence {s.confidence:.2f})"))
        if not result.certain:
            limit = (f"{self.deadline:g} s" if self.search_steps is None
                     else f"{self.search_steps} search steps")
            steps.append(Step("robust", "info", "", "deadline", result.lower_bound,
                              f"not certain: the search stopped at its deadline "
                              f"({limit}); the best explanation found costs "
                              f"{result.cost:.1f} bits, the cheapest costs at least "
                              f"{result.lower_bound:.1f}; the next update carries on"))
        tie = len(result.explanations) > 1
        steps.append(Step("robust", "info", "", "alternatives", float(len(subsets) - 1),
                          ("the best explanation found before the deadline"
                           if not result.certain else
                           f"{len(result.explanations)} explanations tie at {result.cost:.1f} "
                           f"bits" if tie else "one explanation is the cheapest")
                          + ("" if result.complete or not result.certain else
                             f" (enumeration capped at {self.max_alternatives})")
                          + (f"; {len(gone)} placements left out (instructor: mistake)"
                             if gone else "")))
        return Refinement(subset=subset, scores=tuple(share[f] for f in subset), model=model,
                          train_accuracy=training_accuracy(kept_data, subset),
                          steps=tuple(steps), alternatives=tuple(subsets[1:]),
                          suspects=tuple(suspects), certain=result.certain,
                          cost=result.cost, cost_lower_bound=result.lower_bound)

    def _budget(self) -> Budget | None:
        if self.search_steps is not None:
            return SolveBudget(self.search_steps)
        if self.deadline is None:
            return None
        return Budget(self.deadline) if self.clock is None else Budget(self.deadline,
                                                                       self.clock)

    @staticmethod
    def _suspects(data: Dataset, result, gone: frozenset, confidence: dict[int, float]
                  ) -> list[Suspect]:
        """
        Return the suspected placements of the cheapest explanations, each with its rivals.

        A suspect's suggested place comes from the model of an explanation that suspects
        it (the cheapest such, fit to the placements that explanation keeps): the model of
        an explanation that keeps the placement would put the block back where the
        instructor put it, a suspect that contradicts itself. Its ``rivals`` are the
        placements that the tied explanations without it suspect instead: one of them, or
        it, is wrong, and the data cannot yet tell which.
        """
        names = data.feature_names
        explanations = result.explanations
        everywhere = frozenset.intersection(*(frozenset(e.suspects) for e in explanations))
        models: dict[int, DecisionTree] = {}
        out = []
        for u in confidence:
            k = next(i for i, e in enumerate(explanations) if u in e.suspects)
            if k not in models:
                e = explanations[k]
                out_rows = np.fromiter(set(e.suspects) | gone, dtype=np.int64)
                models[k] = DecisionTree.fit(data.subset_rows(~np.isin(data.unit, out_rows)),
                                             tuple(names[j] for j in e.subset))
            rivals = sorted({v for e in explanations if u not in e.suspects
                             for v in e.suspects} - everywhere)
            out.append(RobustStrategy._suspect(
                data, models[k], u, confidence[u],
                tuple((data.placements[v].demonstration_id, data.placements[v].block_id)
                      for v in rivals)))
        return out

    @staticmethod
    def _suspect(data: Dataset, model: DecisionTree, u: int, confidence: float,
                 rivals: tuple[tuple[str, str], ...] = ()) -> Suspect:
        """
        Return the suspected placement ``u``, with the place the model puts its block on.

        The suggestion is never the block's own place: among the other places, the one the
        model gives the highest probability, if above one half; otherwise none ("").
        """
        placement = data.placements[u]
        rows = [r for r in np.flatnonzero(data.unit == u) if data.place[r] != placement.place_id]
        suggested = ""
        if rows:
            proba = model.predict_proba(data.X[rows])
            i = int(np.argmax(proba))
            suggested = data.place[rows[i]] if proba[i] > 0.5 else ""
        return Suspect(placement.demonstration_id, placement.block_id, placement.place_id,
                       suggested, float(confidence), rivals)
