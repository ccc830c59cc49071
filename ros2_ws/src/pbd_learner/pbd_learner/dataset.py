"""Labelled categorical instances accumulated over demonstrations.

Feature values arrive as text (or any hashable); learning works on small integer codes.
Each column keeps its own code book, which only grows, so codes stay valid as new
demonstrations bring new values and earlier models keep evaluating correctly.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Hashable, Sequence

import numpy as np


class DatasetError(ValueError):
    """A demonstration that cannot be added: wrong shape, labels or feature names."""


@dataclass
class Dataset:
    """All instances seen so far, integer-coded per feature.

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
    """

    feature_names: tuple[str, ...]
    X: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    demo: np.ndarray = field(repr=False)
    _codebooks: list[dict[Hashable, int]] = field(repr=False, default_factory=list)

    @classmethod
    def empty(cls, feature_names: Sequence[str]) -> "Dataset":
        names = tuple(str(n) for n in feature_names)
        if len(set(names)) != len(names):
            raise DatasetError("feature names must be unique")
        if not names:
            raise DatasetError("a demonstration needs at least one feature")
        d = len(names)
        return cls(names, np.zeros((0, d), dtype=np.int64), np.zeros(0, dtype=np.int64),
                   np.zeros(0, dtype=np.int64), [dict() for _ in range(d)])

    @property
    def n_features(self) -> int:
        return len(self.feature_names)

    @property
    def n_instances(self) -> int:
        return int(self.y.shape[0])

    @property
    def n_demonstrations(self) -> int:
        return int(self.demo.max()) + 1 if self.demo.size else 0

    def index(self, names: Sequence[str]) -> list[int]:
        """Column indices of the named features (KeyError names the unknown one)."""
        lookup = {n: j for j, n in enumerate(self.feature_names)}
        try:
            return [lookup[n] for n in names]
        except KeyError as err:
            raise KeyError(f"unknown feature {err.args[0]!r}") from None

    def encode(self, rows: Sequence[Sequence[Hashable]], grow: bool = False) -> np.ndarray:
        """Integer codes of raw rows.

        With ``grow=False`` a value never seen in a column gets code -1, which no
        model has a branch for (models then fall back to their node's majority).
        """
        d = self.n_features
        out = np.empty((len(rows), d), dtype=np.int64)
        for i, row in enumerate(rows):
            if len(row) != d:
                raise DatasetError(f"instance {i} has {len(row)} values, expected {d}")
            for j, value in enumerate(row):
                book = self._codebooks[j]
                code = book.get(value)
                if code is None:
                    if grow:
                        code = book[value] = len(book)
                    else:
                        code = -1
                out[i, j] = code
        return out

    def validate(self, feature_names: Sequence[str], rows: Sequence[Sequence[Hashable]],
                 labels: Sequence[int]) -> np.ndarray:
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
        return y

    def append(self, feature_names: Sequence[str], rows: Sequence[Sequence[Hashable]],
               labels: Sequence[int]) -> np.ndarray:
        """Validate and add one demonstration; return the codes of its rows.

        Nothing is changed when validation fails.
        """
        y = self.validate(feature_names, rows, labels)
        codes = self.encode(rows, grow=True)
        self.X = np.vstack([self.X, codes])
        self.y = np.concatenate([self.y, y])
        self.demo = np.concatenate([self.demo, np.full(len(y), self.n_demonstrations)])
        return codes

    def decode(self, j: int, code: int) -> Hashable:
        """The raw value behind code ``code`` of column ``j``."""
        for value, c in self._codebooks[j].items():
            if c == code:
                return value
        raise KeyError(f"column {j} has no code {code}")

    def values(self, j: int) -> list[Hashable]:
        """Raw values of column ``j`` in code order."""
        return sorted(self._codebooks[j], key=self._codebooks[j].__getitem__)

    def subset_rows(self, mask: np.ndarray) -> "Dataset":
        """A view-like copy holding only the selected instances (code books shared)."""
        return Dataset(self.feature_names, self.X[mask], self.y[mask], self.demo[mask],
                       self._codebooks)
