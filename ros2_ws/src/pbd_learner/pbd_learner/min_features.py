"""
Smallest feature subsets consistent with every demonstration (the MIN-FEATURES bias).

Let the demonstrations be instances ``x_1..x_n`` over features ``F = {1..d}`` with labels
``y_i in {0, 1}``. A subset ``S`` is *consistent* when no positive and negative instance
agree on every feature of ``S``::

    consistent(S)  <=>  for all p with y_p = 1, n with y_n = 0:  x_p[S] != x_n[S]

i.e. some function of the features in ``S`` reproduces every label. Writing the
*difference set* of a positive-negative pair as ``D(p, n) = {j : x_p[j] != x_n[j]}``,

    consistent(S)  <=>  S intersects every D(p, n),

so the smallest consistent subsets are exactly the minimum *hitting sets* of the family
of difference sets (Almuallim and Dietterich, 1991, "Learning with many irrelevant
features", whose FOCUS algorithm searches subsets by increasing size). Only the
inclusion-minimal difference sets matter, and the family only grows as demonstrations
arrive, so the minimum size never decreases and a subset that was inconsistent stays so.

This module holds the definitions (consistency, the result, the instructor's known
answers) and :class:`IncrementalMinFeatures`, which keeps the answer up to date as rows
arrive. The search itself is a :class:`Solver` object, chosen by the caller:

- :class:`pbd_learner.focus.FocusSolver`: FOCUS-style branching with a bound from a
  grouping of the features (the default, at every size);
- :class:`pbd_learner.milp.MilpSolver`: a lazy integer program (HiGHS), an independent
  formulation for checking focus and the scaling benchmark's baseline.

Known answers from the instructor (:class:`Known`) enter both as fixed variables:
``required`` features (known to matter) are in every reported subset, ``excluded`` ones
(known irrelevant) in none; sizes then count the required features too.

Reported order (the deterministic tie-break): subsets are tuples of increasing column
indices, listed in lexicographic order; the first is the one a strategy reports.

Inputs are checked once, at the public entry points (:func:`minimum_consistent_subsets`,
:meth:`IncrementalMinFeatures.update` and the public consistency helpers); solvers trust
what they are given.
"""
from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from .search_budget import OutOfBudget


class NoConsistentSubset(ValueError):
    """
    No allowed subset separates the positives from the negatives.

    Raised when a positive and a negative instance agree on every allowed feature
    (contradictory demonstrations, or the needed features were excluded).
    """


class SearchCutShort(OutOfBudget):
    """
    The budget ran out before the minimum was found: no subset smaller than ``min_size``.

    ``min_size`` is proven: every smaller size was searched to the end and holds no
    consistent subset (under the search's ``known`` answers).
    """

    def __init__(self, min_size: int):
        super().__init__(f"the search ran out of budget at size {min_size}")
        self.min_size = int(min_size)


@dataclass(frozen=True)
class MinFeaturesResult:
    """
    All smallest consistent subsets found.

    Attributes
    ----------
    size : int
        The minimum size ``k`` (required features included).
    subsets : tuple of tuple of int
        Every consistent subset of size ``k`` (column indices, increasing), in
        lexicographic order; the first is the reported one.
    complete : bool
        False when enumeration stopped at ``max_solutions``: more subsets of size
        ``k`` may exist.
    method : str
        ``"focus"`` or ``"milp"``: the formulation that ran.

    """

    size: int
    subsets: tuple[tuple[int, ...], ...]
    complete: bool
    method: str

    @property
    def best(self) -> tuple[int, ...]:
        return self.subsets[0]

    @property
    def unique(self) -> bool:
        return self.complete and len(self.subsets) == 1


@dataclass(frozen=True)
class Known:
    """
    The instructor's answers: features in every subset, features in none.

    Features are named by column index for the solvers (by name in a strategy, which
    maps them with :meth:`columns`). Checked when built: a feature cannot be both.
    """

    required: frozenset = frozenset()
    excluded: frozenset = frozenset()

    def __post_init__(self):
        object.__setattr__(self, "required", frozenset(self.required))
        object.__setattr__(self, "excluded", frozenset(self.excluded))
        both = self.required & self.excluded
        if both:
            raise ValueError(f"features both required and excluded: {sorted(both)}")

    def told(self, feature, matters: bool) -> "Known":
        """Return these answers plus the new one about ``feature`` (replacing an older one)."""
        req, exc = set(self.required) - {feature}, set(self.excluded) - {feature}
        (req if matters else exc).add(feature)
        return Known(frozenset(req), frozenset(exc))

    def columns(self, index) -> "Known":
        """Return these answers with every feature mapped by ``index`` (a name -> column map)."""
        return Known(frozenset(index[f] for f in self.required),
                     frozenset(index[f] for f in self.excluded))

    def excluded_mask(self, d: int) -> np.ndarray:
        mask = np.zeros(d, dtype=bool)
        mask[sorted(self.excluded)] = True
        return mask


