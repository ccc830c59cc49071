"""
Interaction-aware forward selection: joint mutual information of feature pairs.

CMIM (:mod:`pbd_learner.forward_selection`) ranks single features, so a *complementary*
pair -- two features that tell nothing about the label alone but everything together,
such as an object colour and a place colour under "same colour" (an XOR of the two) --
is invisible to it: ``I(X_i; Y) = I(X_j; Y) = 0`` while ``I(X_i, X_j; Y) = H(Y)``.

This selector scores pairs by their joint mutual information (the quantity inside JMI,
Yang and Moody 1999, whose criterion sums it over the selected features), conditioned on
the subset ``S`` selected so far::

    gain1(i)    = I(X_i; Y | X_S)                 one feature
    gain2(i, j) = I(X_i, X_j; Y | X_S)            a pair, treated as one joint variable

(``X_S`` is the joint value of the selected features; with ``S`` empty these are plain
mutual informations). A step adds the best pair when it gains more per feature than the
best single feature, ``gain2(i, j) / 2 > gain1(k)``, else the single feature; by the chain
rule ``gain2(i, j) = gain1(i) + I(X_j; Y | X_S, X_i)``, so this asks whether the second
feature of the pair adds more than the first one brings alone, which is exactly the
case of complementary features. Selection stops when ID3's training accuracy is 100%,
as in the paper's SFS.

All pair scores of a step come from one call of
:func:`~pbd_learner.information.conditional_mutual_information_columns` on the matrix of
pair codes ``X_i * K + X_j`` (in chunks, for memory): ``O(n d^2)`` per step.

Ties: within :data:`~pbd_learner.forward_selection.TIE_TOLERANCE` the lowest column
index (for pairs: the lexicographically first pair) wins, as in the CMIM selector.
"""
from __future__ import annotations

from typing import Sequence, TYPE_CHECKING

import numpy as np

from .forward_selection import argmax_first, finish_selection, ForwardSelection, TIE_TOLERANCE
from .id3 import training_accuracy
from .information import (conditional_mutual_information_columns, joint_codes,
                          mutual_information_columns)
from .steps import Step

if TYPE_CHECKING:
    from .dataset import Dataset

__all__ = ["pair_information", "single_information", "interaction_forward_select"]

# pair columns per call, bounding the (n, chunk) code matrix
_CHUNK = 1 << 15


def _condition(X: np.ndarray, selected: Sequence[int]) -> np.ndarray:
    if len(selected) == 0:
        return np.zeros(X.shape[0], dtype=np.int64)
    return joint_codes(X[:, j] for j in selected)


def single_information(X: np.ndarray, y: np.ndarray, selected: Sequence[int]) -> np.ndarray:
    """``gain1(i) = I(X_i; Y | X_S)`` for every column (selected columns get -inf)."""
    X = np.asarray(X, dtype=np.int64)
    if len(selected):
        g = conditional_mutual_information_columns(X, y, _condition(X, selected))
    else:
        g = mutual_information_columns(X, y)
    g = g.astype(float)
    g[list(selected)] = -np.inf
    return g


def pair_information(X: np.ndarray, y: np.ndarray, selected: Sequence[int] = ()
                     ) -> tuple[np.ndarray, np.ndarray]:
    """
    ``gain2(i, j) = I(X_i, X_j; Y | X_S)`` for every pair ``i < j`` outside ``S``.

    Returns ``(pairs, scores)``: an ``(m, 2)`` array of column pairs in lexicographic
    order and their scores.
    """
    X = np.asarray(X, dtype=np.int64)
    if X.size and X.min() < 0:
        raise ValueError("codes must be non-negative")
    free = np.setdiff1d(np.arange(X.shape[1]), np.asarray(selected, dtype=np.int64))
    ii, jj = np.triu_indices(free.size, k=1)
    pairs = np.stack([free[ii], free[jj]], axis=1)
    z = _condition(X, selected)
    k = int(X.max()) + 1 if X.size else 1
    scores = np.empty(len(pairs))
    for start in range(0, len(pairs), _CHUNK):
        p = pairs[start:start + _CHUNK]
        codes = X[:, p[:, 0]] * k + X[:, p[:, 1]]   # one joint variable per pair
        scores[start:start + _CHUNK] = conditional_mutual_information_columns(codes, y, z)
    return pairs, scores


def interaction_forward_select(data: "Dataset", subset: Sequence[str] = (),
                               scores: Sequence[float] = ()) -> ForwardSelection:
    """
    Grow ``subset`` by single features or complementary pairs until it fits the data.

    Same contract as :func:`~pbd_learner.forward_selection.forward_select` (the paper's
    SFS) with the pair-aware criterion of the module docstring; each added feature gets
    the gain of the step that added it as its score (``gain2`` for both members of a
    pair).
    """
    subset, scores = list(subset), list(scores) or [float("nan")] * len(subset)
    cols = data.index(subset)
    X, y = data.X, data.y
    accuracy = training_accuracy(data, subset)
    steps: list[Step] = []
    while accuracy < 1.0 and len(cols) < data.n_features:
        g1 = single_information(X, y, cols)
        j = argmax_first(g1)
        add, score, criterion = [j], float(g1[j]), "cmi"
        how = f"I(X;Y|X_S) = {g1[j]:.3f} bits"
        if data.n_features - len(cols) >= 2:
            pairs, g2 = pair_information(X, y, cols)
            p = argmax_first(g2)
            if g2[p] / 2.0 > g1[j] + TIE_TOLERANCE:
                a, b = (int(v) for v in pairs[p])
                # the member that is stronger alone first (the order of the steps only)
                add = [a, b] if g1[a] >= g1[b] else [b, a]
                score, criterion = float(g2[p]), "pair_jmi"
                how = (f"I(X_a,X_b;Y|X_S) = {g2[p]:.3f} bits for the pair "
                       f"({data.feature_names[a]}, {data.feature_names[b]}) "
                       f"> 2 x best single {g1[j]:.3f}")
        for c in add:
            cols.append(c)
            subset.append(data.feature_names[c])
            scores.append(score)
        accuracy = training_accuracy(data, subset)
        for c in add:
            steps.append(Step("jmi", "add", data.feature_names[c], criterion, score,
                              f"{how}; training accuracy now {accuracy:.3f}"))
    return finish_selection("jmi", subset, scores, accuracy, steps)
