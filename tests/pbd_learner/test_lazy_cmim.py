"""
The fast CMIM (lazy evaluation, popcount and bincount tables) against the reference.

``cmim_select_reference`` is the plain implementation (one vectorised CMI pass over every
column per addition); the fast ``cmim_select`` must make the same choices, ties included,
with the same scores, on binary and few-valued data, with copies of columns (ties), tiny
or empty samples, constant columns and labels, initial sets and candidate restrictions.
"""
import math

import numpy as np
import pytest
from skfeature.function.information_theoretical_based.CMIM import cmim as skfeature_cmim

from pbd_learner.dataset import Dataset
from pbd_learner.forward_selection import cmim_scores, cmim_select, cmim_select_reference
from pbd_learner.lazy_cmim import LazyCMIM, pack_columns, popcount64


def countings(X):
    """Every way of counting that applies to ``X`` (bit planes need two codes or more)."""
    X = np.asarray(X)
    return ["auto", "dense", "codes"] + (["planes"] if X.size and X.max() >= 1 else [])


def assert_same(X, y, k, **kwargs):
    """Every counting makes the reference's choices, with its scores; the "auto" one."""
    ref = cmim_select_reference(X, y, k, **kwargs)
    for counting in countings(X):
        fast = cmim_select(X, y, k, counting=counting, **kwargs)
        assert fast.indices == ref.indices, counting
        np.testing.assert_allclose(fast.scores, ref.scores, rtol=0, atol=1e-12)
    return cmim_select(X, y, k, **kwargs)


