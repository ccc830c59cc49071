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
from typing import Callable, Sequence

import numpy as np

from .dataset import Dataset
from .id3 import group_accuracy, training_accuracy
from .information import (_densify, _entropy_of_codes, _MAX_TABLE_CELLS, entropy_from_counts,
                          joint_codes, symmetrical_uncertainty_columns,
                          symmetrical_uncertainty_from_entropies)
from .lazy_cmim import pack_columns, popcount64
from .steps import Step

__all__ = ["Redundancy", "redundancy_analysis", "redundancy_analysis_reference",
           "BackwardSelection", "backward_select", "backward_select_reference"]

#: Up to this many data cells (instances x subset features) :func:`redundancy_analysis`
#: runs :func:`redundancy_analysis_reference` (the 30 features of the matching task).
_SMALL_CELLS = 1 << 16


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
        predominant = set(self.predominant)
        return tuple(f for f in reversed(self.features) if f not in predominant)


def redundancy_analysis(data: Dataset, subset: Sequence[str]) -> Redundancy:
    """
    C- and F-correlations of ``subset`` and the approximate Markov blankets among it.

    The FCBF walk of :func:`redundancy_analysis_reference`, with the F-correlations of a
    predominant feature against the later ones from :class:`_PairCounts` (the same count
    tables, by popcounts or one-byte codes, through the same formulas), so the result
    equals the reference's, floats included. Up to :data:`_SMALL_CELLS` data cells the
    reference runs itself: setting up the counts would cost more than they save.
    """
    if data.n_instances * len(subset) <= _SMALL_CELLS:
        return redundancy_analysis_reference(data, subset)
    subset = tuple(subset)
    cols = data.index(subset)
    X = np.take(data.X, cols, axis=1)
    pairs = _PairCounts(X)
    su_y = pairs.su(range(len(subset)), data.y) if subset else np.zeros(0)
    return _fcbf_walk(subset, su_y, lambda later, p: pairs.su(
        later, X[:, p], pairs.bits[:, p] if pairs.binary else None))


def _fcbf_walk(subset: tuple[str, ...], su_y: np.ndarray,
               su_with: Callable[[list[int], int], np.ndarray]) -> Redundancy:
    """
    Walk ``subset`` as FCBF does (module docstring), given its C-correlations ``su_y``.

    ``su_with(later, p)`` returns the F-correlations SU(X_q, X_p) of the columns ``later``
    with column ``p`` (positions in ``subset``): the one step the fast analysis and the
    reference compute in their own ways.
    """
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
        for q, s in zip(later, su_with(later, p)):
            if su_y[p] >= su_y[q] and s > su_y[q]:
                blanket[q], f_corr[q] = subset[p], float(s)
    return Redundancy(tuple(subset[k] for k in order), tuple(float(su_y[k]) for k in order),
                      tuple(blanket[k] for k in order), tuple(f_corr[k] for k in order))


class _PairCounts:
    """
    ``symmetrical_uncertainty_columns(X[:, later], z)`` from faster counts.

    That call counts two tables per column q of ``later``: the values of q (width ``k``,
    the largest code among ``later`` plus one) and the pairs (q, z) (width ``k * nz``,
    ``nz`` the values of z). The first is a slice of a value table counted once; the
    second comes from popcounts of bit-packed columns when all are binary, and from one
    ``bincount`` of small codes otherwise. Both go through the same formulas
    (:func:`~pbd_learner.information.entropy_from_counts`,
    :func:`~pbd_learner.information.symmetrical_uncertainty_from_entropies`) on tables
    of the same widths, so the floats are the reference's. Where the reference would
    count sparsely (huge tables) or codes are large, the reference call itself is made.
    """

    def __init__(self, X: np.ndarray):
        self.X = X
        self.n, d = n, d = X.shape
        self.high = X.max(axis=0) if n else np.zeros(d, dtype=np.int64)
        top = int(self.high.max(initial=0)) + 1
        self.small = top <= 1 << 7
        self.binary = top <= 2
        self.values = np.zeros((d, top), dtype=np.int64)           # c(q = v)
        if not self.small:
            return
        XT = np.ascontiguousarray(X.astype(np.uint16).T)           # (d, n)
        for v in range(top):
            self.values[:, v] = np.count_nonzero(XT == v, axis=1)
        if self.binary:
            self.bits = pack_columns(X)                               # (words, d)
        else:
            self.codes = XT

    def su(self, later: Sequence[int], given: np.ndarray, bits: np.ndarray | None = None
           ) -> np.ndarray:
        """
        Return SU(X_q, Z) for every q in ``later``, Z the codes ``given``.

        ``bits`` are the packed bits of ``given`` when it is a 0/1 column of ``X``.
        """
        later = np.asarray(later, dtype=np.intp)
        if self.n == 0 or not self.small:
            return symmetrical_uncertainty_columns(self.X[:, later], given)
        z = _densify(np.asarray(given, dtype=np.int64))
        k = int(self.high[later].max()) + 1
        nz = int(z.max()) + 1
        if k * nz * later.size > _MAX_TABLE_CELLS or (self.binary and nz > 2):
            return symmetrical_uncertainty_columns(self.X[:, later], given)
        hx = entropy_from_counts(self.values[later, :k], self.n)
        if self.binary:
            joint = self._binary_pairs(later, z, bits, k, nz)
        else:
            code = self.codes[later] * nz + z.astype(np.uint16)     # (d, n): x * nz + z
            flat = code.astype(np.intp)
            flat += (np.arange(later.size, dtype=np.intp) * (k * nz))[:, None]
            joint = np.bincount(flat.ravel(), minlength=later.size * k * nz).reshape(
                later.size, k * nz)
        hxy = entropy_from_counts(joint, self.n)
        return symmetrical_uncertainty_from_entropies(hx, _entropy_of_codes(z), hxy)

    def _binary_pairs(self, later: np.ndarray, z: np.ndarray, bits: np.ndarray | None,
                      k: int, nz: int) -> np.ndarray:
        """Return the (x, z) tables, cell ``x * nz + z``, of binary columns by popcounts."""
        joint = np.zeros((later.size, k * nz), dtype=np.int64)
        cz = np.bincount(z, minlength=nz)
        if k == 1:                       # every later column is constant 0
            joint[:, :] = cz
            return joint
        x1 = self.values[later, 1]
        if nz == 1:                      # z constant
            joint[:, 0], joint[:, 1] = self.n - x1, x1
            return joint
        if bits is None:
            bits = pack_columns(z[:, None])[:, 0]
        both = popcount64(self.bits[:, later] & bits[:, None]).sum(axis=0, dtype=np.int64)
        joint[:, 3] = both
        joint[:, 2] = x1 - both
        joint[:, 1] = cz[1] - both
        joint[:, 0] = self.n - x1 - cz[1] + both
        return joint


