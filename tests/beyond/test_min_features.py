"""Smallest consistent subsets: FOCUS and MILP against an independent brute force."""
import itertools

import numpy as np
import pytest

from pbd_learner.min_features import (IncrementalMinFeatures, LazyHittingSetMILP,
                                      NoConsistentSubset, difference_sets,
                                      focus_hitting_sets, is_consistent,
                                      minimum_consistent_subsets)


def consistent_ref(X, y, S):
    """Literal definition: no positive and negative row agree on every feature of S."""
    for p in np.flatnonzero(y == 1):
        for n in np.flatnonzero(y == 0):
            if all(X[p, j] == X[n, j] for j in S):
                return False
    return True


def minimum_ref(X, y, required=(), excluded=()):
    """All smallest consistent subsets (containing ``required``, avoiding ``excluded``)
    by itertools over every subset in increasing size; () if there is none."""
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
    """Assert the search lists exactly the brute force's subsets (or refuses when there
    are none); True when some subset is consistent."""
    ref = minimum_ref(X, y)
    if not ref:
        with pytest.raises(NoConsistentSubset):
            minimum_consistent_subsets(X, y, **kwargs)
        return False
    got = minimum_consistent_subsets(X, y, **kwargs)
    assert got.subsets == ref
    assert got.size == len(ref[0]) and got.complete
    return True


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
                minimum_consistent_subsets(X, y, method=method, required=req, excluded=exc)
            continue
        got = minimum_consistent_subsets(X, y, method=method, required=req, excluded=exc)
        assert got.subsets == ref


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
            minimum_consistent_subsets(X, y, method=method)


def test_enumeration_cap_is_flagged():
    # y = x0 and four exact copies of x0: five singleton solutions
    rng = np.random.default_rng(5)
    x = rng.integers(0, 2, 20)
    X = np.stack([x] * 5 + [rng.integers(0, 2, 20)], axis=1)
    full = minimum_consistent_subsets(X, x)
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
    inc = IncrementalMinFeatures(d, method=method)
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
    """d = 80 (more than a machine word): a hidden XOR pair among noise columns."""
    rng = np.random.default_rng(7)
    X = rng.integers(0, 2, (120, 80))
    y = X[:, 17] ^ X[:, 62]
    got = minimum_consistent_subsets(X, y, method=method)
    assert got.method == method
    # reference: no single column is consistent, and among all pairs only (17, 62)
    assert not any(consistent_ref(X, y, (j,)) for j in range(80))
    pos, neg = X[y == 1], X[y == 0]
    pairs = [(i, j) for i, j in itertools.combinations(range(80), 2)
             if not ({tuple(r) for r in pos[:, [i, j]]} & {tuple(r) for r in neg[:, [i, j]]})]
    assert got.subsets == tuple(pairs) == ((17, 62),)


def test_bad_input_is_rejected():
    with pytest.raises(ValueError):
        minimum_consistent_subsets(np.zeros((3, 2)), np.array([0, 1]))
    with pytest.raises(ValueError):
        minimum_consistent_subsets(np.zeros((2, 2)), np.array([0, 2]))
    with pytest.raises(ValueError):
        minimum_consistent_subsets(np.zeros((2, 2)), np.array([0, 1]), method="greedy")
    with pytest.raises(ValueError):
        minimum_consistent_subsets(np.eye(2), np.array([0, 1]), required=[0], excluded=[0])


def test_large_families_skip_the_minimality_reduction_with_the_same_answer():
    """More than 4096 distinct difference sets: the search runs on all of them."""
    rng = np.random.default_rng(8)
    X = rng.integers(0, 2, (300, 20))
    y = (X[:, 3] ^ X[:, 11]) | (X[:, 7] & X[:, 15])
    sets = difference_sets(X, y)
    assert len(sets) > 4096
    got = focus_hitting_sets(sets)
    pos, neg = X[y == 1], X[y == 0]

    def consistent(S):
        cols = list(S)
        return not ({tuple(r) for r in pos[:, cols]} & {tuple(r) for r in neg[:, cols]})

    for k in range(got.size):
        assert not any(consistent(S) for S in itertools.combinations(range(20), k))
    ref = tuple(S for S in itertools.combinations(range(20), got.size) if consistent(S))
    assert got.subsets == ref == ((3, 7, 11, 15),)


def relational_problems(n_problems, seed=0):
    """Problems shaped like the matching task: every instance is a (block, place) pair of
    one scene, described by the block's features then the place's; the label says
    whether the block goes on the place. Returns (X, y, groups)."""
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


def test_grouped_search_matches_brute_force_on_relational_problems(monkeypatch):
    """The group bound and the per-group split against itertools; the split must run."""
    from pbd_learner import min_features

    splits = []
    real_split = min_features._FocusSearch.split

    def counting_split(self, *args):
        done = real_split(self, *args)
        splits.append(done)
        return done

    monkeypatch.setattr(min_features._FocusSearch, "split", counting_split)
    checked = 0
    for X, y, groups in relational_problems(120, seed=4):
        if matches_brute_force(X, y, groups=groups):
            checked += matches_brute_force(X, y)                      # one group
    assert checked > 60
    assert sum(splits) > 30          # tight nodes were solved group by group


def test_random_groupings_do_not_change_the_answer():
    rng = np.random.default_rng(9)
    for X, y in random_problems(80, seed=5):
        ref = minimum_ref(X, y)
        if not ref:
            continue
        groups = rng.integers(0, 3, X.shape[1])
        got = minimum_consistent_subsets(X, y, groups=groups)
        assert got.subsets == ref


def test_lazy_pool_gives_the_same_answers(monkeypatch):
    """With no room for difference sets the search learns them from its checks alone."""
    from pbd_learner import min_features

    monkeypatch.setattr(min_features, "POOL_MAX_BYTES", 0)
    smaller = 0
    for X, y, groups in relational_problems(40, seed=6):
        ref = minimum_ref(X, y)
        if not ref:
            continue
        inc = IncrementalMinFeatures(X.shape[1], groups=groups)
        assert inc.update(X, y).subsets == ref
        smaller += len(inc._pool) < len(difference_sets(X, y))
    assert smaller > 10     # the pool held only the sets the checks found


def test_capped_grouped_enumeration_is_flagged_and_valid():
    X, y, groups = next(p for p in relational_problems(50, seed=7)
                        if len(minimum_ref(p[0], p[1])) > 3)
    full = minimum_ref(X, y)
    capped = minimum_consistent_subsets(X, y, groups=groups, max_solutions=2)
    assert len(capped.subsets) == 2 and not capped.complete
    assert set(capped.subsets) <= set(full)
