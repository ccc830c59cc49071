"""ID3: hand-built trees, XOR, unseen values, message round trip, and a peer check."""
from collections import Counter, defaultdict
import itertools
import math

import numpy as np
import pytest
from sklearn.tree import DecisionTreeClassifier

from pbd_learner.dataset import Dataset
from pbd_learner.id3 import DecisionTree, training_accuracy

MSG_FIELDS = {"feature", "branch_values", "children", "label", "positive_fraction", "samples"}


def dataset(names, rows, labels):
    data = Dataset.empty(names)
    data.append(names, rows, labels)
    return data


def truth_table(fn, n_features, repeat=1):
    rows = [list(r) for r in itertools.product(("0", "1"), repeat=n_features)] * repeat
    return rows, [int(fn(*[int(v) for v in r])) for r in rows]


def test_and_rule_with_a_noise_feature():
    rows, y = truth_table(lambda a, b, c: a and b, 3)
    data = dataset(["a", "b", "c"], rows, y)
    tree = DecisionTree.fit(data, ["a", "b"])
    assert tree.accuracy(data.X, data.y) == 1.0
    assert tree.nodes[0].feature in ("a", "b")
    assert "c" not in [n.feature for n in tree.nodes]
    # a tree on {a} alone: group majorities a=0 -> 0 (4/4), a=1 -> tie 2/2 -> 0
    tree_a = DecisionTree.fit(data, ["a"])
    assert tree_a.predict(data.X).tolist() == [0] * 8
    assert tree_a.accuracy(data.X, data.y) == pytest.approx(6 / 8)


def test_xor_needs_a_zero_gain_split():
    rows, y = truth_table(lambda a, b: a ^ b, 2, repeat=3)
    data = dataset(["a", "b"], rows, y)
    tree = DecisionTree.fit(data, ["a", "b"])
    assert tree.accuracy(data.X, data.y) == 1.0
    assert tree.depth == 2


def test_root_is_the_highest_gain_feature_like_sklearn_entropy_tree():
    # On binary features ID3's multiway split is a binary split, so the root must be the
    # same as scikit-learn's entropy-criterion tree (data chosen without gain ties).
    for seed in range(5):
        rng = np.random.default_rng(seed)
        X = rng.integers(0, 2, (120, 6))
        y = ((X[:, 1] & X[:, 3]) | (rng.random(120) < 0.15)).astype(int)
        data = dataset([f"x{j}" for j in range(6)], X.tolist(), y.tolist())
        tree = DecisionTree.fit(data, data.feature_names)
        peer = DecisionTreeClassifier(criterion="entropy", random_state=0).fit(X, y)
        assert tree.nodes[0].column == peer.tree_.feature[0]
        assert tree.accuracy(data.X, data.y) == pytest.approx(peer.score(X, y))


def test_training_accuracy_is_the_best_group_majority():
    rng = np.random.default_rng(7)
    X = rng.integers(0, 3, (90, 5))
    y = ((X[:, 0] + X[:, 2] + rng.integers(0, 2, 90)) % 2).tolist()
    data = dataset(list("abcde"), X.tolist(), y)
    for r in range(0, 6):
        for subset in itertools.combinations("abcde", r):
            groups = defaultdict(Counter)
            cols = data.index(subset)
            for row, label in zip(X, y):
                groups[tuple(row[cols])][label] += 1
            best = sum(max(c.values()) for c in groups.values()) / len(y)
            assert training_accuracy(data, subset) == pytest.approx(best)
            assert DecisionTree.fit(data, subset).accuracy(data.X, data.y) == pytest.approx(best)


def test_unseen_value_falls_back_to_node_majority():
    names = ["color", "shape"]
    rows = [["red", "cube"], ["red", "ball"], ["red", "cube"], ["green", "cube"]]
    y = [1, 1, 1, 0]
    data = dataset(names, rows, y)
    tree = DecisionTree.fit(data, names)
    assert tree.nodes[0].feature == "color"
    assert tree.nodes[0].label == 1 and tree.nodes[0].positive_fraction == 0.75
    codes = data.encode([["blue", "cube"], ["red", "cube"], ["green", "cube"]])
    assert codes[0, 0] == -1
    assert tree.predict(codes).tolist() == [1, 1, 0]
    assert tree.predict_proba(codes).tolist() == [0.75, 1.0, 0.0]
    assert tree.predict_values([["blue", "cube"]]).tolist() == [1]
    # a tie at the node falls back to 0
    data2 = dataset(names, [["red", "cube"], ["green", "cube"]], [1, 0])
    tie = DecisionTree.fit(data2, ["color"])
    assert tie.predict(data2.encode([["blue", "cube"]])).tolist() == [0]


def test_message_round_trip():
    rng = np.random.default_rng(11)
    X = rng.integers(0, 3, (80, 4))
    y = ((X[:, 0] == X[:, 1]) | (X[:, 3] == 2)).astype(int)
    rows = [[f"v{v}" for v in r] for r in X]
    names = ["p", "q", "r", "s"]
    data = dataset(names, rows, y.tolist())
    tree = DecisionTree.fit(data, ["p", "q", "s"])
    nodes = tree.to_nodes()
    assert all(set(n) == MSG_FIELDS for n in nodes)
    assert nodes[0]["samples"] == 80
    for k, n in enumerate(nodes):
        assert all(isinstance(v, str) for v in n["branch_values"])
        assert all(c > k for c in n["children"])           # pre-order: children after parent
        assert (n["feature"] == "") == (n["children"] == [])
    test_rows = [[f"v{v}" for v in r] for r in rng.integers(0, 4, (50, 4))]  # v3 is unseen
    expected = tree.predict(data.encode(test_rows))
    rebuilt = DecisionTree.from_nodes(nodes, names)
    assert rebuilt.predict_values(test_rows).tolist() == expected.tolist()
    bound = DecisionTree.from_nodes(nodes, names, data=data)
    assert bound.predict(data.encode(test_rows)).tolist() == expected.tolist()
    assert bound.to_nodes() == nodes
    text = tree.to_text()
    assert "p = v0" in text or "q = v0" in text or "s = v0" in text


def test_from_nodes_rejects_bad_messages():
    with pytest.raises(ValueError, match="unknown feature"):
        DecisionTree.from_nodes([{"feature": "zz", "branch_values": ["a"], "children": [1],
                                  "label": 0, "positive_fraction": 0.0, "samples": 1},
                                 {"feature": "", "branch_values": [], "children": [],
                                  "label": 0, "positive_fraction": 0.0, "samples": 1}], ["a"])
    with pytest.raises(ValueError, match="out of range"):
        DecisionTree.from_nodes([{"feature": "a", "branch_values": ["x"], "children": [0],
                                  "label": 0, "positive_fraction": 0.0, "samples": 1}], ["a"])


def test_empty_subset_is_a_majority_leaf():
    data = dataset(["a"], [["0"], ["1"], ["1"]], [1, 1, 0])
    tree = DecisionTree.fit(data, [])
    assert len(tree.nodes) == 1 and tree.nodes[0].label == 1
    assert tree.accuracy(data.X, data.y) == pytest.approx(2 / 3)
    assert math.isclose(tree.nodes[0].positive_fraction, 2 / 3)
