"""
The minimum consistent subsets as a lazy integer program (HiGHS): the baseline of focus.

Integer program ``min sum_j x_j  s.t.  sum_{j in D} x_j >= 1`` for each difference set
``D``, ``x in {0,1}^d``, solved exactly by HiGHS through :func:`scipy.optimize.milp` (see
:mod:`pbd_learner.min_features` for the problem). The ``n_pos * n_neg`` constraints are
never built: they are generated lazily. A candidate solution is checked by grouping
instances on their projection onto the solution (``O(n |S|)``); each positive-negative
collision is a violated constraint and is added, and the program is solved again until
the solution is consistent. Further minimum solutions are enumerated with *no-good* cuts
``sum_{j in S} x_j <= |S| - 1`` under ``sum_j x_j = k`` until the program becomes
infeasible or a cap is reached. The constraint pool is kept between updates (a
difference set stays valid forever).

An independent formulation for checking :mod:`pbd_learner.focus` and a baseline for the
scaling benchmark: its LP relaxation is weak on dense random difference sets (about 2
where the optimum is 4), so it is slow above ~100 features.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .min_features import Known, MinFeaturesResult, missed_sets, NoConsistentSubset, Solver


class LazyHittingSetMILP:
    """
    Exact minimum hitting sets of all difference sets of a growing dataset, by MILP.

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
        # scipy on first use, not on import: a learner node that never solves here (its
        # strategies import this module) starts without it, 0.4-0.5 s of CPU less
        from scipy.optimize import Bounds, LinearConstraint, milp
        from scipy.sparse import csr_matrix
        d = self.d
        lb = fixed_one.astype(float)
        ub = (~fixed_zero).astype(float)
        # One dense matrix, made sparse once: a sparse matrix a row (hundreds of no-good
        # cuts a solve when subsets are enumerated) cost twice HiGHS's own time.
        bounded = size is not None or min_size > 0
        n_rows, n_cuts = len(self.rows), len(cuts)
        A = np.zeros((n_rows + n_cuts + bounded, d))
        lo = np.ones(len(A))
        hi = np.full(len(A), np.inf)
        if n_rows:
            A[:n_rows] = self.rows
        for i, cut in enumerate(cuts, start=n_rows):  # no-good: not all of this solution again
            A[i, list(cut)] = 1.0
            lo[i], hi[i] = -np.inf, len(cut) - 1
        if bounded:
            # sum_j x_j = size, or >= a known lower bound: the LP relaxation of dense
            # difference sets is weak (about 2 where the optimum is 4), so the bound
            # spares HiGHS proving it and lets the first feasible subset be optimal.
            A[-1] = 1.0
            lo[-1] = size if size is not None else min_size
            hi[-1] = size if size is not None else np.inf
        constraints = [LinearConstraint(csr_matrix(A), lo, hi)] if len(A) else []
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

    def solve(self, X: np.ndarray, y: np.ndarray, known: Known = Known(), *,
              max_solutions: int = 1000, start: Sequence[Sequence[int]] = (),
              min_size: int = 0) -> MinFeaturesResult:
        """
        All minimum consistent subsets of ``(X, y)`` (see :class:`MinFeaturesResult`).

        ``start`` may list subsets already known to be consistent *and* of minimum size
        (all of one size, fitting ``required``/``excluded``); the search then only
        enumerates the others. ``min_size`` is a known lower bound on the minimum size
        (valid, e.g., from the same data with fewer rows: it never decreases).
        """
        if X.shape[1] != self.d:
            raise ValueError(f"X has {X.shape[1]} features, the program {self.d}")
        fixed_one = np.zeros(self.d, dtype=bool)
        fixed_one[sorted(known.required)] = True
        fixed_zero = known.excluded_mask(self.d)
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


class MilpSolver(Solver):
    """
    :class:`LazyHittingSetMILP` as a :class:`~pbd_learner.min_features.Solver`.

    The constraints found are kept across updates.
    """

    name = "milp"

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self._program: LazyHittingSetMILP | None = None

    def search(self, X, y, known, *, min_size, max_solutions, start=()):
        if self._program is None:
            self._program = LazyHittingSetMILP(X.shape[1])
        return self._program.solve(X, y, known, max_solutions=max_solutions, start=start,
                                   min_size=min_size)
