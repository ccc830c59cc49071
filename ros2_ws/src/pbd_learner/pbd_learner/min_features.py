"""Smallest feature subsets consistent with every demonstration (the MIN-FEATURES bias).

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

Two exact formulations find *all* minimum subsets (the ambiguity the learner reports):

``focus`` (the default, at every size)
    Depth-first branching by increasing size ``k``: take a difference set not yet hit
    and branch on each of its features, excluding the features of earlier siblings, so
    every hitting set of size ``k`` is produced exactly once. Sets are bit-packed rows,
    so any ``d`` works. What makes it scale is a partition of the features into groups
    (:func:`focus_hitting_sets`): on the matching task, the block's attributes and the
    place's. Two instances of the same block differ only in place features, two of the
    same place only in block features, so each group needs its own features; that gives
    a lower bound (4 at once on the paper's rules), and a node whose bound equals its
    budget splits into one small search per group, joined by a matrix product over the
    sets that span groups. Every reported subset is checked against the data, so the
    pool of sets may be partial (pairs of further rows enter lazily once the pool holds
    :data:`POOL_MAX_BYTES`).
``milp``
    Integer program ``min sum_j x_j  s.t.  sum_{j in D} x_j >= 1`` for each difference set
    ``D``, ``x in {0,1}^d``, solved exactly by HiGHS through :func:`scipy.optimize.milp`.
    The ``n_pos * n_neg`` constraints are never built: they are generated lazily. A
    candidate solution is checked by grouping instances on their projection onto the
    solution (``O(n |S|)``); each positive-negative collision is a violated constraint
    and is added, and the program is solved again until the solution is consistent.
    Further minimum solutions are enumerated with *no-good* cuts
    ``sum_{j in S} x_j <= |S| - 1`` under ``sum_j x_j = k`` until the program becomes
    infeasible or a cap is reached. The constraint pool is kept between updates (a
    difference set stays valid forever). An independent formulation for checking focus
    and a baseline for the scaling benchmark: its LP relaxation is weak on dense random
    difference sets (about 2 where the optimum is 4), so it is slow above ~100 features.

Known answers from the instructor enter both as fixed variables: ``required`` features
(known to matter) are in every reported subset, ``excluded`` ones (known irrelevant) in
none; sizes then count the required features too.

Reported order (the deterministic tie-break): subsets are tuples of increasing column
indices, listed in lexicographic order; the first is the one a strategy reports.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

#: Largest pool of difference sets kept in memory (bytes of packed rows); beyond it the
#: pairs of further rows enter only when a candidate subset misses them (lazy).
POOL_MAX_BYTES = 1 << 24


class NoConsistentSubset(ValueError):
    """No allowed subset separates the positives from the negatives.

    Raised when a positive and a negative instance agree on every allowed feature
    (contradictory demonstrations, or the needed features were excluded).
    """


@dataclass(frozen=True)
class MinFeaturesResult:
    """All smallest consistent subsets found.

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


# --------------------------------------------------------------------------- consistency

