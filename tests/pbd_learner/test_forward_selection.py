"""CMIM forward selection: against scikit-feature, a reference CMI, and hand-built cases."""
import math

import numpy as np
import pytest
from skfeature.function.information_theoretical_based.CMIM import cmim as skfeature_cmim
from sklearn.metrics import mutual_info_score

from pbd_learner.dataset import Dataset
from pbd_learner.forward_selection import (argmax_first, cmim_scores, cmim_select, forward_select,
                                           TIE_NOTE)
from pbd_learner.id3 import DecisionTree

LN2 = math.log(2)


def ref_cmi(x, y, z):
    return sum((z == v).mean() * mutual_info_score(x[z == v], y[z == v]) / LN2
               for v in np.unique(z))


def ref_cmim_scores(X, y, selected):
    d = X.shape[1]
    out = np.full(d, -np.inf)
    for i in range(d):
        if i in selected:
            continue
        if not selected:
            out[i] = mutual_info_score(X[:, i], y) / LN2
        else:
            out[i] = min(ref_cmi(X[:, i], y, X[:, j]) for j in selected)
    return out


def seeded_data(seed, n=400, d=14):
    """Discrete data where the label depends on a few columns through noise."""
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.integers(0, int(rng.integers(2, 6)), n) for _ in range(d)])
    score = X[:, 0] % 2 + (X[:, 1] > 1) + (X[:, 2] == 0) + rng.normal(0, 0.6, n)
    y = (score > np.median(score)).astype(np.int64)
    return X, y


@pytest.mark.parametrize("seed", range(6))
def test_cmim_ranking_equals_scikit_feature(seed):
    X, y = seeded_data(seed)
    k = 8
    ours = cmim_select(X, y, k)
    # The comparison is only meaningful without ties: check every step's margin.
    selected = []
    for j in ours.indices:
        s = cmim_scores(X, y, selected)
        top2 = np.sort(s[np.isfinite(s)])[-2:]
        assert top2[1] - top2[0] > 1e-9, "seeded data should have no ties"
        selected.append(j)
    peer = skfeature_cmim(X, y, mode="index", n_selected_features=k)
    assert list(ours.indices) == [int(i) for i in peer]


@pytest.mark.parametrize("seed", range(3))
def test_cmim_scores_match_reference(seed):
    X, y = seeded_data(50 + seed, n=200, d=8)
    for selected in ([], [0], [3, 1], [2, 5, 7]):
        np.testing.assert_allclose(cmim_scores(X, y, selected),
                                   ref_cmim_scores(X, y, selected), atol=1e-12)
    # the running minimum of cmim_select gives the scores cmim_scores gives from scratch
    sel = cmim_select(X, y, 4)
    for t, j in enumerate(sel.indices):
        assert sel.scores[t] == pytest.approx(
            ref_cmim_scores(X, y, list(sel.indices[:t]))[j], abs=1e-12)
    cont = cmim_select(X, y, 2, initial=sel.indices[:2])
    assert cont.indices == sel.indices[2:4]


def test_ties_go_to_the_first_column():
    assert argmax_first(np.array([0.1, 0.5, 0.5, -np.inf])) == 1
    assert argmax_first(np.array([-np.inf, 0.3, 0.3 + 1e-13])) == 1
    rng = np.random.default_rng(0)
    a = rng.integers(0, 2, 100)
    X = np.column_stack([rng.integers(0, 2, 100), a, a])    # columns 1 and 2 identical
    y = a.copy()
    sel = cmim_select(X, y, 3)
    assert sel.indices[0] == 1
    # the copy adds nothing once the original is in: I(X2; Y | X1) = 0
    assert cmim_scores(X, y, [1])[2] == pytest.approx(0.0, abs=1e-12)
    # forward_select says when a tie decided, and only then
    names = ["n", "a", "a_copy"]
    step = forward_select(make_dataset(X, y, names)).steps[0]
    assert step.feature == "a" and TIE_NOTE in step.reason and "tied with 1 other" in step.reason
    X2 = np.column_stack([X[:, 0], a])
    assert TIE_NOTE not in forward_select(make_dataset(X2, y, ["n", "a"])).steps[0].reason


