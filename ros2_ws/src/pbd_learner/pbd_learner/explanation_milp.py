"""
The cheapest explanations as a lazy integer program (HiGHS), with an anytime deadline.

The problem is that of :mod:`pbd_learner.explanations` (read its docstring first): a
feature subset ``S`` and suspected placements ``M`` of least cost. With a binary ``x_j``
per feature (``j`` in ``S``) and ``z_u`` per placement (``u`` in ``M``) it is

    minimise   c_f * sum_j x_j + c_m * sum_u z_u
    subject to sum_{j in D(p, n)} x_j + z_a + z_b >= 1   for every positive p of placement a
                                                         and negative n of placement b != a,
               sum_{j in D(p, n)} x_j >= 1               for p and n of one placement,
               sum_u z_u <= max_suspects,

``D(p, n)`` the features on which the two instances differ; the instructor's answers fix
variables (a required feature ``x_j = 1``, an excluded one 0, a placement said intended
``z_u = 0``; one said a mistake leaves the problem with its instances).

The ``n_pos * n_neg`` pair constraints are never all built. The pool starts with the pairs
inside each demonstration (the same scene) and grows lazily: a solution is checked
against every instance by grouping them on their projection onto ``S``; each colliding
value adds, for each of its instances, the pair with the closest instance (Hamming, over
all features) of the other label that the solution does not excuse, and the program is
solved again until the solution holds. A difference set stays valid forever, so the pool
is kept between updates (rows are only appended).

The optimum of the pool's program is a lower bound on the cost (the pool is a subset of
the constraints); once its solution holds on the data it is the optimum. The other
explanations of that cost are then enumerated: with ``cost <= optimum`` added, each
feature subset found is excluded by a no-good cut on ``x`` and the program solved again
until infeasible; the suspects of each subset are all minimum vertex covers of its
conflict graph (:func:`pbd_learner.explanations.minimum_covers`), the same sets the
reference enumerates.

Anytime: every solve takes its time limit from a :class:`Budget`. When the budget runs out
before the optimum is proven, the answer is the cheapest explanation known to hold (the
last answer's subsets and every subset the program proposed, each with the minimum cover
of its conflict graph), marked not *certain*, with the best proven lower bound (the
pool's optimum or HiGHS's dual bound). The next update starts from that bound and from
the grown pool.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Iterable, Sequence

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_matrix

from .explanations import (completed, conflict_edges, Explanation, ExplanationResult,
                           minimum_covers, NoExplanation, Prices, separates_own_places)
from .min_features import Known, projection_keys
from .search_budget import Budget, OutOfBudget

#: Two costs closer than this (bits) are a tie.
TOLERANCE = 1e-6


@dataclass(frozen=True)
class Found:
    """A feasible solution of the program: its subset, suspects and cost."""

    subset: tuple[int, ...]
    suspects: tuple[int, ...]
    cost: float


class ExplanationProgram:
    """
    The pool of pair constraints of a growing dataset and the solves over it.

    Parameters
    ----------
    d : int
        Number of features.
    per_round : int
        Most pairs added per check of a solution.

    """

    def __init__(self, d: int, per_round: int = 400):
        self.d = int(d)
        self.per_round = int(per_round)
        self._bits: list[np.ndarray] = []
        self._a: list[int] = []
        self._b: list[int] = []
        self._seen: set[bytes] = set()
        self._demos_seeded = 0
        self.n_solves = 0

    def __len__(self) -> int:
        return len(self._a)

    # ------------------------------------------------------------------ the pool
    def add_pairs(self, X, unit, p: np.ndarray, n: np.ndarray) -> int:
        """Add the pairs (positive ``p[i]``, negative ``n[i]``); returns how many were new."""
        if not len(p):
            return 0
        bits = X[p] != X[n]
        ua, ub = unit[p], unit[n]
        lo, hi = np.minimum(ua, ub), np.maximum(ua, ub)
        packed = np.packbits(bits, axis=1)
        new = 0
        for i in range(len(p)):
            key = packed[i].tobytes() + int(lo[i]).to_bytes(4, "little") + \
                int(hi[i]).to_bytes(4, "little")
            if key in self._seen:
                continue
            self._seen.add(key)
            self._bits.append(bits[i])
            self._a.append(int(lo[i]))
            self._b.append(int(hi[i]))
            new += 1
        return new

    def seed(self, X, y, unit, demo) -> None:
        """Add every pair inside each demonstration not seeded before."""
        n_demos = int(demo.max()) + 1 if demo.size else 0
        for k in range(self._demos_seeded, n_demos):
            rows = np.flatnonzero(demo == k)
            P, N = rows[y[rows] == 1], rows[y[rows] == 0]
            self.add_pairs(X, unit, np.repeat(P, len(N)), np.tile(N, len(P)))
        self._demos_seeded = n_demos

    def violated(self, X, y, unit, active, subset: Sequence[int], suspects: Iterable[int]
                 ) -> int:
        """
        Add the pairs the solution ``(subset, suspects)`` breaks; returns how many were new.

        A pair breaks it when its two instances agree on ``subset`` and neither placement
        is suspected, or both are of one placement.
        """
        rows = np.flatnonzero(active)
        keys = projection_keys(X[rows][:, list(subset)])
        yy = y[rows]
        n_keys = int(keys.max()) + 1 if keys.size else 0
        both = (np.bincount(keys[yy == 1], minlength=n_keys) > 0) & \
            (np.bincount(keys[yy == 0], minlength=n_keys) > 0)
        bad = np.flatnonzero(both)
        if not bad.size:
            return 0
        susp = np.zeros(int(unit.max()) + 1, dtype=bool)
        susp[list(suspects)] = True
        order = np.argsort(keys, kind="stable")
        starts = np.searchsorted(keys[order], bad)
        ends = np.searchsorted(keys[order], bad, side="right")
        ps, ns = [], []
        for lo, hi in zip(starts, ends):
            members = rows[order[lo:hi]]
            pos, neg = members[y[members] == 1], members[y[members] == 0]
            up, un = unit[pos][:, None], unit[neg][None, :]
            counts = (up == un) | (~susp[up] & ~susp[un])
            if not counts.any():
                continue
            dist = (X[pos][:, None, :] != X[neg][None, :, :]).sum(axis=2)
            dist = np.where(counts, dist, np.iinfo(np.int64).max)
            i = np.arange(len(pos))
            ok = counts.any(axis=1)
            j = np.argmin(dist, axis=1)
            ps.extend(pos[i[ok]])
            ns.extend(neg[j[ok]])
            ok = counts.any(axis=0)
            j = np.arange(len(neg))
            i = np.argmin(dist, axis=0)
            ps.extend(pos[i[ok]])
            ns.extend(neg[j[ok]])
            if len(ps) >= self.per_round:
                break
        return self.add_pairs(X, unit, np.asarray(ps, dtype=np.int64),
                              np.asarray(ns, dtype=np.int64))

    # ------------------------------------------------------------------ one solve
    def solve(self, problem: "ProgramInputs", budget: Budget, *, cap: float | None = None,
              cuts: Sequence[Sequence[int]] = (), floor: float = 0.0
              ) -> tuple[str, Found | None, float]:
        """
        Solve the pool's program once.

        Returns ``(status, solution, bound)``: status "optimal", "infeasible" or "limit"
        (the budget ran out: ``solution`` the best one HiGHS found, if any, and ``bound``
        its proven lower bound on the pool's optimum). ``cap`` is an upper bound on the
        cost; ``cuts`` feature subsets excluded (no-good cuts on ``x``).
        """
        if budget.expired():
            raise OutOfBudget
        c, lb, ub, integrality = problem.variables()
        A, lo, hi = self._matrix(problem, cap, cuts, floor)
        options = {"mip_rel_gap": 0.0, "presolve": True}
        limit = budget.time_limit()
        if limit is not None:
            options["time_limit"] = limit
        res = milp(c, integrality=integrality, bounds=Bounds(lb, ub),
                   constraints=[LinearConstraint(A, lo, hi)], options=options)
        budget.spend()
        self.n_solves += 1
        if res.status == 2:
            return "infeasible", None, math.inf
        found = None
        if res.x is not None:
            x = res.x
            subset = tuple(int(j) for j in np.flatnonzero(x[:self.d] > 0.5))
            z = x[self.d:self.d + problem.n_units]
            suspects = tuple(int(u) for u in np.flatnonzero(z > 0.5))
            found = Found(subset, suspects, problem.cost(len(subset), len(suspects)))
        if res.status == 0:
            return "optimal", found, found.cost
        if res.status == 1:
            bound = getattr(res, "mip_dual_bound", None)
            bound = -math.inf if bound is None or not np.isfinite(bound) else float(bound)
            return "limit", found, bound
        raise RuntimeError(f"HiGHS failed: {res.message}")

    def _matrix(self, problem: "ProgramInputs", cap, cuts, floor=0.0):
        d, U = self.d, problem.n_units
        a = np.asarray(self._a, dtype=np.int64)
        b = np.asarray(self._b, dtype=np.int64)
        keep = problem.active_unit[a] & problem.active_unit[b]
        bits = (np.asarray(self._bits)[keep] if len(self._bits)
                else np.zeros((0, d), dtype=bool))
        a, b = a[keep], b[keep]
        r, cidx = np.nonzero(bits)
        rows, cols, vals = [r], [cidx], [np.ones(len(r))]
        two = np.flatnonzero(a != b)
        rows += [two, two]
        cols += [d + a[two], d + b[two]]
        vals += [np.ones(len(two)), np.ones(len(two))]
        lo = [np.ones(len(a))]
        hi = [np.full(len(a), np.inf)]
        n = len(a)
        rows.append(np.full(U, n))          # at most max_suspects suspects
        cols.append(np.arange(d, d + U))
        vals.append(np.ones(U))
        lo.append([-np.inf])
        hi.append([problem.max_suspects])
        n += 1
        if cap is not None or floor > 0:
            # floor <= cost <= cap: a proven lower bound spares HiGHS proving it (the
            # relaxation of the feature part is weak, as for the clean problem)
            c = problem.variables()[0]
            nz = np.flatnonzero(c)
            rows.append(np.full(len(nz), n))
            cols.append(nz)
            vals.append(c[nz])
            lo.append([floor - TOLERANCE if floor > 0 else -np.inf])
            hi.append([np.inf if cap is None else cap + TOLERANCE])
            n += 1
        for cut in cuts:    # not this subset again: sum_{S} x - sum_{not S} x <= |S| - 1
            sign = -np.ones(d)
            sign[list(cut)] = 1.0
            rows.append(np.full(d, n))
            cols.append(np.arange(d))
            vals.append(sign)
            lo.append([-np.inf])
            hi.append([len(cut) - 1])
            n += 1
        A = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n, problem.n_vars)).tocsr()
        return A, np.concatenate(lo), np.concatenate(hi)


@dataclass
class ProgramInputs:
    """One update's program: prices, fixed variables, the active placements."""

    d: int
    n_units: int
    prices: Prices
    max_suspects: int
    known: Known
    kept: frozenset
    active_unit: np.ndarray         # bool per placement: its instances count

    def __post_init__(self):
        self.n_vars = self.d + self.n_units

    def cost(self, k: int, m: int) -> float:
        return self.prices.cost(k, m)

    def allows(self, subset) -> bool:
        """Whether ``subset`` fits the feature answers."""
        s = set(subset)
        return self.known.required <= s and not (self.known.excluded & s)

    def variables(self):
        """Objective, bounds and integrality of ``x`` (features) then ``z`` (placements)."""
        d, U = self.d, self.n_units
        c = np.concatenate([np.full(d, self.prices.feature), np.full(U, self.prices.suspect)])
        lb, ub = np.zeros(self.n_vars), np.ones(self.n_vars)
        lb[sorted(self.known.required)] = 1.0
        ub[sorted(self.known.excluded)] = 0.0
        blocked = ~self.active_unit.copy()
        blocked[sorted(u for u in self.kept if u < U)] = True
        if self.max_suspects == 0:
            blocked[:] = True
        ub[d:][blocked] = 0.0
        return c, lb, ub, np.ones(self.n_vars)


# --------------------------------------------------------------------------- the search

def cheapest_explanations(program: ExplanationProgram, X, y, unit, demo, active,
                          inputs: ProgramInputs, budget: Budget, *, limit: int = 100,
                          floor: float = 0.0, incumbents: Sequence[Sequence[int]] = ()
                          ) -> ExplanationResult:
    """
    Return every explanation of least cost, or the best known one when ``budget`` runs out.

    ``floor`` is a proven lower bound on the cost (the last update's); ``incumbents`` feature
    subsets to try first (the last update's): one that still explains the data at the
    floor's cost is optimal without a solve. Raises :class:`NoExplanation`.
    """
    program.seed(X, y, unit, demo)
    lower, best = floor, None
    tried: dict[tuple[int, ...], Found | None] = {}

    def consider(subset) -> None:
        nonlocal best
        subset = tuple(sorted(int(j) for j in subset))
        if subset in tried or not inputs.allows(subset):
            return
        found = tried[subset] = _completed(X, y, unit, active, subset, inputs)
        if found is not None and (best is None or found.cost < best.cost - TOLERANCE):
            best = found

    for s in incumbents:
        consider(s)
    for f in list(tried.values()):
        if f is not None:       # the conflicts each old subset must pay suspects for
            program.violated(X, y, unit, active, f.subset, ())
    proposed: list[tuple[int, ...]] = []
    try:
        # 1. the optimum: solve, add what the solution breaks, until it holds
        while best is None or best.cost > lower + TOLERANCE:
            status, sol, bound = program.solve(inputs, budget, floor=lower)
            if status == "infeasible":
                raise NoExplanation(f"no explanation with at most {inputs.max_suspects} "
                                    f"suspected placements")
            lower = max(lower, bound)
            if sol is None:
                raise OutOfBudget
            proposed.append(sol.subset)
            if status == "limit":
                raise OutOfBudget
            if not program.violated(X, y, unit, active, sol.subset, sol.suspects):
                consider(sol.subset)
                break
    except OutOfBudget:
        for s in proposed[-3:]:
            consider(s)
        if best is None:    # every allowed feature: the explanation of last resort
            consider(j for j in range(inputs.d) if j not in inputs.known.excluded)
        if best is None:
            raise NoExplanation("no explanation found before the deadline") from None
        return ExplanationResult(best.cost, (Explanation(best.subset, best.suspects),),
                                 complete=False, certain=False,
                                 lower_bound=min(lower, best.cost))
    optimum = best.cost
    # 2. every other subset of that cost, and every minimum cover of each (those known
    #    already, from the last update that was cut short, are not searched again)
    subsets = [s for s, f in tried.items() if f is not None and f.cost <= optimum + TOLERANCE]
    found = set()
    for s in subsets:
        found |= _explanations(X, y, unit, active, s, inputs, optimum, limit)
    complete = True
    try:
        while len(found) < limit:
            status, sol, _ = program.solve(inputs, budget, cap=optimum, cuts=subsets)
            if status == "infeasible":
                break
            if status == "limit":
                raise OutOfBudget
            if program.violated(X, y, unit, active, sol.subset, sol.suspects):
                continue
            subsets.append(sol.subset)
            found |= _explanations(X, y, unit, active, sol.subset, inputs, optimum, limit)
        else:
            complete = False
    except OutOfBudget:
        complete = False
    return ExplanationResult(optimum, tuple(sorted(found))[:limit], complete=complete)


def _cover_graph(X, y, unit, active, subset, inputs):
    if not separates_own_places(X, y, unit, subset, active):
        return None
    return conflict_edges(X, y, unit, subset, active, inputs.max_suspects)


def _completed(X, y, unit, active, subset, inputs: ProgramInputs) -> Found | None:
    """Return the subset with a minimum cover of its conflict graph, when one fits."""
    done = completed(X, y, unit, active, subset, inputs.kept, inputs.max_suspects,
                     inputs.prices)
    return None if done is None else Found(done[1].subset, done[1].suspects, done[0])


def _explanations(X, y, unit, active, subset, inputs, optimum, limit) -> set[Explanation]:
    """Return the cheapest explanations with ``subset``: each minimum cover of its conflicts."""
    edges = _cover_graph(X, y, unit, active, subset, inputs)
    if edges is None:
        return set()
    tau, covers = minimum_covers(edges, inputs.max_suspects, inputs.kept, limit)
    if tau is None or inputs.cost(len(subset), tau) > optimum + TOLERANCE:
        return set()
    return {Explanation(tuple(subset), tuple(sorted(c))) for c in covers}
