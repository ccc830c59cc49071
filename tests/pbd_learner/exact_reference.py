"""
The ``exact`` learner as it was before issue 15.

The reference the fast paths are checked against (tests/pbd_learner/test_exact_fast_paths.py)
and the baseline of ``benchmarks/bench_scaling.py --learners "exact (focus),exact (before)"``.

What changed, each kept here as it was:

- a tight node's options for a group of bound 2 came from a search of its own, one node
  per pair (now :func:`pbd_learner.focus._hitting_pairs`), and the groups were joined by
  float matrix products (now bit masks): :class:`ReferenceFocusSearch`;
- a demonstration was encoded one cell at a time through the column's dict (now
  :class:`pbd_learner.dataset.CodeBooks`' table), and ``X`` was re-stacked on every
  append (now a buffer): :class:`ReferenceDataset`;
- the loop encoded each demonstration twice, for the testing accuracy and to append it
  (now once): :class:`ReferenceLearner`.
"""
from __future__ import annotations

import numpy as np

from pbd_learner.dataset import Dataset, DatasetError
from pbd_learner.focus import _FocusSearch, _SPLIT_CELLS_MAX, _SPLIT_OPTIONS_MAX, _unpack, \
    FocusSolver
from pbd_learner.refinement import IncrementalLearner
from pbd_learner.strategies.exact import ExactStrategy, feature_groups


def encode_reference(books, rows, grow):
    """Return the codes of ``rows``, cell by cell through the column code books ``books``."""
    d = len(books)
    out = np.empty((len(rows), d), dtype=np.int64)
    for i, row in enumerate(rows):
        if len(row) != d:
            raise DatasetError(f"instance {i} has {len(row)} values, expected {d}")
        for j, value in enumerate(row):
            book = books[j]
            code = book.get(value)
            if code is None:
                if grow:
                    code = book[value] = len(book)
                else:
                    code = -1
            out[i, j] = code
    return out


class ReferenceDataset(Dataset):
    """A :class:`Dataset` that encodes cell by cell and re-stacks ``X`` on every append."""

    def encode(self, rows, grow=False):
        return encode_reference(self._codebooks.books, rows, grow)

    def _append_codes(self, codes):
        self.X = np.vstack([self.X, codes])


class ReferenceFocusSearch(_FocusSearch):
    """The focus search with the tight-node split as it was."""

    def split(self, chosen: list[int], idx: np.ndarray, allowed: np.ndarray,
              parts) -> bool:
        """
        Solve a *tight* node (bound == budget) group by group; False if it cannot.

        Tight means every group takes exactly its bound: 1 feature from its AND, or 2
        that hit its own unhit sets (a search inside the group alone, the same for every
        choice in the other groups). The product of the groups' options is filtered by
        the sets spanning groups, with one matrix product per pair of groups.
        """
        mixed = idx[self.pool.group[idx] < 0]
        if len(parts) < 2 and not mixed.size:
            return False                     # nothing to split: plain branching
        d = self.pool.d
        options = []
        for g, g_lb, inter in parts:
            if g_lb == 1:
                opts = _unpack(inter, d)[:, None]
            else:
                inside = self.pool.inside[g] & allowed
                sub = _FocusSearch(self.pool, None, _SPLIT_OPTIONS_MAX)
                sub.node([], idx[self.pool.group[idx] == g], inside, g_lb)
                if len(sub.found) >= _SPLIT_OPTIONS_MAX:
                    return False             # too many to join: branch instead
                opts = np.array(sorted(sub.found), dtype=np.int64).reshape(-1, g_lb)
            if not len(opts):
                return True                  # a group cannot be completed: no solution
            if len(opts) * max(1, len(mixed)) > _SPLIT_CELLS_MAX:
                return False
            options.append(opts)
        bits = np.unpackbits(self.pool.rows[mixed], axis=1, bitorder="little")[:, :d]
        # misses[k][s, i]: option i of group k misses spanning set s
        misses = [(bits[:, o].sum(axis=2) == 0).astype(np.float32) for o in options]
        # partial combinations of the first groups, and the spanning sets each misses
        combos = np.zeros((1, 0), dtype=np.int64)
        missing = np.ones((len(mixed), 1), dtype=np.float32)
        for opts, miss in zip(options[:-1], misses[:-1]):
            if len(combos) * len(opts) * max(1, len(mixed)) > _SPLIT_CELLS_MAX:
                return False
            i, j = np.divmod(np.arange(len(combos) * len(opts)), len(opts))
            combos = np.concatenate([combos[i], opts[j]], axis=1)
            missing = missing[:, i] * miss[:, j]
        # with the last group: keep the pairs missing no spanning set (a zero in the
        # product of the miss indicators), a block of combinations at a time so that an
        # enumeration stopped at the cap stops early
        for start in range(0, len(combos), 256):
            both = missing[:, start:start + 256].T @ misses[-1]
            for i, row in enumerate(both):
                for j in np.flatnonzero(row == 0):
                    self.leaf(chosen + combos[start + i].tolist() + options[-1][j].tolist(), 0)
                    if len(self.found) >= self.cap:
                        return True
        return True


class ReferenceFocusSolver(FocusSolver):
    """:class:`FocusSolver` running :class:`ReferenceFocusSearch`."""

    searcher = ReferenceFocusSearch


class ReferenceExactStrategy(ExactStrategy):
    """``exact`` on :class:`ReferenceFocusSolver` (``method="milp"`` is unchanged)."""

    def _solver(self, names):
        if self.method == "milp":
            return super()._solver(names)
        return ReferenceFocusSolver(feature_groups(names))


class ReferenceLearner(IncrementalLearner):
    """
    The incremental loop as it was, with :class:`ReferenceExactStrategy`.

    On a :class:`ReferenceDataset`, and encoding each demonstration twice (once for the
    testing accuracy, once to append it).
    """

    def __init__(self, **params):
        super().__init__(ReferenceExactStrategy(**params))

    def add_demonstration(self, feature_names, rows, labels, *, demonstration_id=None,
                          blocks=None, places=None):
        data = self.data if self.data is not None else ReferenceDataset.empty(feature_names)
        y = data.validate(feature_names, rows, labels, blocks, places)
        test_accuracy = None
        if self.refinement is not None:
            test_accuracy = self.refinement.model.accuracy(data.encode(rows), y)
        mark = data.mark()
        data.append(feature_names, rows, labels, demonstration_id=demonstration_id,
                    blocks=blocks, places=places)
        try:
            refinement = self.strategy.refine(data, self.refinement, test_accuracy)
        except Exception:
            data.rollback(mark)
            raise
        self.data, self.refinement = data, refinement
        self.demonstrations += 1
        return self._record(refinement, self.demonstrations,
                            None if test_accuracy is None else float(test_accuracy))
