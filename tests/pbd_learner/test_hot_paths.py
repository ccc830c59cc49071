"""
The fast backward step and ID3 counting (issue 15) give the results of the code they replaced.

``redundancy_analysis`` counts the SU tables by popcounts or small codes and
``backward_select`` joins precomputed prefix and suffix groupings per trial instead of the
whole trial subset; ``DecisionTree.fit`` indexes its count tables from one precombined
byte per cell (both above a size; the tests lower it to 0). The old code is kept as
``redundancy_analysis_reference``, ``backward_select_reference`` and
``DecisionTree.fit_reference``; here the two are run
side by side on random data (ties, copies, constant columns, tiny and empty data, many
values) and on matching-task data, and must agree exactly: the same order, blankets and
SU floats, subsets, removals, steps (scores included) and trees.
"""
import numpy as np
import pytest

from pbd_learner import backward_selection, id3
from pbd_learner.backward_selection import backward_select, backward_select_reference, \
    redundancy_analysis, redundancy_analysis_reference
from pbd_learner.dataset import Dataset
from pbd_learner.id3 import DecisionTree, group_accuracy, training_accuracy
from pbd_learner.refinement import IncrementalLearner
from pbd_sim import matching_task as mt
from pbd_sim.instructors import DeliberateInstructor, RandomInstructor


def dataset(X, y):
    names = [f"f{j}" for j in range(X.shape[1])]
    data = Dataset.empty(names)
    data.append(names, X.tolist(), y.tolist())
    return data, names


def random_case(rng):
    """Return (data, names): small random data with copies, constants and label noise."""
    n = int(rng.choice([1, 2, 3, 5, 12, 40, 200]))
    d = int(rng.integers(1, 16))
    values = int(rng.choice([1, 2, 3, 4, 7]))
    X = rng.integers(0, values, (n, d))
    for j in range(1, d):
        roll = rng.random()
        if roll < 0.2:
            X[:, j] = X[:, int(rng.integers(0, j))]             # a copy: SU ties
        elif roll < 0.3:
            X[:, j] = 0                                          # a constant column
    if rng.random() < 0.5:      # a label the columns explain (accuracy 1), else noise
        y = (X[:, 0] + X[:, min(1, d - 1)]) % 2
    else:
        y = rng.integers(0, 2, n)
    if rng.random() < 0.2:
        y[:] = y[0]
    return dataset(X, y.astype(np.int64))


def test_backward_step_equals_reference_on_random_data():
    rng = np.random.default_rng(15)
    removals = trials = 0
    for _ in range(600):
        data, names = random_case(rng)
        subset = list(rng.permutation(names))[:int(rng.integers(1, len(names) + 1))]
        got, ref = backward_select(data, subset), backward_select_reference(data, subset)
        assert got == ref
        removals += len(ref.removed)
        trials += sum(s.criterion == "train_accuracy" for s in ref.steps)
    assert removals > 300 and trials > 100     # both outcomes of a trial were exercised


def same_analysis(got, ref):
    """Return whether two Redundancy results are equal, float for float (nan = nan)."""
    return (got.features == ref.features and got.c_correlation == ref.c_correlation
            and got.blanket == ref.blanket
            and np.array_equal(got.f_correlation, ref.f_correlation, equal_nan=True))


@pytest.fixture(autouse=True)
def fast_paths_even_on_tiny_data(monkeypatch):
    """Lower the sizes below which the fast code hands over to the reference to 0."""
    monkeypatch.setattr(backward_selection, "_SMALL_CELLS", 0)
    monkeypatch.setattr(id3, "_SMALL_CELLS", 0)


def test_redundancy_analysis_equals_reference_on_random_data():
    rng = np.random.default_rng(17)
    blankets = 0
    for _ in range(600):
        data, names = random_case(rng)
        subset = list(rng.permutation(names))[:int(rng.integers(1, len(names) + 1))]
        got, ref = redundancy_analysis(data, subset), redundancy_analysis_reference(data, subset)
        assert same_analysis(got, ref)
        blankets += sum(1 for b in ref.blanket if b)
    assert blankets > 300


