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

``focus``
    Depth-first branching by increasing size ``k``: take the smallest difference set not
    yet hit and branch on each of its features, excluding the features of earlier
    siblings, so every hitting set of size ``k`` is produced exactly once. A packing of
    pairwise disjoint unhit sets is a lower bound that prunes a branch. Difference sets
    are machine words (one bit per feature), so it is used when ``d <= 64``; it is what
    runs on the paper's 30-feature benchmark.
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
    difference set stays valid forever), so it scales with the number of *needed*
    constraints, not with pairs. Used when ``d > 64``.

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

# Families larger than this are not reduced to their inclusion-minimal members.
_MINIMAL_MAX = 4096

#: Largest feature count handled by the word-packed ``focus`` search under ``method="auto"``.
FOCUS_MAX_FEATURES = 64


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
    cols = list(subset)
    if len(cols) == 0:
        keys = np.zeros(len(y), dtype=np.int64)
    else:
        _, keys = np.unique(X[:, cols], axis=0, return_inverse=True)
        keys = keys.reshape(-1)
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


def is_consistent(X: np.ndarray, y: np.ndarray, subset: Sequence[int]) -> bool:
    """True when no positive and negative row of ``X`` agree on all of ``subset``."""
    return not colliding_pairs(X, y, subset, limit=1)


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


def minimal_sets(masks: np.ndarray, chunk: int = 1024) -> np.ndarray:
    """Inclusion-minimal members of a family of word-packed sets (``uint64`` array).

    A superset is hit whenever its subset is, so dropping it keeps every hitting set.
    Returned sorted by size, then value (the branching order of :func:`focus_hitting_sets`).
    """
    masks = np.unique(np.asarray(masks, dtype=np.uint64))
    keep = np.ones(masks.size, dtype=bool)
    for start in range(0, masks.size, chunk):
        block = masks[start:start + chunk]
        # s is a proper subset of m  <=>  s & m == s and s != m
        sub = ((masks[None, :] & block[:, None]) == masks[None, :]) & \
              (masks[None, :] != block[:, None])
        keep[start:start + chunk] = ~sub.any(axis=1)
    kept = masks[keep]
    return kept[np.lexsort((kept, _popcount(kept)))]


def _popcount(a: np.ndarray) -> np.ndarray:
    return np.bitwise_count(np.asarray(a, dtype=np.uint64)).astype(np.int64)


def pack(rows: np.ndarray) -> np.ndarray:
    """Boolean ``(m, d)`` rows, ``d <= 64``, as ``uint64`` words (bit j = feature j)."""
    rows = np.asarray(rows, dtype=bool)
    if rows.shape[1] > 64:
        raise ValueError(f"cannot pack {rows.shape[1]} features into a 64-bit word")
    weights = np.left_shift(np.uint64(1), np.arange(rows.shape[1], dtype=np.uint64))
    return (rows.astype(np.uint64) * weights).sum(axis=1, dtype=np.uint64)


def _bits(word: int) -> list[int]:
    out = []
    while word:
        low = word & -word
        out.append(low.bit_length() - 1)
        word ^= low
    return out


def _as_mask(features: Iterable[int]) -> int:
    m = 0
    for j in features:
        m |= 1 << int(j)
    return m


# ------------------------------------------------------------------------------- focus

def focus_hitting_sets(masks: np.ndarray, d: int, *, required: Iterable[int] = (),
                       excluded: Iterable[int] = (), min_size: int = 0,
                       max_solutions: int = 1000) -> MinFeaturesResult:
    """All minimum hitting sets of word-packed sets by FOCUS-style branching.

    Parameters
    ----------
    masks : array of uint64
        The difference sets (bit j = feature j), any order, duplicates allowed.
    d : int
        Number of features (``<= 64``).
    required, excluded : iterables of int
        Features forced into, or kept out of, every solution.
    min_size : int
        A known lower bound on the answer (e.g. the previous update's size); sizes below
        it are not searched.
    max_solutions : int
        Stop enumerating after this many subsets (``complete`` is then False).
    """
    if d > 64:
        raise ValueError("focus_hitting_sets packs features into 64-bit words; use milp")
    req, exc = _as_mask(required), _as_mask(excluded)
    if req & exc:
        raise ValueError("a feature cannot be both required and excluded")
    allowed = ((1 << d) - 1) & ~exc
    masks = np.unique(np.asarray(masks, dtype=np.uint64))
    # Dropping supersets only shrinks the arrays the search filters; it is quadratic,
    # so for large families the sets are just ordered by size (same answer).
    masks = (minimal_sets(masks) if masks.size <= _MINIMAL_MAX
             else masks[np.lexsort((masks, _popcount(masks)))])
    # sets the required features already hit impose nothing
    unhit = masks[(masks & np.uint64(req)) == 0] if req else masks
    if unhit.size and np.any((unhit & np.uint64(allowed)) == 0):
        raise NoConsistentSubset("a positive and a negative instance agree on every "
                                 "allowed feature")
    n_req = bin(req).count("1")
    # the lower bound of a disjoint packing also gives the first size worth trying
    k = max(min_size, n_req + _packing_bound(unhit, allowed))
    while True:
        found: list[int] = []
        _focus(req, unhit, allowed, k - n_req, found, max_solutions)
        if found:
            subsets = sorted(tuple(_bits(s)) for s in found)
            return MinFeaturesResult(k, tuple(subsets), len(found) < max_solutions, "focus")
        k += 1
        if k > n_req + bin(allowed).count("1"):  # pragma: no cover - guarded above
            raise NoConsistentSubset("no allowed subset is consistent")