def _check_xy(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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
    """Positive-negative pairs (row indices) that agree on every feature of ``subset``.

    One pair per colliding projection value: the positive and its closest negative (in
    Hamming distance over all features), because that pair has the smallest difference
    set, i.e. the tightest hitting-set constraint. At most ``limit`` pairs.
    """
    X, y = _check_xy(X, y)
    keys = _projection_keys(X[:, list(subset)])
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


def _projection_keys(P: np.ndarray) -> np.ndarray:
    """Group ids ``0..g-1`` of the distinct rows of ``P`` (equal rows, equal ids)."""
    if P.shape[1] == 0:
        return np.zeros(P.shape[0], dtype=np.int64)
    if P.size and P.min() >= 0:
        # non-negative codes: one mixed-radix integer per row, then a 1-D unique,
        # much faster than a row-wise one (this runs for every candidate subset)
        radix = P.max(axis=0).astype(np.int64) + 1
        if float(np.prod(radix.astype(float))) < 2.0 ** 62:
            code = np.ravel_multi_index(P.T.astype(np.int64), radix)
            return np.unique(code, return_inverse=True)[1].reshape(-1)
    return np.unique(P, axis=0, return_inverse=True)[1].reshape(-1)


def is_consistent(X: np.ndarray, y: np.ndarray, subset: Sequence[int]) -> bool:
    """True when no positive and negative row of ``X`` agree on all of ``subset``."""
    return not colliding_pairs(X, y, subset, limit=1)


def missed_sets(X: np.ndarray, y: np.ndarray, subset: Sequence[int],
                excluded: np.ndarray | None = None, limit: int = 32) -> np.ndarray:
    """Difference sets (boolean rows) that ``subset`` does not hit: one per colliding
    projection value (see :func:`colliding_pairs`), at most ``limit``; empty when the
    subset is consistent. Raises :class:`NoConsistentSubset` when such a set has no
    feature outside the boolean mask ``excluded``: nothing allowed can ever hit it.
    """
    pairs = colliding_pairs(X, y, subset, limit=limit)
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
    """Distinct difference sets ``D(p, n)`` of all positive-negative pairs.

    Returns a boolean matrix of shape ``(m, d)``, one distinct row per set, rows in
    lexicographic order of their bytes (deterministic). Memory is
    ``n_pos * n_neg * d`` booleans before deduplication.
    """
    X, y = _check_xy(X, y)
    pos, neg = X[y == 1], X[y == 0]
    if len(pos) == 0 or len(neg) == 0:
        return np.zeros((0, X.shape[1]), dtype=bool)
    diff = (pos[:, None, :] != neg[None, :, :]).reshape(-1, X.shape[1])
    return np.unique(diff, axis=0)


# ------------------------------------------------------------------------------- focus

class DifferenceSetPool:
    """Distinct difference sets, one bit-packed row (one bit per feature) each.

    Rows are ``uint8`` words in little bit order (feature ``j`` is bit ``j % 8`` of byte
    ``j // 8``). Each set also knows its *group*: the features may be partitioned into
    groups (e.g. the attributes of the block and those of the place), and a set whose
    features all lie in one group ``g`` can only be hit by a feature of ``g``; that gives
    the search its lower bound (see :func:`focus_hitting_sets`). ``group[i]`` is that
    group, or -1 for a set spanning several.

    Parameters
    ----------
    d : int
        Number of features.
    groups : sequence of int, optional
        Group id of each feature (any partition is valid; it only changes the bound's
        strength). Default: one group.
    """

    def __init__(self, d: int, groups: Sequence[int] | None = None):
        self.d = int(d)
        self.nbytes = (self.d + 7) // 8
        g = np.zeros(self.d, dtype=np.int64) if groups is None else np.asarray(groups)
        if g.shape != (self.d,):
            raise ValueError(f"groups must give one group per feature: {g.shape} vs ({self.d},)")
        _, g = np.unique(g, return_inverse=True)
        self.inside = [self.pack(g == k)[0] for k in range(int(g.max()) + 1 if d else 0)]
        self.rows = np.zeros((0, self.nbytes), dtype=np.uint8)
        self.group = np.zeros(0, dtype=np.int64)

    def __len__(self) -> int:
        return self.rows.shape[0]

    def pack(self, sets: np.ndarray) -> np.ndarray:
        """Boolean ``(m, d)`` rows (or one ``(d,)`` row) as packed ``(m, nbytes)`` rows."""
        sets = np.atleast_2d(np.asarray(sets, dtype=bool))
        if sets.shape[1] != self.d:
            raise ValueError(f"sets have {sets.shape[1]} features, the pool {self.d}")
        return np.packbits(sets, axis=1, bitorder="little")

    def add(self, sets: np.ndarray, *, dedupe: bool = True) -> np.ndarray:
        """Append boolean ``(m, d)`` sets; returns the indices of the rows added.

        With ``dedupe`` the whole pool is re-sorted into distinct rows (indices change:
        only between searches). Without it the rows are appended as given (the search's
        own additions, new by construction).
        """
        new = self.pack(sets) if np.asarray(sets).size else np.zeros((0, self.nbytes), np.uint8)
        start = len(self)
        rows = np.concatenate([self.rows, new])
        if dedupe:
            rows = np.unique(rows, axis=0)
            start = 0
        self.rows = rows
        fresh = rows[start:]
        group = np.full(len(fresh), -1, dtype=np.int64)
        for k, inside in enumerate(self.inside):
            group[~(fresh & ~inside).any(axis=1)] = k
        self.group = np.concatenate([self.group[:start], group])
        return np.arange(start, len(self))

    def contains(self, idx: np.ndarray, j: int) -> np.ndarray:
        """For the sets ``idx``: does each contain feature ``j``?"""
        return ((self.rows[idx, j >> 3] >> (j & 7)) & 1).astype(bool)

    def unhit(self, idx: np.ndarray, features) -> np.ndarray:
        """The sets of ``idx`` that contain none of ``features``."""
        for j in features:
            idx = idx[~self.contains(idx, j)]
        return idx


def _unpack(word: np.ndarray, d: int) -> np.ndarray:
    return np.flatnonzero(np.unpackbits(word, bitorder="little")[:d])


class _FocusSearch:
    """Depth-first enumeration of the hitting sets of one size (see focus_hitting_sets)."""

    def __init__(self, pool: DifferenceSetPool, check, cap: int):
        self.pool, self.check, self.cap = pool, check, cap
        self.found: list[tuple[int, ...]] = []
        self.missed: np.ndarray | None = None   # pool indices of the last leaf's misses

    def bound(self, idx: np.ndarray, allowed: np.ndarray):
        """(lower bound on the features still needed, [(group, its bound, AND of its
        unhit sets)], the unhit sets restricted to ``allowed``).

        A group's unhit sets need 0 features (none unhit), 1 (some allowed feature of the
        group lies in all of them: their AND) or at least 2. Groups share no feature, so
        the bounds add up; sets spanning groups need at least 1 when nothing else does.
        """
        rows = self.pool.rows[idx] & allowed
        groups = self.pool.group[idx]
        total, parts = 0, []
        for g in np.unique(groups[groups >= 0]):
            inter = np.bitwise_and.reduce(rows[groups == g], axis=0)
            lb = 1 if inter.any() else 2
            total += lb
            parts.append((int(g), lb, inter))
        return max(total, 1 if idx.size else 0), parts, rows

    def node(self, chosen: list[int], idx: np.ndarray, allowed: np.ndarray,
             budget: int) -> None:
        if idx.size == 0:
            self.leaf(chosen, budget)
            if self.missed is None:
                return
            # sets the pool lacked: the search goes on against them (lazy constraints)
            idx = self.missed
        if budget == 0:
            return
        lb, parts, rows = self.bound(idx, allowed)
        if lb > budget or not rows.any(axis=1).all():
            return
        if lb == budget > 1 and self.split(chosen, idx, allowed, parts):
            return
        if budget == 1:
            candidates = np.bitwise_and.reduce(rows, axis=0)
            if self.check is None:   # nothing to check: each candidate is a solution
                room = self.cap - len(self.found)
                self.found += [tuple(sorted(chosen + [int(j)]))
                               for j in _unpack(candidates, self.pool.d)[:room]]
                return
        else:
            candidates = next((inter for _, g_lb, inter in parts
                               # the other groups take lb - g_lb features at least: this
                               # one gets one at most, in every unhit set of the group
                               if g_lb == 1 and budget - (lb - 1) == 1), None)
            if candidates is None:   # the smallest unhit set: fewest branches
                candidates = rows[int(np.argmin(np.bitwise_count(rows).sum(axis=1)))]
        allowed = allowed.copy()
        seen = len(self.pool)
        for j in _unpack(candidates, self.pool.d):
            if len(self.pool) > seen:   # a leaf below added sets: this node needs them too
                more = self.pool.unhit(np.arange(seen, len(self.pool)), chosen)
                idx, seen = np.concatenate([idx, more]), len(self.pool)
            rest = idx[~self.pool.contains(idx, int(j))]
            self.node(chosen + [int(j)], rest, allowed, budget - 1)
            if len(self.found) >= self.cap:
                return
            # later siblings may not use j: each hitting set is reached by one path only
            allowed[j >> 3] &= np.uint8(~(1 << (j & 7)) & 0xFF)

    def leaf(self, chosen: list[int], budget: int) -> None:
        """``chosen`` hits every set of the pool: report it if the check agrees, else
        keep the sets it misses in ``self.missed`` (added to the pool)."""
        missed = self.check(chosen) if self.check is not None else None
        if missed is None or len(missed) == 0:
            if budget:
                raise ValueError("a consistent subset smaller than the lower bound "
                                 "exists: min_size was not a valid bound")
            self.found.append(tuple(sorted(chosen)))
            self.missed = None
        else:
            self.missed = self.pool.add(missed, dedupe=False)

    def split(self, chosen: list[int], idx: np.ndarray, allowed: np.ndarray,
              parts) -> bool:
        """Solve a *tight* node (bound == budget) group by group; False if it cannot.

        Tight means every group takes exactly its bound: 1 feature from its AND, or 2
        that hit its own unhit sets (a search inside the group alone, the same for every
        choice in the other groups). The product of the groups' options is filtered by
        the sets spanning groups, with one matrix product per pair of groups.
        """
        mixed = idx[self.pool.group[idx] < 0]
        if len(parts) < 2 and not mixed.size:
            return False                     # nothing to split: plain branching
        d = self.pool.d
        options = []
        for g, g_lb, inter in parts:
            if g_lb == 1:
                opts = _unpack(inter, d)[:, None]
            else:
                inside = self.pool.inside[g] & allowed
                sub = _FocusSearch(self.pool, None, _SPLIT_OPTIONS_MAX)
                sub.node([], idx[self.pool.group[idx] == g], inside, g_lb)
                if len(sub.found) >= _SPLIT_OPTIONS_MAX:
                    return False             # too many to join: branch instead
                opts = np.array(sorted(sub.found), dtype=np.int64).reshape(-1, g_lb)
            if not len(opts):
                return True                  # a group cannot be completed: no solution
            if len(opts) * max(1, len(mixed)) > _SPLIT_CELLS_MAX:
                return False
            options.append(opts)
        bits = np.unpackbits(self.pool.rows[mixed], axis=1, bitorder="little")[:, :d]
        # misses[k][s, i]: option i of group k misses spanning set s
        misses = [(bits[:, o].sum(axis=2) == 0).astype(np.float32) for o in options]
        # partial combinations of the first groups, and the spanning sets each misses
        combos = np.zeros((1, 0), dtype=np.int64)
        missing = np.ones((len(mixed), 1), dtype=np.float32)
        for opts, miss in zip(options[:-1], misses[:-1]):
            if len(combos) * len(opts) * max(1, len(mixed)) > _SPLIT_CELLS_MAX:
                return False
            i, j = np.divmod(np.arange(len(combos) * len(opts)), len(opts))
            combos = np.concatenate([combos[i], opts[j]], axis=1)
            missing = missing[:, i] * miss[:, j]
        # with the last group: keep the pairs missing no spanning set (a zero in the
        # product of the miss indicators), a block of combinations at a time so that an
        # enumeration stopped at the cap stops early
        for start in range(0, len(combos), 256):
            both = missing[:, start:start + 256].T @ misses[-1]
            for i, row in enumerate(both):
                for j in np.flatnonzero(row == 0):
                    self.leaf(chosen + combos[start + i].tolist() + options[-1][j].tolist(), 0)
                    if len(self.found) >= self.cap:
                        return True
        return True


#: Most options per group a tight node joins, and most (option x spanning set) cells of
#: its miss matrices (else it branches as usual).
_SPLIT_OPTIONS_MAX = 50000
_SPLIT_CELLS_MAX = 20_000_000


def focus_hitting_sets(pool: DifferenceSetPool | np.ndarray, *, required: Iterable[int] = (),
                       excluded: Iterable[int] = (), min_size: int = 0,
                       max_solutions: int = 1000, check=None) -> MinFeaturesResult:
    """All minimum hitting sets of a family of difference sets, by FOCUS-style search.

    By increasing size ``k`` from a lower bound: take a set not yet hit and branch on each
    of its allowed features, excluding the features of earlier siblings so that every
    hitting set of size ``k`` is produced once. Two facts prune and narrow the branches
    (``g`` ranges over the feature groups of the pool, ``U_g`` the unhit sets inside
    ``g``, ``r`` the features left to choose):

    * ``LB = sum_g LB_g``, ``LB_g = 0`` if ``U_g`` is empty, 1 if some allowed feature of
      ``g`` is in every set of ``U_g`` (``AND U_g != 0``), else 2: a branch with
      ``LB > r`` is cut;
    * if a group can get only one more feature (``r - (LB - LB_g) = 1``), that feature is
      in ``AND U_g``: the node branches on that intersection, usually a handful of
      features, instead of a set of hundreds. At ``r = 1`` it branches on the AND of all
      unhit sets.

    On the matching task the groups are the block's and the place's attributes: sets
    from two instances of the same block contain only place features and vice versa, so
    the bound is 4 at once and each side is completed by intersections.

    Parameters
    ----------
    pool : DifferenceSetPool or boolean array (m, d)
        The difference sets (a boolean array is one group, no lazy constraints).
    required, excluded : iterables of int
        Features forced into, or kept out of, every solution.
    min_size : int
        A known lower bound on the answer (e.g. the previous update's size).
    max_solutions : int
        Stop enumerating after this many subsets (``complete`` is then False).
    check : callable, optional
        ``check(subset) -> boolean (m', d)`` difference sets the subset does not hit
        (empty when it is consistent). Given, every subset is checked against it before
        it is reported, so the pool may hold only some of the sets (lazy constraints):
        the missing ones are added when a subset misses them.
    """
    if not isinstance(pool, DifferenceSetPool):
        sets = np.asarray(pool, dtype=bool)
        pool = DifferenceSetPool(sets.shape[1])
        pool.add(sets)
    d = pool.d
    req, exc = sorted({int(j) for j in required}), sorted({int(j) for j in excluded})
    if set(req) & set(exc):
        raise ValueError("a feature cannot be both required and excluded")
    allowed_bool = np.ones(d, dtype=bool)
    allowed_bool[exc] = False
    allowed_bool[req] = False        # already chosen
    allowed = pool.pack(allowed_bool)[0]
    idx = pool.unhit(np.arange(len(pool)), req)
    if idx.size and not (pool.rows[idx] & allowed).any(axis=1).all():
        raise NoConsistentSubset("a positive and a negative instance agree on every "
                                 "allowed feature")
    search = _FocusSearch(pool, check, max_solutions)
    k = max(min_size - len(req), search.bound(idx, allowed)[0])
    while k <= int(allowed_bool.sum()):
        search.node(list(req), idx, allowed, k)
        if search.found:
            subsets = tuple(sorted(search.found))
            return MinFeaturesResult(k + len(req), subsets, len(subsets) < max_solutions,
                                     "focus")
        # sets added by checks below stay in the pool and count from now on
        idx = pool.unhit(np.arange(len(pool)), req)
        k += 1
    raise NoConsistentSubset("no allowed subset is consistent")


# -------------------------------------------------------------------------------- milp

class LazyHittingSetMILP:
    """Exact minimum hitting sets of all difference sets of a growing dataset, by MILP.

    Keeps the generated constraints (boolean rows over features) between calls; see
    the module docstring for the formulation.

    Parameters
    ----------
    d : int
        Number of features.
    batch : int
        Violated constraints added per round (one per colliding projection value).
    """

    def __init__(self, d: int, batch: int = 32):
        self.d = int(d)
        self.batch = int(batch)
        self.rows: list[np.ndarray] = []
        self._seen: set[bytes] = set()
        self.n_solves = 0

    def add_constraints(self, rows: np.ndarray) -> int:
        """Add difference sets (boolean rows); returns how many were new."""
        new = 0
        for r in np.atleast_2d(np.asarray(rows, dtype=bool)):
            key = np.packbits(r).tobytes()
            if key not in self._seen:
                self._seen.add(key)
                self.rows.append(r.copy())
                new += 1
        return new

    def _solve(self, fixed_one: np.ndarray, fixed_zero: np.ndarray,
               cuts: list[tuple[int, ...]], size: int | None,
               min_size: int = 0) -> tuple[int, ...] | None:
        from scipy.optimize import Bounds, LinearConstraint, milp
        from scipy.sparse import csr_matrix, vstack

        d = self.d
        lb = fixed_one.astype(float)
        ub = (~fixed_zero).astype(float)
        blocks, lo, hi = [], [], []
        if self.rows:
            A = csr_matrix(np.asarray(self.rows, dtype=float))
            blocks.append(A)
            lo.append(np.ones(A.shape[0]))
            hi.append(np.full(A.shape[0], np.inf))
        for cut in cuts:  # no-good: not all of this solution again
            row = np.zeros(d)
            row[list(cut)] = 1.0
            blocks.append(csr_matrix(row))
            lo.append([-np.inf])
            hi.append([len(cut) - 1])
        if size is not None or min_size > 0:
            # sum_j x_j = size, or >= a known lower bound: the LP relaxation of dense
            # difference sets is weak (about 2 where the optimum is 4), so the bound
            # spares HiGHS proving it and lets the first feasible subset be optimal.
            blocks.append(csr_matrix(np.ones((1, d))))
            lo.append([size if size is not None else min_size])
            hi.append([size if size is not None else np.inf])
        constraints = ([LinearConstraint(vstack(blocks).tocsr(), np.concatenate(lo),
                                         np.concatenate(hi))] if blocks else [])
        # Pure cardinality: ties between minimum subsets are left to the solver (which is
        # deterministic); the caller enumerates all of them and sorts.
        res = milp(np.ones(d), integrality=np.ones(d), bounds=Bounds(lb, ub),
                   constraints=constraints)
        self.n_solves += 1
        if res.status == 2:  # infeasible
            return None
        if not res.success:
            raise RuntimeError(f"HiGHS failed: {res.message}")
        return tuple(int(j) for j in np.flatnonzero(res.x > 0.5))

    def _solve_consistent(self, X, y, fixed_one, fixed_zero, cuts, size, min_size=0):
        """Solve, add the constraints the solution violates, repeat until consistent."""
        while True:
            sol = self._solve(fixed_one, fixed_zero, cuts, size, min_size)
            if sol is None:
                return None
            diffs = missed_sets(X, y, sol, fixed_zero, self.batch)
            if not len(diffs):
                return sol
            self.add_constraints(diffs)

    def solve(self, X: np.ndarray, y: np.ndarray, *, required: Iterable[int] = (),
              excluded: Iterable[int] = (), max_solutions: int = 1000,
              start: Sequence[Sequence[int]] = (), min_size: int = 0) -> MinFeaturesResult:
        """All minimum consistent subsets of ``(X, y)`` (see :class:`MinFeaturesResult`).

        ``start`` may list subsets already known to be consistent *and* of minimum size
        (all of one size, fitting ``required``/``excluded``); the search then only
        enumerates the others. ``min_size`` is a known lower bound on the minimum size
        (valid, e.g., from the same data with fewer rows: it never decreases).
        """
        X, y = _check_xy(X, y)
        if X.shape[1] != self.d:
            raise ValueError(f"X has {X.shape[1]} features, the program {self.d}")
        fixed_one = np.zeros(self.d, dtype=bool)
        fixed_zero = np.zeros(self.d, dtype=bool)
        fixed_one[list(required)] = True
        fixed_zero[list(excluded)] = True
        if np.any(fixed_one & fixed_zero):
            raise ValueError("a feature cannot be both required and excluded")
        if start:
            # Known minimum subsets (e.g. the survivors of the last update) fix k
            # and are excluded by cuts; only the others are searched.
            found = [tuple(sorted(int(j) for j in s)) for s in start]
        else:
            first = self._solve_consistent(X, y, fixed_one, fixed_zero, [], None, min_size)
            if first is None:
                raise NoConsistentSubset("no allowed subset is consistent")
            found = [first]
        k = len(found[0])
        while len(found) < max_solutions:
            nxt = self._solve_consistent(X, y, fixed_one, fixed_zero, found, k)
            if nxt is None:
                break
            found.append(nxt)
        return MinFeaturesResult(k, tuple(sorted(found)), len(found) < max_solutions,
                                 "milp")


# ------------------------------------------------------------------------ entry points

def minimum_consistent_subsets(X: np.ndarray, y: np.ndarray, *, method: str = "auto",
                               required: Iterable[int] = (), excluded: Iterable[int] = (),
                               groups: Sequence[int] | None = None,
                               max_solutions: int = 1000) -> MinFeaturesResult:
    """Every smallest subset of columns of ``X`` consistent with labels ``y``.

    ``method`` is ``"focus"`` (the default under ``"auto"``) or ``"milp"``; ``groups``
    partitions the features for focus's bound (see :func:`focus_hitting_sets`). Raises
    :class:`NoConsistentSubset` for contradictory data.
    """
    X, y = _check_xy(X, y)
    search = IncrementalMinFeatures(X.shape[1], method, max_solutions, groups=groups)
    return search.update(X, y, required=required, excluded=excluded)


def _resolve(method: str) -> str:
    if method == "auto":
        return "focus"
    if method not in ("focus", "milp"):
        raise ValueError(f"method must be 'auto', 'focus' or 'milp', not {method!r}")
    return method


class IncrementalMinFeatures:
    """Minimum consistent subsets of a dataset that only grows (rows appended).

    Two facts make updates cheap: difference sets of old pairs never change (only the
    pairs involving new rows are added), and the minimum size never decreases. So when
    the previous enumeration was complete and some of its subsets are still consistent,
    those survivors *are* the new complete answer, found without any search; otherwise
    the search restarts at the previous size.

    Parameters
    ----------
    d : int
        Number of features.
    method : {"auto", "focus", "milp"}
        See :func:`minimum_consistent_subsets`.
    max_solutions : int
        Enumeration cap.
    groups : sequence of int, optional
        Feature groups for focus's bound (e.g. block and place attributes).
    """

    def __init__(self, d: int, method: str = "auto", max_solutions: int = 1000,
                 groups: Sequence[int] | None = None):
        self.d = int(d)
        self.method = _resolve(method)
        self.max_solutions = int(max_solutions)
        self.groups = groups
        self.reset()

    def reset(self) -> None:
        self._n = 0           # rows seen
        self._pooled = 0      # rows whose pairs were offered to the pool
        self._pool = DifferenceSetPool(self.d, self.groups) if self.method == "focus" else None
        self._milp = LazyHittingSetMILP(self.d) if self.method == "milp" else None
        self._last: MinFeaturesResult | None = None
        self._known: tuple[frozenset[int], frozenset[int]] = (frozenset(), frozenset())

    def update(self, X: np.ndarray, y: np.ndarray, *, required: Iterable[int] = (),
               excluded: Iterable[int] = ()) -> MinFeaturesResult:
        """The answer for all of ``(X, y)``; rows beyond the previous call are new.

        If ``X`` has fewer rows than before (a different dataset), state is reset.
        """
        X, y = _check_xy(X, y)
        if X.shape[1] != self.d:
            raise ValueError(f"X has {X.shape[1]} features, expected {self.d}")
        known = (frozenset(int(j) for j in required), frozenset(int(j) for j in excluded))
        if known[0] & known[1]:
            raise ValueError("a feature cannot be both required and excluded")
        if X.shape[0] < self._n:
            self.reset()
        if known != self._known:  # answers change the problem: no reuse of the last one
            self._last = None
            self._known = known
        self._n = X.shape[0]
        last = self._last
        alive: tuple[tuple[int, ...], ...] = ()
        if last is not None:
            alive = tuple(s for s in last.subsets if is_consistent(X, y, s))
            if alive and (last.complete or len(alive) >= self.max_solutions):
                # complete: the survivors are the answer; capped and still full: the
                # cap allows nothing more to be found
                self._last = MinFeaturesResult(last.size, alive, last.complete, self.method)
                return self._last
        # Survivors of a truncated list still have the minimum size (it never
        # decreases); the search only has to find the others.
        min_size = last.size if last is not None else 0
        if self.method == "focus":
            self._grow_pool(X, y)   # only when a search runs: most updates need none
            excluded_mask = np.zeros(self.d, dtype=bool)
            excluded_mask[list(known[1])] = True
            result = focus_hitting_sets(
                self._pool, required=known[0], excluded=known[1], min_size=min_size,
                max_solutions=self.max_solutions,
                check=lambda subset: missed_sets(X, y, subset, excluded_mask))
        else:
            result = self._milp.solve(X, y, required=known[0], excluded=known[1],
                                      max_solutions=self.max_solutions, start=alive,
                                      min_size=min_size)
        self._last = result
        return result

    def _grow_pool(self, X: np.ndarray, y: np.ndarray) -> None:
        """Add the difference sets of the pairs involving rows not offered yet, while the
        pool stays under :data:`POOL_MAX_BYTES` (the search's checks add the rest)."""
        old, n = self._pooled, X.shape[0]
        if n == old:
            return
        self._pooled = n
        new_pos = np.flatnonzero(y[old:] == 1) + old
        new_neg = np.flatnonzero(y[old:] == 0) + old
        old_pos = np.flatnonzero(y[:old] == 1)
        all_neg = np.flatnonzero(y == 0)
        n_pairs = len(new_pos) * len(all_neg) + len(old_pos) * len(new_neg)
        if (len(self._pool) + n_pairs) * self._pool.nbytes > POOL_MAX_BYTES:
            return
        # new positives against every negative, old positives against new negatives
        parts = [(X[P][:, None, :] != X[N][None, :, :]).reshape(-1, self.d)
                 for P, N in ((new_pos, all_neg), (old_pos, new_neg)) if len(P) and len(N)]
        if parts:
            self._pool.add(np.concatenate(parts))
