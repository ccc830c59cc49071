"""SBS: approximate Markov blankets, predominant features, the training-accuracy guard."""
import itertools
import math

import numpy as np
import pytest
from scipy.stats import entropy as scipy_entropy
from sklearn.metrics import mutual_info_score

from pbd_learner.backward_selection import backward_select, redundancy_analysis
from pbd_learner.dataset import Dataset
from pbd_learner.id3 import DecisionTree


def ref_su(a, b):
    def h(v):
        return scipy_entropy(np.unique(v, return_counts=True)[1], base=2)
    return 2 * mutual_info_score(a, b) / math.log(2) / (h(a) + h(b))


def dataset(names, X, y):
    data = Dataset.empty(names)
    data.append(names, np.asarray(X).tolist(), np.asarray(y).tolist())
    return data


def and_with_copy_and_noise():
    """Make y = a AND b; a2 is a copy of a; n is balanced noise independent of everything."""
    rows = np.array(list(itertools.product((0, 1), repeat=3)) * 2)   # a, b, n
    a, b, n = rows.T
    y = a & b
    return np.column_stack([a, a, b, n]), y


def test_copy_is_blanketed_and_noise_is_irrelevant():
    X, y = and_with_copy_and_noise()
    data = dataset(["a", "a2", "b", "n"], X, y)
    red = redundancy_analysis(data, ["a", "a2", "b", "n"])
    su = {f: ref_su(X[:, j], y) for j, f in enumerate(["a", "a2", "b", "n"])}
    assert dict(zip(red.features, red.c_correlation)) == pytest.approx(su)
    assert su["n"] == pytest.approx(0.0, abs=1e-12)
    # a, a2, b tie on C-correlation; the stable sort keeps subset order, so a blankets a2
    # (SU(a, a2) = 1 > SU(a2, y)), and b has no blanket since SU(a, b) = 0.
    blankets = dict(zip(red.features, red.blanket))
    assert blankets == {"a": "", "a2": "a", "b": "", "n": ""}
    assert set(red.predominant) == {"a", "b"}
    assert red.candidates == ("n", "a2")          # weakest C-correlation first
    bwd = backward_select(data, ["a", "a2", "b", "n"])
    assert bwd.subset == ("a", "b")
    assert bwd.removed == ("n", "a2")
    assert DecisionTree.fit(data, bwd.subset).accuracy(data.X, data.y) == 1.0
    removes = [s for s in bwd.steps if s.action == "remove"]
    assert [s.feature for s in removes] == ["n", "a2"]
    assert removes[1].criterion == "markov_blanket" and removes[1].score == pytest.approx(1.0)


def test_blanket_needs_strictly_larger_f_correlation():
    # y = a exactly: SU(a, y) = SU(a2, y) = 1 and SU(a, a2) = 1 is not > 1: no blanket
    a = np.array([0, 1] * 4)
    data = dataset(["a", "a2"], np.column_stack([a, a]), a)
    red = redundancy_analysis(data, ["a", "a2"])
    assert red.blanket == ("", "")
    assert backward_select(data, ["a", "a2"]).subset == ("a", "a2")


def test_removal_only_when_training_accuracy_stays_full():
    # XOR pair: both have SU(., y) = 0 (irrelevant candidates), but neither can go.
    rows = np.array(list(itertools.product((0, 1), repeat=3)) * 2)
    a, b, n = rows.T
    y = a ^ b
    data = dataset(["a", "b", "n"], rows, y)
    bwd = backward_select(data, ["a", "b", "n"])
    assert bwd.subset == ("a", "b")
    kept = {s.feature: s for s in bwd.steps if s.action == "keep"}
    assert kept["a"].criterion == "train_accuracy" and kept["a"].score < 1.0
    # with training accuracy below 100% nothing is removed
    data2 = dataset(["a", "n"], np.column_stack([a, n]), y)
    assert backward_select(data2, ["a", "n"]).subset == ("a", "n")


def test_blanket_relation_against_reference_on_random_data():
    rng = np.random.default_rng(5)
    X = rng.integers(0, 3, (150, 6))
    X[:, 4] = (X[:, 0] + (rng.random(150) < 0.1)) % 3      # a noisy copy of column 0
    y = ((X[:, 0] == 0) ^ (rng.random(150) < 0.1)).astype(int)
    names = [f"x{j}" for j in range(6)]
    data = dataset(names, X, y)
    red = redundancy_analysis(data, names)
    su_y = {f: ref_su(X[:, j], y) for j, f in enumerate(names)}
    order = sorted(names, key=lambda f: -su_y[f])
    assert list(red.features) == order
    # Reference FCBF walk with the paper's definition.
    blanket = {f: "" for f in names}
    for i, p in enumerate(order):
        if blanket[p] or su_y[p] <= 0:
            continue
        for q in order[i + 1:]:
            if not blanket[q] and su_y[q] > 0:
                su_pq = ref_su(X[:, names.index(p)], X[:, names.index(q)])
                if su_y[p] >= su_y[q] and su_pq > su_y[q]:
                    blanket[q] = p
    assert dict(zip(red.features, red.blanket)) == blanket
    assert blanket["x4"] == "x0" and "x0" in red.predominant   # the noisy copy is redundant
