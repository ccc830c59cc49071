"""Information measures against scikit-learn / scipy and hand-worked tables."""
import math

import numpy as np
import pytest
from scipy.stats import entropy as scipy_entropy
from sklearn.metrics import mutual_info_score

from pbd_learner import information as info

LN2 = math.log(2)


def ref_entropy(values):
    """Compute the scipy entropy (bits) of the empirical distribution of hashable values."""
    _, counts = np.unique(np.asarray([repr(v) for v in values]), return_counts=True)
    return scipy_entropy(counts, base=2)


def ref_mi(x, y):
    """scikit-learn's mutual_info_score (nats) converted to bits."""
    return mutual_info_score([repr(v) for v in x], [repr(v) for v in y]) / LN2


def ref_cmi(x, y, z_rows):
    """Eq. 2 term by term: sum_z p(z) I(X; Y | Z = z), each I from scikit-learn."""
    z_keys = [repr(tuple(r)) if isinstance(r, (list, tuple)) else repr(r) for r in z_rows]
    x, y = np.asarray([repr(v) for v in x]), np.asarray([repr(v) for v in y])
    z_keys = np.asarray(z_keys)
    total = 0.0
    for key in set(z_keys.tolist()):
        m = z_keys == key
        total += m.mean() * mutual_info_score(x[m], y[m]) / LN2
    return total


def random_columns(rng, n, kinds):
    """Random categorical columns of mixed value kinds (strings, ints, tuples)."""
    cols = []
    for k, kind in kinds:
        codes = rng.integers(0, k, n)
        if kind == "str":
            cols.append([f"v{c}" for c in codes])
        elif kind == "int":
            cols.append((codes * 7 - 3).tolist())
        else:
            cols.append([(int(c), "t") for c in codes])
    return cols