def xor_with_distractors():
    """
    Y = A xor B over a balanced design, plus distractors D1, D2 that echo Y noisily.

    A and B are independent of Y alone and of Y given any distractor, since the
    distractors depend on Y only. Columns: D1, D2, A, B, N (pure noise).
    """
    rows = []
    for a in (0, 1):
        for b in (0, 1):
            for n in (0, 1):
                for k in range(8):          # D1 agrees with Y 6/8, D2 5/8 of the time
                    yv = a ^ b
                    d1 = yv if k < 6 else 1 - yv
                    d2 = yv if k in (0, 2, 4, 6, 7) else 1 - yv
                    rows.append((d1, d2, a, b, n, yv))
    arr = np.array(rows)
    return arr[:, :5], arr[:, 5]


def test_cmim_cannot_see_an_xor_pair():
    X, y = xor_with_distractors()
    # The pair is all the information there is: I(A;Y|B) = 1 bit = H(Y) ...
    assert ref_cmi(X[:, 2], y, X[:, 3]) == pytest.approx(1.0)
    # ... but CMIM starts from a distractor, after which A and B both score 0.
    sel = cmim_select(X, y, 5)
    assert sel.indices[:2] == (0, 1)
    assert sel.scores[0] > 0 and sel.scores[1] > 0
    s = cmim_scores(X, y, [0])
    assert s[2] == pytest.approx(0.0, abs=1e-12) and s[3] == pytest.approx(0.0, abs=1e-12)
    # Even with A selected, B's minimum over S stays 0 because of the distractors.
    assert cmim_scores(X, y, [0, 1, 2])[3] == pytest.approx(0.0, abs=1e-12)


def make_dataset(X, y, names=None):
    names = names or [f"x{j}" for j in range(X.shape[1])]
    data = Dataset.empty(names)
    data.append(names, X.tolist(), y.tolist())
    return data


def test_forward_select_stops_at_full_training_accuracy():
    X, y = xor_with_distractors()
    data = make_dataset(X, y, ["d1", "d2", "a", "b", "n"])
    fwd = forward_select(data)
    # The distractors come first and are kept; the pair only completes the fit.
    assert fwd.subset[:2] == ("d1", "d2")
    assert set(fwd.subset) >= {"a", "b"}
    assert fwd.train_accuracy == 1.0
    assert DecisionTree.fit(data, fwd.subset).accuracy(data.X, data.y) == 1.0
    assert [s.action for s in fwd.steps] == ["add"] * len(fwd.subset)
    assert fwd.steps[0].criterion == "mi" and fwd.steps[1].criterion == "cmim"


def test_forward_select_a_copy_of_the_label():
    rng = np.random.default_rng(3)
    X = rng.integers(0, 3, (60, 6))
    y = (X[:, 4] == 2).astype(int)
    fwd = forward_select(make_dataset(X, y))
    assert fwd.subset == ("x4",)
    assert fwd.scores[0] == pytest.approx(mutual_info_score(X[:, 4], y) / LN2)
    # starting from a given subset keeps it and its scores
    fwd2 = forward_select(make_dataset(X, y), ["x0"], [0.25])
    assert fwd2.subset[0] == "x0" and fwd2.scores[0] == 0.25 and "x4" in fwd2.subset


def test_forward_select_scores_are_the_cmim_scores_of_each_stage():
    # The loop keeps a running minimum; every step must equal CMIM from scratch.
    X, y = seeded_data(9, n=60, d=10)
    y = (X[:, 0] + X[:, 1] + X[:, 2] + X[:, 3]) % 2          # needs many features to fit
    data = make_dataset(X, y)
    fwd = forward_select(data, ["x5"], [0.0])
    cols = [5]
    for step in fwd.steps:
        if step.action != "add":
            continue
        ref = ref_cmim_scores(X, y, cols)
        j = data.feature_names.index(step.feature)
        assert step.score == pytest.approx(ref[j], abs=1e-12)
        assert ref[j] == pytest.approx(ref.max(), abs=1e-12)
        cols.append(j)
    assert len(cols) > 3
