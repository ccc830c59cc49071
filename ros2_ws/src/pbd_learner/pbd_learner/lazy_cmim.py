"""
Exact CMIM at scale: Fleuret's lazy evaluation over fast counts.

CMIM (see :mod:`pbd_learner.forward_selection`) adds, at each step, the candidate with the
highest score ``min_{j in S} I(X_i; Y | X_j)`` (``I(X_i; Y)`` while S is empty). Computed
naively that is one conditional-MI pass over every candidate per added feature. Fleuret
(JMLR 2004) makes it fast with two ideas, both used here, neither an approximation:

* **Lazy evaluation.** A score only goes down as S grows, so each candidate keeps its
  *partial* minimum over the first ``done[i]`` features of S, an upper bound of its true
  score. A step re-scores candidates best bound first, and each only against the features
  selected since its last update and only while its bound could still win: once the bound
  falls below the best known complete score (less the tie tolerance), the candidate can
  neither win nor tie and is left for later. The candidates with the highest bounds are
  kept in a pool (every one outside is below its floor), so a step looks at the pool,
  not at every column.
* **Fast counting.** The table of counts ``c(x, z, y)`` behind ``I(X_i; Y | X_j)`` comes
  from popcounts of bit planes for binary and few-valued columns (``c(a, b, y)`` for
  a, b >= 1 is the popcount of ``[X_i = a] & [X_j = b] & [Y = y]``; the other cells
  follow from margins), and from one ``bincount`` of combined codes over just the
  candidates being re-scored for columns with more values.

Scores come from the same count-to-bits formulas as the vectorised columns functions of
:mod:`pbd_learner.information`, and ties are broken as there (within
:data:`~pbd_learner.forward_selection.TIE_TOLERANCE` bits of the best, the lowest column
wins), so the selections equal the plain implementation's, ties included. Everything is
plain NumPy that also runs on NumPy 1.26 (no ``bitwise_count`` there: the popcount is then
the classic SWAR bit trick on uint64 words).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .information import (_densify, clog_sum, conditional_mutual_information_columns,
                          conditional_mutual_information_from_counts,
                          mutual_information_columns, mutual_information_from_counts)

__all__ = ["TIE_TOLERANCE", "popcount64", "pack_columns", "LazyCMIM"]

#: With at most this many candidates, each addition completes them all at once: the
#: bookkeeping of lazy evaluation would cost more than the counts it saves.
EAGER_CANDIDATES = 64

#: Few-valued columns are counted from bit planes while the popcounts per pair,
#: (k - 1)^2 classes for codes 0..k-1, are at most this many; beyond, one bincount.
_PLANE_CELLS = 128

#: Up to this many cells (rows x columns) the counts are the reference's own vectorised
#: passes: on the matching task's few hundred rows by 30 features, packing bit planes or
#: code rows costs more than it saves (measured: about 2x slower than the reference).
_DENSE_CELLS = 1 << 15

#: How the counts are made: "auto" picks by size and values (see :class:`LazyCMIM`).
COUNTINGS = ("auto", "dense", "planes", "codes")

#: The search keeps about this many of the highest bounds in its pool (see
#: ``LazyCMIM._in_pool``), so a step costs the pool's size, not the number of columns.
_POOL = 2048

#: Scores closer than this (bits) are treated as equal; the lower column index wins.
#: (Defined here, where the search lives; forward_selection re-exports it.)
TIE_TOLERANCE = 1e-10

_M1 = np.uint64(0x5555555555555555)
_M2 = np.uint64(0x3333333333333333)
_M4 = np.uint64(0x0F0F0F0F0F0F0F0F)
_H01 = np.uint64(0x0101010101010101)
_S1, _S2, _S4, _S56 = np.uint64(1), np.uint64(2), np.uint64(4), np.uint64(56)
_bitwise_count = getattr(np, "bitwise_count", None)      # NumPy >= 2.0


def popcount64(words: np.ndarray) -> np.ndarray:
    """
    Return the number of set bits of every uint64 word (the input may be overwritten).

    ``np.bitwise_count`` (one CPU popcount a word) where NumPy has it (2.0 on), else the
    SWAR popcount (pairs, nibbles, bytes, then one multiply sums the bytes), all in
    place. Both are exact; the result's integer type differs (sum it with a ``dtype``).
    """
    if _bitwise_count is not None:
        return _bitwise_count(words)
    t = words >> _S1
    t &= _M1
    words -= t
    np.right_shift(words, _S2, out=t)
    t &= _M2
    words &= _M2
    words += t
    np.right_shift(words, _S4, out=t)
    words += t
    words &= _M4
    words *= _H01
    words >>= _S56
    return words


def pack_columns(B: np.ndarray) -> np.ndarray:
    """
    Bit-pack the 0/1 columns of an (n, d) array into uint64 words of shape (ceil(n/64), d).

    Bit ``r % 64`` of word ``r // 64`` of column i is ``B[r, i]``; padding bits are 0, so
    they never add to a popcount. Eight rows make one byte per column; the shifts run on
    the rows viewed as uint64, eight columns per word (a 0/1 byte shifted by at most 7
    stays in its byte), which is several times faster than ``np.packbits`` along axis 0.
    """
    B = np.asarray(B)
    if B.dtype == bool:
        B = B.view(np.uint8)
    elif B.dtype != np.uint8:
        B = B.astype(np.uint8)
    n, d = B.shape
    words = -(-n // 64)
    pad = (-d) % 8                                      # columns up to a multiple of 8
    if pad or not B.flags.c_contiguous:
        wide = np.zeros((n, d + pad), dtype=np.uint8)
        wide[:, :d] = B
        B = wide
    lanes = B.view(np.uint64)                           # (n, (d + pad) / 8)
    packed = np.zeros((words * 8, lanes.shape[1]), dtype=np.uint64)
    full = n // 8
    if full:
        groups = lanes[:full * 8].reshape(full, 8, lanes.shape[1])
        for bit in range(8):
            packed[:full] |= groups[:, bit, :] << np.uint64(bit)
    for r in range(full * 8, n):
        packed[full] |= lanes[r] << np.uint64(r - full * 8)
    as_bytes = packed.view(np.uint8)[:, :d]             # (bytes, d): byte b of column i
    # bytes of a word must be adjacent: transpose to (d, bytes), view as words, back
    return np.ascontiguousarray(np.ascontiguousarray(as_bytes.T).view(np.uint64).T)


#: Words (uint64) or cells a single counting call may hold; larger work is chunked.
_CHUNK = 1 << 22


def _pair_chunks(total: int, per_pair: int):
    """Yield slices of ``range(total)`` holding at most ``_CHUNK // per_pair`` pairs."""
    step = max(1, _CHUNK // max(per_pair, 1))
    for start in range(0, total, step):
        yield slice(start, min(start + step, total))


class _PlaneCounts:
    """
    Count tables of few-valued columns from popcounts of bit planes.

    Each code a >= 1 of the columns' codes 0..k-1 is a bit-packed plane ``[X = a]`` (a
    binary column is its own plane), each class a mask ``[Y = y]``, and each selected
    feature, densified to codes 0..nz-1 as the reference does, the planes
    ``[Z = b and Y = y]`` for b >= 1. Per pair (candidate X, selected Z) only the cells
    ``c(x=a, z=b, y)`` with a, b >= 1 are counted, as popcounts of ``[X = a] & [Z = b and
    Y = y]``; the cells of x = 0 and of z = 0 follow from margins counted once, ``c(x, y)``
    per column and ``c(z, y)`` per selected feature. The tables have the reference's
    shape (k, nz, y), so the shared count-to-bits formula gives the same floats.
    """

    def __init__(self, X: np.ndarray, y: np.ndarray, ny: int, k: int):
        self.n, self.d = X.shape
        self.k, self.ny = k, ny
        self.planes = [pack_columns(X if k == 2 else X == a) for a in range(1, k)]
        self.ymask = pack_columns(y[:, None] == np.arange(ny)[None, :])   # (words, ny)
        self.cy = np.bincount(y, minlength=ny)
        self.xy = np.empty((self.d, k, ny), dtype=np.int64)               # c(x, y)
        for a, plane in enumerate(self.planes, 1):
            for c in range(ny):
                self.xy[:, a, c] = popcount64(plane & self.ymask[:, c, None]).sum(
                    axis=0, dtype=np.int64)
        self.xy[:, 0] = self.cy - self.xy[:, 1:].sum(axis=1)
        words = self.ymask.shape[0]
        # per step (selected feature): its number of codes, clog_sum of c(z, y) and of
        # c(z), and c(z, y) padded to k codes
        self.nz: list[int] = []
        self.nz_a = np.zeros(0, dtype=np.int64)
        self.clogs_a = np.zeros((0, 2))
        self.czy = np.zeros((0, k, ny), dtype=np.int64)
        # [Z = b and Y = y] of every step, as 2-D (words, steps) arrays, one per (b, y),
        # so every count below runs on 2-D arrays (a trailing axis of classes made
        # NumPy's AND and sum several times slower)
        self._stacked = np.zeros((k - 1, ny, words, 0), dtype=np.uint64)
        # popcount sums of one column fit 16 bits up to 65,535 rows: a faster sum
        self._sum_type = np.uint16 if self.n < 1 << 16 else np.int64

    def mi(self) -> np.ndarray:
        return mutual_information_from_counts(self.xy, self.cy)

    def add(self, s: int) -> None:
        """
        Register the selected feature X_s as the next condition Z.

        Everything comes from X_s's planes and margins: its codes present, in order, are
        the dense codes b = 0..nz-1 the reference gives it, so ``c(z=b, y)`` is
        ``c(x=u_b, y)`` and ``[Z = b]`` (b >= 1, so u_b >= 1) is the plane of u_b.
        """
        present = np.flatnonzero(self.xy[s].sum(axis=1))        # u_0 < u_1 < ...
        nz = max(int(present.size), 1)
        czy = np.zeros((self.k, self.ny), dtype=np.int64)
        czy[:present.size] = self.xy[s, present]
        flat = czy[:nz].ravel()                 # = np.bincount(z * ny + y), trailing 0s cut
        last = np.flatnonzero(flat)
        flat = flat[:last[-1] + 1] if last.size else flat[:1]
        used = len(self.nz)
        self.nz.append(nz)
        self.nz_a = np.append(self.nz_a, nz)
        self.clogs_a = np.vstack([self.clogs_a, [clog_sum(flat),
                                                 clog_sum(czy[:nz].sum(axis=1))]])
        self.czy = np.concatenate([self.czy, czy[None]])
        if used == self._stacked.shape[3]:           # grow the (k-1, ny, words, S) store
            grown = np.zeros(self._stacked.shape[:3] + (2 * used + 8,), dtype=np.uint64)
            grown[..., :used] = self._stacked
            self._stacked = grown
        for b in range(1, nz):
            plane = self.planes[present[b] - 1][:, s]
            for c in range(self.ny):
                self._stacked[b - 1, c, :, used] = plane & self.ymask[:, c]

    def cmi(self, cols: np.ndarray, steps) -> np.ndarray:
        """Return I(X_cols[p]; Y | Z_steps[p]) for every pair p (``steps`` may be one int)."""
        if np.ndim(steps) == 0:
            return self._cmi_group(cols, int(steps), self.nz[steps])
        out = np.empty(len(cols))
        nz = self.nz_a[steps]
        for width in range(1, self.k + 1):          # one table shape (k, nz, ny) a group
            sel = np.flatnonzero(nz == width)
            if sel.size:
                out[sel] = self._cmi_group(cols[sel], steps[sel], width)
        return out

    def _cmi_group(self, cols: np.ndarray, steps, width: int) -> np.ndarray:
        """CMI of pairs whose Z all take ``width`` codes."""
        one = np.ndim(steps) == 0
        xy = self.xy[cols]                                          # (m, k, ny)
        counts = np.empty((len(cols), self.k, width, self.ny), dtype=np.int64)
        if width == 1:                     # Z constant: the table is c(x, y)
            counts[:, :, 0] = xy
        else:
            words = self.ymask.shape[0]
            for part in _pair_chunks(len(cols), words * (width - 1) * self.ny):
                for a, plane in enumerate(self.planes, 1):
                    x = plane[:, cols[part]]
                    for b in range(1, width):
                        for c, zy in enumerate(self._stacked[b - 1]):
                            mask = zy[:, steps, None] if one else zy[:, steps[part]]
                            counts[part, a, b, c] = popcount64(x & mask).sum(
                                axis=0, dtype=self._sum_type)
            # z = 0 from the margins c(x, y), then x = 0 from the margins c(z, y)
            counts[:, 1:, 0] = xy[:, 1:] - counts[:, 1:, 1:].sum(axis=2)
            counts[:, 0] = self.czy[steps][..., :width, :] - counts[:, 1:].sum(axis=1)
        clog_yz, clog_z = self.clogs_a[steps].T
        return conditional_mutual_information_from_counts(counts, clog_yz, clog_z, self.n)


def _small_uint(cells: int):
    """Return the smallest integer type that holds the codes 0..cells-1."""
    return np.uint8 if cells <= 1 << 8 else np.uint16 if cells <= 1 << 16 else np.int64


def _cell_indices(x: np.ndarray, factor: int, low: np.ndarray, cells: int) -> np.ndarray:
    """
    Return ``x * factor + low + row * cells``, flattened: bincount indices, one block a row.

    ``x`` (a fresh copy, changed in place) holds codes of several rows; ``x * factor + low``
    is below ``cells``, so it is computed in one byte per code for few-valued columns and
    widened only to add the row offsets.
    """
    small = _small_uint(cells)
    code = x.astype(small, copy=False)
    code *= factor                      # in place: stays `small` on every NumPy
    code += low
    index = code.astype(np.intp)
    index += (np.arange(index.shape[0], dtype=np.intp) * cells)[:, None]
    return index.ravel()


class _CodeCounts:
    """
    Count tables of few-valued columns from one ``bincount`` of combined codes.

    Columns are kept as contiguous rows (``X.T``) and the codes ``z * ny + y`` of every
    selected feature as rows too, both in the smallest integer type, so the codes of a
    batch of (candidate, feature) pairs are gathered row by row and counted at once.
    """

    def __init__(self, X: np.ndarray, y: np.ndarray, ny: int):
        self.n, self.d = X.shape
        self.k = int(X.max(initial=0)) + 1 if X.size else 1
        self.XT = np.ascontiguousarray(np.asarray(X).T, dtype=_small_uint(self.k))  # (d, n)
        self.y, self.ny = y, ny
        self.yz: list[np.ndarray] = []      # per selected feature: z * ny + y
        self.nz: list[int] = []
        self.clogs: list[tuple[float, float]] = []

    def mi(self) -> np.ndarray:
        cells = self.k * self.ny
        counts = np.zeros((self.d, cells), dtype=np.int64)
        if self.n:
            y = self.y.astype(_small_uint(self.ny))
            for part in _pair_chunks(self.d, max(cells, self.n)):
                flat = _cell_indices(self.XT[part].copy(), self.ny, y, cells)
                m = part.stop - part.start
                counts[part] = np.bincount(flat, minlength=m * cells).reshape(m, cells)
        return mutual_information_from_counts(counts.reshape(self.d, self.k, self.ny),
                                              np.bincount(self.y, minlength=self.ny))

    def add(self, s: int) -> None:
        """Register the selected feature X_s as the next condition Z."""
        z = _densify(self.XT[s].astype(np.int64))
        yz = z * self.ny + self.y           # z-major, so counts reshape to (x, z, y)
        nz = int(z.max(initial=0)) + 1
        self.yz.append(yz.astype(_small_uint(nz * self.ny)))
        self.nz.append(nz)
        self.clogs.append((clog_sum(np.bincount(yz)), clog_sum(np.bincount(z))))
        self.nz_a, self.clogs_a = np.asarray(self.nz), np.asarray(self.clogs)

    def cmi(self, cols: np.ndarray, steps) -> np.ndarray:
        """Return I(X_cols[p]; Y | Z_steps[p]) for every pair p (``steps`` may be one int)."""
        out = np.zeros(len(cols))
        if self.n == 0:
            return out
        if np.ndim(steps) == 0:
            steps = np.full(len(cols), int(steps))
        nz = self.nz_a[steps]
        clog_yz, clog_z = self.clogs_a[steps].T
        for width in np.unique(nz):         # one table shape (k, nz, ny) per group
            width = int(width)
            sel = np.flatnonzero(nz == width)
            cells = self.k * width * self.ny
            for part in _pair_chunks(sel.size, max(cells, self.n)):
                p = sel[part]
                first = steps[p[0]]
                if (steps[p] == first).all():          # one Z: its codes broadcast
                    low = self.yz[first]
                else:
                    low = np.stack([self.yz[t] for t in steps[p]])
                flat = _cell_indices(self.XT[cols[p]], width * self.ny, low, cells)
                counts = np.bincount(flat, minlength=p.size * cells).reshape(
                    p.size, self.k, width, self.ny)
                out[p] = conditional_mutual_information_from_counts(
                    counts, clog_yz[p], clog_z[p], self.n)
        return out


class _DenseCounts:
    """
    The reference's own passes: one vectorised (x, z, y) count over the candidates per Z.

    :func:`~pbd_learner.information.mutual_information_columns` and
    :func:`~pbd_learner.information.conditional_mutual_information_columns`, which
    :func:`~pbd_learner.forward_selection.cmim_select_reference` calls, on the columns
    asked for: per column the same floats, with no set-up to pay on small samples.
    """

    def __init__(self, X: np.ndarray, y: np.ndarray):
        self.X = np.asarray(X, dtype=np.int64)
        self.y = y
        self.z: list[int] = []              # the column of each step

    def mi(self) -> np.ndarray:
        return mutual_information_columns(self.X, self.y)

    def add(self, s: int) -> None:
        """Register the selected feature X_s as the next condition Z."""
        self.z.append(s)

    def cmi(self, cols: np.ndarray, steps) -> np.ndarray:
        """Return I(X_cols[p]; Y | Z_steps[p]) for every pair p (``steps`` may be one int)."""
        cols = np.asarray(cols, dtype=np.int64)
        steps = np.broadcast_to(np.asarray(steps, dtype=np.int64), cols.shape)
        out = np.empty(len(cols))
        for t in np.unique(steps).tolist():
            sel = np.flatnonzero(steps == t)
            out[sel] = conditional_mutual_information_columns(self.X[:, cols[sel]], self.y,
                                                              self.X[:, self.z[t]])
        return out


class LazyCMIM:
    """
    CMIM's greedy search with lazy evaluation, one :meth:`best` / :meth:`add` at a time.

    ``initial`` columns are in S from the start; ``candidates`` (default all) are the
    columns that may be chosen. :meth:`best` returns what the plain implementation's
    ``argmax_first`` over its full score vector would; :meth:`ties` counts the other
    candidates within the tolerance of a score. With at most :data:`EAGER_CANDIDATES`
    candidates left (the 30 features of the matching task), every addition completes them
    all at once instead.

    ``counting`` says how the counts are made: "planes" (bit-packed ``[X = a]`` planes and
    popcounts), "codes" (one ``bincount`` of combined codes per batch of pairs), "dense"
    (the reference's vectorised passes), or "auto": dense up to :data:`_DENSE_CELLS`
    rows x columns, else planes for binary and few-valued columns, codes beyond. The
    choice changes the speed only, never a selection or a score.
    """

    def __init__(self, X: np.ndarray, y: np.ndarray, initial: Sequence[int] = (),
                 candidates: Sequence[int] | None = None, counting: str = "auto"):
        if counting not in COUNTINGS:
            raise ValueError(f"counting must be one of {COUNTINGS}, not {counting!r}")
        X = np.asarray(X)
        if X.ndim != 2:
            raise ValueError(f"expected a 2-D code matrix, got shape {X.shape}")
        if X.dtype.kind not in "biu":
            X = np.asarray(X, dtype=np.int64)
        n, d = X.shape
        y = np.asarray(y, dtype=np.int64).reshape(-1)
        if y.shape[0] != n:
            raise ValueError(f"y has {y.shape[0]} labels for {n} rows of X")
        if n and d and X.min() < 0:
            raise ValueError("codes must be non-negative (unseen values have no place in "
                             "counts)")
        y = _densify(y)
        ny = int(y.max(initial=0)) + 1
        k = int(X.max()) + 1 if n and d else 1
        if counting == "auto":
            planes = k == 2 or 2 < k and (k - 1) ** 2 * ny <= _PLANE_CELLS
            counting = ("dense" if n * d <= _DENSE_CELLS else "planes" if planes
                        else "codes")
        if counting == "planes" and k < 2:
            raise ValueError("counting 'planes' needs columns with two codes or more")
        self.counting = counting
        self._counts = {"dense": lambda: _DenseCounts(X, y),
                        "planes": lambda: _PlaneCounts(X, y, ny, k),
                        "codes": lambda: _CodeCounts(X, y, ny)}[counting]()
        self.allowed = np.zeros(d, dtype=bool)
        self.allowed[np.arange(d) if candidates is None else list(candidates)] = True
        self.selected: list[int] = []
        self.partial = np.full(d, np.inf)      # upper bound: min over S[:done] of the CMI
        self.done = np.zeros(d, dtype=np.int64)
        self._pool: np.ndarray | None = None   # see _in_pool
        self._pool_floor = -np.inf
        for j in initial:
            self._select(int(j))
        if not self.selected:
            self.partial = self._counts.mi()    # final scores while S is empty
        self._complete_if_few()

    # ------------------------------------------------------------------ public

    def best(self, exclude: Sequence[int] = ()) -> tuple[int, float] | None:
        """Return (column, score) CMIM adds next (lowest column among ties), or None."""
        mask = self._mask(exclude)
        k = len(self.selected)
        if not self._complete:              # the winner and its ties are in the pool
            cols = self._settle(mask)
            scores = np.where(self.done[cols] == k, self.partial[cols], -np.inf)
        else:
            cols = np.arange(mask.shape[0])
            scores = np.where(mask, self.partial, -np.inf)
        top = scores.max(initial=-np.inf)
        if top == -np.inf:
            return None
        at = int(np.argmax(scores >= top - TIE_TOLERANCE))     # cols ascend: lowest wins
        return int(cols[at]), float(scores[at])

    def ties(self, score: float, exclude: Sequence[int] = ()) -> int:
        """Return how many candidates (besides ``exclude``) score >= score - tolerance."""
        mask = self._mask(exclude)
        floor = score - TIE_TOLERANCE
        k = len(self.selected)
        if self._complete:
            return int(np.count_nonzero(mask & (self.partial >= floor)))
        cols = self._settle(mask, floor)
        return int(np.count_nonzero((self.done[cols] == k) & (self.partial[cols] >= floor)))

    def _mask(self, exclude: Sequence[int]) -> np.ndarray:
        """Return the candidates, less ``exclude``."""
        if not len(exclude):
            return self.allowed
        mask = self.allowed.copy()
        mask[list(exclude)] = False
        return mask

    def add(self, j: int) -> None:
        """Put column ``j`` into S (it stops being a candidate)."""
        first = not self.selected
        self._select(j)
        if first:                               # from MI to a minimum of CMIs
            self.partial = np.full(self.allowed.shape[0], np.inf)
            self.done[:] = 0
            self._pool, self._pool_floor = None, -np.inf
        self._complete_if_few()

    @property
    def n_candidates(self) -> int:
        return int(self.allowed.sum())

    # ------------------------------------------------------------------ internals

    def _complete_if_few(self) -> None:
        """
        With at most :data:`EAGER_CANDIDATES` candidates, complete them all now.

        ``_complete`` then says every candidate's score is final (as it is while S is
        empty: the MI), so :meth:`best` and :meth:`ties` read the scores directly.
        """
        self._complete = not self.selected
        if self.selected and self.n_candidates <= EAGER_CANDIDATES:
            self._update(np.flatnonzero(self.allowed), -np.inf)
            self._complete = True

    def _select(self, j: int) -> None:
        self.selected.append(j)
        self.allowed[j] = False
        self._counts.add(j)

    def _settle(self, mask: np.ndarray, floor: float | None = None) -> np.ndarray:
        """
        Complete every candidate in ``mask`` that could score ``floor`` or more.

        Without ``floor``, every candidate that could tie with the best: afterwards each
        candidate is either complete (its partial minimum covers all of S) or its bound is
        below ``best - tolerance``, where best is the highest complete score, so the
        winner and everything tied with it are complete. Candidates are completed best
        bound first, in batches that double, so a high complete score is known early and
        prunes the rest. Return, ascending, the candidates of ``mask`` in the pool: every
        candidate whose bound is at least the final cut is among them.
        """
        k = len(self.selected)
        cols = self._in_pool(mask)
        done, part = self.done[cols], self.partial[cols]
        known = done == k
        best = part[known].max() if known.any() else -np.inf
        cut = best - TIE_TOLERANCE if floor is None else floor
        if cut < self._pool_floor and (floor is not None or best > -np.inf):
            cols = self._in_pool(mask, cut)        # a lower cut than the pool covers
            done, part = self.done[cols], self.partial[cols]
        batch = 64
        # First the candidates that were complete before the last addition (the strongest
        # of the last step, likely strong again): a high complete score, found cheaply.
        need = cols[(done == k - 1) & (part >= cut)]
        if need.size == 0:
            need = cols[(done < k) & (part >= cut)]
        while need.size:
            # (no finite bound: nothing to order by or prune with, complete them all)
            if need.size > batch and np.isfinite(self.partial[need]).any():
                need = need[np.argpartition(-self.partial[need], batch)[:batch]]
            batch *= 2
            self._update(need, cut)
            full = need[self.done[need] == k]
            if full.size:
                best = max(best, float(self.partial[full].max()))
            cut = best - TIE_TOLERANCE if floor is None else floor
            if cut < self._pool_floor:             # only while no score is known yet
                cols = self._in_pool(mask, cut)
            part = self.partial[cols]
            need = cols[(self.done[cols] < k) & (part >= cut)]
        if cols.size > 4 * _POOL and cut > self._pool_floor:
            cols = self._in_pool(mask, cut, rebuild=True)   # tighten a loose pool
        return cols

    def _in_pool(self, mask: np.ndarray, cut: float = np.inf,
                 rebuild: bool = False) -> np.ndarray:
        """
        Return, ascending, the candidates of ``mask`` in the pool, one that covers ``cut``.

        The pool holds the candidates whose bound was at least ``_pool_floor`` when it was
        made; bounds only fall, so every candidate outside it is below that floor, and the
        search, whose cut is at least the floor, needs to look only inside: its work per
        step follows the pool, not the number of columns. A cut below the floor (or
        ``rebuild``) makes a new pool with one pass over every column: the candidates down
        to the cut, or to the :data:`_POOL`-th highest bound if that is lower.
        """
        if rebuild or cut < self._pool_floor or self._pool is None:
            cand = np.flatnonzero(self.allowed)
            bound = self.partial[cand]
            floor = min(cut, np.partition(bound, bound.size - _POOL)[bound.size - _POOL]
                        if bound.size > _POOL else -np.inf)
            self._pool, self._pool_floor = cand[bound >= floor], floor
        else:                                       # drop the ones that fell below
            pool = self._pool
            self._pool = pool[self.allowed[pool] & (self.partial[pool] >= self._pool_floor)]
        pool = self._pool
        return pool if mask is self.allowed else pool[mask[pool]]

    def _update(self, cols: np.ndarray, cut: float) -> None:
        """
        Fold the missing features of S into ``cols`` while their bound is >= cut.

        Features are folded in selection order, in rounds of 4, 8, 16, ... features per
        candidate, each round one vectorised count over all (candidate, feature) pairs;
        a candidate whose bound drops below ``cut`` leaves at the end of its round.
        """
        k = len(self.selected)
        block = 4
        while True:
            live = cols[(self.done[cols] < k) & (self.partial[cols] >= cut)]
            if live.size == 0:
                return
            start = self.done[live]
            if start[0] == k - 1 and (start == k - 1).all():   # the usual: one feature
                cmi = self._counts.cmi(live, k - 1)
                self.partial[live] = np.minimum(self.partial[live], cmi)
                self.done[live] = k
                return
            stop = np.minimum(start + block, k)
            reps = stop - start
            first = np.cumsum(reps) - reps            # where each candidate's pairs begin
            steps = np.repeat(start - first, reps) + np.arange(int(reps.sum()))
            cmi = self._counts.cmi(np.repeat(live, reps), steps)
            self.partial[live] = np.minimum(self.partial[live], np.minimum.reduceat(cmi, first))
            self.done[live] = stop
            block *= 2