def test_redundancy_analysis_equals_reference_wide_and_many_valued():
    """Binary (popcounts), 3- and 4-valued (table widths of 8 and more), codes past 127."""
    rng = np.random.default_rng(18)
    for values in (2, 3, 4, 200):
        X = rng.integers(0, values, (600, 80))
        X[:, 40:50] = X[:, :10]
        X[:, 50:55] = 0
        y = ((X[:, 0] + X[:, 1]) % 2).astype(np.int64)
        data, names = dataset(X, y)
        for subset in (names, names[5:60]):
            ref = redundancy_analysis_reference(data, subset)
            assert same_analysis(redundancy_analysis(data, subset), ref)
        assert any(ref.blanket)
    empty = Dataset.empty(["a", "b"])
    assert same_analysis(redundancy_analysis(empty, ["a", "b"]),
                         redundancy_analysis_reference(empty, ["a", "b"]))
    assert backward_select(empty, ["a", "b"]) == backward_select_reference(empty, ["a", "b"])


def test_backward_step_equals_reference_with_repeated_names():
    X = np.array([[0, 0, 1], [1, 1, 0], [1, 0, 1], [0, 1, 1]])
    data, names = dataset(X, X[:, 0].copy())
    subset = ["f0", "f1", "f1", "f2"]
    assert backward_select(data, subset) == backward_select_reference(data, subset)


def test_backward_step_equals_reference_at_a_thousand_instances():
    """Wide enough for the suffix groupings to separate every instance (the shortcut)."""
    rng = np.random.default_rng(4)
    for values in (2, 4):
        X = rng.integers(0, values, (1000, 60))
        X[:, 30:40] = X[:, :10]
        y = ((X[:, 0] + X[:, 1] + X[:, 2]) % values == 0).astype(np.int64)
        data, names = dataset(X, y)
        for subset in (names, names[:12], names[25:45]):
            got, ref = backward_select(data, subset), backward_select_reference(data, subset)
            assert got == ref
        assert len(ref.removed) > 0


def test_group_accuracy_is_training_accuracy():
    rng = np.random.default_rng(2)
    for _ in range(50):
        data, names = random_case(rng)
        cols = data.index(names[:3])
        _, group = np.unique(data.X[:, cols], axis=0, return_inverse=True)
        assert group_accuracy(group.reshape(-1), data.y) == training_accuracy(data, names[:3])


def test_id3_equals_reference_on_random_data():
    rng = np.random.default_rng(16)
    for _ in range(300):
        data, names = random_case(rng)
        subset = list(rng.permutation(names))[:int(rng.integers(1, len(names) + 1))]
        got, ref = DecisionTree.fit(data, subset), DecisionTree.fit_reference(data, subset)
        assert got.to_nodes() == ref.to_nodes() and got.subset == ref.subset
        assert [n.column for n in got.nodes] == [n.column for n in ref.nodes]
        assert [n.codes for n in got.nodes] == [n.codes for n in ref.nodes]


def test_id3_equals_reference_with_many_values_and_no_instances():
    rng = np.random.default_rng(3)
    for values in (129, 300):          # codes in two bytes, then in int64
        X = rng.integers(0, values, (400, 5))
        y = (X[:, 0] % 3 == 0).astype(np.int64)
        data, names = dataset(X, y)
        assert DecisionTree.fit(data, names).to_nodes() == \
            DecisionTree.fit_reference(data, names).to_nodes()
    empty = Dataset.empty(["a", "b"])
    assert DecisionTree.fit(empty, ["a"]).to_nodes() == \
        DecisionTree.fit_reference(empty, ["a"]).to_nodes()


def test_matching_task_equals_reference():
    """Every update's data of the 30-feature matching task, both instructors."""
    compared = 0
    for seed, instructor in ((0, RandomInstructor), (1, DeliberateInstructor)):
        rng = np.random.default_rng(seed)
        teacher = instructor(mt.PAPER_TASK, rng)
        learner = IncrementalLearner("paper")
        for _ in range(20):
            learner.add_record(mt.demonstration_record(teacher.next_scene(), mt.PAPER_TASK))
            data = learner.data
            names = list(data.feature_names)
            for subset in (names, list(learner.refinement.subset),
                           list(rng.permutation(names))[:10]):
                assert backward_select(data, subset) == backward_select_reference(data, subset)
                assert DecisionTree.fit(data, subset).to_nodes() == \
                    DecisionTree.fit_reference(data, subset).to_nodes()
                compared += 1
    assert compared == 120
