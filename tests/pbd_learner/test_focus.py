"""
The grouped FOCUS search against the brute force of min_features_reference.

The group bound, the per-group split, the lazy pool and the search's budget.
"""
import itertools

import numpy as np
import pytest

from min_features_reference import (matches_brute_force, minimum_ref, random_problems,
                                    relational_problems, solve)
from pbd_learner.focus import focus_hitting_sets, FocusSolver
from pbd_learner.min_features import difference_sets, IncrementalMinFeatures, SearchCutShort
from pbd_learner.search_budget import SolveBudget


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


def test_grouped_search_matches_brute_force_on_relational_problems(monkeypatch):
    """The group bound and the per-group split against itertools; the split must run."""
    from pbd_learner import focus

    splits = []
    real_split = focus._FocusSearch.split

    def counting_split(self, *args):
        done = real_split(self, *args)
        splits.append(done)
        return done

    monkeypatch.setattr(focus._FocusSearch, "split", counting_split)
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
        got = solve(X, y, groups=groups)
        assert got.subsets == ref


def test_lazy_pool_gives_the_same_answers(monkeypatch):
    """With no room for difference sets the search learns them from its checks alone."""
    from pbd_learner import focus

    monkeypatch.setattr(focus, "POOL_MAX_BYTES", 0)
    smaller = 0
    for X, y, groups in relational_problems(40, seed=6):
        ref = minimum_ref(X, y)
        if not ref:
            continue
        solver = FocusSolver(groups)
        assert IncrementalMinFeatures(solver).update(X, y).subsets == ref
        smaller += len(solver._pool) < len(difference_sets(X, y))
    assert smaller > 10     # the pool held only the sets the checks found


def test_capped_grouped_enumeration_is_flagged_and_valid():
    X, y, groups = next(p for p in relational_problems(50, seed=7)
                        if len(minimum_ref(p[0], p[1])) > 3)
    full = minimum_ref(X, y)
    capped = solve(X, y, groups=groups, max_solutions=2)
    assert len(capped.subsets) == 2 and not capped.complete
    assert set(capped.subsets) <= set(full)


def steps_of(X, y, groups):
    """Return the nodes an unbudgeted search of ``(X, y)`` visits, and its answer."""
    budget = SolveBudget(10 ** 9)
    got = IncrementalMinFeatures(FocusSolver(groups)).update(X, y, budget=budget)
    return budget.spent, got


def test_a_search_cut_short_proves_a_size_and_loses_nothing():
    """
    A budget of s nodes, for every s short of what the search needs.

    The search stops with a size below which brute force finds no consistent subset, the
    same size for the same s, never less for more steps; then, unbudgeted, the same solver
    gives the brute force's answer.
    """
    cut_at_a_size = 0
    for X, y, groups in relational_problems(30, seed=5):
        ref = minimum_ref(X, y)
        if not ref:
            continue
        steps, whole = steps_of(X, y, groups)
        assert whole.subsets == ref
        proven = []
        for s in range(steps):
            search = IncrementalMinFeatures(FocusSolver(groups))
            with pytest.raises(SearchCutShort) as cut:
                search.update(X, y, budget=SolveBudget(s))
            assert cut.value.min_size <= len(ref[0]) == whole.size
            assert search.min_size == cut.value.min_size
            proven.append(cut.value.min_size)
            again = search.update(X, y)          # goes on from there, with the checks' sets
            assert again.subsets == ref and again.complete
        assert proven == sorted(proven)
        assert steps_of(X, y, groups)[0] == steps      # a budget counts the same every time
        cut_at_a_size += any(p > 0 for p in proven)
    assert cut_at_a_size >= 5     # else no cut came after a size was proven
