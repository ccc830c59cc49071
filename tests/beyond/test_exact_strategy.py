"""The exact strategy on the matching task: alternatives listed exactly."""
import itertools

import numpy as np

from pbd_learner.refinement import IncrementalLearner
from pbd_learner.strategy import available_strategies
from pbd_sim import matching_task as mt


def consistent_subsets_of_size(X, y, k):
    """Reference: every k-subset whose positive and negative projections are disjoint."""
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
