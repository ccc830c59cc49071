"""
Independent references for the minimum-consistent-subset tests.

Itertools brute force, random and matching-task-shaped problems, and the solvers by name.
"""
import itertools

import numpy as np
import pytest

from pbd_learner.focus import FocusSolver
from pbd_learner.milp import MilpSolver
from pbd_learner.min_features import minimum_consistent_subsets, NoConsistentSubset


def solver_of(method="focus", groups=None):
    return MilpSolver() if method == "milp" else FocusSolver(groups)


def solve(X, y, method="focus", groups=None, **kwargs):
    """All minimum consistent subsets by the solver ``method``."""
    return minimum_consistent_subsets(X, y, solver_of(method, groups), **kwargs)


def consistent_ref(X, y, S):
    """Literal definition: no positive and negative row agree on every feature of S."""
    for p in np.flatnonzero(y == 1):
        for n in np.flatnonzero(y == 0):
            if all(X[p, j] == X[n, j] for j in S):
                return False
    return True


def minimum_ref(X, y, required=(), excluded=()):
    """
    All smallest consistent subsets (containing ``required``, avoiding ``excluded``).

    Found by itertools over every subset in increasing size; () if there is none.
    """
    free = [j for j in range(X.shape[1]) if j not in required and j not in excluded]
    for k in range(len(free) + 1):
        hits = sorted(tuple(sorted(set(required) | set(c)))
                      for c in itertools.combinations(free, k)
                      if consistent_ref(X, y, set(required) | set(c)))
        if hits:
            return tuple(hits)
    return ()


def random_problems(n_problems, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n_problems):
        n, d, k = rng.integers(3, 16), rng.integers(1, 8), rng.integers(2, 4)
        X = rng.integers(0, k, (n, d))
        # labels from a hidden rule on 1-2 columns (plus some pure noise problems)
        if rng.random() < 0.7:
            cols = rng.choice(d, size=min(d, rng.integers(1, 3)), replace=False)
            y = (X[:, cols].sum(axis=1) % 2).astype(int)
        else:
            y = rng.integers(0, 2, n)
        yield X, y


def matches_brute_force(X, y, **kwargs) -> bool:
    """
    Assert the search lists exactly the brute force's subsets; True when one is consistent.

    When there are none, the search must refuse.
    """
    ref = minimum_ref(X, y)
    if not ref:
        with pytest.raises(NoConsistentSubset):
            solve(X, y, **kwargs)
        return False
    got = solve(X, y, **kwargs)
    assert got.subsets == ref
    assert got.size == len(ref[0]) and got.complete
    return True


def relational_problems(n_problems, seed=0):
    """
    Problems shaped like the matching task; returns (X, y, groups).

    Every instance is a (block, place) pair of one scene, described by the block's
    features then the place's; the label says whether the block goes on the place.
    """
    rng = np.random.default_rng(seed)
    for _ in range(n_problems):
        d_obj, d_place = int(rng.integers(3, 7)), int(rng.integers(3, 7))
        k = int(rng.integers(1, 3))            # rule pairs: block col i == place col i
        rows, labels = [], []
        for _scene in range(int(rng.integers(1, 4))):
            blocks = rng.integers(0, 2, (int(rng.integers(2, 5)), d_obj))
            places = rng.integers(0, 2, (int(rng.integers(2, 4)), d_place))
            for b in blocks:
                for q in places:
                    rows.append(np.concatenate([b, q]))
                    labels.append(int(np.array_equal(b[:k], q[:k])))
        yield (np.array(rows), np.array(labels),
               [0] * d_obj + [1] * d_place)