def redundancy_analysis_reference(data: Dataset, subset: Sequence[str]) -> Redundancy:
    """
    :func:`redundancy_analysis` as first written: two SU passes over the later columns.

    Kept as the reference the fast analysis is tested and benchmarked against: the same
    walk (:func:`_fcbf_walk`), every correlation by
    :func:`~pbd_learner.information.symmetrical_uncertainty_columns`.
    """
    subset = tuple(subset)
    cols = data.index(subset)
    X = data.X[:, cols]
    su_y = symmetrical_uncertainty_columns(X, data.y) if subset else np.zeros(0)
    return _fcbf_walk(subset, su_y,
                      lambda later, p: symmetrical_uncertainty_columns(X[:, later], X[:, p]))


@dataclass(frozen=True)
class BackwardSelection:
    subset: tuple[str, ...]
    train_accuracy: float            # of the ID3 tree on ``subset`` (not grown here)
    removed: tuple[str, ...]
    steps: tuple[Step, ...]


class _ReferenceTrials:
    """Trial accuracies as first written: the joint codes of the whole trial subset each time."""

    def __init__(self, data: Dataset, subset: Sequence[str], candidates: Sequence[str]):
        self.data, self.subset = data, list(subset)

    def full_accuracy(self) -> float:
        return training_accuracy(self.data, self.subset)

    def accuracy_without(self, f: str) -> float:
        return training_accuracy(self.data, [g for g in self.subset if g != f])

    def remove(self, f: str) -> None:
        self.subset = [g for g in self.subset if g != f]

    def keep(self, f: str) -> None:
        pass


class _JoinTrials:
    """
    Trial accuracies from prefix and suffix joint codes: one two-column join per trial.

    Training accuracy depends only on the grouping of the instances by their values on
    the subset, not on column order. Candidates are tried in a fixed order c_1..c_k, so
    the trial without c_t groups by (the never-tried features and the c_s kept before t)
    joined with (c_{t+1}, ..., c_k): the first part grows by one column per kept
    candidate, the second is precomputed right to left. A grouping with n groups (every
    instance alone) stays so when joined with more columns; its accuracy is 1.0.
    """

    def __init__(self, data: Dataset, subset: Sequence[str], candidates: Sequence[str]):
        self.y = data.y
        self.n = n = data.n_instances
        tried = set(candidates)
        fixed = [data.X[:, j] for j in data.index([g for g in subset if g not in tried])]
        self.prefix = _Grouping.of(fixed, n)
        self.step = {f: t for t, f in enumerate(candidates)}
        self.columns = [data.X[:, j] for j in data.index(candidates)]
        self.suffix: list[_Grouping] = [_Grouping.of([], n)] * len(candidates)
        for t in range(len(candidates) - 2, -1, -1):
            self.suffix[t] = self.suffix[t + 1].join(self.columns[t + 1])

    def full_accuracy(self) -> float:
        """Return the training accuracy of the whole subset (before any trial)."""
        if not self.columns:
            return self.prefix.accuracy(self.y)
        return self.prefix.joined(self.suffix[0].join(self.columns[0])).accuracy(self.y)

    def accuracy_without(self, f: str) -> float:
        return self.prefix.joined(self.suffix[self.step[f]]).accuracy(self.y)

    def remove(self, f: str) -> None:
        pass

    def keep(self, f: str) -> None:
        self.prefix = self.prefix.join(self.columns[self.step[f]])


