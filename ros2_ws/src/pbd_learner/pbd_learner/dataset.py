"""
Labelled categorical instances accumulated over demonstrations.

Feature values arrive as text (or any hashable); learning works on small integer codes.
Each column keeps its own code book, which only grows, so codes stay valid as new
demonstrations bring new values and earlier models keep evaluating correctly.

Every instance also belongs to a *placement*: one block of one demonstration, its one
positive instance (the place it was put on) and its negatives (the other places). A
demonstration that names no blocks makes each instance a placement of its own. The
placements are what a noise-aware learner may suspect of being mistakes.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from itertools import chain, repeat
from typing import Hashable, NamedTuple, Sequence

import numpy as np


class DatasetError(ValueError):
    """A demonstration that cannot be added: wrong shape, labels or feature names."""


class Placement(NamedTuple):
    """One block of one demonstration: where it was put (its positive instance's place)."""

    demonstration_id: str
    block_id: str
    place_id: str


class CodeBooks:
    """
    The code book of every column: value -> code, codes 0, 1, ... in order of first sight.

    ``books[j]`` (a dict) is column ``j``'s code book, and the truth. Encoding a
    demonstration one dictionary lookup at a time in Python costs about a microsecond
    per cell, tens of milliseconds at thousands of features, so the books are also
    cached as a table NumPy can index: every distinct value gets a number (``ids``, one
    dict for all columns, with the books' equality), and ``table[id, j]`` is the code of
    that value in column ``j`` (-1: not known there). A block of rows is then encoded
    with one C-level pass of dictionary lookups and one fancy index; only what the table
    does not know (new values, or values beyond its :data:`TABLE_CELLS`) goes through
    the books, once per value and column, in the order the cell-by-cell loop used.
    That gives the loop's codes whenever the values' equality is an equivalence, as for
    every ordinary dict key (numbers, strings, tuples, None; NaN objects are distinct).
    """

    #: Most cells (ids x columns) of the cached table; values numbered beyond it are
    #: looked up in the books.
    TABLE_CELLS = 1 << 22

    def __init__(self, d: int):
        self.d = int(d)
        self.books: list[dict[Hashable, int]] = [{} for _ in range(self.d)]
        self.ids: dict[Hashable, int] = {}
        self.sizes = np.zeros(self.d, dtype=np.int64)     # len(books[j]) of every column
        self._table = np.full((0, self.d), -1, dtype=np.int32)

    def encode(self, rows: Sequence[Sequence[Hashable]], grow: bool) -> np.ndarray:
        """
        Return the ``(len(rows), d)`` codes of rows of ``d`` values each (lengths checked).

        With ``grow`` new values get new codes; without, -1.
        """
        n, d = len(rows), self.d
        ids = self._ids(rows)
        if grow and (ids < 0).any():
            for value in dict.fromkeys(chain.from_iterable(rows)):   # the distinct values
                self.ids.setdefault(value, len(self.ids))
            ids = self._ids(rows)
        columns = np.tile(np.arange(d), n)
        table = self._table
        cached = (ids >= 0) & (ids < len(table))
        codes = np.full(n * d, -1, dtype=np.int64)
        codes[cached] = table[ids[cached], columns[cached]]
        # A value without an id is in no book. The others the table does not know go
        # through the books, once per (value, column), in order of first sight (row by
        # row, column by column): the codes the cell-by-cell loop would give.
        miss = np.flatnonzero((codes < 0) & (ids >= 0))
        if miss.size:
            keys = ids[miss] * d + columns[miss]
            _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
            found = np.full(len(first), -1, dtype=np.int64)
            for k in np.argsort(first):
                i, j = divmod(int(miss[first[k]]), d)
                book = self.books[j]
                code = book.get(rows[i][j])
                if code is None and grow:
                    code = book[rows[i][j]] = len(book)
                    self.sizes[j] = code + 1
                found[k] = -1 if code is None else code
            codes[miss] = found[inverse.reshape(-1)]
            learnt = miss[codes[miss] >= 0]
            if learnt.size:
                self._cache(ids[learnt], columns[learnt], codes[learnt])
        return codes.reshape(n, d)

    def _ids(self, rows: Sequence[Sequence[Hashable]]) -> np.ndarray:
        """Return the id of every cell's value, row by row (-1: a value without one)."""
        return np.fromiter(map(self.ids.get, chain.from_iterable(rows), repeat(-1)),
                           dtype=np.int64, count=len(rows) * self.d)

    def _cache(self, ids: np.ndarray, columns: np.ndarray, codes: np.ndarray) -> None:
        """Enter codes in the table, growing it (doubling) up to :data:`TABLE_CELLS`."""
        rows = len(self._table)
        need = int(ids.max()) + 1
        if need > rows:
            fits = max(rows, self.TABLE_CELLS // self.d)
            size = min(max(need, 2 * rows, 16), fits)
            if size > rows:
                table = np.full((size, self.d), -1, dtype=np.int32)
                table[:rows] = self._table
                self._table = table
        keep = ids < len(self._table)
        self._table[ids[keep], columns[keep]] = codes[keep]


@dataclass
class Dataset:
    """
    All instances seen so far, integer-coded per feature.

    Attributes
    ----------
    feature_names : tuple of str
        Column names, fixed by the first demonstration.
    X : ndarray of shape (n_instances, n_features), int
        ``X[i, j]`` is the code of instance i's value of feature j (see :meth:`decode`).
    y : ndarray of shape (n_instances,), int
        Labels, 1 for the goal state and 0 otherwise.
    demo : ndarray of shape (n_instances,), int
        Zero-based index of the demonstration each instance came from.
    unit : ndarray of shape (n_instances,), int
        Index into ``placements`` of each instance's placement.
    placements : list of Placement
        Every placement, in arrival order.
    place : list of str
        The place id of each instance ("" when the demonstration names none).

    """

    feature_names: tuple[str, ...]
    X: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    demo: np.ndarray = field(repr=False)
    _codebooks: CodeBooks = field(repr=False, default=None)
    unit: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0, dtype=np.int64))
    placements: list[Placement] = field(repr=False, default_factory=list)
    place: list[str] = field(repr=False, default_factory=list)
    demonstration_ids: list[str] = field(repr=False, default_factory=list)
    # X is the first rows of this buffer, which has room for more (see _append_codes)
    _buffer: np.ndarray | None = field(repr=False, default=None, compare=False)

    @classmethod
    def empty(cls, feature_names: Sequence[str]) -> "Dataset":
        names = tuple(str(n) for n in feature_names)
        if len(set(names)) != len(names):
            raise DatasetError("feature names must be unique")
        if not names:
            raise DatasetError("a demonstration needs at least one feature")
        d = len(names)
        return cls(names, np.zeros((0, d), dtype=np.int64), np.zeros(0, dtype=np.int64),
                   np.zeros(0, dtype=np.int64), CodeBooks(d))

    @property
    def n_features(self) -> int:
        return len(self.feature_names)

    @property
    def n_instances(self) -> int:
        return int(self.y.shape[0])

    @property
    def n_demonstrations(self) -> int:
        return int(self.demo.max()) + 1 if self.demo.size else 0

    @cached_property
    def _columns(self) -> dict[str, int]:
        """Column index of each feature name (built once: the names never change)."""
        return {n: j for j, n in enumerate(self.feature_names)}

    def index(self, names: Sequence[str]) -> list[int]:
        """Column indices of the named features (KeyError names the unknown one)."""
        try:
            return [self._columns[n] for n in names]
        except KeyError as err:
            raise KeyError(f"unknown feature {err.args[0]!r}") from None

    def encode(self, rows: Sequence[Sequence[Hashable]], grow: bool = False) -> np.ndarray:
        """
        Integer codes of raw rows.

        With ``grow=False`` a value never seen in a column gets code -1, which no
        model has a branch for (models then fall back to their node's majority).
        """
        d = self.n_features
        for i, row in enumerate(rows):
            if len(row) != d:
                raise DatasetError(f"instance {i} has {len(row)} values, expected {d}")
        return self._codebooks.encode(rows, grow)

    def validate(self, feature_names: Sequence[str], rows: Sequence[Sequence[Hashable]],
                 labels: Sequence[int], blocks: Sequence[str] | None = None,
                 places: Sequence[str] | None = None) -> np.ndarray:
        """Check a demonstration against this dataset; return its labels as an int array."""
        if tuple(feature_names) != self.feature_names:
            raise DatasetError("feature names differ from the first demonstration's")
        if len(rows) == 0:
            raise DatasetError("a demonstration needs at least one instance")
        if len(rows) != len(labels):
            raise DatasetError(f"{len(rows)} instances but {len(labels)} labels")
        d = self.n_features
        for i, row in enumerate(rows):
            if len(row) != d:
                raise DatasetError(f"instance {i} has {len(row)} values, expected {d}")
        y = np.asarray([int(v) if isinstance(v, (bool, int, np.integer)) else -1 for v in labels],
                       dtype=np.int64)
        if np.any((y != 0) & (y != 1)):
            raise DatasetError("labels must be 0 or 1")
        for what, ids in (("blocks", blocks), ("places", places)):
            if ids is not None and len(ids) != len(rows):
                raise DatasetError(f"{len(rows)} instances but {len(ids)} {what}")
        if blocks is not None:
            positives: dict[str, int] = {}
            for b, label in zip(blocks, y):
                positives[b] = positives.get(b, 0) + int(label)
            many = sorted(b for b, n in positives.items() if n > 1)
            if many:
                raise DatasetError(f"blocks {many} have more than one positive instance")
        return y

    def append(self, feature_names: Sequence[str], rows: Sequence[Sequence[Hashable]],
               labels: Sequence[int], *, demonstration_id: str | None = None,
               blocks: Sequence[str] | None = None,
               places: Sequence[str] | None = None) -> np.ndarray:
        """
        Validate and add one demonstration; return the codes of its rows.

        ``blocks[i]`` names instance i's block (its placement in this demonstration;
        default: each instance its own), ``places[i]`` its place. Nothing is changed when
        validation fails.
        """
        y = self.validate(feature_names, rows, labels, blocks, places)
        codes = self.encode(rows, grow=True)
        demo_id = demonstration_id or f"demonstration-{self.n_demonstrations + 1}"
        blocks = ([str(b) for b in blocks] if blocks is not None
                  else [f"#{i}" for i in range(len(y))])
        places = [str(q) for q in places] if places is not None else [""] * len(y)
        index: dict[str, int] = {}
        unit = np.empty(len(y), dtype=np.int64)
        for i, b in enumerate(blocks):
            if b not in index:
                index[b] = len(self.placements)
                self.placements.append(Placement(demo_id, b, ""))
            unit[i] = index[b]
            if y[i] == 1:
                self.placements[index[b]] = Placement(demo_id, b, places[i])
        self._append_codes(codes)
        self.y = np.concatenate([self.y, y])
        self.demo = np.concatenate([self.demo, np.full(len(y), self.n_demonstrations)])
        self.unit = np.concatenate([self.unit, unit])
        self.place.extend(places)
        self.demonstration_ids.append(demo_id)
        return codes

    def _append_codes(self, codes: np.ndarray) -> None:
        """
        Append rows of codes to ``X``.

        ``X`` is a view of the first rows of a buffer that doubles when full, so an
        append copies only the new rows (amortised), not all of ``X`` as a stack would:
        megabytes per demonstration at thousands of features. Views of an earlier ``X``
        stay valid: rows already in the buffer are never written again.
        """
        n, m = self.n_instances, len(codes)
        buffer = self._buffer
        if buffer is None or self.X.base is not buffer or len(buffer) < n + m:
            buffer = np.empty((max(2 * (n + m), 64), self.n_features), dtype=np.int64)
            buffer[:n] = self.X
            self._buffer = buffer
        buffer[n:n + m] = codes
        self.X = buffer[:n + m]

    def mark(self) -> tuple[int, int, int]:
        """Sizes to :meth:`rollback` to (instances, placements, demonstrations)."""
        return self.n_instances, len(self.placements), len(self.demonstration_ids)

    def rollback(self, mark: tuple[int, int, int]) -> None:
        """Forget everything appended since ``mark`` (code books keep their codes)."""
        n, n_units, n_demos = mark
        # a fresh copy: rows of the buffer that views of the longer X still show are not
        # overwritten by the next append
        self.X, self._buffer = self.X[:n].copy(), None
        self.y, self.demo, self.unit = self.y[:n], self.demo[:n], self.unit[:n]
        del self.place[n:], self.placements[n_units:], self.demonstration_ids[n_demos:]

    def unit_of(self, demonstration_id: str, block_id: str) -> int | None:
        """Return the placement index of a block of a demonstration (None if there is none)."""
        for u, p in enumerate(self.placements):
            if p.demonstration_id == demonstration_id and p.block_id == block_id:
                return u
        return None

    def code_counts(self) -> np.ndarray:
        """
        Return how many codes each column has so far.

        A code at or above its column's count was given later: to a value not seen when
        the counts were taken (how the learner reads a new demonstration's codes as the
        previous model saw them, without encoding it twice).
        """
        return self._codebooks.sizes.copy()

    def decode(self, j: int, code: int) -> Hashable:
        """Return the raw value behind code ``code`` of column ``j``."""
        for value, c in self._codebooks.books[j].items():
            if c == code:
                return value
        raise KeyError(f"column {j} has no code {code}")

    def values(self, j: int) -> list[Hashable]:
        """Raw values of column ``j`` in code order."""
        book = self._codebooks.books[j]
        return sorted(book, key=book.__getitem__)

    def subset_rows(self, mask: np.ndarray) -> "Dataset":
        """
        Return a view-like copy holding only the selected instances.

        The code books and the list of placements are shared.
        """
        return Dataset(self.feature_names, self.X[mask], self.y[mask], self.demo[mask],
                       self._codebooks, self.unit[mask], self.placements,
                       [q for q, keep in zip(self.place, mask) if keep], self.demonstration_ids)
