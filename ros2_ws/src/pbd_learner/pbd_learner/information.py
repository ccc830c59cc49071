"""
Information measures on discrete (categorical) data, in bits.

Every quantity is a combination of plug-in (maximum-likelihood) entropies of empirical
distributions, so one entropy routine carries all of them:

    H(X)        = - sum_x p(x) log2 p(x)
    H(X, Y)     = - sum_{x,y} p(x, y) log2 p(x, y)                 (joint entropy)
    H(X | Y)    = H(X, Y) - H(Y)
    I(X; Y)     = H(X) + H(Y) - H(X, Y)                           (Eq. 1 of the paper)
    I(X; Y | Z) = H(X, Z) + H(Y, Z) - H(X, Y, Z) - H(Z)           (Eq. 2; Z may be a set)
    IG(X | Y)   = H(X) - H(X | Y)                                  (Eq. 5; equals I(X; Y))
    SU(X, Y)    = 2 IG(X | Y) / (H(X) + H(Y))                      (Eq. 4)

Two layers:

* The public functions :func:`entropy`, :func:`joint_entropy`, :func:`mutual_information`,
  ... take 1-D sequences of any hashable values (strings, ints, tuples; mixed is fine) and
  factorize them first.
* The ``*_columns`` functions are the vectorised fast paths used by the selectors: they
  take a matrix of non-negative integer codes (such as ``Dataset.X``) and return the
  measure for every column at once from a single ``bincount``.

Identical values give identical codes, so nothing depends on how values are spelt or
ordered; results are deterministic.
"""
from __future__ import annotations

from typing import Hashable, Iterable, Sequence

import numpy as np

__all__ = [
    "factorize", "joint_codes", "entropy", "joint_entropy", "joint_entropy_codes",
    "conditional_entropy",
    "mutual_information", "conditional_mutual_information", "information_gain",
    "symmetrical_uncertainty", "entropy_columns", "mutual_information_columns",
    "conditional_mutual_information_columns", "conditional_mutual_information_table",
    "symmetrical_uncertainty_columns", "symmetrical_uncertainty_from_entropies",
    "entropy_from_counts", "clog_sum", "mutual_information_from_counts",
    "conditional_mutual_information_from_counts",
]

# Above this many cells a per-column contingency table is counted by sorting instead of
# bincount, so a column with very many distinct values cannot blow up memory.
_MAX_TABLE_CELLS = 1 << 24


# --------------------------------------------------------------------------- coding

def factorize(values: Sequence[Hashable] | np.ndarray) -> np.ndarray:
    """
    Dense integer codes 0..k-1 of a 1-D sequence of hashable values.

    Equal values get equal codes. Numeric and string numpy arrays go through
    ``np.unique``; any other sequence through a dictionary in first-seen order, so
    mixed types stay distinct (``1`` and ``"1"`` are different values). Unhashable
    rows (lists) are read as tuples.
    """
    if isinstance(values, np.ndarray):
        if values.ndim != 1:
            raise ValueError(f"expected a 1-D sequence of values, got shape {values.shape}")
        if values.dtype.kind in "biuUS":
            return np.unique(values, return_inverse=True)[1].astype(np.int64).reshape(-1)
        values = values.tolist()
    book: dict[Hashable, int] = {}
    return np.fromiter((book.setdefault(tuple(v) if isinstance(v, list) else v, len(book))
                        for v in values), dtype=np.int64, count=len(values))


def joint_codes(columns: Iterable[np.ndarray]) -> np.ndarray:
    """
    One dense code per distinct row of several integer-coded columns.

    Two rows get the same code exactly when they agree on every column, so
    ``H(joint_codes([a, b])) == H(A, B)``. Codes are combined in mixed radix; the running
    code is re-densified only when the next product could overflow int64.
    """
    out: np.ndarray | None = None
    total = 1
    for col in columns:
        col = np.asarray(col, dtype=np.int64)
        if col.size and col.min() < 0:
            col = _densify(col)
        k = int(col.max(initial=0)) + 1
        if out is None:
            out, total = col.copy(), k
            continue
        if col.shape != out.shape:
            raise ValueError("all columns must have the same length")
        if total * k >= 1 << 62:
            out = _densify(out)
            total = int(out.max(initial=0)) + 1
        out = out * k + col
        total *= k
    if out is None:
        raise ValueError("joint_codes needs at least one column")
    return _densify(out)


