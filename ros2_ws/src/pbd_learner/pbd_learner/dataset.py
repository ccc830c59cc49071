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
from typing import Hashable, NamedTuple, Sequence

import numpy as np


class DatasetError(ValueError):
    """A demonstration that cannot be added: wrong shape, labels or feature names."""


class Placement(NamedTuple):
    """One block of one demonstration: where it was put (its positive instance's place)."""

    demonstration_id: str
    block_id: str
    place_id: str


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
    _codebooks: list[dict[Hashable, int]] = field(repr=False, default_factory=list)
    unit: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0, dtype=np.int64))
    placements: list[Placement] = field(repr=False, default_factory=list)
    place: list[str] = field(repr=False, default_factory=list)
    demonstration_ids: list[str] = field(repr=False, default_factory=list)

    @classmethod
    def empty(cls, feature_names: Sequence[str]) -> "Dataset":
        names = tuple(str(n) for n in feature_names)
        if len(set(names)) != len(names):
            raise DatasetError("feature names must be unique")
        if not names:
            raise DatasetError("a demonstration needs at least one feature")
        d = len(names)
        return cls(names, np.zeros((0, d), dtype=np.int64), np.zeros(0, dtype=np.int64),
                   np.zeros(0, dtype=np.int64), [{} for _ in range(d)])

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
        """
        Integer codes of raw rows.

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
        self.X = np.vstack([self.X, codes])
        self.y = np.concatenate([self.y, y])
        self.demo = np.concatenate([self.demo, np.full(len(y), self.n_demonstrations)])
        self.unit = np.concatenate([self.unit, unit])
        self.place.extend(places)
        self.demonstration_ids.append(demo_id)
        return codes

    def mark(self) -> tuple[int, int, int]:
        """Sizes to :meth:`rollback` to (instances, placements, demonstrations)."""
        return self.n_instances, len(self.placements), len(self.demonstration_ids)

    def rollback(self, mark: tuple[int, int, int]) -> None:
        """Forget everything appended since ``mark`` (code books keep their codes)."""
        n, n_units, n_demos = mark
        self.X, self.y, self.demo, self.unit = self.X[:n], self.y[:n], self.demo[:n], self.unit[:n]
        del self.place[n:], self.placements[n_units:], self.demonstration_ids[n_demos:]

    def unit_of(self, demonstration_id: str, block_id: str) -> int | None:
        """Return the placement index of a block of a demonstration (None if there is none)."""
        for u, p in enumerate(self.placements):
            if p.demonstration_id == demonstration_id and p.block_id == block_id:
                return u
        return None

    def decode(self, j: int, code: int) -> Hashable:
        """Return the raw value behind code ``code`` of column ``j``."""
        for value, c in self._codebooks[j].items():
            if c == code:
                return value
        raise KeyError(f"column {j} has no code {code}")

    def values(self, j: int) -> list[Hashable]:
        """Raw values of column ``j`` in code order."""
        return sorted(self._codebooks[j], key=self._codebooks[j].__getitem__)

    def subset_rows(self, mask: np.ndarray) -> "Dataset":
        """
        Return a view-like copy holding only the selected instances.

        The code books and the list of placements are shared.
        """
        return Dataset(self.feature_names, self.X[mask], self.y[mask], self.demo[mask],
                       self._codebooks, self.unit[mask], self.placements,
                       [q for q, keep in zip(self.place, mask) if keep], self.demonstration_ids)