@dataclass(frozen=True)
class _Grouping:
    """Dense group codes of the instances (``codes`` is None once every instance is alone)."""

    codes: np.ndarray | None
    size: int                       # number of groups

    @classmethod
    def of(cls, columns: Sequence[np.ndarray], n: int) -> "_Grouping":
        if not columns:              # one group (none if there are no instances)
            return cls(np.zeros(n, dtype=np.int64) if n > 1 else None, min(n, 1))
        return cls._dense(joint_codes(columns), n)

    @classmethod
    def _dense(cls, codes: np.ndarray, n: int) -> "_Grouping":
        size = int(codes.max(initial=-1)) + 1
        return cls(None if size >= n else codes, size)

    def join(self, column: np.ndarray) -> "_Grouping":
        if self.codes is None:
            return self
        return self._dense(joint_codes([self.codes, column]), self.codes.shape[0])

    def joined(self, other: "_Grouping") -> "_Grouping":
        if self.codes is None:
            return self
        if other.codes is None:
            return other
        return self._dense(joint_codes([self.codes, other.codes]), self.codes.shape[0])

    def accuracy(self, y: np.ndarray) -> float:
        return 1.0 if self.codes is None else group_accuracy(self.codes, y)


def backward_select(data: Dataset, subset: Sequence[str]) -> BackwardSelection:
    """
    Remove redundant features from ``subset`` while training accuracy stays at 100%.

    Trial accuracies are :func:`~pbd_learner.id3.training_accuracy` (what the refit ID3
    tree would score), so no tree is grown here. Subset order is kept. Each trial is one
    join of precomputed prefix and suffix groupings (:class:`_JoinTrials`); the result
    equals :func:`backward_select_reference`'s, which runs itself up to
    :data:`_SMALL_CELLS` data cells (there the groupings cost more calls than they save:
    the 30-feature loop update).
    """
    if (len(set(subset)) != len(subset)     # a repeated name: trials drop every copy
            or data.n_instances * len(subset) <= _SMALL_CELLS):
        return backward_select_reference(data, subset)
    return _backward_walk(data, subset, redundancy_analysis, _JoinTrials)


def backward_select_reference(data: Dataset, subset: Sequence[str]) -> BackwardSelection:
    """
    :func:`backward_select` as first written: each trial groups by the whole trial subset.

    Kept as the reference the fast trials are tested and benchmarked against.
    """
    return _backward_walk(data, subset, redundancy_analysis_reference, _ReferenceTrials)


def _backward_walk(data: Dataset, subset: Sequence[str], analysis,
                   trials_of) -> BackwardSelection:
    """Walk the removal candidates weakest first; ``trials_of`` computes trial accuracies."""
    subset = list(subset)
    red = analysis(data, subset)
    candidates = red.candidates
    trials = trials_of(data, subset, candidates)
    accuracy = trials.full_accuracy()
    steps: list[Step] = []
    for f, c, b in zip(red.features, red.c_correlation, red.blanket):
        if c > 0 and not b:
            steps.append(Step("sbs", "keep", f, "su", c,
                              f"predominant: SU({f}, Y) = {c:.3f} and no approximate "
                              "Markov blanket in the subset"))
    removed: list[str] = []
    for f in candidates:
        k = red.features.index(f)
        c, b, s = red.c_correlation[k], red.blanket[k], red.f_correlation[k]
        why = (f"approximate Markov blanket {b}: SU({f}, {b}) = {s:.3f} > SU({f}, Y) = {c:.3f}"
               if b else f"irrelevant: SU({f}, Y) = 0")
        if accuracy < 1.0:
            steps.append(Step("sbs", "keep", f, "train_accuracy", accuracy,
                              f"{why}, but training accuracy is {accuracy:.3f} < 1, "
                              "so nothing is removed"))
            continue
        trial_acc = trials.accuracy_without(f)
        if trial_acc == 1.0:
            subset = [g for g in subset if g != f]
            trials.remove(f)
            removed.append(f)
            steps.append(Step("sbs", "remove", f, "markov_blanket" if b else "su",
                              s if b else c,
                              f"{why}; training accuracy stays 1.000 without it"))
        else:
            trials.keep(f)
            steps.append(Step("sbs", "keep", f, "train_accuracy", trial_acc,
                              f"{why}, but training accuracy would drop to {trial_acc:.3f}"))
    return BackwardSelection(tuple(subset), accuracy, tuple(removed), tuple(steps))
