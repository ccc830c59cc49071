"""The incremental loop of Fig. 2 and the strategy interface."""
import itertools

import numpy as np
import pytest

from pbd_learner.dataset import DatasetError
from pbd_learner.id3 import DecisionTree
from pbd_learner.refinement import IncrementalLearner, Update
from pbd_learner.strategies import available_strategies, Refinement, STRATEGIES, Strategy

NAMES = ["a", "b", "n1", "n2"]


def equal_rule_demos(rng, count, size=8):
    """Demonstrations of 'a equals b' with two noise features; values are strings."""
    out = []
    for _ in range(count):
        X = rng.integers(0, 2, (size, 4))
        y = (X[:, 0] == X[:, 1]).astype(int)
        out.append((NAMES, [[str(v) for v in r] for r in X], y.tolist()))
    return out


def full_design_demo():
    rows = [list(r) for r in itertools.product("01", repeat=4)]
    return NAMES, rows, [int(r[0] == r[1]) for r in rows]


def test_first_demo_then_sbs_when_the_model_already_works():
    learner = IncrementalLearner("paper")
    u1 = learner.add_demonstration(*full_design_demo())
    assert u1.demonstration == 1 and u1.test_accuracy is None and not u1.converged
    assert u1.train_accuracy == 1.0
    assert set(u1.subset) == {"a", "b"}
    assert u1.steps[0].phase == "sfs"
    u2 = learner.add_demonstration(*full_design_demo())
    assert u2.test_accuracy == 1.0 and u2.train_accuracy == 1.0 and u2.converged
    assert u2.steps[0].phase == "sbs"              # passed the test: backward selection
    assert not any(s.action == "add" for s in u2.steps)


def test_failed_test_triggers_forward_selection():
    names = ["a", "b"]
    learner = IncrementalLearner()
    # demo 1: only a varies with the label (b constant): the model learns "a"
    u1 = learner.add_demonstration(names, [["0", "0"], ["1", "0"]], [1, 0])
    assert u1.subset == ("a",)
    # demo 2 contradicts "a" alone (label = a xor b): the test fails, SFS adds b
    u2 = learner.add_demonstration(names, [["0", "1"], ["1", "1"]], [0, 1])
    assert u2.test_accuracy == 0.0 and not u2.converged
    assert u2.steps[0].phase == "sfs" and u2.steps[0].criterion == "test_accuracy"
    added = [s for s in u2.steps if s.action == "add"]
    assert [s.feature for s in added] == ["b"] and added[0].criterion == "cmim"
    assert set(u2.subset) == {"a", "b"} and u2.train_accuracy == 1.0
    u3 = learner.add_demonstration(names, [["0", "0"], ["1", "1"]], [1, 1])
    assert u3.converged


def test_converges_on_the_equality_rule_and_to_dict_is_the_json_line():
    rng = np.random.default_rng(0)
    learner = IncrementalLearner()
    updates = [learner.add_demonstration(*d) for d in equal_rule_demos(rng, 12)]
    assert [u.demonstration for u in updates] == list(range(1, 13))
    for u in updates:
        assert u.converged == (u.test_accuracy == 1.0 and u.train_accuracy == 1.0)
        assert len(u.scores) == len(u.subset)
    assert updates[-1].converged and {"a", "b"} <= set(updates[-1].subset)
    d = updates[-1].to_dict()
    assert list(d) == ["demonstration", "subset", "train_accuracy", "test_accuracy",
                       "converged", "steps", "alternatives", "suspects"]
    assert d["suspects"] == []   # paper suspects nothing
    assert set(d["steps"][0]) == {"phase", "action", "feature", "criterion", "score", "reason"}
    assert updates[0].to_dict()["test_accuracy"] is None


def test_replay_is_deterministic():
    demos = equal_rule_demos(np.random.default_rng(4), 8)
    records = [{"features": n, "instances": r, "labels": y} for n, r, y in demos]
    a = IncrementalLearner.replay(demos)
    b = IncrementalLearner.replay(records)
    assert a.last.to_dict() == b.last.to_dict() and a.demonstrations == b.demonstrations == 8
    assert a.model.to_nodes() == b.model.to_nodes()
    one, other = IncrementalLearner(), IncrementalLearner()   # and every update on the way
    for demo, record in zip(demos, records):
        assert one.add_demonstration(*demo).to_dict() == other.add_record(record).to_dict()


