"""Smallest consistent subsets: the FOCUS and MILP solvers against an independent brute force."""
import itertools
import warnings

import numpy as np
import pytest

from min_features_reference import (consistent_ref, matches_brute_force, minimum_ref,
                                    random_problems, solve, solver_of)
from pbd_learner.focus import focus_hitting_sets
from pbd_learner.milp import LazyHittingSetMILP
from pbd_learner.min_features import (difference_sets, IncrementalMinFeatures,
                                      is_consistent, NoConsistentSubset, projection_keys)
from pbd_learner.strategies import ExactStrategy


@pytest.mark.parametrize("method", ["focus", "milp"])
def test_all_minimum_subsets_match_brute_force(method):
    checked = sum(matches_brute_force(X, y, method=method)
                  for X, y in random_problems(150, seed=1))
    assert checked > 80   # most random problems are consistent


@pytest.mark.parametrize("method", ["focus", "milp"])
def test_required_and_excluded_features(method):
    rng = np.random.default_rng(2)
    for X, y in random_problems(60, seed=3):
        d = X.shape[1]
        req = tuple(int(j) for j in rng.choice(d, size=min(d, 1), replace=False))
        exc = tuple(int(j) for j in range(d) if j not in req and rng.random() < 0.3)
        ref = minimum_ref(X, y, req, exc)
        if not ref:
            with pytest.raises(NoConsistentSubset):
                solve(X, y, method, required=req, excluded=exc)
            continue
        got = solve(X, y, method, required=req, excluded=exc)
        assert got.subsets == ref


@pytest.mark.parametrize("d", [3, 30, 3000])
def test_projection_keys_group_equal_rows_narrow_or_wide(d):
    """Wide rows (codes past int64) take the row-wise path, without an overflow warning."""
    rng = np.random.default_rng(d)
    P = rng.integers(0, 3, (40, d))
    P[20:] = P[:20]                              # every row twice
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        keys = projection_keys(P)
    _, reference = np.unique(P, axis=0, return_inverse=True)
    # the same partition of the rows (ids may be numbered otherwise)
    assert len({(int(a), int(b)) for a, b in zip(keys, reference.reshape(-1))}) == \
        len(set(keys.tolist())) == len(set(reference.reshape(-1).tolist()))


def test_is_consistent_and_difference_sets_follow_the_definition():
    for X, y in random_problems(40, seed=4):
        d = X.shape[1]
        for k in range(d + 1):
            for S in itertools.combinations(range(d), k):
                assert is_consistent(X, y, S) == consistent_ref(X, y, S)
        ref = {tuple(X[p] != X[n]) for p in np.flatnonzero(y == 1)
               for n in np.flatnonzero(y == 0)}
        assert {tuple(r) for r in difference_sets(X, y)} == ref


def test_contradictory_demonstrations_are_reported():
    X = np.array([[0, 1], [0, 1], [1, 0]])
    y = np.array([1, 0, 0])
    for method in ("focus", "milp"):
        with pytest.raises(NoConsistentSubset):
            solve(X, y, method)


def test_enumeration_cap_is_flagged():
    # y = x0 and four exact copies of x0: five singleton solutions
    rng = np.random.default_rng(5)
    x = rng.integers(0, 2, 20)
    X = np.stack([x] * 5 + [rng.integers(0, 2, 20)], axis=1)
    full = solve(X, x)
    assert full.subsets == ((0,), (1,), (2,), (3,), (4,)) and full.complete
    capped = focus_hitting_sets(difference_sets(X, x), max_solutions=2)
    assert len(capped.subsets) == 2 and not capped.complete
    capped = LazyHittingSetMILP(6).solve(X, x, max_solutions=2)
    assert len(capped.subsets) == 2 and not capped.complete
    assert set(capped.subsets) <= set(full.subsets)


@pytest.mark.parametrize("method", ["focus", "milp"])
def test_incremental_updates_equal_one_shot(method):
    rng = np.random.default_rng(6)
    d = 7
    X = rng.integers(0, 2, (60, d))
    y = (X[:, 1] ^ X[:, 4]) & X[:, 5]
    inc = IncrementalMinFeatures(solver_of(method))
    sizes = []
    for n in range(4, 61, 4):
        got = inc.update(X[:n], y[:n])
        assert got.subsets == minimum_ref(X[:n], y[:n])
        sizes.append(got.size)
    assert sizes == sorted(sizes)          # the minimum size never decreases
    assert got.subsets == ((1, 4, 5),)
    # a shorter dataset is a new problem: state is reset, answer still right
    assert inc.update(X[:8], y[:8]).subsets == minimum_ref(X[:8], y[:8])


@pytest.mark.parametrize("method", ["focus", "milp"])
def test_80_features_planted_pair(method):
    """Hide an XOR pair among noise columns, d = 80 (more than a machine word)."""
    rng = np.random.default_rng(7)
    X = rng.integers(0, 2, (120, 80))
    y = X[:, 17] ^ X[:, 62]
    got = solve(X, y, method)
    assert got.method == method
    # reference: no single column is consistent, and among all pairs only (17, 62)
    assert not any(consistent_ref(X, y, (j,)) for j in range(80))
    pos, neg = X[y == 1], X[y == 0]
    pairs = [(i, j) for i, j in itertools.combinations(range(80), 2)
             if not ({tuple(r) for r in pos[:, [i, j]]} & {tuple(r) for r in neg[:, [i, j]]})]
    assert got.subsets == tuple(pairs) == ((17, 62),)


def test_bad_input_is_rejected():
    with pytest.raises(ValueError):
        solve(np.zeros((3, 2)), np.array([0, 1]))
    with pytest.raises(ValueError):
        solve(np.zeros((2, 2)), np.array([0, 2]))
    with pytest.raises(ValueError, match="method must be"):
        ExactStrategy(method="greedy")
    with pytest.raises(ValueError, match="both required and excluded"):
        solve(np.eye(2), np.array([0, 1]), required=[0], excluded=[0])
