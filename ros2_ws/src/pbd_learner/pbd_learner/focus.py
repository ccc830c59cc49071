"""
FOCUS: all minimum hitting sets of the difference sets, by branching with a group bound.

The search behind :class:`FocusSolver` (see :mod:`pbd_learner.min_features` for the
problem). By increasing size ``k``: take a difference set not yet hit and branch on each
of its features, excluding the features of earlier siblings, so every hitting set of
size ``k`` is produced exactly once. Sets are bit-packed rows, so any number of features
works.

Why grouping the features makes it fast
---------------------------------------
This is the one place the argument is written down; the code, the README and the results
link here. Partition the features into groups; on the matching task, the block's
attributes (``object.*``) and the place's (``place.*``), read from the feature names by
:func:`pbd_learner.strategies.exact.feature_groups`. Two instances of the same block
differ only in place features, and two instances of the same place only in block
features, so each group must contribute features of its own to any consistent subset.
Per group, the unhit sets inside it need 0 features (none), 1 (some allowed feature of
the group is in all of them) or at least 2; groups share no feature, so these bounds add
up: 4 at once on the paper's rules (two pairs of attributes). A node whose bound equals
its budget (*tight*) is solved group by group: each group's options (one feature of the
AND of its sets, or every pair of features that hits them all) are listed at once with
bit masks of the sets each feature misses, and joined over the sets that span groups the
same way. Any grouping gives the same answer; a good one makes it fast.

Every reported subset is checked against the data, so the pool of sets may be partial:
once it holds :data:`POOL_MAX_BYTES`, the pairs of further rows enter only when a
candidate subset misses them (lazy constraints).
"""
from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

from .min_features import (Known, MinFeaturesResult, missed_sets, NoConsistentSubset,
                           SearchCutShort, Solver)
from .search_budget import Budget, OutOfBudget

#: Largest pool of difference sets kept in memory (bytes of packed rows); beyond it the
#: pairs of further rows enter only when a candidate subset misses them (lazy).
POOL_MAX_BYTES = 1 << 24