def _densify(codes: np.ndarray) -> np.ndarray:
    """Map arbitrary integer codes to 0..k-1 (cheap when they already are dense)."""
    if codes.size == 0:
        return codes.astype(np.int64)
    lo, hi = int(codes.min()), int(codes.max())
    if lo >= 0 and hi < 4 * codes.size + 16:
        present = np.zeros(hi + 1, dtype=bool)
        present[codes] = True
        if present.all():
            return codes.astype(np.int64, copy=False)
        remap = np.cumsum(present) - 1
        return remap[codes]
    return np.unique(codes, return_inverse=True)[1].astype(np.int64).reshape(-1)


def _as_condition(given) -> np.ndarray:
    """
    Codes of a condition: one column, a 2-D (n, k) array, or a list of columns.

    A list or tuple whose items are all lists or arrays is a list of columns; any
    other sequence is one column of values (tuples are values).
    """
    if isinstance(given, np.ndarray) and given.ndim == 2:
        columns = [given[:, j] for j in range(given.shape[1])]
    elif (isinstance(given, (list, tuple)) and given
          and all(isinstance(c, (list, np.ndarray)) for c in given)):
        columns = list(given)
    else:
        return factorize(given)
    return joint_codes(factorize(c) for c in columns)


# --------------------------------------------------------------------------- entropy core

def _entropy_of_codes(codes: np.ndarray) -> float:
    """Plug-in entropy (bits) of the empirical distribution of integer codes."""
    n = codes.shape[0]
    if n == 0:
        return 0.0
    counts = np.bincount(_densify(codes))
    counts = counts[counts > 0]
    return float(np.log2(n) - np.dot(counts, np.log2(counts)) / n)


def entropy(x: Sequence[Hashable]) -> float:
    """H(X) in bits. An empty sequence has entropy 0."""
    return _entropy_of_codes(factorize(x))


def joint_entropy(*columns: Sequence[Hashable]) -> float:
    """H(X1, ..., Xk) in bits: the entropy of the rows formed by the columns."""
    return _entropy_of_codes(joint_codes(factorize(c) for c in columns))


def joint_entropy_codes(X: np.ndarray) -> float:
    """
    H(X_1, ..., X_k) of the columns of an integer-code matrix (n, k).

    Fast path of :func:`joint_entropy` (0 for no columns: the empty joint is constant).
    """
    X = np.asarray(X, dtype=np.int64)
    if X.ndim != 2:
        raise ValueError(f"expected a 2-D code matrix, got shape {X.shape}")
    if X.shape[1] == 0:
        return 0.0
    return _entropy_of_codes(joint_codes(X.T))


def conditional_entropy(x: Sequence[Hashable], given) -> float:
    """H(X | Z) = H(X, Z) - H(Z); ``given`` may be one column or several (see below)."""
    xc, zc = factorize(x), _as_condition(given)
    _check_lengths(xc, zc)
    return max(_entropy_of_codes(joint_codes([xc, zc])) - _entropy_of_codes(zc), 0.0)


def mutual_information(x: Sequence[Hashable], y: Sequence[Hashable]) -> float:
    """I(X; Y) = sum p(x,y) log2 p(x,y) / (p(x) p(y))  (Eq. 1), in bits, >= 0."""
    xc, yc = factorize(x), factorize(y)
    _check_lengths(xc, yc)
    mi = _entropy_of_codes(xc) + _entropy_of_codes(yc) - _entropy_of_codes(joint_codes([xc, yc]))
    return max(mi, 0.0)  # clip float round-off below zero


def conditional_mutual_information(x: Sequence[Hashable], y: Sequence[Hashable], given) -> float:
    """
    I(X; Y | Z) in bits (Eq. 2), >= 0.

    ``given`` is the condition Z: one column, a 2-D array of shape (n, k) or a list of
    k columns; several columns condition on their joint value (the paper's X_S).
    """
    xc, yc, zc = factorize(x), factorize(y), _as_condition(given)
    _check_lengths(xc, yc, zc)
    h = _entropy_of_codes
    cmi = (h(joint_codes([xc, zc])) + h(joint_codes([yc, zc]))
           - h(joint_codes([xc, yc, zc])) - h(zc))
    return max(cmi, 0.0)


def information_gain(x: Sequence[Hashable], y: Sequence[Hashable]) -> float:
    """IG(X | Y) = H(X) - H(X | Y)  (Eq. 5); symmetric and equal to I(X; Y)."""
    return mutual_information(x, y)