@pytest.mark.parametrize("seed", range(5))
def test_measures_match_sklearn_and_scipy_on_random_data(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(20, 400))
    x, y, z, w = random_columns(rng, n, [(int(rng.integers(2, 6)), "str"),
                                         (int(rng.integers(2, 4)), "int"),
                                         (int(rng.integers(2, 5)), "tuple"),
                                         (3, "int")])
    # make y depend on x so MI is not ~0
    y = [yy if rng.random() < 0.5 else int(xx[1:]) % 3 for xx, yy in zip(x, y)]
    assert info.entropy(x) == pytest.approx(ref_entropy(x), abs=1e-12)
    assert info.joint_entropy(x, y) == pytest.approx(ref_entropy(list(zip(x, y))), abs=1e-12)
    assert info.joint_entropy(x, y, z) == pytest.approx(ref_entropy(list(zip(x, y, z))), abs=1e-12)
    codes = np.column_stack([info.factorize(c) for c in (x, y, z)])
    assert info.joint_entropy_codes(codes) == pytest.approx(
        ref_entropy(list(zip(x, y, z))), abs=1e-12)
    assert info.mutual_information(x, y) == pytest.approx(ref_mi(x, y), abs=1e-12)
    assert info.information_gain(x, y) == pytest.approx(ref_mi(x, y), abs=1e-12)
    assert info.conditional_entropy(x, y) == pytest.approx(
        ref_entropy(x) - ref_mi(x, y), abs=1e-12)
    assert info.conditional_mutual_information(x, y, z) == pytest.approx(
        ref_cmi(x, y, z), abs=1e-12)
    # multi-column condition, given as a list of columns and as a 2-D array
    zw = list(zip(z, w))
    expected = ref_cmi(x, y, zw)
    assert info.conditional_mutual_information(x, y, [z, w]) == pytest.approx(expected, abs=1e-12)
    arr = np.array([[str(a), str(b)] for a, b in zw])
    assert info.conditional_mutual_information(x, y, arr) == pytest.approx(expected, abs=1e-12)
    su = 2 * ref_mi(x, y) / (ref_entropy(x) + ref_entropy(y))
    assert info.symmetrical_uncertainty(x, y) == pytest.approx(su, abs=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_column_fast_paths_match_reference(seed, monkeypatch):
    rng = np.random.default_rng(100 + seed)
    n, d = 300, 12
    X = rng.integers(0, 4, (n, d))
    X[:, 3] = rng.integers(0, 50, n)          # a column with many levels
    y = (X[:, 0] + rng.integers(0, 2, n)) % 2
    z = rng.integers(0, 3, n)
    mi_ref = np.array([ref_mi(X[:, i], y) for i in range(d)])
    cmi_ref = np.array([ref_cmi(X[:, i], y, z) for i in range(d)])
    cmi2_ref = np.array([ref_cmi(X[:, i], y, list(zip(z, X[:, 1]))) for i in range(d)])
    su_ref = np.array([2 * ref_mi(X[:, i], y) / (ref_entropy(X[:, i]) + ref_entropy(y))
                       for i in range(d)])
    h_ref = np.array([ref_entropy(X[:, i]) for i in range(d)])
    for sparse in (False, True):
        if sparse:   # force the sort-based counting path
            monkeypatch.setattr(info, "_MAX_TABLE_CELLS", 1)
        np.testing.assert_allclose(info.entropy_columns(X), h_ref, atol=1e-12)
        np.testing.assert_allclose(info.mutual_information_columns(X, y), mi_ref, atol=1e-12)
        np.testing.assert_allclose(info.conditional_mutual_information_columns(X, y, z),
                                   cmi_ref, atol=1e-12)
        np.testing.assert_allclose(
            info.conditional_mutual_information_columns(X, y, np.column_stack([z, X[:, 1]])),
            cmi2_ref, atol=1e-12)
        np.testing.assert_allclose(info.symmetrical_uncertainty_columns(X, y), su_ref,
                                   atol=1e-12)


def test_hand_worked_tables():
    # H of {a, a, b, c} = 1/2*1 + 1/4*2 + 1/4*2 = 1.5 bits
    assert info.entropy(["a", "a", "b", "c"]) == pytest.approx(1.5)
    # 2x2 table with counts [[3, 1], [1, 3]]: I = 1 - H(1/4) = 1 - 0.8112781245 bits
    x = [0, 0, 0, 0, 1, 1, 1, 1]
    y = [0, 0, 0, 1, 1, 1, 1, 0]
    h14 = -(0.25 * math.log2(0.25) + 0.75 * math.log2(0.75))
    assert info.mutual_information(x, y) == pytest.approx(1 - h14)
    assert info.conditional_entropy(y, x) == pytest.approx(h14)
    assert info.symmetrical_uncertainty(x, y) == pytest.approx(2 * (1 - h14) / 2)
    # copies carry all information, independent variables none
    assert info.mutual_information([0, 0, 1, 1], ["u", "u", "v", "v"]) == pytest.approx(1.0)
    assert info.symmetrical_uncertainty([0, 0, 1, 1], ["u", "u", "v", "v"]) == pytest.approx(1.0)
    assert info.mutual_information([0, 0, 1, 1], [0, 1, 0, 1]) == pytest.approx(0.0, abs=1e-15)
    # XOR: Y = A xor B. Neither alone tells anything; each given the other tells 1 bit.
    a, b = [0, 0, 1, 1], [0, 1, 0, 1]
    yx = [p ^ q for p, q in zip(a, b)]
    assert info.mutual_information(a, yx) == pytest.approx(0.0, abs=1e-15)
    assert info.conditional_mutual_information(a, yx, b) == pytest.approx(1.0)
    assert info.joint_entropy(a, b, yx) == pytest.approx(2.0)
    # constant variables: SU 0/0 is defined as 0, entropy 0
    assert info.entropy(["k"] * 5) == 0.0
    assert info.symmetrical_uncertainty(["k"] * 5, [1] * 5) == 0.0


def test_values_of_any_hashable_kind_stay_distinct():
    # 1, "1", (1,), None and True-as-distinct-from-"True" are four/five different values
    assert info.entropy([1, "1", (1,), None]) == pytest.approx(2.0)
    assert info.entropy(["True", True, "x", "x"]) == pytest.approx(1.5)
    assert info.factorize(["b", "a", "b"]).tolist() == [0, 1, 0]


def test_length_mismatch_is_an_error():
    with pytest.raises(ValueError, match="same number of samples"):
        info.mutual_information([0, 1, 0], [0, 1])
    with pytest.raises(ValueError, match="same number of samples"):
        info.conditional_mutual_information([0, 1], [0, 1], [0, 1, 1])
    with pytest.raises(ValueError, match="non-negative"):
        info.entropy_columns(np.array([[0, -1]]))


def test_joint_codes_of_many_columns_do_not_overflow():
    # 70 binary columns: 2**70 combinations would overflow a plain mixed-radix code
    rng = np.random.default_rng(0)
    X = rng.integers(0, 2, (50, 70))
    X[25:] = X[:25]
    codes = info.joint_codes(X.T)
    rows = [tuple(r) for r in X]
    assert codes.max() + 1 == len(set(rows))
    for i in range(50):
        for j in range(50):
            assert (codes[i] == codes[j]) == (rows[i] == rows[j])


def ref_cmi_strata_bits(x, y, z):
    """I(X;Y|Z) = sum_z p(z) I(X;Y|Z=z), from scikit-learn's MI (nats) per stratum."""
    total = 0.0
    for v in np.unique(z):
        m = z == v
        total += m.mean() * mutual_info_score(x[m], y[m])
    return total / LN2


@pytest.mark.parametrize("values", [2, 3])
def test_conditional_mi_table_matches_scikit_learn(values):
    g = np.random.default_rng(0)
    X = g.integers(0, values, size=(60, 5))
    y = ((X[:, 0] % 2) ^ (X[:, 1] % 2)) | (g.random(60) < 0.2)
    cols = np.array([0, 2, 4])
    table = info.conditional_mutual_information_table(X, y.astype(np.int64), cols)
    for i, c in enumerate(cols):
        for j in range(5):
            assert table[i, j] == pytest.approx(ref_cmi_strata_bits(X[:, c], y, X[:, j]),
                                                abs=1e-12)
        assert table[i, 5] == pytest.approx(mutual_info_score(X[:, c], y) / LN2,
                                            abs=1e-12)
