"""Query selection for active teaching, on hand-built cases with known answers."""
import numpy as np
import pytest
from scipy.stats import entropy

from pbd_learner.active import (apply_feature_answer, choose_feature_question,
                                choose_query, expected_survivors, partition_entropy,
                                predicted_assignment)
from pbd_learner.dataset import Dataset
from pbd_learner.id3 import DecisionTree
from pbd_learner.strategies import make_strategy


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


def test_survival_criterion_prefers_the_query_that_eliminates_most():
    from pbd_learner.active import choose_query_by_survival
    # three candidates (also the three possible truths). Query 0: whatever the truth,
    # only it survives. Query 1: nobody is ever eliminated. Query 2: one candidate
    # (abstaining) always survives besides the truth.
    eye = np.eye(3, dtype=bool)
    q0 = eye
    q1 = np.ones((3, 3), dtype=bool)
    q2 = eye.copy()
    q2[:, 2] = True
    choice = choose_query_by_survival(np.stack([q1, q2, q0]))
    assert choice.index == 2 and choice.expected_survivors == 1.0
    # mean survivors: q1 = 3, q2 = (2 + 2 + 1) / 3
    assert choose_query_by_survival(np.stack([q1, q2])).index == 1
    assert np.isclose(choose_query_by_survival(np.stack([q2])).expected_survivors, 5 / 3)
    # equal scores: the first
    assert choose_query_by_survival(np.stack([q0, q0])).index == 0
    with pytest.raises(ValueError):
        choose_query_by_survival(np.ones((2, 3, 4), dtype=bool))


def test_scene_proposal_on_the_matching_task_returns_a_pool_index():
    from pbd_sim import matching_task as mt
    from pbd_sim.active_teaching import forced_labels, propose_scene
    rule = mt.PAPER_TASK
    rng = np.random.default_rng(4)
    data = Dataset.empty(mt.FEATURE_NAMES)
    rec = mt.demonstration_record(mt.sample_scene(rule, rng), rule)
    data.append(rec["features"], rec["instances"], rec["labels"])
    ref = make_strategy("exact").refine(data, None, None)
    assert ref.alternatives   # ambiguous after one demonstration
    # forced labels reproduce the demonstrated labels on the demonstrated rows
    assert (forced_labels(data, ref.subset, data.X) == data.y).all()
    pool = [mt.sample_scene(rule, rng) for _ in range(6)]
    cands = [ref.subset, *ref.alternatives]
    idx, score = propose_scene(data, cands, pool)

    def mean_survivors(scene):
        """
        Count, for reference, the candidates still consistent after each prediction.

        Append the scene labelled as each candidate's tree predicts, and count the
        candidates still consistent (literal pairwise definition).
        """
        rows = [r[2] for r in mt.instances(scene, {b.id: scene.places[0].id
                                                   for b in scene.blocks})]
        codes = data.encode(rows)
        total = 0
        for h in cands:
            proba = DecisionTree.fit(data, h).predict_proba(codes).reshape(-1, 4)
            labels = np.zeros_like(proba, dtype=int)
            labels[np.arange(len(proba)), proba.argmax(axis=1)] = 1
            X = np.vstack([data.X, codes])
            y = np.concatenate([data.y, labels.reshape(-1)])
            for g in cands:
                cols = data.index(g)
                P = {tuple(r) for r in X[y == 1][:, cols]}
                N = {tuple(r) for r in X[y == 0][:, cols]}
                total += not (P & N)
        return total / len(cands)

    ref_scores = [mean_survivors(s) for s in pool]
    assert np.isclose(score, ref_scores[idx])
    assert idx == int(np.argmin(ref_scores))