def symmetrical_uncertainty(x: Sequence[Hashable], y: Sequence[Hashable]) -> float:
    """
    SU(X, Y) = 2 IG(X | Y) / (H(X) + H(Y))  (Eq. 4), in [0, 1].

    When both variables are constant the ratio is 0/0; we return 0 (no correlation can
    be observed), the convention of FCBF implementations.
    """
    xc, yc = factorize(x), factorize(y)
    _check_lengths(xc, yc)
    hx, hy = _entropy_of_codes(xc), _entropy_of_codes(yc)
    if hx + hy <= 0.0:
        return 0.0
    mi = max(hx + hy - _entropy_of_codes(joint_codes([xc, yc])), 0.0)
    return min(2.0 * mi / (hx + hy), 1.0)


def _check_lengths(*codes: np.ndarray) -> None:
    if len({c.shape[0] for c in codes}) > 1:
        raise ValueError("all variables must have the same number of samples, got "
                         + ", ".join(str(c.shape[0]) for c in codes))


# --------------------------------------------------------------------------- fast paths

def entropy_columns(X: np.ndarray, given: np.ndarray | None = None) -> np.ndarray:
    """
    H(X_i, Z) for every column i of an integer-code matrix, in one pass.

    Parameters
    ----------
    X : ndarray of shape (n, d)
        Non-negative int codes.
    given : ndarray of shape (n,), non-negative int codes, optional
        A column (use :func:`joint_codes` for several) joined to every X_i;
        without it the result is H(X_i).

    Each column's joint value with Z is offset into its own block of one flat
    ``bincount``; the entropy per block is ``log2 n - sum c log2 c / n``.

    """
    X = np.asarray(X, dtype=np.int64)
    n, d = X.shape
    if n == 0 or d == 0:
        return np.zeros(d)
    if X.min() < 0:
        raise ValueError("codes must be non-negative (unseen values have no place in counts)")
    k = int(X.max()) + 1
    if given is None:
        cell = X
        width = k
    else:
        z = _densify(np.asarray(given, dtype=np.int64))
        if z.shape[0] != n:
            raise ValueError("given must have one code per row of X")
        nz = int(z.max()) + 1
        cell = X * nz + z[:, None]
        width = k * nz
    if width * d <= _MAX_TABLE_CELLS:
        flat = (cell + np.arange(d, dtype=np.int64) * width).ravel()
        counts = np.bincount(flat, minlength=width * d).reshape(d, width)
        return entropy_from_counts(counts, n)
    else:
        # Sparse path: count only the cells that occur.
        keys = cell + np.arange(d, dtype=np.int64) * width   # (n, d); fits int64 for sane sizes
        uniq, c = np.unique(keys.ravel(), return_counts=True)
        s = np.bincount(uniq // width, weights=c * np.log2(c), minlength=d)
    return np.log2(n) - s / n


def entropy_from_counts(counts: np.ndarray, n: int) -> np.ndarray:
    """
    Return the entropy (bits) of each row of a (d, width) table of counts over n instances.

    The dense path of :func:`entropy_columns`, shared with the counts of
    :mod:`pbd_learner.backward_selection`, so equal tables of equal width give equal
    floats: ``log2 n - sum c log2 c / n`` per row.
    """
    clogc = np.zeros(counts.shape)
    np.multiply(counts, np.log2(counts, where=counts > 0, out=clogc), out=clogc,
                where=counts > 0)
    s = clogc.sum(axis=1)
    return np.log2(n) - s / n


def symmetrical_uncertainty_from_entropies(hx: np.ndarray, hy: float,
                                           hxy: np.ndarray) -> np.ndarray:
    """
    Return SU = 2 I / (H(X) + H(Y)) from H(X_i), H(Y) and H(X_i, Y) (0 where both are 0).

    The formula of :func:`symmetrical_uncertainty_columns`, shared with the backward step.
    """
    mi = np.maximum(hx + hy - hxy, 0.0)
    denom = hx + hy
    su = np.divide(2.0 * mi, denom, out=np.zeros_like(mi), where=denom > 0)
    return np.minimum(su, 1.0)


def _dense_counts(X: np.ndarray, z: np.ndarray, nz: int | None = None) -> np.ndarray | None:
    """
    Per-column contingency tables ``counts[i, x, z]`` from one bincount, or None if huge.

    ``nz`` is the number of z codes (default ``max(z) + 1``).
    """
    n, d = X.shape
    if n == 0 or d == 0 or X.min() < 0:
        return None
    k = int(X.max()) + 1
    nz = int(z.max()) + 1 if nz is None else nz
    width = k * nz
    if width * d > _MAX_TABLE_CELLS:
        return None
    flat = (X * nz + z[:, None] + np.arange(d, dtype=np.int64) * width).ravel()
    return np.bincount(flat, minlength=width * d).reshape(d, k, nz)


#: Count arrays of at least this many cells take the fast paths below (on smaller ones
#: their set-up costs more than it saves: the 30 features of the matching task).
_LARGE = 1 << 12

#: Integer counts up to this many get ``c log2 c`` from :func:`_clogc_table`.
_CLOGC_TABLE_MAX = 1 << 20
_clogc_cache = np.zeros(1)


def _clogc_table(top: int) -> np.ndarray:
    """
    Return ``t[c] = c log2 c`` for c = 0..top at least (0 log 0 = 0), cached and grown.

    Computed by the very operations :func:`_sum_clogc` applies elementwise, so a look-up
    gives the same float as computing it in place (checked on NumPy 1.26 and 2.x): only
    faster, one gather instead of a log and a multiply per cell.
    """
    global _clogc_cache
    table = _clogc_cache
    if table.shape[0] <= top:
        c = np.arange(max(top + 1, 2 * table.shape[0]), dtype=np.int64)
        table = np.zeros(c.shape, dtype=float)
        np.log2(c, where=c > 0, out=table)
        table *= c
        _clogc_cache = table
    return table


def _sum_clogc(counts: np.ndarray, axes: tuple[int, ...]) -> np.ndarray:
    """Sum ``c log2 c`` of integer-valued counts over ``axes`` (0 log 0 = 0)."""
    if counts.dtype.kind in "iu" and counts.size >= _LARGE:
        top = int(counts.max())
        if top <= _CLOGC_TABLE_MAX and counts.min() >= 0:
            return _clogc_table(top)[counts].sum(axis=axes)
    out = np.zeros(counts.shape, dtype=float)
    np.log2(counts, where=counts > 0, out=out)
    out *= counts
    return out.sum(axis=axes)


def _sum_last_axis(counts: np.ndarray) -> np.ndarray:
    """
    Return ``counts.sum(axis=-1)``, for integer counts as a loop over the few last values.

    The same integers (integer sums are exact in any order); NumPy's reduction over a
    short trailing axis costs several times more than these adds of whole slices.
    """
    if counts.dtype.kind not in "iu" or counts.shape[-1] > 16 or counts.size < _LARGE:
        return counts.sum(axis=-1)
    out = counts[..., 0].copy()
    for c in range(1, counts.shape[-1]):
        out += counts[..., c]
    return out


def mutual_information_columns(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """I(X_i; Y) for every column i of an integer-code matrix."""
    X = np.asarray(X, dtype=np.int64)
    y = _densify(np.asarray(y, dtype=np.int64))
    counts = _dense_counts(X, y)
    if counts is None:
        mi = entropy_columns(X) + _entropy_of_codes(y) - entropy_columns(X, y)
    else:
        return mutual_information_from_counts(counts, np.bincount(y))
    return np.maximum(mi, 0.0)


def clog_sum(c: np.ndarray) -> float:
    """``sum c log2 c`` of a vector of counts (0 log 0 = 0)."""
    return float(np.dot(c, np.log2(np.maximum(c, 1))))


def mutual_information_from_counts(counts: np.ndarray, cy: np.ndarray) -> np.ndarray:
    """
    I(X_i; Y) in bits from per-column contingency tables ``counts[i, x, y]``.

    ``cy`` is ``bincount`` of the class codes. This is the one formula every MI fast path
    uses (the bincount one here and the popcount one of :mod:`pbd_learner.lazy_cmim`), so
    equal tables give equal floats:
    ``n I = sum c_xy log c_xy - sum c_x log c_x - sum c_y log c_y + n log n``.
    """
    n = int(cy.sum())
    if n == 0:
        return np.zeros(counts.shape[0])
    mi = (_sum_clogc(counts, (1, 2)) - _sum_clogc(_sum_last_axis(counts), (1,))
          - clog_sum(cy) + n * np.log2(n)) / n
    return np.maximum(mi, 0.0)


def conditional_mutual_information_from_counts(counts: np.ndarray, clog_yz, clog_z,
                                               n: int) -> np.ndarray:
    """
    I(X_i; Y | Z_i) in bits from per-column tables ``counts[i, x, z, y]`` over n rows.

    ``clog_yz`` and ``clog_z`` are :func:`clog_sum` of the (z, y) and z margins: one
    number, or one per table when each table has its own Z. Shared by the bincount and
    popcount fast paths (see :func:`mutual_information_from_counts`):
    ``n I = sum c_xzy log c_xzy - sum c_xz log c_xz - sum c_zy log c_zy + sum c_z log c_z``.
    """
    if n == 0:
        return np.zeros(counts.shape[0])
    cmi = (_sum_clogc(counts, (1, 2, 3)) - _sum_clogc(_sum_last_axis(counts), (1, 2))
           - clog_yz + clog_z) / n
    return np.maximum(cmi, 0.0)


def conditional_mutual_information_columns(X: np.ndarray, y: np.ndarray,
                                           given: np.ndarray) -> np.ndarray:
    """
    I(X_i; Y | Z) for every column i; ``given`` is one code column or a 2-D code matrix.

    Uses I(X;Y|Z) = H(X,Z) + H(Y,Z) - H(X,Y,Z) - H(Z); the two X-dependent terms come from
    one table of (x, z, y) counts per column, counted for all columns at once.
    """
    X = np.asarray(X, dtype=np.int64)
    given = np.asarray(given, dtype=np.int64)
    z = joint_codes(given.T) if given.ndim == 2 else _densify(given)
    y = _densify(np.asarray(y, dtype=np.int64))
    nz, ny = int(z.max(initial=0)) + 1, int(y.max(initial=0)) + 1
    yz = z * ny + y              # z-major and not densified, so counts reshape to (x, z, y)
    counts = _dense_counts(X, yz, nz * ny)
    if counts is None:
        cmi = (entropy_columns(X, z) + _entropy_of_codes(yz)
               - entropy_columns(X, yz) - _entropy_of_codes(z))
    else:
        d, k = counts.shape[:2]
        return conditional_mutual_information_from_counts(
            counts.reshape(d, k, nz, ny), clog_sum(np.bincount(yz)), clog_sum(np.bincount(z)),
            X.shape[0])
    return np.maximum(cmi, 0.0)


def symmetrical_uncertainty_columns(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """
    SU(X_i, Y) = 2 I(X_i; Y) / (H(X_i) + H(Y)) for every column i.

    The value is 0 where both are constant.
    """
    y = _densify(np.asarray(y, dtype=np.int64))
    hx, hy = entropy_columns(X), _entropy_of_codes(y)
    return symmetrical_uncertainty_from_entropies(hx, hy, entropy_columns(X, y))


def conditional_mutual_information_table(X: np.ndarray, y: np.ndarray,
                                         cols: Sequence[int] | None = None) -> np.ndarray:
    """
    ``out[i, j] = I(X_cols[i]; Y | X_j)`` for every column j, and ``out[i, d] = I(X_cols[i]; Y)``.

    The last column conditions on a constant, i.e. is the plain mutual information. With
    counts ``c(x, z, y)`` over n instances,
    ``I(X;Y|Z) = sum p(x,z,y) log2( p(x,z,y) p(z) / (p(x,z) p(z,y)) )``; every (i, j)
    table comes from one flat ``bincount`` (``len(cols) * (d + 1) * k^2 * |Y|`` cells for
    codes ``0..k-1``), so this suits few-valued columns, such as a deliberate
    instructor's scoring of every noise feature against every other feature.
    """
    X = np.asarray(X, dtype=np.int64)
    y = _densify(np.asarray(y, dtype=np.int64))
    n, d = X.shape
    cols = np.arange(d) if cols is None else np.asarray(cols, dtype=np.int64)
    if n == 0:
        return np.zeros((len(cols), d + 1))
    if X.min() < 0:
        raise ValueError("codes must be non-negative (unseen values have no place in counts)")
    k, ny = int(X.max()) + 1, int(y.max()) + 1
    Z = np.concatenate([X, np.zeros((n, 1), dtype=np.int64)], axis=1)
    width = k * k * ny
    code = (X[:, cols][:, :, None] * k + Z[:, None, :]) * ny + y[:, None, None]
    offset = (np.arange(len(cols))[:, None] * (d + 1) + np.arange(d + 1)[None, :]) * width
    counts = np.bincount((code + offset).ravel(), minlength=len(cols) * (d + 1) * width)
    p = counts.reshape(len(cols), d + 1, k, k, ny) / n     # p[i, j, x, z, y]
    p_xz = p.sum(axis=4, keepdims=True)
    p_zy = p.sum(axis=2, keepdims=True)
    p_z = p.sum(axis=(2, 4), keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(p > 0, p * np.log2(p * p_z / (p_xz * p_zy)), 0.0)
    return np.maximum(terms.sum(axis=(2, 3, 4)), 0.0)
