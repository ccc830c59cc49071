"""Query selection for active teaching, on hand-built cases with known answers."""
import numpy as np
import pytest
from scipy.stats import entropy

from pbd_learner.active import (apply_feature_answer, choose_feature_question,
                                choose_query, expected_survivors, partition_entropy,
                                predicted_assignment)
from pbd_learner.dataset import Dataset
from pbd_learner.strategy import make_strategy


def test_partition_measures_match_scipy():
    outcomes = ["a", "b", "a", "c", "a", "b"]
    assert np.isclose(partition_entropy(outcomes), entropy([3, 2, 1], base=2))
    assert np.isclose(expected_survivors(outcomes), (9 + 4 + 1) / 6)


def test_the_most_even_split_wins():
    # four hypotheses; query 0 splits 2/2, query 1 3/1, query 2 into singletons
    outcomes = [["x", "x", "y", "y"], ["x", "x", "x", "y"], [1, 2, 3, 4]]
    choice = choose_query(outcomes)
    assert choice.index == 2 and np.isclose(choice.entropy, 2.0)
    assert choice.n_groups == 4 and choice.expected_survivors == 1.0
    # equal entropy: the earlier query
    assert choose_query([["x", "x", "y", "y"], ["p", "q", "q", "p"]]).index == 0
    # no query separates anything: entropy 0, first query
    assert choose_query([["s"] * 3, ["t"] * 3]).entropy == 0.0


def test_bad_queries_are_rejected():
    with pytest.raises(ValueError):
        choose_query([])
    with pytest.raises(ValueError):
        choose_query([["a", "b"], ["a"]])


def test_feature_question_and_answers():
    subsets = [("a", "b"), ("a", "c"), ("b", "c"), ("a", "d")]
    # a is in 3 of 4 (split 3/1), b and c in 2 of 4 (even), d in 1: b comes first
    assert choose_feature_question(subsets, ["a", "b", "c", "d"]) == "b"
    assert choose_feature_question(subsets, ["a", "b", "c", "d"], asked=["b"]) == "c"
    assert apply_feature_answer(subsets, "b", True) == [("a", "b"), ("b", "c")]
    assert apply_feature_answer(subsets, "b", False) == [("a", "c"), ("a", "d")]
    # one candidate, or a feature every candidate agrees on: nothing to ask
    assert choose_feature_question([("a",)], ["a", "b"]) is None
    assert choose_feature_question([("a", "b"), ("a", "c")], ["a"]) is None


def test_predicted_assignment():
    proba = np.array([[0.1, 0.9, 0.0], [0.5, 0.5, 0.2]])
    assert predicted_assignment(proba) == (1, 0)   # tie -> first place


def test_exact_strategy_uses_feature_answers():
    # x0 and x1 both copy the label: two minimum subsets {x0}, {x1}
    names = ["x0", "x1", "x2"]
    rows = [["0", "0", "1"], ["1", "1", "1"], ["0", "0", "0"], ["1", "1", "0"]]
    labels = [0, 1, 0, 1]
    data = Dataset.empty(names)
    data.append(names, rows, labels)
    strategy = make_strategy("exact")
    ref = strategy.refine(data, None, None)
    assert ref.subset == ("x0",) and ref.alternatives == (("x1",),)
    strategy.tell("x0", False)           # "x0 does not matter"
    ref = strategy.refine(data, None, None)
    assert ref.subset == ("x1",) and ref.alternatives == ()
    strategy.tell("x2", True)            # "x2 matters": kept although not needed
    ref = strategy.refine(data, None, None)
    assert ref.subset == ("x1", "x2") and ref.alternatives == ()
    assert ref.train_accuracy == 1.0
