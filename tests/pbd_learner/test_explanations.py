"""
Minimum-cost explanations (feature subset + suspected placements) against brute force.

Both solvers: the reference search by levels and the integer program (``milp``).
"""
import math

import numpy as np
import pytest

from explanations_reference import optimum_ref, relational
from pbd_learner.explanations import ExplanationSearch, minimum_covers, NoExplanation, Prices
from pbd_learner.min_features import Known


SOLVERS = pytest.mark.parametrize("solver", ["levels", "milp"])


@SOLVERS
@pytest.mark.parametrize("prices", [Prices(1.0, 0.75), Prices(1.0, 1.4), Prices(1.0, 2.3)],
                         ids=["suspect-cheaper", "suspect-dearer", "suspect-two-features"])
def test_all_minimum_cost_explanations_match_brute_force(prices, solver):
    checked = suspected = 0
    for X, y, unit, demo, groups in relational(140, seed=1):
        cost, ref = optimum_ref(X, y, unit, demo, prices, max_suspects=3)
        search = ExplanationSearch(groups, prices, max_suspects=3, max_explanations=10_000,
                                   solver=solver)
        if not ref:
            with pytest.raises(NoExplanation):
                search.update(X, y, unit, demo)
            continue
        got = search.update(X, y, unit, demo)
        assert got.explanations == tuple(ref), (X.tolist(), y.tolist(), unit.tolist())
        assert got.cost == pytest.approx(cost) and got.complete
        checked += 1
        suspected += any(e.suspects for e in ref)
    assert checked > 50 and suspected > 10


@SOLVERS
def test_knowledge_and_kept_placements_match_brute_force(solver):
    rng = np.random.default_rng(3)
    prices = Prices(1.0, 0.75)
    checked = 0
    for X, y, unit, demo, groups in relational(90, seed=2):
        d = X.shape[1]
        req = (int(rng.integers(d)),)
        exc = tuple(int(j) for j in range(d) if j not in req and rng.random() < 0.25)
        kept = frozenset(int(u) for u in np.unique(unit) if rng.random() < 0.3)
        cost, ref = optimum_ref(X, y, unit, demo, prices, 3, req, exc, kept)
        search = ExplanationSearch(groups, prices, max_suspects=3, max_explanations=10_000,
                                   solver=solver)
        if not ref:
            with pytest.raises(NoExplanation):
                search.update(X, y, unit, demo, known=Known(frozenset(req), frozenset(exc)),
                              kept=kept)
            continue
        got = search.update(X, y, unit, demo, known=Known(frozenset(req), frozenset(exc)),
                            kept=kept)
        assert got.explanations == tuple(ref)
        checked += 1
    assert checked > 25


@SOLVERS
def test_incremental_updates_equal_one_shot_and_never_get_cheaper_from_the_second_on(solver):
    """Suspects become possible with the second demonstration, then the cost only grows."""
    prices = Prices(1.0, 0.75)
    for X, y, unit, demo, groups in relational(30, seed=4, mistake_rate=0.15):
        search = ExplanationSearch(groups, prices, max_suspects=3, max_explanations=10_000,
                                   solver=solver)
        costs = []
        for last_demo in range(int(demo.max()) + 1):
            part = demo <= last_demo
            cost, ref = optimum_ref(X[part], y[part], unit[part], demo[part], prices, 3)
            if not ref:
                break
            got = search.update(X[part], y[part], unit[part], demo[part])
            assert got.explanations == tuple(ref)
            costs.append(got.cost)
        assert costs[1:] == sorted(costs[1:])


@SOLVERS
def test_excluded_placements_are_left_out(solver):
    prices = Prices(1.0, 0.75)
    for X, y, unit, demo, groups in relational(30, seed=5):
        units = np.unique(unit)
        gone = frozenset(int(u) for u in units[::3])
        keep = ~np.isin(unit, list(gone))
        cost, ref = optimum_ref(X[keep], y[keep], unit[keep], demo[keep], prices, 3)
        if not ref:
            continue
        got = ExplanationSearch(groups, prices, 3, 10_000, solver=solver).update(
            X, y, unit, demo, excluded=gone)
        assert got.explanations == tuple(ref)


def test_minimum_covers_of_small_graphs():
    # a star: its centre; a triangle: any two; a loop forces its vertex
    assert minimum_covers({(0, 1), (0, 2), (0, 3)}, 3) == (1, [frozenset({0})])
    tau, covers = minimum_covers({(0, 1), (1, 2), (0, 2)}, 3)
    assert tau == 2 and sorted(map(sorted, covers)) == [[0, 1], [0, 2], [1, 2]]
    assert minimum_covers({(4, 4), (4, 5)}, 2) == (1, [frozenset({4})])
    assert minimum_covers({(0, 1), (2, 3)}, 1) == (None, [])
    tau, covers = minimum_covers({(0, 1), (0, 2)}, 2, kept={0})
    assert tau == 2 and covers == [frozenset({1, 2})]
    assert minimum_covers(set(), 0) == (0, [frozenset()])


def test_prices_state_the_trade_off():
    p = Prices.from_rates(feature_prior=0.02, error_rate=0.05)
    assert p.feature == pytest.approx(math.log2(49)) and p.suspect == pytest.approx(math.log2(19))
    assert p.suspect < p.feature          # a suspect is suspected when it saves a feature
    with pytest.raises(ValueError):
        Prices.from_rates(feature_prior=0.02, error_rate=0.7)