def random_case(seed):
    """Binary or few-valued data, with copied and constant columns now and then."""
    rng = np.random.default_rng(seed)
    n = int(rng.choice([0, 1, 2, 3, 5, 17, 64, 65, 130, 300]))
    d = int(rng.integers(1, 30))
    values = 2 if seed % 2 == 0 else int(rng.integers(2, 6))
    X = rng.integers(0, values, (n, d))
    if d > 2 and seed % 3 == 0:                       # copies: exact ties
        src = rng.integers(0, d, d // 2)
        X[:, rng.integers(0, d, d // 2)] = X[:, src]
    if d > 1 and seed % 5 == 0:                       # constant columns
        X[:, rng.integers(0, d, 2)] = rng.integers(0, values)
    kind = seed % 4
    if kind == 0:
        y = rng.integers(0, int(rng.integers(1, 4)), n)
    elif kind == 1 and n:
        y = (X[:, 0] + X[:, -1] + rng.integers(0, 2, n)) % 2
    elif kind == 2 and n:
        y = (X[:, : min(3, d)].sum(axis=1) > values) * 2 + 1    # labels 1 and 3
    else:
        y = np.zeros(n, dtype=np.int64)               # one class: every score is 0
    return X, y


@pytest.mark.parametrize("block", range(8))
def test_equals_the_reference_on_random_data(block):
    for seed in range(block * 40, block * 40 + 40):
        X, y = random_case(seed)
        rng = np.random.default_rng(10_000 + seed)
        d = X.shape[1]
        assert_same(X, y, int(rng.integers(1, d + 2)))
        initial = [int(j) for j in rng.choice(d, min(d, int(rng.integers(1, 4))),
                                              replace=False)]
        assert_same(X, y, 3, initial=initial)
        allowed = [int(j) for j in rng.choice(d, max(1, d // 2), replace=False)]
        assert_same(X, y, d, initial=initial[:1], candidates=allowed)


@pytest.mark.parametrize("values", [2, 3])
def test_equals_the_reference_on_wide_data_with_many_ties(values):
    rng = np.random.default_rng(values)
    base = rng.integers(0, values, (200, 40))
    X = base[:, rng.integers(0, 40, 400)]             # 400 columns, each about 10 times
    y = ((base[:, 0] + base[:, 1] + rng.integers(0, 2, 200)) > values).astype(int)
    fast = assert_same(X, y, 40)
    # the copies tie exactly, and the first copy in column order wins
    firsts = {tuple(X[:, j]): j for j in reversed(range(X.shape[1]))}
    assert all(firsts[tuple(X[:, j])] == j for j in fast.indices)


def test_equals_the_reference_on_wide_binary_data():
    # more than 64 rows (several words per column) and enough columns for real pruning
    rng = np.random.default_rng(7)
    X = rng.integers(0, 2, (333, 3000)).astype(np.uint8)
    y = ((X[:, 0] + X[:, 1] + X[:, 2] + rng.integers(0, 2, 333)) > 2).astype(int)
    fast = assert_same(X, y, 30)
    assert fast.indices[0] in (0, 1, 2)               # one of the columns y depends on
    # bool and int64 input give the same as uint8
    assert cmim_select(X.astype(bool), y, 30) == fast
    assert cmim_select(X.astype(np.int64), y, 30) == fast


def test_equals_the_reference_on_the_matching_task():
    from pbd_sim import matching_task as mt
    for seed in range(5):
        rng = np.random.default_rng(seed)
        data = Dataset.empty(mt.FEATURE_NAMES)
        for _ in range(int(rng.integers(1, 25))):
            rec = mt.demonstration_record(mt.sample_scene(mt.PAPER_TASK, rng), mt.PAPER_TASK)
            data.append(rec["features"], rec["instances"], rec["labels"])
        assert_same(data.X, data.y, data.n_features)
        assert_same(data.X, data.y, 5, initial=[0, 3])


def hand_worked():
    """
    Y = X0 and X1 over the four combinations twice; X2 is a copy of X0.

    I(X0; Y) = H(Y) - H(Y | X0) = H(1/4) - 1/2 = 0.311278 bits, the same for X1 and X2:
    a three-way tie, X0 first. Given X0, X1 decides Y whenever X0 = 1, so
    I(X1; Y | X0) = 1/2 * 1 bit = 0.5, while the copy X2 adds nothing: I(X2; Y | X0) = 0.
    Last comes X2 with min(I(X2; Y | X0), I(X2; Y | X1)) = min(0, 0.5) = 0.
    """
    x0 = np.array([0, 0, 1, 1, 0, 0, 1, 1])
    x1 = np.array([0, 1, 0, 1, 0, 1, 0, 1])
    return np.column_stack([x0, x1, x0]), x0 & x1


@pytest.mark.parametrize("scale", [1, 2])      # 0/1 (popcounts) and 0/2 (bincount) codes
def test_a_hand_worked_example(scale):
    X, y = hand_worked()
    h_quarter = -(0.25 * math.log2(0.25) + 0.75 * math.log2(0.75))
    sel = cmim_select(X * scale, y, 3)
    assert sel.indices == (0, 1, 2)
    assert sel.scores == pytest.approx((h_quarter - 0.5, 0.5, 0.0), abs=1e-12)
    assert cmim_select_reference(X * scale, y, 3) == sel


def well_separated(X, y, k):
    """Return True when CMIM's top two scores differ clearly at each of the k steps."""
    selected = []
    for _ in range(k):
        s = cmim_scores(X, y, selected)
        top2 = np.sort(s[np.isfinite(s)])[-2:]
        if top2[1] - top2[0] <= 1e-9:
            return False
        selected.append(int(np.argmax(s)))
    return True


@pytest.mark.parametrize("values", [2, 4])
def test_agrees_with_scikit_feature(values):
    compared = 0
    for seed in range(6):
        rng = np.random.default_rng(100 + seed)
        X = rng.integers(0, values, (300, 25))
        y = ((X[:, 0] + X[:, 1] + (X[:, 2] > 0) + rng.integers(0, 2, 300)) > values)
        y = y.astype(np.int64)
        if not well_separated(X, y, 8):     # their ties break another way: skip those
            continue
        peer = skfeature_cmim(X, y, mode="index", n_selected_features=8)
        assert list(cmim_select(X, y, 8).indices) == [int(i) for i in peer]
        compared += 1
    assert compared >= 3


def test_lazy_evaluation_skips_work():
    # Few candidates are completed against every selected feature: the bounds prune.
    rng = np.random.default_rng(3)
    X = rng.integers(0, 2, (400, 2000))
    y = ((X[:, 0] + X[:, 1] + X[:, 2] + rng.integers(0, 2, 400)) > 2).astype(int)
    search = LazyCMIM(X, y)
    for _ in range(20):
        search.add(search.best()[0])
    search.best()
    assert (search.done == len(search.selected)).sum() < 0.2 * 2000
    assert search.done.sum() < 0.2 * 2000 * len(search.selected)


def test_popcount_and_packing():
    rng = np.random.default_rng(0)
    words = rng.integers(0, 2**63, 1000, dtype=np.uint64) * np.uint64(2) + np.uint64(1)
    expected = [bin(int(w)).count("1") for w in words]
    assert popcount64(words.copy()).tolist() == expected
    for n, d in [(1, 1), (7, 3), (8, 9), (64, 8), (65, 5), (200, 17)]:
        B = rng.integers(0, 2, (n, d))
        packed = pack_columns(B)
        assert packed.shape == (-(-n // 64), d)
        bits = np.unpackbits(packed.T.copy().view(np.uint8), axis=1, bitorder="little")
        assert (bits[:, :n] == B.T).all() and not bits[:, n:].any()


def test_bad_input_is_refused_clearly():
    X, y = hand_worked()
    with pytest.raises(ValueError, match="non-negative"):
        cmim_select(X - 1, y, 2)
    with pytest.raises(ValueError, match="labels"):
        cmim_select(X, y[:-1], 2)
    with pytest.raises(ValueError, match="2-D"):
        cmim_select(X[:, 0], y, 1)
    assert cmim_select(X, y, 0).indices == ()
    assert cmim_select(X, y, 5, candidates=[2]).indices == (2,)


def test_forward_select_explains_as_the_full_scores_say():
    """Each step's score, runner-up and tie count, from the full reference score vector."""
    from pbd_sim import matching_task as mt
    from pbd_learner.forward_selection import argmax_first, forward_select, TIE_TOLERANCE
    tie_steps = 0
    for seed in range(8):
        rng = np.random.default_rng(seed)
        data = Dataset.empty(mt.FEATURE_NAMES)
        for _ in range(int(rng.integers(1, 10))):
            rec = mt.demonstration_record(mt.sample_scene(mt.PAPER_TASK, rng), mt.PAPER_TASK)
            data.append(rec["features"], rec["instances"], rec["labels"])
        cols = []
        for step in forward_select(data).steps:
            if step.action != "add":
                continue
            s = cmim_scores(data.X, data.y, cols)
            j = argmax_first(s)
            assert step.feature == data.feature_names[j]
            assert step.score == pytest.approx(s[j], abs=1e-12)
            rest = s.copy()
            rest[j] = -np.inf
            if np.isfinite(rest).any():
                r = argmax_first(rest)
                assert f"runner-up {data.feature_names[r]} {rest[r]:.3f}" in step.reason
                tied = int(np.sum(rest >= s[j] - TIE_TOLERANCE))
                assert (f"tied with {tied} other" in step.reason) == (tied > 0)
                tie_steps += tied > 0
            cols.append(j)
    assert tie_steps > 0


def test_auto_counting_is_dense_on_small_samples_and_packed_on_large_ones():
    # Speed only (every counting makes the same choices, above); the rule is by size.
    from pbd_learner.lazy_cmim import _DENSE_CELLS

    rng = np.random.default_rng(7)
    small = rng.integers(0, 4, (480, 30))              # the matching task's loop update
    assert small.size <= _DENSE_CELLS
    assert LazyCMIM(small, small[:, 0] % 2).counting == "dense"
    binary = rng.integers(0, 2, (2000, 30))
    assert LazyCMIM(binary, binary[:, 0]).counting == "planes"
    many = rng.integers(0, 12, (2000, 30))             # (k - 1)^2 planes: too many
    assert LazyCMIM(many, many[:, 0] % 2).counting == "codes"
    with pytest.raises(ValueError, match="counting must be one of"):
        LazyCMIM(small, small[:, 0] % 2, counting="fast")
    with pytest.raises(ValueError, match="two codes"):
        LazyCMIM(np.zeros((5, 3), dtype=int), np.zeros(5, dtype=int), counting="planes")
