"""
The fast paths of ``exact`` (issue 15) give the answers of the code they replaced.

The old code is kept in exact_reference.py: the per-pair search of a tight node's group
options and the float join, the cell-by-cell encoding and the re-stacked ``X``. Here the
new code is run beside it on random and matching-task data at a few hundred features,
enumeration caps included (a capped list depends on the order of the search, so equal
capped lists mean the search visits the subsets in the same order).
"""
import numpy as np
import pytest

from exact_reference import encode_reference, ReferenceFocusSolver, ReferenceLearner
from pbd_learner import focus
from pbd_learner.dataset import CodeBooks, Dataset
from pbd_learner.focus import _distinct_rows, _FocusSearch, _hitting_pairs, DifferenceSetPool, \
    FocusSolver
from pbd_learner.min_features import IncrementalMinFeatures
from pbd_learner.refinement import IncrementalLearner
from pbd_sim import matching_task as mt
from wide_demonstrations import noisy_demonstrations


def pair_search(pool, idx, allowed, cap):
    """Return the options of a group of bound 2 as they were found: by a search of their own."""
    sub = _FocusSearch(pool, None, cap)
    sub.node([], idx, allowed, 2)
    if len(sub.found) >= cap:
        return None
    return sorted(sub.found)


def test_hitting_pairs_are_the_pairs_the_search_finds():
    rng = np.random.default_rng(21)
    compared = capped = 0
    for _ in range(300):
        d = int(rng.integers(4, 300))
        m = int(rng.integers(1, 160))                      # up to 3 words of sets
        sets = rng.random((m, d)) < rng.uniform(0.2, 0.9)
        pool = DifferenceSetPool(d)
        pool.add(sets, dedupe=False)
        allowed = pool.pack(rng.random(d) < rng.uniform(0.5, 1.0))[0]
        rows = pool.rows & allowed
        if not rows.any(axis=1).all() or np.bitwise_and.reduce(rows, axis=0).any():
            continue                  # the split asks only groups with bound 2
        cap = int(rng.choice([3, 40, 50000]))
        ref = pair_search(pool, np.arange(m), allowed, cap)
        got = _hitting_pairs(pool.rows, allowed, d, cap)
        if ref is None:
            assert got is None
            capped += 1
        else:
            assert got is not None and [tuple(p) for p in got.tolist()] == ref
            compared += 1
    assert compared > 100 and capped > 20


