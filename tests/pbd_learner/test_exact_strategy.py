"""The exact strategy on the matching task: alternatives listed exactly."""
import itertools
import math

import numpy as np
import pytest

from pbd_learner.refinement import IncrementalLearner
from pbd_learner.strategies import available_strategies, ExactStrategy, RobustStrategy
from pbd_sim import matching_task as mt


def consistent_subsets_of_size(X, y, k):
    """List, for reference, every k-subset whose positive and negative projections are disjoint."""
    pos, neg = X[y == 1], X[y == 0]
    out = []
    for S in itertools.combinations(range(X.shape[1]), k):
        cols = list(S)
        if not ({tuple(r) for r in pos[:, cols]} & {tuple(r) for r in neg[:, cols]}):
            out.append(S)
    return out


def test_strategies_are_registered():
    assert {"paper", "exact", "jmi"} <= set(available_strategies())


def test_alternatives_are_exactly_the_other_minimum_subsets():
    rule = mt.TASKS["task1"]
    rng = np.random.default_rng(3)
    learner = IncrementalLearner("exact", max_alternatives=100_000)   # no cap in play
    for _ in range(2):
        rec = mt.demonstration_record(mt.sample_scene(rule, rng), rule)
        update = learner.add_demonstration(rec["features"], rec["instances"], rec["labels"])
        X, y = learner.data.X, learner.data.y
        k = len(update.subset)
        # nothing smaller is consistent ...
        assert not consistent_subsets_of_size(X, y, k - 1)
        # ... and subset + alternatives are all the consistent subsets of size k
        ref = {tuple(mt.FEATURE_NAMES[j] for j in S) for S in consistent_subsets_of_size(X, y, k)}
        got = {update.subset, *update.alternatives}
        assert len(got) == 1 + len(update.alternatives)
        assert got == ref
        assert update.train_accuracy == 1.0


def test_exact_learns_the_true_set_of_every_task():
    for name, rule in mt.TASKS.items():
        rng = np.random.default_rng(11)
        learner = IncrementalLearner("exact")
        for _ in range(6):
            rec = mt.demonstration_record(mt.sample_scene(rule, rng), rule)
            update = learner.add_demonstration(rec["features"], rec["instances"],
                                               rec["labels"])
        assert set(update.subset) == set(rule.relevant_features), name
        assert update.alternatives == ()


def test_feature_groups_follow_the_entity_prefix():
    from pbd_learner.strategies.exact import feature_groups
    assert feature_groups(["object.size", "place.size", "object.f1", "count"]) == \
        ["object", "place", "object", ""]


def test_many_noise_features_same_answers_as_the_milp():
    """
    120 features (extra per-block and per-place noise): grouped search and MILP agree.

    The grouped search and the independent MILP formulation list the same minimum
    subsets after every demonstration.
    """
    rule = mt.TASKS["task2"]
    rng = np.random.default_rng(12)
    extra = 45                                   # per side: 30 + 2 * 45 = 120 features
    names = (list(mt.FEATURE_NAMES) + [f"object.x{i}" for i in range(extra)]
             + [f"place.x{i}" for i in range(extra)])
    focus = IncrementalLearner("exact", max_alternatives=400)
    milp = IncrementalLearner("exact", method="milp", max_alternatives=400)
    compared = 0
    for _ in range(4):
        scene = mt.sample_scene(rule, rng)
        rec = mt.demonstration_record(scene, rule)
        block_noise = rng.integers(0, 2, (len(scene.blocks), extra)).astype(str)
        place_noise = rng.integers(0, 2, (len(scene.places), extra)).astype(str)
        n_places = len(scene.places)
        rows = [list(r) + block_noise[i // n_places].tolist() + place_noise[i % n_places].tolist()
                for i, r in enumerate(rec["instances"])]
        a = focus.add_demonstration(names, rows, rec["labels"])
        b = milp.add_demonstration(names, rows, rec["labels"])
        if len(a.alternatives) < 399:              # complete lists: compare them whole
            assert {a.subset, *a.alternatives} == {b.subset, *b.alternatives}
            compared += 1
    assert compared >= 2
    assert set(a.subset) == set(rule.relevant_features) and a.alternatives == ()


@pytest.mark.parametrize("strategy, reason", [
    (lambda: ExactStrategy(excluded=["c"]), "no consistent subset: "),
    (lambda: RobustStrategy(max_suspects=0, excluded=["c"]), "no explanation: "),
])
def test_contradictory_demonstrations_keep_every_allowed_feature_and_say_why(strategy, reason):
    # The same two instances, labelled one way and then the other: nothing explains both
    # (robust may suspect no placement here), so every feature not excluded is kept.
    learner = IncrementalLearner(strategy())
    rows = [["1", "x", "p"], ["0", "y", "q"]]
    learner.add_demonstration(["a", "b", "c"], rows, [1, 0], demonstration_id="d1")
    update = learner.add_demonstration(["a", "b", "c"], rows, [0, 1], demonstration_id="d2")
    assert update.subset == ("a", "b") and all(math.isnan(s) for s in update.scores)
    assert update.train_accuracy == 0.5
    assert update.steps[-1].reason.startswith(reason), update.steps[-1]
