"""
Active teaching: which demonstration, or which question, the robot should ask for.

The learner holds a set ``H`` of candidate hypotheses -- for the ``exact`` strategy, the
smallest feature subsets consistent with every demonstration so far, each with the model
it implies. A *query* is something the instructor can answer: a scene to demonstrate, or
the question "does feature F matter?". Each hypothesis predicts the answer; the true answer
keeps only the hypotheses that predicted it. Nothing here knows the domain: a query is
scored from the outcomes the hypotheses predict for it.

Scoring a query whose predicted outcomes split ``H`` (uniform prior) into groups of sizes
``n_1..n_g`` (``N = sum n_k``):

    partition entropy    H_q  = - sum_k (n_k / N) log2 (n_k / N)     (maximised)
    expected survivors   E_q  = sum_k n_k^2 / N                      (its tie-breaker)

``H_q`` is the expected information of the answer about which hypothesis is true; the
most even split maximises it. Ties (within 1e-12) go to the lower expected number of
survivors, then to the first query in the given order, so choices are deterministic.

When candidates can abstain (a hypothesis that has not seen the values a query shows
predicts nothing definite), grouping by predicted outcome over-counts differences;
:func:`choose_query_by_survival` instead simulates each candidate's answer and counts the
candidates that would survive it (the version-space view).

Feature questions partition ``H`` into the subsets that contain ``F`` and those that do
not. "F matters" keeps the first group (and the learner must use ``F`` from now on); "F
does not matter" keeps the second (and the learner must never use ``F``).
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Hashable, Iterable, Sequence

import numpy as np

__all__ = ["QueryChoice", "partition_entropy", "expected_survivors", "choose_query",
           "choose_query_by_survival",
           "feature_question_outcomes", "choose_feature_question", "apply_feature_answer",
           "predicted_assignment"]

_TIE = 1e-12


def partition_entropy(outcomes: Iterable[Hashable]) -> float:
    """Entropy (bits) of the partition of hypotheses by their predicted outcome."""
    counts = np.fromiter(Counter(outcomes).values(), dtype=float)
    if counts.size == 0:
        return 0.0
    p = counts / counts.sum()
    return float(-(p * np.log2(p)).sum())


def expected_survivors(outcomes: Iterable[Hashable]) -> float:
    """Return the expected number of hypotheses left after the answer, ``sum n_k^2 / N``."""
    counts = np.fromiter(Counter(outcomes).values(), dtype=float)
    return float((counts ** 2).sum() / counts.sum()) if counts.size else 0.0


@dataclass(frozen=True)
class QueryChoice:
    """The chosen query and why."""

    index: int                  # position in the list of queries
    entropy: float              # H_q of the chosen query, bits
    expected_survivors: float   # E_q
    n_groups: int               # distinct predicted outcomes
    n_hypotheses: int


def choose_query(outcomes: Sequence[Sequence[Hashable]]) -> QueryChoice:
    """
    Return the query that splits the hypotheses most evenly.

    Parameters
    ----------
    outcomes : sequence over queries of sequences over hypotheses
        ``outcomes[q][h]`` is the (hashable) answer hypothesis ``h`` predicts for query
        ``q``; every query lists the same hypotheses in the same order.

    """
    if len(outcomes) == 0:
        raise ValueError("no query to choose from")
    sizes = {len(o) for o in outcomes}
    if len(sizes) != 1 or 0 in sizes:
        raise ValueError("every query needs one predicted outcome per hypothesis "
                         f"(got lengths {sorted(sizes)})")
    best, best_key = 0, None
    for q, o in enumerate(outcomes):
        key = (partition_entropy(o), -expected_survivors(o))
        # strictly better beyond the tolerance, else the earlier query stays
        if best_key is None or key[0] > best_key[0] + _TIE or (
                abs(key[0] - best_key[0]) <= _TIE and key[1] > best_key[1] + _TIE):
            best, best_key = q, key
    o = outcomes[best]
    return QueryChoice(best, best_key[0], -best_key[1], len(set(o)), len(o))


def choose_query_by_survival(survives: np.ndarray) -> QueryChoice:
    """
    Return the query with the fewest expected surviving candidates, by simulating answers.

    ``survives[q, h, g]`` is True when candidate ``g`` would still fit the data if query
    ``q`` were answered as candidate ``h`` predicts (``h`` taken as the truth, uniform
    prior). The score is the version-space criterion

        E_q = mean_h  #{g : survives[q, h, g]},

    minimised; ties (1e-12) go to the first query. Unlike grouping by predicted answers,
    this sees that a candidate which cannot predict a query (its features take values
    not seen yet) survives any answer. ``entropy`` of the result is that of the
    partition of the candidates by their survival pattern under the chosen query.
    """
    survives = np.asarray(survives, dtype=bool)
    if survives.ndim != 3 or survives.shape[1] != survives.shape[2] or survives.shape[0] == 0:
        raise ValueError(f"survives must have shape (queries, H, H), got {survives.shape}")
    score = survives.sum(axis=2).mean(axis=1)
    best = int(np.flatnonzero(score <= score.min() + _TIE)[0])
    patterns = [tuple(col) for col in survives[best].T]
    return QueryChoice(best, partition_entropy(patterns), float(score[best]),
                       len(set(patterns)), survives.shape[1])


def feature_question_outcomes(subsets: Sequence[Iterable[Hashable]],
                              features: Sequence[Hashable]) -> list[list[bool]]:
    """``out[f][h]``: whether hypothesis ``h`` (a subset) says feature ``features[f]`` matters."""
    sets = [frozenset(s) for s in subsets]
    return [[f in s for s in sets] for f in features]


def choose_feature_question(subsets: Sequence[Iterable[Hashable]],
                            features: Sequence[Hashable],
                            asked: Iterable[Hashable] = ()) -> Hashable | None:
    """
    Return the feature whose "does it matter?" answer splits the subsets most evenly.

    Features in ``asked`` are skipped. Returns None when no feature splits the candidates
    (all of them agree on every feature), i.e. a question cannot help.
    """
    asked = set(asked)
    pool = [f for f in features if f not in asked]
    if not pool or len(subsets) < 2:
        return None
    choice = choose_query(feature_question_outcomes(subsets, pool))
    return pool[choice.index] if choice.n_groups > 1 else None


def apply_feature_answer(subsets: Sequence[Iterable[Hashable]], feature: Hashable,
                         matters: bool) -> list[tuple]:
    """Return the candidate subsets that agree with the answer (order kept)."""
    return [tuple(s) for s in subsets if (feature in set(s)) == bool(matters)]


def predicted_assignment(proba: np.ndarray) -> tuple[int, ...]:
    """
    Return the place index each block goes to (argmax; ties to the first place).

    ``proba`` is a ``(n_blocks, n_places)`` table of predicted match probabilities.

    This is what a hypothesis predicts the instructor will *do* with a scene, the
    observable outcome of a demonstration query in the matching task.
    """
    proba = np.asarray(proba, dtype=float)
    if proba.ndim != 2 or proba.shape[1] == 0:
        raise ValueError(f"expected a (blocks, places) table, got shape {proba.shape}")
    return tuple(int(i) for i in proba.argmax(axis=1))
