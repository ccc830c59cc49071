"""
Sequential Forward Selection with CMIM (Eq. 3, Algorithm 1 of the paper).

Conditional Mutual Information Maximin (Fleuret 2004; Wang et al.) scores a candidate
X_i against the already selected set S by its *worst* conditional relevance:

    score(X_i) = I(X_i; Y)                          if S is empty   (Algorithm 1, first step)
    score(X_i) = min_{j in S} I(X_i; Y | X_j)       otherwise       (Eq. 3)

and adds ``argmax_i score(X_i)``. Taking the minimum over single features avoids the
joint distribution of X_S, but it also means a feature that is informative only *together
with* another one (an XOR pair, or the paper's complementary object/place colours) scores
zero as long as any unrelated feature is in S: CMIM cannot see such pairs.

Tie-breaking: among candidates whose score is within ``TIE_TOLERANCE`` bits of the best,
the one that comes first in column order wins. Scores are exact functions of counts, so
the choice is deterministic for given data and column order.

:func:`cmim_select` and :func:`forward_select` run the search of
:class:`~pbd_learner.lazy_cmim.LazyCMIM` (Fleuret's lazy evaluation over popcount or
bincount tables: exact, and orders of magnitude faster on wide data);
:func:`cmim_select_reference` keeps the plain running-minimum implementation, one
vectorised pass over every column per added feature, that the tests and benchmarks compare
it against.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, TYPE_CHECKING

import numpy as np

from .id3 import training_accuracy
from .information import conditional_mutual_information_columns, mutual_information_columns
from .lazy_cmim import LazyCMIM, TIE_TOLERANCE
from .steps import Step

if TYPE_CHECKING:
    from .dataset import Dataset

__all__ = ["TIE_TOLERANCE", "TIE_NOTE", "CMIMSelection", "cmim_scores", "cmim_select",
           "cmim_select_reference", "argmax_first", "ForwardSelection", "forward_select"]

#: Appears in a step's reason when the addition was decided by the tie-breaking rule.
TIE_NOTE = "tie broken by column order"


def argmax_first(scores: np.ndarray, tolerance: float = TIE_TOLERANCE) -> int:
    """Index of the first entry within ``tolerance`` of the maximum (NaN/-inf never win)."""
    scores = np.asarray(scores, dtype=float)
    finite = np.isfinite(scores)
    if not finite.any():
        raise ValueError("no candidate to choose from")
    best = scores[finite].max()
    return int(np.flatnonzero(finite & (scores >= best - tolerance))[0])


def cmim_scores(X: np.ndarray, y: np.ndarray, selected: Sequence[int]) -> np.ndarray:
    """
    CMIM score of every column; selected columns get ``-inf``.

    Parameters
    ----------
    X : ndarray (n, d)
        Non-negative integer codes.
    y : ndarray (n,)
        Class codes.
    selected : sequence of int
        Column indices already in S.

    """
    X = np.asarray(X, dtype=np.int64)
    if not selected:
        scores = mutual_information_columns(X, y)
    else:
        scores = np.full(X.shape[1], np.inf)
        for j in selected:
            np.minimum(scores, conditional_mutual_information_columns(X, y, X[:, j]),
                       out=scores)
    scores[list(selected)] = -np.inf
    return scores


@dataclass(frozen=True)
class CMIMSelection:
    """Columns in the order CMIM added them, each with the score it won with."""

    indices: tuple[int, ...]
    scores: tuple[float, ...]


def cmim_select(X: np.ndarray, y: np.ndarray, n_select: int,
                initial: Sequence[int] = (), candidates: Sequence[int] | None = None,
                counting: str = "auto") -> CMIMSelection:
    """
    Greedily add ``n_select`` columns to ``initial`` by CMIM (fast and exact).

    Same arguments and result as :func:`cmim_select_reference`; the search is
    :class:`~pbd_learner.lazy_cmim.LazyCMIM`, which re-scores a candidate only against
    the features selected since its last update and only while it could still win.
    ``counting`` ("auto", "dense", "planes", "codes") is LazyCMIM's: how the counts are
    made, a matter of speed only.
    """
    search = LazyCMIM(X, y, initial, candidates, counting=counting)
    chosen: list[int] = []
    scores: list[float] = []
    while len(chosen) < n_select:
        pick = search.best()
        if pick is None:
            break
        chosen.append(pick[0])
        scores.append(pick[1])
        search.add(pick[0])
    return CMIMSelection(tuple(chosen), tuple(scores))


def cmim_select_reference(X: np.ndarray, y: np.ndarray, n_select: int,
                          initial: Sequence[int] = (),
                          candidates: Sequence[int] | None = None) -> CMIMSelection:
    """
    Greedily add ``n_select`` columns to ``initial`` by CMIM: the plain implementation.

    The running minimum over S is updated with one vectorised conditional-MI pass per
    added feature, so selecting k of d features costs k passes over the data. Kept as the
    reference :func:`cmim_select` is tested and benchmarked against.

    Parameters
    ----------
    X, y : ndarray
        Integer codes, as in :func:`cmim_scores`.
    n_select : int
        How many columns to add (fewer if the candidates run out).
    initial : sequence of int
        Columns already selected (not returned).
    candidates : sequence of int, optional
        Columns allowed to be added; default all.

    """
    X = np.asarray(X, dtype=np.int64)
    d = X.shape[1]
    allowed = np.zeros(d, dtype=bool)
    allowed[list(range(d)) if candidates is None else list(candidates)] = True
    selected = list(initial)
    allowed[selected] = False
    if selected:
        running = cmim_scores(X, y, selected)
    else:
        running = mutual_information_columns(X, y)
    chosen: list[int] = []
    scores: list[float] = []
    while len(chosen) < n_select and allowed.any():
        masked = np.where(allowed, running, -np.inf)
        j = argmax_first(masked)
        chosen.append(j)
        scores.append(float(running[j]))
        allowed[j] = False
        if not selected:   # S was empty: from now on the score is a minimum of CMIs
            running = np.full(d, np.inf)
        selected.append(j)
        if allowed.any():
            np.minimum(running, conditional_mutual_information_columns(X, y, X[:, j]),
                       out=running)
    return CMIMSelection(tuple(chosen), tuple(scores))


@dataclass(frozen=True)
class ForwardSelection:
    """Result of growing a subset until its model fits the training data."""

    subset: tuple[str, ...]
    scores: tuple[float, ...]        # parallel to subset; kept entries keep their old score
    train_accuracy: float            # of the ID3 tree on ``subset`` (not grown here)
    steps: tuple[Step, ...]


def forward_select(data: "Dataset", subset: Sequence[str] = (),
                   scores: Sequence[float] = ()) -> ForwardSelection:
    """
    SFS of Fig. 2: add CMIM's best feature, repeat until ID3's training accuracy is 100%.

    Starts from ``subset`` (the previous promising subset, possibly empty) and stops early
    when no candidate is left. Every addition is recorded as a :class:`Step` with its
    criterion ("mi" for the first feature, "cmim" after), score and the runner-up. The
    accuracy after each addition is :func:`~pbd_learner.id3.training_accuracy` (equal to
    the refit tree's), so no tree is grown here: the caller fits the one it keeps.
    """
    subset, scores = list(subset), list(scores) or [float("nan")] * len(subset)
    cols = data.index(subset)
    accuracy = training_accuracy(data, subset)
    steps: list[Step] = []
    search = LazyCMIM(data.X, data.y, cols)       # CMIM scores against S = cols, lazily
    while accuracy < 1.0 and len(cols) < data.n_features:
        criterion = "cmim" if cols else "mi"
        candidates = search.n_candidates
        j, score = search.best()
        runner = ""
        second = search.best(exclude=[j])
        if second is not None:
            r, r_score = second
            runner = f"; runner-up {data.feature_names[r]} {r_score:.3f}"
            tied = search.ties(score, exclude=[j])
            if tied:
                runner += f"; {TIE_NOTE} (tied with {tied} other{'s' if tied > 1 else ''})"
        search.add(j)
        cols.append(j)
        subset.append(data.feature_names[j])
        scores.append(score)
        accuracy = training_accuracy(data, subset)
        label = "I(X;Y)" if criterion == "mi" else "min_j I(X;Y|X_j)"
        steps.append(Step("sfs", "add", subset[-1], criterion, score,
                          f"highest {label} = {score:.3f} bits among "
                          f"{candidates} candidates{runner}; "
                          f"training accuracy now {accuracy:.3f}"))
    return finish_selection("sfs", subset, scores, accuracy, steps)


def finish_selection(stage: str, subset, scores, accuracy: float, steps) -> ForwardSelection:
    """
    Return the result of a forward selection.

    Says why when it ends short of 100% training accuracy (no feature is left to tell some
    instances apart).
    """
    if accuracy < 1.0:
        steps = [*steps, Step(stage, "info", "", "train_accuracy", accuracy,
                              "no candidate feature left: some instances agree on every "
                              "feature but have different labels")]
    return ForwardSelection(tuple(subset), tuple(scores), accuracy, tuple(steps))
