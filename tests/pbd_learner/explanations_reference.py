"""
Brute-force references for the explanations of :mod:`pbd_learner.explanations`.

The literal definition of an explanation, the optimum by enumeration, and small problems of
the matching task's shape (test_explanations.py, test_explanation_milp.py).
"""
import itertools
import math

import numpy as np

from pbd_learner.explanations import Explanation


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