def test_distinct_rows_are_numpys_unique_rows():
    """The pool's deduplication keeps np.unique's order, on which the search's order rests."""
    rng = np.random.default_rng(8)
    for _ in range(200):
        m, width = int(rng.integers(0, 300)), int(rng.integers(0, 40))
        rows = rng.integers(0, int(rng.choice([2, 256])), (m, width), dtype=np.uint8)
        rows = np.concatenate([rows, rows[: m // 2]])
        assert np.array_equal(_distinct_rows(rows), np.unique(rows, axis=0))


@pytest.mark.parametrize("n_features,max_alternatives", [(300, 100), (300, 1), (120, 1000)])
def test_exact_learns_as_before_on_the_matching_task(monkeypatch, n_features, max_alternatives):
    """Every update of the learner equals the old learner's, subsets to steps."""
    paths = []
    real = focus._hitting_pairs

    def counting(*args):
        out = real(*args)
        paths.append(out is not None)
        return out

    monkeypatch.setattr(focus, "_hitting_pairs", counting)
    capped = 0
    for seed, rule in ((0, mt.PAPER_TASK), (1, mt.TASKS["task2"]), (2, mt.PAPER_TASK)):
        new = IncrementalLearner("exact", max_alternatives=max_alternatives)
        old = ReferenceLearner(max_alternatives=max_alternatives)
        demos = noisy_demonstrations(n_features, 12, seed, rule)
        for names, rows, labels, blocks, places in demos:
            a = new.add_demonstration(names, rows, labels, blocks=blocks, places=places)
            b = old.add_demonstration(names, rows, labels, blocks=blocks, places=places)
            assert a.to_dict() == b.to_dict()
            assert a.scores == b.scores
            capped += len(a.alternatives) + 1 == max_alternatives > 1
        assert np.array_equal(new.data.X, old.data.X)
    assert any(paths)                        # options were joined, not only refused
    if max_alternatives == 100:
        assert capped                         # capped lists: the same search order


def test_the_search_answers_as_before_on_random_grouped_data():
    """Random rows over a few hundred features in random groups, added in chunks."""
    rng = np.random.default_rng(5)
    compared = 0
    for _ in range(8):
        d = int(rng.integers(150, 400))
        X = rng.integers(0, int(rng.integers(2, 4)), (60, d))
        cols = rng.choice(d, 3, replace=False)
        y = ((X[:, cols[0]] == X[:, cols[1]]) | (X[:, cols[2]] == 0)).astype(int)
        groups = rng.integers(0, int(rng.integers(1, 4)), d)
        cap = int(rng.choice([5, 100]))
        new = IncrementalMinFeatures(FocusSolver(groups), cap)
        old = IncrementalMinFeatures(ReferenceFocusSolver(groups), cap)
        for n in (8, 16, 30, 60):
            assert new.update(X[:n], y[:n]) == old.update(X[:n], y[:n])
            compared += 1
    assert compared == 32


class Alias:
    """A value equal to whatever its key equals: a custom ``__eq__`` that is an equivalence."""

    def __init__(self, key):
        self.key = key

    def __hash__(self):
        return hash(self.key)

    def __eq__(self, other):
        return (other.key if isinstance(other, Alias) else other) == self.key


def test_code_books_encode_as_the_cell_by_cell_loop():
    """
    Encode mixed values as the loop did.

    1 == 1.0 == True, None, tuples, NaN objects, a custom equality; new values in later
    rows, lookups without growing, and a table too small for the ids.
    """
    rng = np.random.default_rng(3)
    nan = float("nan")
    pool = [0, 1, 1.0, True, 2, "2", "a", None, (1, 2), nan, float("nan"), Alias(1), Alias("a"),
            np.int64(5), "é"]
    for table_cells in (CodeBooks.TABLE_CELLS, 8):
        for _ in range(30):
            d = int(rng.integers(1, 12))
            books = CodeBooks(d)
            books.TABLE_CELLS = table_cells
            ref = [{} for _ in range(d)]
            for _ in range(6):
                rows = [[pool[int(k)] for k in rng.integers(0, len(pool), d)]
                        for _ in range(int(rng.integers(1, 6)))]
                grow = bool(rng.random() < 0.6)
                assert np.array_equal(books.encode(rows, grow), encode_reference(ref, rows, grow))
            for mine, theirs in zip(books.books, ref):
                assert list(mine.items()) == list(theirs.items())


def test_append_keeps_every_earlier_view_of_x():
    """X grows in a buffer: earlier views keep their rows, a rollback copies."""
    data = Dataset.empty(["a", "b"])
    seen = []
    for i in range(40):
        data.append(["a", "b"], [[i, i % 3], [-i, "x"]], [1, 0])
        seen.append((data.X, data.X.copy()))
    mark = data.mark()
    data.append(["a", "b"], [["new", "y"]], [0])
    data.rollback(mark)
    data.append(["a", "b"], [["other", "z"]], [1])
    for view, copy in seen:
        assert np.array_equal(view, copy)
    assert data.X.shape == (81, 2) and np.array_equal(data.X[:80], seen[-1][1])
    assert data.decode(0, int(data.X[80, 0])) == "other"


def test_testing_accuracy_reads_values_new_to_a_column_as_unseen():
    """The new demonstration is encoded once; its new values still count as never seen."""
    names = ["object.color", "place.color", "object.size"]
    first = ([["red", "red", "s"], ["red", "blue", "s"], ["blue", "blue", "l"],
              ["blue", "red", "l"]], [1, 0, 1, 0])
    # "green" is new everywhere, "blue" new to object.size, "s" seen
    second = ([["green", "green", "blue"], ["green", "red", "s"], ["red", "green", "s"]],
              [1, 0, 0])
    new, old = IncrementalLearner("exact"), ReferenceLearner()
    for learner in (new, old):
        learner.add_demonstration(names, *first)
    expected = new.model.accuracy(new.data.encode(second[0]), np.asarray(second[1]))
    a, b = new.add_demonstration(names, *second), old.add_demonstration(names, *second)
    assert a.test_accuracy == b.test_accuracy == expected
    assert a.to_dict() == b.to_dict()
    # what the loop relies on: codes at or above the counts taken before are new values
    data = Dataset.empty(names)
    data.append(names, *first)
    seen, before = data.code_counts(), data.encode(second[0])
    codes = data.append(names, *second)
    assert (before == -1).sum() == 5
    assert np.array_equal(np.where(codes < seen, codes, -1), before)