# --------------------------------------------------------------------------- consistency

def check_xy(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``X`` (instances x features) and 0/1 labels ``y`` as arrays; ValueError if not."""
    X = np.asarray(X)
    y = np.asarray(y)
    if X.ndim != 2:
        raise ValueError(f"X must be 2-D (instances x features), got shape {X.shape}")
    if y.shape != (X.shape[0],):
        raise ValueError(f"y must have one label per row of X: {y.shape} vs {X.shape}")
    if np.any((y != 0) & (y != 1)):
        raise ValueError("labels must be 0 or 1")
    return X, y


def colliding_pairs(X: np.ndarray, y: np.ndarray, subset: Sequence[int],
                    limit: int | None = None) -> list[tuple[int, int]]:
    """
    Positive-negative pairs (row indices) that agree on every feature of ``subset``.

    One pair per colliding projection value: the positive and its closest negative (in
    Hamming distance over all features), because that pair has the smallest difference
    set, i.e. the tightest hitting-set constraint. At most ``limit`` pairs.
    """
    X, y = check_xy(X, y)
    return _colliding_pairs(X, y, subset, limit)


def _colliding_pairs(X, y, subset, limit=None) -> list[tuple[int, int]]:
    keys = projection_keys(X[:, list(subset)])
    # a projection value collides when it carries both labels
    n_groups = int(keys.max()) + 1 if keys.size else 0
    has_pos = np.bincount(keys[y == 1], minlength=n_groups) > 0
    has_neg = np.bincount(keys[y == 0], minlength=n_groups) > 0
    bad = np.flatnonzero(has_pos & has_neg)
    pairs = []
    for g in bad[:limit] if limit is not None else bad:
        members = np.flatnonzero(keys == g)
        pos = members[y[members] == 1]
        neg = members[y[members] == 0]
        p = pos[0]
        dist = np.count_nonzero(X[neg] != X[p], axis=1)
        pairs.append((int(p), int(neg[int(np.argmin(dist))])))
    return pairs


def projection_keys(P: np.ndarray) -> np.ndarray:
    """Group ids ``0..g-1`` of the distinct rows of ``P`` (equal rows, equal ids)."""
    if P.shape[1] == 0:
        return np.zeros(P.shape[0], dtype=np.int64)
    if P.size and P.min() >= 0:
        # non-negative codes: one mixed-radix integer per row, then a 1-D unique,
        # much faster than a row-wise one (this runs for every candidate subset)
        radix = P.max(axis=0).astype(np.int64) + 1
        if float(np.log2(radix).sum()) < 62:     # the codes fit an int64 (no overflow)
            code = np.ravel_multi_index(P.T.astype(np.int64), radix)
            return np.unique(code, return_inverse=True)[1].reshape(-1)
    return np.unique(P, axis=0, return_inverse=True)[1].reshape(-1)


def is_consistent(X: np.ndarray, y: np.ndarray, subset: Sequence[int]) -> bool:
    """Return True when no positive and negative row of ``X`` agree on all of ``subset``."""
    X, y = check_xy(X, y)
    return not _colliding_pairs(X, y, subset, limit=1)


def missed_sets(X: np.ndarray, y: np.ndarray, subset: Sequence[int],
                excluded: np.ndarray | None = None, limit: int = 32) -> np.ndarray:
    """
    Difference sets (boolean rows) that ``subset`` does not hit.

    One per colliding projection value (see :func:`colliding_pairs`), at most ``limit``; empty when
    the subset is consistent. Raises :class:`NoConsistentSubset` when such a set has no feature
    outside the boolean mask ``excluded``: nothing allowed can ever hit it.
    """
    pairs = _colliding_pairs(X, y, subset, limit=limit)
    if not pairs:
        return np.zeros((0, X.shape[1]), dtype=bool)
    p, n = np.asarray(pairs).T
    diffs = X[p] != X[n]
    allowed = diffs if excluded is None else diffs & ~excluded
    if not allowed.any(axis=1).all():
        raise NoConsistentSubset("a positive and a negative instance agree on every "
                                 "allowed feature")
    return diffs


def difference_sets(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """
    Distinct difference sets ``D(p, n)`` of all positive-negative pairs.

    Returns a boolean matrix of shape ``(m, d)``, one distinct row per set, rows in
    lexicographic order of their bytes (deterministic). Memory is
    ``n_pos * n_neg * d`` booleans before deduplication.
    """
    X, y = check_xy(X, y)
    pos, neg = X[y == 1], X[y == 0]
    if len(pos) == 0 or len(neg) == 0:
        return np.zeros((0, X.shape[1]), dtype=bool)
    diff = (pos[:, None, :] != neg[None, :, :]).reshape(-1, X.shape[1])
    return np.unique(diff, axis=0)


# ------------------------------------------------------------------------- the solvers

class Solver(abc.ABC):
    """
    A search for all minimum consistent subsets, keeping its own state between updates.

    :class:`IncrementalMinFeatures` calls :meth:`search` only when the survivors of the
    last answer do not settle the new one, with checked inputs; a solver may keep what
    it learnt (difference sets, constraints) because rows are only ever appended, until
    :meth:`reset`.
    """

    name: str

    @abc.abstractmethod
    def search(self, X: np.ndarray, y: np.ndarray, known: Known, *, min_size: int,
               max_solutions: int, start: Sequence[Sequence[int]] = ()) -> MinFeaturesResult:
        """
        All minimum consistent subsets of ``(X, y)`` under ``known``.

        ``min_size`` is a valid lower bound (the answer never shrinks as rows arrive);
        ``start`` lists subsets already known to be consistent and of minimum size.
        Raises :class:`NoConsistentSubset`.
        """

    @abc.abstractmethod
    def reset(self) -> None:
        """Forget everything learnt: the next rows are a different dataset."""


# ------------------------------------------------------------------------ entry points

def minimum_consistent_subsets(X: np.ndarray, y: np.ndarray, solver: Solver, *,
                               required: Iterable[int] = (), excluded: Iterable[int] = (),
                               max_solutions: int = 1000) -> MinFeaturesResult:
    """
    Find every smallest subset of columns of ``X`` consistent with labels ``y``.

    Found by ``solver`` (e.g. ``FocusSolver()``). Raises :class:`NoConsistentSubset` for
    contradictory data (or when ``excluded`` leaves nothing that separates them).
    """
    return IncrementalMinFeatures(solver, max_solutions).update(
        X, y, required=required, excluded=excluded)


class IncrementalMinFeatures:
    """
    Minimum consistent subsets of a dataset that only grows (rows appended).

    Two facts make updates cheap: difference sets of old pairs never change (only the
    pairs involving new rows are added), and the minimum size never decreases. So when
    the previous enumeration was complete and some of its subsets are still consistent,
    those survivors *are* the new complete answer, found without any search; otherwise
    the solver searches from the previous size. A search cut short by its budget
    (:class:`SearchCutShort`) leaves the size it proved, and the next one starts there.

    Parameters
    ----------
    solver : Solver
        The search (:class:`~pbd_learner.focus.FocusSolver`,
        :class:`~pbd_learner.milp.MilpSolver`).
    max_solutions : int
        Enumeration cap.

    """

    def __init__(self, solver: Solver, max_solutions: int = 1000):
        self.solver = solver
        self.max_solutions = int(max_solutions)
        self.reset()

    def reset(self) -> None:
        self._n = 0           # rows seen
        self._d: int | None = None
        self._last: MinFeaturesResult | None = None
        self._floor = 0       # proven: no consistent subset is smaller (a search cut short)
        self._known = Known()
        self.solver.reset()

    @property
    def min_size(self) -> int:
        """Return a proven lower bound on the minimum size of the rows seen so far (0: none)."""
        return max(self._floor, self._last.size if self._last is not None else 0)

    def update(self, X: np.ndarray, y: np.ndarray, *, required: Iterable[int] = (),
               excluded: Iterable[int] = (), budget=None) -> MinFeaturesResult:
        """
        Return the answer for all of ``(X, y)``; rows beyond the previous call are new.

        If ``X`` has fewer rows or other columns than before (a different dataset), state
        is reset. ``budget`` (a :class:`~pbd_learner.search_budget.Budget`, for a solver
        whose ``search`` takes one: :class:`~pbd_learner.focus.FocusSolver`) bounds the
        search; when it runs out, :class:`SearchCutShort` is raised and the next update
        goes on from the size it proved.
        """
        X, y = check_xy(X, y)
        known = Known(frozenset(int(j) for j in required), frozenset(int(j) for j in excluded))
        if X.shape[0] < self._n or X.shape[1] != self._d:
            self.reset()            # a different dataset
            self._d = X.shape[1]
        if known != self._known:  # answers change the problem: no reuse of the last one
            self._last, self._floor = None, 0
            self._known = known
        self._n = X.shape[0]
        last = self._last
        alive: tuple[tuple[int, ...], ...] = ()
        if last is not None:
            alive = tuple(s for s in last.subsets if not _colliding_pairs(X, y, s, limit=1))
            if alive and (last.complete or len(alive) >= self.max_solutions):
                # complete: the survivors are the answer; capped and still full: the
                # cap allows nothing more to be found
                self._last = MinFeaturesResult(last.size, alive, last.complete, last.method)
                return self._last
        # Survivors of a truncated list still have the minimum size (it never
        # decreases); the search only has to find the others.
        limit = {} if budget is None else {"budget": budget}
        try:
            self._last = self.solver.search(X, y, known, min_size=self.min_size,
                                            max_solutions=self.max_solutions, start=alive,
                                            **limit)
        except SearchCutShort as cut:
            self._floor = max(self._floor, cut.min_size)   # more rows never lower it
            raise
        return self._last