class DifferenceSetPool:
    """
    Distinct difference sets, one bit-packed row (one bit per feature) each.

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
        """
        Append boolean ``(m, d)`` sets; returns the indices of the rows added.

        With ``dedupe`` the whole pool is re-sorted into distinct rows (indices change:
        only between searches). Without it the rows are appended as given (the search's
        own additions, new by construction).
        """
        new = self.pack(sets) if np.asarray(sets).size else np.zeros((0, self.nbytes), np.uint8)
        start = len(self)
        rows = np.concatenate([self.rows, new])
        if dedupe:
            rows = _distinct_rows(rows)
            start = 0
        self.rows = rows
        fresh = rows[start:]
        group = np.full(len(fresh), -1, dtype=np.int64)
        for k, inside in enumerate(self.inside):
            group[~(fresh & ~inside).any(axis=1)] = k
        self.group = np.concatenate([self.group[:start], group])
        return np.arange(start, len(self))

    def contains(self, idx: np.ndarray, j: int) -> np.ndarray:
        """Tell for each of the sets ``idx`` whether it contains feature ``j``."""
        return ((self.rows[idx, j >> 3] >> (j & 7)) & 1).astype(bool)

    def unhit(self, idx: np.ndarray, features) -> np.ndarray:
        """Return the sets of ``idx`` that contain none of ``features``."""
        for j in features:
            idx = idx[~self.contains(idx, j)]
        return idx


def _distinct_rows(rows: np.ndarray) -> np.ndarray:
    """
    Return the distinct rows of ``uint8`` rows in lexicographic order of their bytes.

    What ``np.unique(rows, axis=0)`` returns, several times faster on wide rows: each row
    is compared as one opaque value (a memcmp) instead of byte column by byte column.
    """
    if rows.shape[1] == 0:
        return np.unique(rows, axis=0)
    keys = np.ascontiguousarray(rows).view(np.dtype((np.void, rows.shape[1]))).reshape(-1)
    return rows[np.unique(keys, return_index=True)[1]]


# The number of set bits of every byte value (np.bitwise_count needs NumPy 2; the
# ros:jazzy image has NumPy 1.26).
_ONES = np.array([bin(v).count("1") for v in range(256)], dtype=np.uint8)


def _unpack(word: np.ndarray, d: int) -> np.ndarray:
    return np.flatnonzero(np.unpackbits(word, bitorder="little")[:d])


class _FocusSearch:
    """Depth-first enumeration of the hitting sets of one size (see focus_hitting_sets)."""

    def __init__(self, pool: DifferenceSetPool, check, cap: int, budget: Budget | None = None):
        self.pool, self.check, self.cap = pool, check, cap
        self.budget = budget if budget is not None else Budget(None)   # a step: a node
        self.found: list[tuple[int, ...]] = []
        self.missed: np.ndarray | None = None   # pool indices of the last leaf's misses

    def bound(self, idx: np.ndarray, allowed: np.ndarray):
        """
        Bound the features still needed to hit the sets ``idx``.

        Returns (lower bound on the features still needed, [(group, its bound, AND of its unhit
        sets)], the unhit sets restricted to ``allowed``).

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
        if self.budget.expired():
            raise OutOfBudget
        self.budget.spend()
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
                candidates = rows[int(np.argmin(_ONES[rows].sum(axis=1)))]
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
        """
        ``chosen`` hits every set of the pool.

        Report it if the check agrees, else keep the sets it misses in ``self.missed`` (added to
        the pool).
        """
        missed = self.check(chosen) if self.check is not None else None
        if missed is None or len(missed) == 0:
            if budget:
                raise ValueError("a consistent subset smaller than the lower bound "
                                 "exists: min_size was not a valid bound")
            self.found.append(tuple(sorted(chosen)))
            self.missed = None
        else:
            self.missed = self.pool.add(missed, dedupe=False)

    def options(self, idx: np.ndarray, g_lb: int, inter: np.ndarray,
                allowed: np.ndarray) -> np.ndarray | None:
        """
        Return every way one group of a tight node can take its bound, or None if too many.

        The group's unhit sets are ``idx``, its bound ``g_lb``, their AND ``inter``, its
        allowed features ``allowed``. Bound 1: the features of ``inter``, one per row;
        bound 2: every pair of allowed features that hits all of ``idx``
        (:func:`_hitting_pairs`), rows in lexicographic order. None when there are
        :data:`_SPLIT_OPTIONS_MAX` options or more.
        """
        if g_lb == 1:
            return _unpack(inter, self.pool.d)[:, None]
        return _hitting_pairs(self.pool.rows[idx], allowed, self.pool.d, _SPLIT_OPTIONS_MAX)

    def split(self, chosen: list[int], idx: np.ndarray, allowed: np.ndarray,
              parts) -> bool:
        """
        Solve a *tight* node (bound == budget) group by group; False if it cannot.

        Tight means every group takes exactly its bound: 1 feature from its AND, or 2
        that hit its own unhit sets (:meth:`options`, found inside the group alone, the
        same for every choice in the other groups). The product of the groups' options
        is filtered by the sets spanning groups: each option's bit mask of the spanning
        sets it misses (:func:`_miss_masks`), ANDed over the groups; a combination whose
        AND is zero hits them all.
        """
        mixed = idx[self.pool.group[idx] < 0]
        if len(parts) < 2 and not mixed.size:
            return False                     # nothing to split: plain branching
        d = self.pool.d
        options = []
        for g, g_lb, inter in parts:
            opts = self.options(idx[self.pool.group[idx] == g], g_lb, inter,
                                self.pool.inside[g] & allowed)
            if opts is None:
                return False                 # too many to join: branch instead
            if not len(opts):
                return True                  # a group cannot be completed: no solution
            if len(opts) * max(1, len(mixed)) > _SPLIT_CELLS_MAX:
                return False
            options.append(opts)
        # masks[k][i]: the spanning sets option i of group k misses (bit masks, 64 a word)
        features = np.unique(np.concatenate([o.reshape(-1) for o in options]))
        at = np.zeros(d, dtype=np.int64)
        at[features] = np.arange(len(features))
        feature_masks = _miss_masks(self.pool.rows[mixed], features)
        masks = [np.bitwise_and.reduce(feature_masks[at[o]], axis=1) for o in options]
        # partial combinations of the first groups, and the spanning sets each misses
        combos = np.zeros((1, 0), dtype=np.int64)
        missing = np.full((1, feature_masks.shape[1]), ~np.uint64(0), dtype=np.uint64)
        for opts, mask in zip(options[:-1], masks[:-1]):
            if len(combos) * len(opts) * max(1, len(mixed)) > _SPLIT_CELLS_MAX:
                return False
            i, j = np.divmod(np.arange(len(combos) * len(opts)), len(opts))
            combos = np.concatenate([combos[i], opts[j]], axis=1)
            missing = missing[i] & mask[j]
        # with the last group: keep the pairs that miss no spanning set together, a block
        # of combinations at a time so that an enumeration stopped at the cap stops early
        last = masks[-1]
        step = max(1, _CLASH_BLOCK_CELLS // len(last))
        for start in range(0, len(combos), step):
            for i, j in zip(*_disjoint(missing[start:start + step], last)):
                self.leaf(chosen + combos[start + i].tolist() + options[-1][j].tolist(), 0)
                if len(self.found) >= self.cap:
                    return True
        return True


#: Most options per group a tight node joins, and most (option x spanning set) cells of
#: its miss matrices (else it branches as usual).
_SPLIT_OPTIONS_MAX = 50000
_SPLIT_CELLS_MAX = 20_000_000
#: Cells of the (option x option) tables of clashes computed at a time.
_CLASH_BLOCK_CELLS = 1 << 18


def _miss_masks(rows: np.ndarray, features: np.ndarray) -> np.ndarray:
    """
    Return, for each of ``features``, the bit mask of the packed sets ``rows`` it is not in.

    Shape ``(len(features), ceil(len(rows) / 64))``, ``uint64`` words: bit ``s`` set when
    set ``s`` lacks the feature. Two features (or options) hit every set together exactly
    when their masks share no bit.
    """
    miss = np.unpackbits(rows, axis=1, bitorder="little")[:, features] == 0   # (sets, n)
    packed = np.packbits(miss, axis=0)                                         # (bytes, n)
    words = np.zeros((len(features), -(-packed.shape[0] // 8) * 8), dtype=np.uint8)
    words[:, :packed.shape[0]] = packed.T
    return words.view(np.uint64)


def _disjoint(left: np.ndarray, right: np.ndarray, *, above: bool = False):
    """
    Return the pairs ``(i, j)`` of rows of ``left`` and ``right`` whose masks share no bit.

    Two index arrays, in row-major order (by ``i``, then ``j``); with ``above`` only
    ``j > i`` (``right`` then starts with the rows of ``left``). The first word is
    compared for every pair, the others only for the pairs still disjoint: on difference
    sets a pair rarely survives 64 sets, so that is one vectorised pass, not one per
    word.
    """
    if left.shape[1]:
        free = (left[:, 0, None] & right[None, :, 0]) == 0
    else:
        free = np.ones((len(left), len(right)), dtype=bool)
    if above:
        block = np.arange(len(left))     # j > i only matters in the first columns
        free[:, :len(left)] &= block > block[:, None]
    first, second = np.divmod(np.flatnonzero(free), free.shape[1])   # faster than nonzero
    for w in range(1, left.shape[1]):
        keep = (left[first, w] & right[second, w]) == 0
        first, second = first[keep], second[keep]
    return first, second


def _hitting_pairs(rows: np.ndarray, allowed: np.ndarray, d: int,
                   cap: int) -> np.ndarray | None:
    """
    Return every pair of ``allowed`` features that hits all the packed sets ``rows``.

    The pairs are ``(a, b)`` rows with ``a < b``, in lexicographic order; None when there
    are ``cap`` or more. This is what the search of a group with bound 2 finds (pick a
    set, branch on its features, then the AND of the sets left), done all at once: each
    feature gets the bit mask of the sets it misses (64 sets a word), and a pair hits
    every set exactly when its two masks share no bit (:func:`_disjoint`, a block of
    first features at a time, stopped as soon as the cap is reached) instead of one
    search node per pair. (A float matrix product would count the same but goes through
    BLAS threads, which are erratic on a loaded machine.)
    """
    features = _unpack(allowed, d)
    n = len(features)
    masks = _miss_masks(rows, features)
    step = max(1, _CLASH_BLOCK_CELLS // max(1, n))
    found, count = [], 0
    for start in range(0, n, step):
        # rows: features start, start + 1, ...; columns: features start, start + 1, ...
        first, second = _disjoint(masks[start:start + step], masks[start:], above=True)
        count += len(first)
        if count >= cap:
            return None
        found.append(np.stack([features[start + first], features[start + second]], axis=1))
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    return np.concatenate(found).astype(np.int64)


def focus_hitting_sets(pool: DifferenceSetPool | np.ndarray, *, required: Iterable[int] = (),
                       excluded: Iterable[int] = (), min_size: int = 0,
                       max_solutions: int = 1000, check=None) -> MinFeaturesResult:
    """
    All minimum hitting sets of a family of difference sets, by FOCUS-style search.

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

    Why a grouping makes this fast is in the module docstring.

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
    return _search(pool, Known(frozenset(int(j) for j in required),
                               frozenset(int(j) for j in excluded)), min_size,
                   max_solutions, check)


def _search(pool: DifferenceSetPool, known: Known, min_size: int, max_solutions: int,
            check, searcher: type[_FocusSearch] = _FocusSearch,
            budget: Budget | None = None) -> MinFeaturesResult:
    """
    :func:`focus_hitting_sets` on a pool, with checked arguments.

    A ``budget`` that runs out raises :class:`SearchCutShort` with the size being
    searched: every smaller one was searched to the end and found empty. The sets the
    checks added stay in the pool (they are the data's own), so a later search is sound.
    """
    d = pool.d
    req, exc = sorted(known.required), sorted(known.excluded)
    allowed_bool = np.ones(d, dtype=bool)
    allowed_bool[exc] = False
    allowed_bool[req] = False        # already chosen
    allowed = pool.pack(allowed_bool)[0]
    idx = pool.unhit(np.arange(len(pool)), req)
    if idx.size and not (pool.rows[idx] & allowed).any(axis=1).all():
        raise NoConsistentSubset("a positive and a negative instance agree on every "
                                 "allowed feature")
    search = searcher(pool, check, max_solutions, budget)
    k = max(min_size - len(req), search.bound(idx, allowed)[0])
    while k <= int(allowed_bool.sum()):
        try:
            search.node(list(req), idx, allowed, k)
        except OutOfBudget:
            raise SearchCutShort(k + len(req)) from None
        if search.found:
            subsets = tuple(sorted(search.found))
            return MinFeaturesResult(k + len(req), subsets, len(subsets) < max_solutions,
                                     "focus")
        # sets added by checks below stay in the pool and count from now on
        idx = pool.unhit(np.arange(len(pool)), req)
        k += 1
    raise NoConsistentSubset("no allowed subset is consistent")


class FocusSolver(Solver):
    """
    The FOCUS search (:func:`focus_hitting_sets`) over a growing pool of difference sets.

    The pool grows with the rows; features are grouped by ``groups`` (one id per feature; None: one
    group).
    """

    name = "focus"
    #: The depth-first search it runs (a subclass may change how a tight node is solved).
    searcher = _FocusSearch

    def __init__(self, groups: Sequence[int] | None = None):
        self.groups = None if groups is None else list(groups)
        self.reset()

    def reset(self) -> None:
        self._pool: DifferenceSetPool | None = None
        self._pooled = 0      # rows whose pairs were offered to the pool

    def search(self, X, y, known, *, min_size, max_solutions, start=(), budget=None):
        """:meth:`Solver.search`; a ``budget`` bounds it (one step per node of the search)."""
        if self._pool is None:
            self._pool = DifferenceSetPool(X.shape[1], self.groups)
        self._grow_pool(X, y)
        excluded_mask = known.excluded_mask(X.shape[1])
        return _search(self._pool, known, min_size, max_solutions,
                       lambda subset: missed_sets(X, y, subset, excluded_mask), self.searcher,
                       budget)

    def _grow_pool(self, X: np.ndarray, y: np.ndarray) -> None:
        """
        Add the difference sets of the pairs involving rows not offered yet.

        Only while the pool stays under :data:`POOL_MAX_BYTES` (the search's checks add the rest).
        """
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
        parts = [(X[P][:, None, :] != X[N][None, :, :]).reshape(-1, X.shape[1])
                 for P, N in ((new_pos, all_neg), (old_pos, new_neg)) if len(P) and len(N)]
        if parts:
            self._pool.add(np.concatenate(parts))