def _packing_bound(unhit: np.ndarray, allowed: int, scan: int = 48) -> int:
    """Size of a greedy packing of pairwise disjoint sets: any hitting set is larger."""
    used, count = 0, 0
    for m in unhit[:scan]:  # sorted by size: small sets pack best
        m = int(m) & allowed
        if not m & used:
            used |= m
            count += 1
    return count


def _focus(chosen: int, unhit: np.ndarray, allowed: int, budget: int,
           found: list[int], cap: int) -> None:
    if unhit.size == 0:
        found.append(chosen)
        return
    if budget == 0 or _packing_bound(unhit, allowed) > budget:
        return
    first = int(unhit[0]) & allowed  # smallest unhit set: fewest branches
    for j in _bits(first):
        bit = 1 << j
        rest = unhit[(unhit & np.uint64(bit)) == 0]
        # later siblings may not use j: each hitting set is reached by one path only
        allowed &= ~bit
        if rest.size and np.any((rest & np.uint64(allowed)) == 0):
            continue  # some remaining set can no longer be hit
        _focus(chosen | bit, rest, allowed, budget - 1, found, cap)
        if len(found) >= cap:
            return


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
            pairs = colliding_pairs(X, y, sol, limit=self.batch)
            if not pairs:
                return sol
            p, n = np.asarray(pairs).T
            diffs = X[p] != X[n]
            if np.any(~(diffs & ~fixed_zero).any(axis=1)):
                raise NoConsistentSubset("a positive and a negative instance agree on "
                                         "every allowed feature")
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
                               max_solutions: int = 1000) -> MinFeaturesResult:
    """Every smallest subset of columns of ``X`` consistent with labels ``y``.

    ``method`` is ``"focus"``, ``"milp"`` or ``"auto"`` (focus when the number of
    features is at most :data:`FOCUS_MAX_FEATURES`, else milp). Raises
    :class:`NoConsistentSubset` for contradictory data.
    """
    X, y = _check_xy(X, y)
    method = _resolve(method, X.shape[1])
    if method == "focus":
        masks = pack(difference_sets(X, y))
        return focus_hitting_sets(masks, X.shape[1], required=required, excluded=excluded,
                                  max_solutions=max_solutions)
    return LazyHittingSetMILP(X.shape[1]).solve(X, y, required=required, excluded=excluded,
                                                max_solutions=max_solutions)


def _resolve(method: str, d: int) -> str:
    if method == "auto":
        return "focus" if d <= FOCUS_MAX_FEATURES else "milp"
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
    """

    def __init__(self, d: int, method: str = "auto", max_solutions: int = 1000):
        self.d = int(d)
        self.method = _resolve(method, self.d)
        self.max_solutions = int(max_solutions)
        self.reset()

    def reset(self) -> None:
        self._n = 0           # rows seen
        self._masked = 0      # rows whose pairs are in _masks
        self._masks = np.zeros(0, dtype=np.uint64)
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
        if self.method == "focus":
            self._grow_masks(X, y)   # only when a search runs: most updates need none
            result = focus_hitting_sets(self._masks, self.d, required=known[0],
                                        excluded=known[1],
                                        min_size=last.size if last is not None else 0,
                                        max_solutions=self.max_solutions)
        else:
            result = self._milp.solve(X, y, required=known[0], excluded=known[1],
                                      max_solutions=self.max_solutions, start=alive,
                                      min_size=last.size if last is not None else 0)
        self._last = result
        return result

    def _grow_masks(self, X: np.ndarray, y: np.ndarray) -> None:
        """Add the difference sets of the pairs involving rows not covered yet."""
        old, n = self._masked, X.shape[0]
        if n == old:
            return
        self._masked = n
        new_pos = np.flatnonzero(y[old:] == 1) + old
        new_neg = np.flatnonzero(y[old:] == 0) + old
        old_pos = np.flatnonzero(y[:old] == 1)
        all_neg = np.flatnonzero(y == 0)
        parts = [self._masks]
        # new positives against every negative, old positives against new negatives
        for P, N in ((new_pos, all_neg), (old_pos, new_neg)):
            if len(P) and len(N):
                parts.append(pack((X[P][:, None, :] != X[N][None, :, :]).reshape(-1, self.d)))
        # only deduplicated here; the quadratic minimality reduction runs in the search,
        # which most updates never reach
        self._masks = np.unique(np.concatenate(parts))
