"""
Sequential Backward Selection by redundancy analysis (Algorithm 2 of the paper).

Redundancy is measured with symmetrical uncertainty (Eq. 4), as in FCBF (Yu & Liu 2004):

* C-correlation of X_i:  SU_{i,y} = SU(X_i, Y)
* F-correlation of a pair: SU_{i,j} = SU(X_i, X_j)
* X_j is an *approximate Markov blanket* of X_i when SU_{j,y} >= SU_{i,y} and
  SU_{i,j} > SU_{i,y} (the paper's strict inequality).
* A *predominant* feature is relevant (SU_{i,y} > 0) and has no approximate Markov
  blanket among the predominant features of the subset.

The subset is sorted by descending C-correlation (ties keep subset order) and walked as in
FCBF: each feature still standing is predominant and marks every later feature it blankets.
Irrelevant features (SU_{i,y} = 0) and blanketed ones are the *removal candidates*.

Because demonstrations are few, a redundancy score alone is not trusted: candidates are
tried weakest first (ascending SU_{i,y}), and one is removed only if the ID3 model refit
without it still has 100% training accuracy (computed by
:func:`~pbd_learner.id3.training_accuracy`). The result is the smallest subset reached
that way, i.e. the model with the highest training accuracy and the fewest features.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .dataset import Dataset
from .id3 import training_accuracy
from .information import symmetrical_uncertainty_columns
from .steps import Step

__all__ = ["Redundancy", "redundancy_analysis", "BackwardSelection", "backward_select"]


@dataclass(frozen=True)
class Redundancy:
    """Outcome of the redundancy analysis of one subset (all tuples parallel to ``features``)."""

    features: tuple[str, ...]       # sorted by descending C-correlation
    c_correlation: tuple[float, ...]
    blanket: tuple[str, ...]        # the approximate Markov blanket found, "" if none
    f_correlation: tuple[float, ...]  # SU with that blanket (nan if none)

    @property
    def predominant(self) -> tuple[str, ...]:
        return tuple(f for f, c, b in zip(self.features, self.c_correlation, self.blanket)
                     if c > 0 and not b)

    @property
    def candidates(self) -> tuple[str, ...]:
        """Non-predominant features, weakest C-correlation first (the order tried)."""
        return tuple(f for f in reversed(self.features) if f not in self.predominant)


def redundancy_analysis(data: Dataset, subset: Sequence[str]) -> Redundancy:
    """C- and F-correlations of ``subset`` and the approximate Markov blankets among it."""
    subset = tuple(subset)
    cols = data.index(subset)
    X = data.X[:, cols]
    su_y = symmetrical_uncertainty_columns(X, data.y) if subset else np.zeros(0)
    order = sorted(range(len(subset)), key=lambda k: -su_y[k])   # stable: ties keep order
    blanket = {k: "" for k in order}
    f_corr = {k: float("nan") for k in order}
    standing = [k for k in order if su_y[k] > 0]
    for a, p in enumerate(standing):
        if blanket[p]:
            continue
        later = [q for q in standing[a + 1:] if not blanket[q]]
        if not later:
            continue
        su_pq = symmetrical_uncertainty_columns(X[:, later], X[:, p])
        for q, s in zip(later, su_pq):
            if su_y[p] >= su_y[q] and s > su_y[q]:
                blanket[q], f_corr[q] = subset[p], float(s)
    return Redundancy(tuple(subset[k] for k in order), tuple(float(su_y[k]) for k in order),
                      tuple(blanket[k] for k in order), tuple(f_corr[k] for k in order))


@dataclass(frozen=True)
class BackwardSelection:
    subset: tuple[str, ...]
    train_accuracy: float            # of the ID3 tree on ``subset`` (not grown here)
    removed: tuple[str, ...]
    steps: tuple[Step, ...]


def backward_select(data: Dataset, subset: Sequence[str]) -> BackwardSelection:
    """
    Remove redundant features from ``subset`` while training accuracy stays at 100%.

    Trial accuracies are :func:`~pbd_learner.id3.training_accuracy` (what the refit ID3
    tree would score), so no tree is grown here. Subset order is kept.
    """
    subset = list(subset)
    accuracy = training_accuracy(data, subset)
    red = redundancy_analysis(data, subset)
    steps: list[Step] = []
    for f, c, b in zip(red.features, red.c_correlation, red.blanket):
        if c > 0 and not b:
            steps.append(Step("sbs", "keep", f, "su", c,
                              f"predominant: SU({f}, Y) = {c:.3f} and no approximate "
                              "Markov blanket in the subset"))
    removed: list[str] = []
    for f in red.candidates:
        k = red.features.index(f)
        c, b, s = red.c_correlation[k], red.blanket[k], red.f_correlation[k]
        why = (f"approximate Markov blanket {b}: SU({f}, {b}) = {s:.3f} > SU({f}, Y) = {c:.3f}"
               if b else f"irrelevant: SU({f}, Y) = 0")
        if accuracy < 1.0:
            steps.append(Step("sbs", "keep", f, "train_accuracy", accuracy,
                              f"{why}, but training accuracy is {accuracy:.3f} < 1, "
                              "so nothing is removed"))
            continue
        trial = [g for g in subset if g != f]
        trial_acc = training_accuracy(data, trial)
        if trial_acc == 1.0:
            subset = trial
            removed.append(f)
            steps.append(Step("sbs", "remove", f, "markov_blanket" if b else "su",
                              s if b else c,
                              f"{why}; training accuracy stays 1.000 without it"))
        else:
            steps.append(Step("sbs", "keep", f, "train_accuracy", trial_acc,
                              f"{why}, but training accuracy would drop to {trial_acc:.3f}"))
    return BackwardSelection(tuple(subset), accuracy, tuple(removed), tuple(steps))
