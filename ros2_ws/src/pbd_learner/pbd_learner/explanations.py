"""
The cheapest explanations of demonstrations that may hold mistaken placements.

A *placement* (here: a unit) is one block of one demonstration: its positive instance
(the place the block was put on) and its negative instances (the other places). An
*explanation* is a feature subset ``S`` and a set ``M`` of suspected placements such that

- every placement outside ``M`` is consistent with ``S``: no positive and negative
  instance of the kept placements agree on every feature of ``S``;
- ``S`` tells apart the place each block was put on from the other places of its scene,
  for every placement, suspected or not: a suspect is a placement that contradicts
  *other* placements; one that looks the same on ``S`` as its own alternatives only shows
  that ``S`` cannot see the scene, and suspecting it repairs nothing;
- nothing is suspected while the data hold a single demonstration: one demonstration
  can be explained by a rule, and nothing yet can contradict it.

The objective (a MAP estimate)
------------------------------
Prior: each feature matters independently with probability ``pi``; each placement is a
mistake independently with probability ``epsilon``. Likelihood: 1 when the kept
placements are consistent with some rule on ``S``, 0 otherwise; a mistaken placement
tells nothing. Then, up to a constant,

    cost(S, M) = -log2 P(S, M | data) = |S| * c_f + |M| * c_m,
    c_f = log2((1 - pi) / pi),    c_m = log2((1 - epsilon) / epsilon)      (bits)

and the explanations reported are *all* those of minimum cost (exactly: a tie is
reported as a tie). With ``M`` empty this is the MIN-FEATURES bias of
:mod:`pbd_learner.min_features`: the clean explanations are exactly the minimum
consistent subsets. Whenever one suspect is cheaper than one feature (``c_m < c_f``, as
with the ``robust`` strategy's defaults, see :mod:`pbd_learner.strategies.robust`), a
placement is suspected as soon as that saves a feature, and explaining a mistake away
with extra features (a subset that carves an exception for it) costs more than
suspecting it.

The confidence in a suspect ``u`` is the posterior odds, given the reported feature
subsets, that ``u`` is a mistake rather than its conflicting placements:
``1 / (1 + 2 ** -(cost_keep(u) - cost*))``, where ``cost_keep(u)`` is the cheapest
explanation with one of the optimal subsets that keeps ``u`` (every placement ``u``
conflicts with is then suspected instead). It is 0.5 when an equally cheap explanation
keeps ``u`` (a tie) and near 1 when ``u`` alone contradicts many placements.

The search
----------
Exact, by levels of increasing cost ``(k features, m suspects)``; a level is searched
only when no cheaper one holds an explanation. ``m = 0`` is the clean minimum
(:class:`~pbd_learner.min_features.IncrementalMinFeatures` with the grouped FOCUS
solver). A level with suspects is a FOCUS-style branching on constraints, each a
positive-negative pair of instances with its difference set and its two placements: a
pair not yet separated is either hit by one of its features, or *escaped* by suspecting
its positive's placement, or (that one kept) its negative's. Each explanation is reached
by one path. The pruning follows :mod:`pbd_learner.focus`: the features are grouped by
entity, pairs inside one group need that group's features, so a group whose unescaped
pairs span more demonstrations than suspects are left needs a feature (two, when no
single feature leaves them coverable), and a group that can take one more feature only
branches on the features that leave it coverable. Leaves are checked against every
instance, the exact minimum vertex cover of the conflict graph (placements as vertices)
giving the suspects.

Updates are incremental: from the second demonstration on, the cost of the best
explanation never decreases as demonstrations arrive (restricted to the old data, a new
explanation explains it at no greater cost), so an old optimum that still holds is still
optimal, the search for a new one starts at the old cost, and a level found empty stays
empty.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Sequence

import numpy as np

from .focus import FocusSolver
from .min_features import (IncrementalMinFeatures, Known, NoConsistentSubset, projection_keys,
                           SearchCutShort)
from .search_budget import Budget, OutOfBudget

TOLERANCE = 1e-9


@dataclass(frozen=True)
class Prices:
    """The cost in bits of one feature (``feature``) and of one suspect (``suspect``)."""

    feature: float
    suspect: float

    @classmethod
    def from_rates(cls, feature_prior: float, error_rate: float) -> "Prices":
        """c_f = log2((1 - pi) / pi), c_m = log2((1 - epsilon) / epsilon)."""
        for name, p in (("feature_prior", feature_prior), ("error_rate", error_rate)):
            if not 0.0 < p < 0.5:
                raise ValueError(f"{name} must be in (0, 0.5), got {p}")
        return cls(math.log2((1 - feature_prior) / feature_prior),
                   math.log2((1 - error_rate) / error_rate))

    def cost(self, k: int, m: int) -> float:
        return k * self.feature + m * self.suspect


@dataclass(frozen=True, order=True)
class Explanation:
    """Feature subset (column indices, increasing) and suspected placements (unit ids)."""

    subset: tuple[int, ...]
    suspects: tuple[int, ...]


@dataclass(frozen=True)
class ExplanationResult:
    """
    Every explanation of minimum ``cost`` (sorted), and whether the list is complete.

    ``certain`` is False when the search stopped at its deadline: ``explanations`` then
    holds the cheapest one found, ``cost`` its cost, and ``lower_bound`` a proven lower
    bound on the least cost (it is ``cost`` when certain).
    """

    cost: float
    explanations: tuple[Explanation, ...]
    complete: bool = True
    certain: bool = True
    lower_bound: float | None = None

    def __post_init__(self):
        if self.lower_bound is None:
            object.__setattr__(self, "lower_bound", self.cost)

    @property
    def best(self) -> Explanation:
        return self.explanations[0]


class NoExplanation(ValueError):
    """Nothing explains the data within the limits (suspects, knowledge)."""


# --------------------------------------------------------------------------- covers

def separates_own_places(X: np.ndarray, y: np.ndarray, unit: np.ndarray,
                         subset: Sequence[int], active: np.ndarray) -> bool:
    """
    Tell whether no placement's positive and negative instances agree on all of ``subset``.

    Only the ``active`` instances count.
    """
    rows = np.flatnonzero(active)
    keys = projection_keys(X[rows][:, list(subset)])
    code = unit[rows] * (int(keys.max()) + 1 if keys.size else 1) + keys
    _, inverse = np.unique(code, return_inverse=True)
    n = int(inverse.max()) + 1 if inverse.size else 0
    yy = y[rows]
    both = (np.bincount(inverse[yy == 1], minlength=n) > 0) & \
        (np.bincount(inverse[yy == 0], minlength=n) > 0)
    return not both.any()


def conflict_edges(X: np.ndarray, y: np.ndarray, unit: np.ndarray, subset: Sequence[int],
                   active: np.ndarray, cap: int) -> set[tuple[int, int]] | None:
    """
    Return the edges between the placements of colliding instances, or None.

    Edges ``(a, b)`` (``a <= b``) join the placements of every positive and negative instance among
    ``active`` ones that agree on all of ``subset``; None when some colliding value holds more than
    ``cap`` placements on both sides (no cover of size ``cap`` exists: all of one side must go), or
    one placement on both (a placement that contradicts itself: no suspicion repairs it).
    """
    rows = np.flatnonzero(active)
    keys = projection_keys(X[rows][:, list(subset)])
    yy, uu = y[rows], unit[rows]
    n_keys = int(keys.max()) + 1 if keys.size else 0
    has_pos = np.bincount(keys[yy == 1], minlength=n_keys) > 0
    has_neg = np.bincount(keys[yy == 0], minlength=n_keys) > 0
    bad = np.flatnonzero(has_pos & has_neg)
    edges: set[tuple[int, int]] = set()
    if not bad.size:
        return edges
    order = np.argsort(keys, kind="stable")
    bounds = np.searchsorted(keys[order], bad)
    ends = np.searchsorted(keys[order], bad, side="right")
    for lo, hi in zip(bounds, ends):
        members = order[lo:hi]
        pos = sorted(set(uu[members[yy[members] == 1]].tolist()))
        neg = sorted(set(uu[members[yy[members] == 0]].tolist()))
        if min(len(pos), len(neg)) > cap or set(pos) & set(neg):
            return None
        edges.update((min(a, b), max(a, b)) for a in pos for b in neg)
    return edges


def minimum_covers(edges, budget: int, kept=frozenset(), limit: int = 1000
                   ) -> tuple[int | None, list[frozenset]]:
    """
    Return ``(tau, covers)``, the minimum vertex covers of ``edges`` within ``budget``.

    ``tau`` is the minimum vertex cover size of the graph ``edges`` (a pair ``(a, a)`` is a loop:
    ``a`` must be in every cover) when ``tau <= budget`` with no vertex of ``kept`` in a cover, and
    ``covers`` every cover of that size (at most ``limit``); ``(None, [])`` when there is none.
    """
    adj: dict[int, set[int]] = {}
    for a, b in edges:
        adj.setdefault(a, set()).add(b)
        adj.setdefault(b, set()).add(a)
    for s in range(0, budget + 1):
        found = _covers(adj, s, kept, limit)
        if found:
            return s, found
    return None, []


def completed(X, y, unit, active, subset, kept, max_suspects: int, prices: "Prices"
              ) -> tuple[float, Explanation] | None:
    """
    Return ``(cost, explanation)`` of ``subset`` with a minimum cover of its conflicts now.

    None when ``subset`` cannot tell a placement's own places apart, or needs more than
    ``max_suspects`` suspects (none may be ``kept``).
    """
    subset = tuple(sorted(int(j) for j in subset))
    if not separates_own_places(X, y, unit, subset, active):
        return None
    edges = conflict_edges(X, y, unit, subset, active, max_suspects)
    if edges is None:
        return None
    tau, covers = minimum_covers(edges, max_suspects, frozenset(kept), 1)
    if tau is None:
        return None
    return prices.cost(len(subset), tau), Explanation(subset, tuple(sorted(covers[0])))


def _covers(adj: dict[int, set[int]], s: int, kept, limit: int) -> list[frozenset]:
    """
    Every vertex cover of at most ``s`` vertices (none in ``kept``), each produced once.

    Branch on a vertex of largest degree, in the cover or (all its neighbours in it) not.
    """
    if not any(adj.values()):
        return [frozenset()]
    if s <= 0:
        return []
    u = max((v for v in adj if adj[v]), key=lambda v: (v in adj[v], len(adj[v]), -v))
    out: list[frozenset] = []
    if u not in kept:
        for c in _covers(_without(adj, {u}), s - 1, kept, limit):
            out.append(c | {u})
            if len(out) >= limit:
                return out
    neighbours = adj[u] - {u}
    if u not in adj[u] and len(neighbours) <= s and not (neighbours & kept):
        for c in _covers(_without(adj, neighbours), s - len(neighbours), kept, limit):
            out.append(c | neighbours)
            if len(out) >= limit:
                break
    return out


def _without(adj, vertices) -> dict[int, set[int]]:
    return {v: n - vertices for v, n in adj.items() if v not in vertices}


# --------------------------------------------------------------------------- one level

class _Constraints:
    """
    The positive-negative pairs inside each feature group, with their placements.

    Two instances that agree on every feature outside group ``g`` differ only inside it,
    so only ``g``'s features separate them; these pairs drive the bound and the branching.
    A pair of identical instances (a contradiction) is in every group and can only be
    escaped.
    """

    def __init__(self, X, y, unit, demo, groups: np.ndarray, active, max_rows: int = 200_000):
        d = X.shape[1]
        bits, gid, u_pos, u_neg, dm = [], [], [], [], []
        for g in np.unique(groups):
            outside = np.flatnonzero(groups != g)
            rows = np.flatnonzero(active)
            keys = projection_keys(X[rows][:, outside])
            for key in np.unique(keys):
                members = rows[keys == key]
                P, N = members[y[members] == 1], members[y[members] == 0]
                if not len(P) or not len(N):
                    continue
                p, n = np.repeat(P, len(N)), np.tile(N, len(P))
                bits.append(X[p] != X[n])
                gid.append(np.full(len(p), g))
                u_pos.append(unit[p])
                u_neg.append(unit[n])
                # pairs inside one demonstration: those of different demonstrations
                # share no placement (the bound counts them); -1 for the others
                dm.append(np.where(demo[p] == demo[n], demo[p], -1))
                if sum(len(b) for b in bits) > max_rows:
                    break   # a partial pool is still valid: leaves check every instance
        self.bits = np.concatenate(bits) if bits else np.zeros((0, d), dtype=bool)
        self.group = np.concatenate(gid) if gid else np.zeros(0, dtype=np.int64)
        self.u_pos = np.concatenate(u_pos) if u_pos else np.zeros(0, dtype=np.int64)
        self.u_neg = np.concatenate(u_neg) if u_neg else np.zeros(0, dtype=np.int64)
        self.demo = np.concatenate(dm) if dm else np.zeros(0, dtype=np.int64)


class _LevelSearch:
    """
    Every explanation with exactly ``k`` features and exactly ``m`` suspects.

    Placements are tracked as boolean masks over unit ids: ``susp`` (suspected on this
    path) and ``kept`` (never suspected: the instructor's word, or decided on this path).
    """

    def __init__(self, problem: "_Problem", k: int, m: int, limit: int,
                 budget: Budget | None = None):
        self.p, self.k, self.m, self.limit = problem, k, m, limit
        self.budget = budget if budget is not None else Budget(None)
        self.found: set[Explanation] = set()
        self.complete = True

    def run(self) -> set[Explanation]:
        p = self.p
        req = sorted(p.known.required)
        idx = (np.flatnonzero(~p.rows.bits[:, req].any(axis=1)) if req
               else np.arange(len(p.rows.bits)))
        allowed = np.ones(p.d, dtype=bool)
        allowed[sorted(p.known.excluded)] = False
        allowed[req] = False
        kept = np.zeros(p.n_units, dtype=bool)
        kept[sorted(p.kept)] = True
        self.node(req, self.k - len(req), allowed, idx, np.zeros(p.n_units, dtype=bool), 0,
                  kept)
        return self.found

    def hard(self, idx, kept) -> np.ndarray:
        """Rows only a feature can settle: inside one placement, or between kept ones."""
        rows = self.p.rows
        u, v = rows.u_pos[idx], rows.u_neg[idx]
        return (u == v) | (kept[u] & kept[v])

    # ------------------------------------------------------------------ bound
    def group_bounds(self, idx, allowed, n_susp, kept):
        """
        Per group: a lower bound on its further features, and the features that keep it coverable.

        Each group gets (lower bound on its further features: 0, 1 or 2, the features that would
        leave it coverable with one more). A row is escapable when one of its placements may still
        be suspected; rows inside different demonstrations share no placement, so rows spanning
        more demonstrations than suspects are left cannot all be escaped (a matching that large
        needs that many suspects).
        """
        p, left, rows = self.p, self.m - n_susp, self.p.rows
        out = {}
        if not idx.size:
            return out
        hard = self.hard(idx, kept)
        gid, dm = rows.group[idx], rows.demo[idx]
        for g in np.unique(gid):
            sel = gid == g
            cols = p.group_cols[g][allowed[p.group_cols[g]]]
            gdm = dm[sel]
            demos = np.unique(gdm[gdm >= 0])
            g_hard = hard[sel]
            if not g_hard.any() and len(demos) <= left:
                out[g] = (0, cols)
                continue
            lack = ~rows.bits[idx[sel]][:, cols]                 # rows each feature misses
            onehot = (gdm[:, None] == demos[None, :]).astype(np.int32)
            spans = ((lack.T.astype(np.int32) @ onehot) > 0).sum(axis=1)
            ok = (spans <= left) & ~lack[g_hard].any(axis=0)
            out[g] = (1, cols[ok]) if ok.any() else (2, cols[:0])
        return out

    # ------------------------------------------------------------------ search
    def node(self, S, k_left, allowed, idx, susp, n_susp, kept):
        if len(self.found) >= self.limit:
            self.complete = False
            return
        if self.budget.expired():
            raise OutOfBudget
        self.budget.spend()
        p, rows = self.p, self.p.rows
        bounds = self.group_bounds(idx, allowed, n_susp, kept)
        lb = sum(b for b, _ in bounds.values())
        if lb > k_left:
            return
        if k_left == 0 or not idx.size:
            if self.leaf(S, k_left, susp, n_susp, kept):
                return
            row = self.conflict_row(S, allowed, susp)
            if row is None:
                return
            diff, a, b = row
            candidates = np.flatnonzero(diff & allowed)
        else:
            tight = next((cols for g, (b, cols) in bounds.items()
                          if b == 1 and lb == k_left), None)
            if tight is not None:
                # this group takes exactly one more feature: one that leaves it coverable
                allowed = allowed.copy()
                for j in tight:
                    self.node(S + [j], k_left - 1, allowed.copy(), idx[~rows.bits[idx, j]],
                              susp, n_susp, kept)
                    allowed[j] = False
                return
            sizes = (rows.bits[idx] & allowed).sum(axis=1)
            hard = self.hard(idx, kept)
            # rows only a feature can settle first, then the one with the fewest features
            pick = idx[int(np.argmin(sizes - np.where(hard, p.d + 1, 0)))]
            diff, a, b = rows.bits[pick], int(rows.u_pos[pick]), int(rows.u_neg[pick])
            candidates = np.flatnonzero(diff & allowed)
        allowed = allowed.copy()
        for j in candidates:
            rest = idx[~rows.bits[idx, j]] if idx.size else idx
            self.node(S + [j], k_left - 1, allowed.copy(), rest, susp, n_susp, kept)
            allowed[j] = False
        # not separated by a feature: its positive's placement is suspected, or (that
        # one kept) its negative's; each explanation is reached once. A row inside one
        # placement has no such way out.
        if n_susp < self.m and a != b:
            for u, keep_a in ((a, False), (b, True)):
                if kept[u] or susp[u]:
                    continue
                u_pos, u_neg = rows.u_pos[idx], rows.u_neg[idx]
                rest = idx[~(((u_pos == u) | (u_neg == u)) & (u_pos != u_neg))]
                now_susp = susp.copy()
                now_susp[u] = True
                now_kept = kept
                if keep_a:
                    now_kept = kept.copy()
                    now_kept[a] = True
                self.node(S, k_left, allowed, rest, now_susp, n_susp + 1, now_kept)

    def leaf(self, S, k_left, susp, n_susp, kept) -> bool:
        """Check ``S`` against every instance; True when nothing below can be new."""
        p = self.p
        if not separates_own_places(p.X, p.y, p.unit, S, p.active):
            return k_left == 0
        active = p.active & ~susp[p.unit]
        edges = conflict_edges(p.X, p.y, p.unit, S, active, self.m - n_susp)
        if edges is None:
            return k_left == 0
        tau, covers = minimum_covers(edges, self.m - n_susp,
                                     frozenset(np.flatnonzero(kept).tolist()), self.limit)
        if tau is None:
            return k_left == 0
        if k_left == 0 and n_susp + tau == self.m:
            chosen = frozenset(np.flatnonzero(susp).tolist())
            for c in covers:
                self.found.add(Explanation(tuple(sorted(int(j) for j in S)),
                                           tuple(sorted(chosen | c))))
        return True   # with features to spare it explains at a lower level: nothing new

    def conflict_row(self, S, allowed, susp):
        """
        Return the colliding pair with the fewest allowed features in its difference set.

        The pair is (difference set, positive's unit, negative's). A pair counts when neither
        placement is suspected, or both instances are of one placement.
        """
        p = self.p
        rows = np.flatnonzero(p.active)
        keys = projection_keys(p.X[rows][:, list(S)])
        best = None
        for key in np.unique(keys):
            members = rows[keys == key]
            pos, neg = members[p.y[members] == 1], members[p.y[members] == 0]
            if not len(pos) or not len(neg):
                continue
            diff = (p.X[pos][:, None, :] != p.X[neg][None, :, :]) & allowed
            size = diff.sum(axis=2)
            up, un = p.unit[pos][:, None], p.unit[neg][None, :]
            counts = (up == un) | (~susp[up] & ~susp[un])
            if not counts.any():
                continue
            size = np.where(counts, size, p.d + 1)
            i, j = np.unravel_index(int(np.argmin(size)), size.shape)
            if best is None or size[i, j] < best[0]:
                best = (int(size[i, j]), p.X[pos[i]] != p.X[neg[j]],
                        int(p.unit[pos[i]]), int(p.unit[neg[j]]))
        return None if best is None else best[1:]


@dataclass
class _Problem:
    X: np.ndarray
    y: np.ndarray
    unit: np.ndarray
    demo: np.ndarray
    groups: np.ndarray
    active: np.ndarray
    known: Known
    kept: frozenset
    rows: _Constraints = field(init=False)

    def __post_init__(self):
        self.d = self.X.shape[1]
        self.n_units = int(self.unit.max()) + 1 if self.unit.size else 0
        self.group_cols = {g: np.flatnonzero(self.groups == g) for g in np.unique(self.groups)}
        self.rows = _Constraints(self.X, self.y, self.unit, self.demo, self.groups, self.active)


# --------------------------------------------------------------------------- the search

class ExplanationSearch:
    """
    All minimum-cost explanations of a dataset that only grows (see the module docstring).

    Parameters
    ----------
    groups : sequence of int, or None
        Feature groups (e.g. block and place attributes), as for the focus search
        (None: every feature a group of its own).
    prices : Prices
        The costs of a feature and of a suspect.
    max_suspects : int
        Explanations with more suspects are not considered.
    max_explanations : int
        Enumeration cap (``complete`` is False when it was hit).
    solver : str
        ``"levels"``: the exact search by levels of this module (the reference);
        ``"milp"``: the lazy integer program of :mod:`pbd_learner.explanation_milp` (the
        same optimum and ties, fast in the worst case, with a deadline).

    """

    def __init__(self, groups: Sequence[int] | None, prices: Prices,
                 max_suspects: int = 16, max_explanations: int = 100, solver: str = "levels"):
        if int(max_suspects) < 0:
            raise ValueError(f"max_suspects cannot be negative, got {max_suspects}")
        self.groups = None if groups is None else np.asarray(groups)
        self.prices = prices
        self.max_suspects = int(max_suspects)
        self.max_explanations = int(max_explanations)
        self._clean = IncrementalMinFeatures(FocusSolver(None if groups is None else list(groups)),
                                             self.max_explanations)
        self._last: ExplanationResult | None = None
        self._state: tuple | None = None
        self._n, self._d = 0, None
        if solver not in ("levels", "milp"):
            raise ValueError(f"solver must be 'levels' or 'milp', got {solver!r}")
        self.solver = solver
        self._program = self._new_program(0) if solver == "milp" else None
        # vc_floor[k]: fewer suspects than this explain nothing with k features. It holds
        # for later rows too (more data never lowers it), and for fewer features.
        self._vc_floor: dict[int, int] = {}

    def update(self, X, y, unit, demo=None, *, known: Known = Known(),
               kept: frozenset = frozenset(), excluded: frozenset = frozenset(),
               lower: float | None = None, budget=None) -> ExplanationResult:
        """
        Return the explanations of all of ``(X, y)``.

        ``unit[i]`` is instance i's placement and ``demo[i]`` its demonstration (placements never
        span demonstrations).

        ``known`` holds the feature answers (column indices); placements in ``kept`` are
        never suspected (the instructor said they were intended), those in ``excluded``
        are left out (the instructor said they were mistakes). Rows beyond the previous
        call are new; fewer rows, or other knowledge, start afresh. ``lower`` is a known
        lower bound on the cost (e.g. of the same data under fewer constraints).

        ``budget`` (a :class:`~pbd_learner.search_budget.Budget`) bounds the whole update:
        the clean search, the levels, or the integer program. When it runs out the result
        is not ``certain`` (see :class:`ExplanationResult`), and the next update carries on
        from its lower bound (and from the clean size proved, when it ran out there).
        """
        X, y = np.asarray(X), np.asarray(y)
        unit = np.asarray(unit, dtype=np.int64)
        demo = (np.zeros(len(y), dtype=np.int64) if demo is None
                else np.asarray(demo, dtype=np.int64))
        if unit.shape != y.shape or demo.shape != y.shape:
            raise ValueError("unit and demo need one entry per instance")
        groups = self.groups if self.groups is not None else np.zeros(X.shape[1], dtype=np.int64)
        max_suspects = self.max_suspects if len(np.unique(demo)) > 1 else 0
        state = (X.shape[1], known, frozenset(kept), frozenset(excluded), max_suspects)
        last, previous = self._last, self._last
        if len(y) < self._n or X.shape[1] != self._d:
            previous = None     # another dataset: nothing of the last one carries over
            if self._program is not None:
                self._program = self._new_program(X.shape[1])
        if last is None or state != self._state or len(y) < self._n:
            last, floor = None, 0.0
            self._clean.reset()     # the clean solver assumes rows are only appended
            self._vc_floor = {}
        else:
            floor = last.lower_bound
        if lower is not None:
            floor = max(floor, lower)
        self._state, self._n, self._d = state, len(y), X.shape[1]
        active = ~np.isin(unit, np.fromiter(excluded, dtype=np.int64, count=len(excluded)))
        # 1. an old optimum that still holds is still optimal
        if last is not None and last.certain:
            alive = tuple(e for e in last.explanations if self._holds(X, y, unit, active, e))
            if alive and last.complete:
                self._last = ExplanationResult(last.cost, alive, True)
                return self._last
        if self._program is not None:
            self._last = self._milp(X, y, unit, demo, active, known, frozenset(kept),
                                    max_suspects, floor, previous, budget)
            return self._last
        # 2. the clean minimum: the upper bound, and the answer when nothing is cheaper
        budget = budget if budget is not None else Budget(None)
        best_cost, found, complete = math.inf, set(), True
        # the last answer's subsets, with the suspects the new data need: an upper bound.
        # The clean minimum only grows (a search cut short proved a size too), so while
        # that size costs more than the bound, the clean search cannot give the answer.
        upper = self._upper_bound(X, y, unit, active, known, kept, max_suspects, last)
        if self.prices.cost(self._clean.min_size, 0) > upper + TOLERANCE:
            best_cost = upper
        else:
            try:
                clean = self._clean.update(X[active], y[active], required=known.required,
                                           excluded=known.excluded, budget=budget)
                best_cost = self.prices.cost(clean.size, 0)
                found = {Explanation(s, ()) for s in clean.subsets}
                complete = clean.complete
            except NoConsistentSubset:
                pass
            except SearchCutShort as cut:   # no level with suspects was searched yet
                lower = min([self.prices.cost(cut.min_size, 0)]
                            + [self.prices.cost(k, max(1, self._floor_of(k)))
                               for k in range(len(known.required), X.shape[1] + 1)
                               if max(1, self._floor_of(k)) <= max_suspects])
                self._last = self._cut_short(X, y, unit, active, known, kept, max_suspects,
                                             max(floor, lower), math.inf, set(), set(),
                                             previous)
                return self._last
        problem = _Problem(X, y, unit, demo, groups, active, known, frozenset(kept))
        # 3. levels with suspects, cheapest first, below the best so far
        max_k = X.shape[1] if math.isinf(best_cost) else int(best_cost / self.prices.feature)
        levels = sorted((self.prices.cost(k, m), k, m)
                        for m in range(1, max_suspects + 1)
                        for k in range(len(known.required), max_k + 1)
                        if floor - TOLERANCE <= self.prices.cost(k, m) <= best_cost + TOLERANCE)
        for cost, k, m in levels:
            if cost > best_cost + TOLERANCE:
                break
            if m < self._floor_of(k):
                continue
            search = _LevelSearch(problem, k, m, self.max_explanations, budget)
            try:
                level = search.run()
            except OutOfBudget:
                self._last = self._cut_short(X, y, unit, active, known, kept, max_suspects,
                                             cost, best_cost, found, search.found, previous)
                return self._last
            if not level:
                # every cheaper level was searched: no k features explain it with <= m
                self._vc_floor[k] = max(self._vc_floor.get(k, 0), m + 1)
            if level:
                if cost < best_cost - TOLERANCE:
                    best_cost, found, complete = cost, set(), True
                found |= level
                complete = complete and search.complete
        if not found:
            raise NoExplanation(f"no explanation with at most {max_suspects} suspected "
                                f"placements")
        self._last = ExplanationResult(best_cost, tuple(sorted(found)), complete)
        return self._last

    def _upper_bound(self, X, y, unit, active, known, kept, max_suspects, last) -> float:
        """Return the least cost of the last answer's subsets on the data now (inf: none)."""
        best = math.inf
        for subset in ([] if last is None else dict.fromkeys(e.subset for e in last.explanations)):
            if not known.required <= set(subset) or known.excluded & set(subset):
                continue
            done = completed(X, y, unit, active, subset, kept, max_suspects, self.prices)
            if done is not None:
                best = min(best, done[0])
        return best

    def _cut_short(self, X, y, unit, active, known, kept, max_suspects, level_cost,
                   best_cost, found, level_found, previous) -> ExplanationResult:
        """
        Return the answer of a search stopped at its deadline, ``level_cost`` a lower bound.

        It is the cost of the level it stopped in (every cheaper level was searched), or,
        stopped in the clean search, the cheapest level it could not rule out. The answer is
        certain (the ties incomplete) when something at most that cheap was found. Otherwise
        the best of what is known: the clean minimum, the last answer's subsets with the
        minimum covers of their conflicts now.
        """
        if level_found and level_cost < best_cost - TOLERANCE:
            return ExplanationResult(level_cost, tuple(sorted(level_found)), False)
        if found and best_cost <= level_cost + TOLERANCE:
            return ExplanationResult(best_cost, tuple(sorted(found | level_found)), False)
        candidates = [(best_cost, e) for e in sorted(found)[:1]]
        for subset in ([] if previous is None else
                       dict.fromkeys(e.subset for e in previous.explanations)):
            if not known.required <= set(subset) or known.excluded & set(subset):
                continue
            done = completed(X, y, unit, active, subset, kept, max_suspects, self.prices)
            if done is not None:
                candidates.append(done)
        every = [j for j in range(X.shape[1]) if j not in known.excluded]
        done = completed(X, y, unit, active, every, kept, max_suspects, self.prices)
        candidates += [] if done is None else [done]    # the explanation of last resort
        if not candidates:
            raise NoExplanation("no explanation found before the deadline")
        cost, best = min(candidates)
        return ExplanationResult(cost, (best,), complete=False, certain=False,
                                 lower_bound=min(level_cost, cost))

    @staticmethod
    def _new_program(d: int):
        from .explanation_milp import ExplanationProgram   # it builds on this module
        return ExplanationProgram(d)

    def _milp(self, X, y, unit, demo, active, known, kept, max_suspects, floor, previous,
              budget) -> ExplanationResult:
        """Return the update by the integer program, from the last answer's subsets and bound."""
        from .explanation_milp import cheapest_explanations, ProgramInputs
        if self._program.d != X.shape[1]:
            self._program = self._new_program(X.shape[1])
        n_units = int(unit.max()) + 1 if unit.size else 0
        active_unit = np.zeros(n_units, dtype=bool)
        active_unit[unit[active]] = True
        inputs = ProgramInputs(X.shape[1], n_units, self.prices, max_suspects, known, kept,
                               active_unit)
        incumbents = ([] if previous is None else
                      list(dict.fromkeys(e.subset for e in previous.explanations)))
        return cheapest_explanations(self._program, X, y, unit, demo, active, inputs,
                                     budget if budget is not None else Budget(None),
                                     limit=self.max_explanations, floor=floor,
                                     incumbents=incumbents)

    def _floor_of(self, k: int) -> int:
        """
        Return the fewest suspects k features can explain with.

        What was found for k, or for more features (fewer features never need fewer suspects).
        """
        return max((m for kk, m in self._vc_floor.items() if kk >= k), default=0)

    def confidences(self, X, y, unit, result: ExplanationResult, *,
                    kept: frozenset = frozenset(), excluded: frozenset = frozenset()
                    ) -> dict[int, float]:
        """Return the confidence of every suspect of ``result`` (see the module docstring)."""
        unit = np.asarray(unit, dtype=np.int64)
        active = ~np.isin(unit, np.fromiter(excluded, dtype=np.int64, count=len(excluded)))
        suspects = sorted({u for e in result.explanations for u in e.suspects})
        out = {}
        for u in suspects:
            keep = []
            for e in result.explanations:
                if u not in e.suspects:
                    keep.append(result.cost)
                    break
                edges = conflict_edges(X, y, unit, e.subset, active, self.max_suspects)
                if edges is None:
                    continue
                tau, _ = minimum_covers(edges, self.max_suspects, frozenset(kept) | {u}, 1)
                if tau is not None:
                    keep.append(self.prices.cost(len(e.subset), tau))
            gap = (min(keep) - result.cost) if keep else math.inf
            out[u] = 1.0 / (1.0 + 2.0 ** -gap) if math.isfinite(gap) else 1.0
        return out

    @staticmethod
    def _holds(X, y, unit, active, e: Explanation) -> bool:
        """Whether ``e`` still explains the data (new rows included)."""
        if not separates_own_places(X, y, unit, e.subset, active):
            return False
        kept = active & ~np.isin(unit, np.asarray(e.suspects, dtype=np.int64))
        edges = conflict_edges(X, y, unit, e.subset, kept, 0)
        return edges is not None and not edges
