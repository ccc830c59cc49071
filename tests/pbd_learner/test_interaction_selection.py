"""Pair-aware forward selection sees complementary (XOR) pairs that CMIM misses."""
import itertools

import numpy as np
from sklearn.metrics import mutual_info_score

from pbd_learner.dataset import Dataset
from pbd_learner.forward_selection import forward_select
from pbd_learner.interaction_selection import (interaction_forward_select,
                                               pair_information, single_information)
from pbd_learner.refinement import IncrementalLearner

LN2 = np.log(2)


def xor_data(d=6, pair=(4, 5)):
    """Every combination of d binary features once; label = XOR of the pair."""
    X = np.array(list(itertools.product((0, 1), repeat=d)))
    y = X[:, pair[0]] ^ X[:, pair[1]]
    return X, y


def as_dataset(X, y):
    names = [f"x{j}" for j in range(X.shape[1])]
    data = Dataset.empty(names)
    data.append(names, X.astype(str).tolist(), y.tolist())
    return data


def test_pair_information_matches_sklearn():
    rng = np.random.default_rng(0)
    X = rng.integers(0, 3, (50, 5))
    y = rng.integers(0, 2, 50)
    pairs, scores = pair_information(X, y)
    for (i, j), s in zip(pairs, scores):
        joint = X[:, i] * 3 + X[:, j]
        assert np.isclose(s, mutual_info_score(joint, y) / LN2)
    # conditioned on column 0: I(P;Y|Z) = sum_z p(z) I(P;Y|Z=z)
    pairs, scores = pair_information(X, y, [0])
    assert 0 not in pairs
    for (i, j), s in zip(pairs, scores):
        joint = X[:, i] * 3 + X[:, j]
        ref = sum((X[:, 0] == z).mean() * mutual_info_score(joint[X[:, 0] == z], y[X[:, 0] == z])
                  for z in np.unique(X[:, 0])) / LN2
        assert np.isclose(s, ref)


def test_single_features_of_an_xor_pair_carry_no_information():
    X, y = xor_data()
    g1 = single_information(X, y, [])
    assert np.allclose(g1, 0.0)
    pairs, g2 = pair_information(X, y)
    best = pairs[np.argmax(g2)]
    assert tuple(best) == (4, 5) and np.isclose(g2.max(), 1.0)


def test_interaction_selection_finds_the_pair_cmim_misses():
    X, y = xor_data()
    data = as_dataset(X, y)
    ours = interaction_forward_select(data)
    assert set(ours.subset) == {"x4", "x5"} and ours.train_accuracy == 1.0
    cmim = forward_select(data)
    # every single MI is 0, so CMIM's first pick is decided by column order: x0, not in the pair
    assert cmim.subset[0] == "x0"
    assert set(cmim.subset) != {"x4", "x5"}


def test_jmi_strategy_learns_the_pair():
    X, y = xor_data()
    learner = IncrementalLearner("jmi")
    names = [f"x{j}" for j in range(X.shape[1])]
    half = len(y) // 2
    order = np.random.default_rng(1).permutation(len(y))
    for part in (order[:half], order[half:]):
        update = learner.add_demonstration(names, X[part].astype(str).tolist(),
                                           y[part].tolist())
    assert set(update.subset) == {"x4", "x5"}
    assert update.train_accuracy == 1.0