def test_rejected_demonstration_changes_nothing():
    learner = IncrementalLearner()
    learner.add_demonstration(*full_design_demo())
    before = (learner.data.X.copy(), learner.data.y.copy(), learner.refinement)
    for bad in ((["a", "b", "n1", "zz"], [["0"] * 4], [1]),       # names changed
                (NAMES, [["0", "1", "0"]], [1]),                  # row too short
                (NAMES, [["0"] * 4], [2])):                       # label not 0/1
        with pytest.raises(DatasetError):
            learner.add_demonstration(*bad)
    assert np.array_equal(learner.data.X, before[0]) and np.array_equal(learner.data.y, before[1])
    assert learner.refinement is before[2] and learner.demonstrations == 1
    assert learner.last.demonstration == 1


def test_unseen_values_count_against_the_test_accuracy_by_majority_fallback():
    names = ["color"]
    learner = IncrementalLearner()
    learner.add_demonstration(names, [["red"], ["green"], ["green"]], [1, 0, 0])
    # 'blue' is new: falls back to the root's majority (0), right for label 0 only
    u = learner.add_demonstration(names, [["blue"], ["blue"]], [0, 1])
    assert u.test_accuracy == 0.5


class _FirstFeature(Strategy):
    """A toy strategy: always the first feature."""

    name = "_test_first_feature"

    def refine(self, data, previous, test_accuracy):
        subset = (data.feature_names[0],)
        model = DecisionTree.fit(data, subset)
        return Refinement(subset, (0.0,), model, model.accuracy(data.X, data.y))


def test_a_new_strategy_plugs_in_as_an_instance_and_the_table_names_the_others():
    assert available_strategies() == sorted(STRATEGIES) and "paper" in STRATEGIES
    assert all(STRATEGIES[name].name == name for name in STRATEGIES)
    learner = IncrementalLearner(_FirstFeature())
    u = learner.add_demonstration(*full_design_demo())
    assert u.subset == ("a",) and isinstance(u, Update)
    assert learner.strategy_name == "_test_first_feature"
    with pytest.raises(ValueError, match="unknown strategy 'no-such-strategy'; choose one of"):
        IncrementalLearner("no-such-strategy")
    with pytest.raises(TypeError):
        IncrementalLearner(_FirstFeature(), extra=1)


def test_paper_strategy_without_sbs_after_sfs_keeps_the_forward_subset():
    rng = np.random.default_rng(1)
    demo = equal_rule_demos(rng, 1, size=6)[0]
    with_sbs = IncrementalLearner("paper").add_demonstration(*demo)
    without = IncrementalLearner("paper", sbs_after_sfs=False).add_demonstration(*demo)
    assert not any(s.phase == "sbs" for s in without.steps)
    assert set(with_sbs.subset) <= set(without.subset)


def test_feature_answers_relearn_with_the_same_demonstration_count():
    # Either a or b alone explains the data: exact reports a, with b as the alternative.
    learner = IncrementalLearner("exact")
    first = learner.add_demonstration(["a", "b", "c"], [["0", "0", "0"], ["1", "1", "0"]], [0, 1])
    assert first.subset == ("a",) and first.alternatives == (("b",),)
    told = learner.tell("a", False)                 # "a does not matter"
    assert told.subset == ("b",) and told.alternatives == ()
    assert told.demonstration == first.demonstration == 1 and told.test_accuracy is None
    with pytest.raises(ValueError, match="unknown feature 'z'"):
        learner.tell("z", True)
    with pytest.raises(ValueError, match="does not take feature answers"):
        IncrementalLearner("paper").tell("a", True)
    with pytest.raises(ValueError, match="no demonstration yet"):
        IncrementalLearner("exact").tell("a", True)


@pytest.mark.parametrize("strategy", ["paper", "exact"])
def test_a_learner_keeps_no_python_objects_per_demonstration(strategy):
    # Its data are in its Dataset's arrays; it keeps the newest update only. Keeping every
    # update and a copy of every demonstration's rows grew it by about 100 objects a
    # demonstration, and every full garbage collection of the learner node with them.
    import gc

    learner = IncrementalLearner(strategy)
    demos = equal_rule_demos(np.random.default_rng(4), 300)

    def objects_after(demos):
        for demo in demos:
            learner.add_demonstration(*demo)
        gc.collect()
        return len(gc.get_objects()), len(learner.data.placements)
    (before, units_before), (after, units) = objects_after(demos[:100]), objects_after(demos[100:])
    assert learner.demonstrations == learner.last.demonstration == 300
    # The dataset's placement units (one small tuple each, like a row of X) are data.
    growth = after - before - (units - units_before)
    assert growth < 100, f"{growth} more objects after 200 more demonstrations"
