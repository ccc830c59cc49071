"""Minimum-cost explanations (feature subset + suspected placements) against brute force."""
import itertools
import math

import numpy as np
import pytest

from pbd_learner.explanations import (Explanation, ExplanationSearch, minimum_covers,
                                      NoExplanation, Prices)
from pbd_learner.min_features import Known


def valid_ref(X, y, unit, S, M, demo):
    """
    Literal definition of an explanation.

    No kept positive and kept negative agree on every feature of S, no placement's own
    positive and negative do (suspected or not), and nothing is suspected while there
    is a single demonstration.
    """
    if M and len(set(demo.tolist())) < 2:
        return False
    keep = [i for i in range(len(y)) if unit[i] not in M]
    for p in range(len(y)):
        for n in range(len(y)):
            if y[p] == 1 and y[n] == 0 and all(X[p, j] == X[n, j] for j in S):
                if unit[p] == unit[n] or (p in keep and n in keep):
                    return False
    return True


def optimum_ref(X, y, unit, demo, prices, max_suspects, required=(), excluded=(), kept=()):
    """(cost, sorted explanations) by itertools over every subset and every suspect set."""
    d, units = X.shape[1], sorted(set(unit.tolist()))
    free = [j for j in range(d) if j not in required and j not in excluded]
    suspectable = [u for u in units if u not in kept]
    best, found = math.inf, []
    for k in range(len(free) + 1):
        for extra in itertools.combinations(free, k):
            S = tuple(sorted(set(required) | set(extra)))
            for m in range(max_suspects + 1):
                cost = prices.cost(len(S), m)
                if cost > best + 1e-9:
                    break
                hits = [M for M in itertools.combinations(suspectable, m)
                        if valid_ref(X, y, unit, S, set(M), demo)]
                if hits:
                    if cost < best - 1e-9:
                        best, found = cost, []
                    found += [Explanation(S, M) for M in hits]
                    break
    return best, sorted(found)


def relational(n_problems, seed, mistake_rate=0.2):
    """
    Matching-task-shaped problems, some placements put on a wrong place.

    Block features then place features; a hidden rule block col i == place col i.
    Yields (X, y, unit, demo, groups).
    """
    rng = np.random.default_rng(seed)
    for _ in range(n_problems):
        d_obj, d_place = int(rng.integers(2, 4)), int(rng.integers(2, 4))
        k = int(rng.integers(1, 3))
        rows, labels, units, demos = [], [], [], []
        u = 0
        for scene in range(int(rng.integers(1, 4))):
            places = rng.integers(0, 2, (int(rng.integers(2, 4)), d_place))
            for _b in range(int(rng.integers(1, 4))):
                b = rng.integers(0, 2, d_obj)
                matches = [i for i, q in enumerate(places) if np.array_equal(b[:k], q[:k])]
                target = matches[0] if matches else int(rng.integers(len(places)))
                if rng.random() < mistake_rate:
                    target = int(rng.integers(len(places)))
                for i, q in enumerate(places):
                    rows.append(np.concatenate([b, q]))
                    labels.append(int(i == target))
                    units.append(u)
                    demos.append(scene)
                u += 1
        yield (np.array(rows), np.array(labels), np.array(units), np.array(demos),
               [0] * d_obj + [1] * d_place)


@pytest.mark.parametrize("prices", [Prices(1.0, 0.75), Prices(1.0, 1.4), Prices(1.0, 2.3)],
                         ids=["suspect-cheaper", "suspect-dearer", "suspect-two-features"])
def test_all_minimum_cost_explanations_match_brute_force(prices):
    checked = suspected = 0
    for X, y, unit, demo, groups in relational(140, seed=1):
        cost, ref = optimum_ref(X, y, unit, demo, prices, max_suspects=3)
        search = ExplanationSearch(groups, prices, max_suspects=3, max_explanations=10_000)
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


def test_knowledge_and_kept_placements_match_brute_force():
    rng = np.random.default_rng(3)
    prices = Prices(1.0, 0.75)
    checked = 0
    for X, y, unit, demo, groups in relational(90, seed=2):
        d = X.shape[1]
        req = (int(rng.integers(d)),)
        exc = tuple(int(j) for j in range(d) if j not in req and rng.random() < 0.25)
        kept = frozenset(int(u) for u in np.unique(unit) if rng.random() < 0.3)
        cost, ref = optimum_ref(X, y, unit, demo, prices, 3, req, exc, kept)
        search = ExplanationSearch(groups, prices, max_suspects=3, max_explanations=10_000)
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


def test_incremental_updates_equal_one_shot_and_never_get_cheaper_from_the_second_on():
    """Suspects become possible with the second demonstration, then the cost only grows."""
    prices = Prices(1.0, 0.75)
    for X, y, unit, demo, groups in relational(30, seed=4, mistake_rate=0.15):
        search = ExplanationSearch(groups, prices, max_suspects=3, max_explanations=10_000)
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


def test_excluded_placements_are_left_out():
    prices = Prices(1.0, 0.75)
    for X, y, unit, demo, groups in relational(30, seed=5):
        units = np.unique(unit)
        gone = frozenset(int(u) for u in units[::3])
        keep = ~np.isin(unit, list(gone))
        cost, ref = optimum_ref(X[keep], y[keep], unit[keep], demo[keep], prices, 3)
        if not ref:
            continue
        got = ExplanationSearch(groups, prices, 3, 10_000).update(X, y, unit, demo,
                                                                  excluded=gone)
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
