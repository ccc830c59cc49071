"""
ID3 decision trees (Quinlan 1986) on categorical features: the paper's task model.

Growing a node with instances S and unused features A:

* all labels equal -> leaf with that label;
* no feature in A takes two different values on S -> leaf with the majority label
  (instances that agree on every feature but disagree on the label cannot be separated);
* otherwise split multiway on ``argmax_{a in A} IG(Y | a) = H(Y) - H(Y | a)`` over the
  features that vary on S, one child per value present, and recurse with A minus a.

The split is taken even when the best gain is zero: ID3 uses the gain only to rank
features, and zero-gain splits are what let a tree represent an XOR pair. Gain ties go to
the feature listed first in the subset.

Consequence used by the selectors (:func:`training_accuracy`): growth stops only at a pure
node or at one whose instances agree on the whole subset, so every training instance is
misclassified exactly when it is in the minority of its group of instances sharing the
subset's values. ID3's training accuracy is therefore ``sum_g max(n0_g, n1_g) / n`` over
those groups -- the best any classifier on the subset can do -- and it is 100% exactly when
no two instances agree on the subset but disagree on the label. It can be computed without
growing the tree.

Prediction follows the branch of the instance's value at each inner node. A value with no
branch at a node -- unseen in training, or never reaching that node -- stops there and
gets the node's majority label (ties -> 0); :meth:`DecisionTree.predict_proba` gives that
node's positive fraction.

Trees flatten to ``pbd_msgs/DecisionNode`` dictionaries (:meth:`DecisionTree.to_nodes`,
breadth-first, node 0 the root, children after their parent) and rebuild from them
(:meth:`DecisionTree.from_nodes`), so a node in another process can evaluate the model
from the message alone.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Hashable, Sequence, TYPE_CHECKING

import numpy as np

from .information import joint_codes

if TYPE_CHECKING:
    from .dataset import Dataset

__all__ = ["DecisionTree", "Node", "group_accuracy", "majority", "training_accuracy"]

# Cells of one level's count table; more open nodes are counted in chunks.
_MAX_COUNT_CELLS = 1 << 22

# Up to this many data cells (instances x subset features) :meth:`DecisionTree.fit` indexes
# its counts as the reference does: the one-byte codes' set-up costs more than it saves.
_SMALL_CELLS = 1 << 16


def majority(n_positive: int, n: int) -> int:
    """Majority label of ``n`` instances with ``n_positive`` positives; ties (and n=0) -> 0."""
    return 1 if 2 * n_positive > n else 0


def training_accuracy(data: "Dataset", subset: Sequence[str]) -> float:
    """
    ``DecisionTree.fit(data, subset).accuracy(data.X, data.y)`` without growing the tree.

    Equal to ``sum_g max(n0_g, n1_g) / n`` over the groups of instances that share their
    values on ``subset`` (see the module docstring for why).
    """
    n = data.n_instances
    if n == 0:
        return 1.0
    cols = data.index(subset)
    group = joint_codes(data.X[:, j] for j in cols) if cols else np.zeros(n, dtype=np.int64)
    return group_accuracy(group, data.y)


def group_accuracy(group: np.ndarray, y: np.ndarray) -> float:
    """
    Return ``sum_g max(n0_g, n1_g) / n`` for dense group codes ``group`` and 0/1 labels.

    The one formula behind :func:`training_accuracy` and the backward step's trials
    (:mod:`pbd_learner.backward_selection`), so equal groupings give equal floats.
    """
    counts = np.bincount(group * 2 + y, minlength=2 * (int(group.max()) + 1))
    return float(counts.reshape(-1, 2).max(axis=1).sum() / group.shape[0])


class _ReferenceCells:
    """Count-table indices of a level as first written: int64 arithmetic on every cell."""

    def __init__(self, data: "Dataset", columns: Sequence[int]):
        self.X = data.X[:, columns]          # local copy: column p is subset[p]
        self.y = data.y
        self.k = int(self.X.max()) + 1 if self.X.size else 1

    def indices(self, r: np.ndarray, li: np.ndarray, m: int) -> np.ndarray:
        """Return ``((node * s + feature) * k + value) * 2 + label`` of rows ``r``, flat."""
        s, k = self.X.shape[1], self.k
        return (((li[:, None] * s + np.arange(s)) * k + self.X[r]) * 2
                + self.y[r][:, None]).ravel()

    def values(self, r: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Return the code of row ``r[i]`` in subset column ``p[i]``."""
        return self.X[r, p]


class _CellCodes:
    """
    The same indices as :class:`_ReferenceCells`, with ``value * 2 + label`` precomputed.

    That code is stored once per cell in the smallest unsigned type (one byte for up to
    128 values), made block by block of rows from ``data.X`` (no int64 copy of the
    subset's columns), so a level gathers one byte per cell and widens it while adding
    the feature's and the node's offsets, into one index buffer allocated once per tree:
    two passes instead of six over int64 cells, and no fresh pages per level (at
    10,000 x 1,000 a fresh 80 MB temporary costs more in page faults than its arithmetic).
    """

    _ROWS = 1024                          # rows per block while making the codes

    def __init__(self, data: "Dataset", columns: Sequence[int]):
        X, y = data.X, data.y
        n, s = X.shape[0], len(columns)
        take = np.asarray(columns, dtype=np.intp)
        every = s == X.shape[1] and bool((take == np.arange(s)).all())

        def block(a: int) -> np.ndarray:
            """Rows a.. of the subset's columns (a view when the subset is every column)."""
            rows = X[a:a + self._ROWS]
            return rows if every else rows.take(take, axis=1)

        high = max((int(block(a).max(initial=0)) for a in range(0, n, self._ROWS)),
                   default=0) if s else 0
        self.k = k = high + 1
        kind = np.uint8 if 2 * k <= 1 << 8 else np.uint16 if 2 * k <= 1 << 16 else np.int64
        self.code = np.empty((n, s), dtype=kind)
        labels = y.astype(kind)
        for a in range(0, n, self._ROWS):            # value * 2 + label, in `kind` itself
            code = self.code[a:a + self._ROWS]
            code[...] = block(a)
            code *= 2
            code += labels[a:a + self._ROWS, None]
        self.feature = np.arange(s, dtype=np.intp) * (2 * k)
        self.block = s * 2 * k
        self.buffer = np.empty(n * s, dtype=np.intp)

    def indices(self, r: np.ndarray, li: np.ndarray, m: int) -> np.ndarray:
        flat = self.buffer[:r.size * self.feature.size].reshape(r.size, self.feature.size)
        np.add(self.code[r], self.feature, out=flat)
        if m > 1:
            flat += (li.astype(np.intp) * self.block)[:, None]
        return flat.reshape(-1)

    def values(self, r: np.ndarray, p: np.ndarray) -> np.ndarray:
        return self.code[r, p].astype(np.int64) >> 1


@dataclass
class Node:
    """One tree node. ``column`` is -1 for a leaf."""

    label: int
    positive_fraction: float
    samples: int
    feature: str = ""
    column: int = -1
    # parallel lists: branch k is taken for code codes[k] / text value values[k]
    codes: list[int] = field(default_factory=list)
    values: list[str] = field(default_factory=list)
    children: list[int] = field(default_factory=list)

    @property
    def is_leaf(self) -> bool:
        return not self.children


class DecisionTree:
    """
    An ID3 tree over a named feature subset.

    Construct with :meth:`fit` (from a :class:`~pbd_learner.dataset.Dataset`) or
    :meth:`from_nodes` (from ``DecisionNode`` dictionaries).
    """

    def __init__(self, nodes: list[Node], subset: tuple[str, ...],
                 feature_names: tuple[str, ...]):
        self.nodes = nodes
        self.subset = subset                 # features the tree may test, in subset order
        self.feature_names = feature_names   # columns of the rows/codes it is applied to
        self._tables: tuple[np.ndarray, np.ndarray] | None = None

    # ------------------------------------------------------------------ fitting
    @classmethod
    def fit(cls, data: "Dataset", subset: Sequence[str]) -> "DecisionTree":
        """
        Grow an ID3 tree on every instance of ``data`` using only ``subset``.

        The tree is grown level by level: the (value, label) counts of every open node
        and every feature come from one ``bincount`` per level. A feature already tested
        on a node's path is constant there, so excluding non-varying features is the
        same as ID3's "unused features". Nodes are numbered breadth-first (root 0).
        Above :data:`_SMALL_CELLS` cells the counts are indexed by :class:`_CellCodes`
        (value and label precombined in one byte for few-valued columns), and a node's
        largest child gets its counts by subtraction, its parent's less its siblings'
        (only the smaller children's rows are counted); the tree equals
        :meth:`fit_reference`'s either way (the same counts).
        """
        small = data.n_instances * len(subset) <= _SMALL_CELLS     # set-up would not pay
        if small:
            return cls._grow(data, subset, _ReferenceCells)
        return cls._grow(data, subset, _CellCodes, subtract=True)

    @classmethod
    def fit_reference(cls, data: "Dataset", subset: Sequence[str]) -> "DecisionTree":
        """
        :meth:`fit` with the count indices computed as first written (int64 arithmetic).

        Kept as the reference the fast counting is tested and benchmarked against.
        """
        return cls._grow(data, subset, _ReferenceCells)

    @classmethod
    def _grow(cls, data: "Dataset", subset: Sequence[str], cells_of,
              subtract: bool = False) -> "DecisionTree":
        """
        Grow the tree level by level; ``cells_of`` indexes each level's count table.

        With ``subtract``, when a node splits and its largest child stays open, the node
        keeps its table, the child's other siblings (open or pure) are counted at the next
        level, and the largest child's table is the node's less the siblings' (exact:
        integers), when that counts fewer rows than the child itself, within a memory
        budget of :data:`_MAX_COUNT_CELLS` kept cells a level.
        """
        subset = tuple(subset)
        columns = data.index(subset)
        y = data.y
        n, s = data.n_instances, len(columns)
        cells = cells_of(data, columns)
        k = cells.k
        # c log2 c for every count a node can have, looked up instead of recomputed
        c = np.arange(n + 1, dtype=float)
        clogc = np.zeros_like(c)
        clogc[1:] = c[1:] * np.log2(c[1:])
        text = [[str(v) for v in data.values(j)] for j in columns]
        nodes: list[Node] = []

        def new_node(pos: int, count: int) -> int:
            nodes.append(Node(label=majority(pos, count),
                              positive_fraction=pos / count if count else 0.0, samples=count))
            return len(nodes) - 1

        pos = int(y.sum())
        new_node(pos, n)
        open_ids = [0] if s and 0 < pos < n else []
        rows = np.arange(n)
        node_of_row = np.zeros(n, dtype=np.int64)
        table_cells = s * k * 2
        chunk = max(1, _MAX_COUNT_CELLS // max(1, table_cells))
        # subtraction: tables kept of split nodes, the largest child -> its parent, every
        # other child -> its parent (rows of pure ones stay one level more, as helpers)
        kept: dict[int, np.ndarray] = {}
        derived_from: dict[int, int] = {}
        sibling_of: dict[int, int] = {}

        def count(units: list[int], unit_of_node: np.ndarray):
            """
            Count tables of ``units``; ``unit_of_node`` maps a row's node to its unit.

            Returns the tables and the rows counted with the unit of each.
            """
            li = unit_of_node[node_of_row[rows]]
            r, li = rows[li >= 0], li[li >= 0]
            m = len(units)
            flat = cells.indices(r, li, m)
            return np.bincount(flat, minlength=m * table_cells).reshape(m, s, k, 2), r, li

        def tables_by_subtraction() -> dict[int, np.ndarray]:
            """Count the siblings of every derived child and subtract: the level's tables."""
            ready: dict[int, np.ndarray] = {}
            parents = sorted(kept)
            acc = {p: np.zeros((s, k, 2), dtype=np.int64) for p in parents}
            siblings = sorted(sibling_of)
            for start in range(0, len(siblings), chunk):
                part = siblings[start:start + chunk]
                unit = np.full(len(nodes), -1, dtype=np.int64)
                unit[part] = np.arange(len(part))
                for nid, table in zip(part, count(part, unit)[0]):
                    acc[sibling_of[nid]] += table
                    if nid in open_set:
                        ready[nid] = table
            for child, parent in derived_from.items():
                ready[child] = kept[parent] - acc[parent]
            return ready

        while open_ids:
            open_set = set(open_ids)
            ready = tables_by_subtraction() if subtract and kept else {}
            kept, derived_from, sibling_of = {}, {}, {}
            budget = _MAX_COUNT_CELLS
            level_ids: list[int] = []                  # the nodes split at this level
            level_best: list[np.ndarray] = []          # their tested subset column
            level_children: list[np.ndarray] = []      # their child per code, or -1
            next_open: list[int] = []
            # The usual small level: one chunk, every table counted; its rows, each with
            # its node's place in the chunk, then move to their children in one step.
            counted = None
            for start in range(0, len(open_ids), chunk):   # bounded memory per bincount
                ids = open_ids[start:start + chunk]
                todo = [nid for nid in ids if nid not in ready]
                if todo:
                    unit = np.full(len(nodes), -1, dtype=np.int64)
                    unit[todo] = np.arange(len(todo))
                    counts, r, li = count(todo, unit)
                    if len(todo) == len(open_ids):
                        counted = r, li
                if len(todo) < len(ids):                # some tables came by subtraction
                    fresh, at = counts if todo else None, {nid: i for i, nid in enumerate(todo)}
                    counts = np.empty((len(ids), s, k, 2), dtype=np.int64)
                    for i, nid in enumerate(ids):
                        counts[i] = ready.pop(nid) if nid in ready else fresh[at[nid]]
                if subtract:   # large: integer sums, the same numbers as the reductions
                    # below without NumPy's slow reductions over a short last axis
                    per_value = counts[..., 0] + counts[..., 1]         # (m, s, k)
                    varies = np.count_nonzero(per_value, axis=2) > 1    # (m, s)
                else:          # small tables: the reductions cost less than the sums
                    per_value = counts.sum(axis=3)
                    varies = (per_value > 0).sum(axis=2) > 1
                # Maximising IG(Y|a) = H(Y) - H(Y|a) is minimising
                #   n H(Y|a) = sum_v c_v log2 c_v - sum_{v,y} c_{v,y} log2 c_{v,y}
                cond = clogc[per_value].sum(axis=2) - clogc[counts].sum(axis=(2, 3))
                cond = np.where(varies, cond, np.inf)
                # first feature (subset order) within 1e-9 of the best: the tie rule
                best = np.argmax(cond <= cond.min(axis=1, keepdims=True) + 1e-9, axis=1)
                child_of = np.full((len(ids), k), -1, dtype=np.int64)
                split = varies.any(axis=1)
                for i, nid in enumerate(ids):
                    if not split[i]:
                        continue             # instances agree on the subset: stays a leaf
                    b = int(best[i])
                    node = nodes[nid]
                    node.column, node.feature = columns[b], subset[b]
                    sizes: list[tuple[int, int, bool]] = []
                    for code in np.flatnonzero(per_value[i, b]).tolist():
                        pos_v, n_v = int(counts[i, b, code, 1]), int(per_value[i, b, code])
                        child = new_node(pos_v, n_v)
                        node.codes.append(code)
                        node.values.append(text[b][code])
                        node.children.append(child)
                        child_of[i, code] = child
                        if subtract:
                            sizes.append((child, n_v, 0 < pos_v < n_v))
                        if 0 < pos_v < n_v:
                            next_open.append(child)
                    level_ids.append(nid)
                    if subtract:
                        largest = max(sizes, key=lambda t: t[1])        # first of the largest
                        others = [t for t in sizes if t[0] != largest[0]]
                        pure = sum(t[1] for t in others if not t[2])
                        need = (2 + sum(t[2] for t in others)) * table_cells
                        if largest[2] and largest[1] > pure and need <= budget:
                            budget -= need
                            kept[nid] = counts[i].copy()
                            derived_from[largest[0]] = nid
                            for t in others:
                                sibling_of[t[0]] = nid
                if counted is None:
                    level_best.append(best[split])
                    level_children.append(child_of[split])
            # every row of a split node moves to its child (rows of a leaf stop here)
            if counted is not None:           # rows of the open nodes, in chunk order
                r, li = counted
                to = child_of[li, cells.values(r, best[li])]   # -1 for a leaf's rows
            else:
                local = np.full(len(nodes), -1, dtype=np.int64)
                local[level_ids] = np.arange(len(level_ids))
                li = local[node_of_row[rows]]
                r, to = rows[li >= 0], li[li >= 0]
                if r.size:                    # then some node split: the tables exist
                    table, tested = np.concatenate(level_children), np.concatenate(level_best)
                    to = table[to, cells.values(r, tested[to])]
            r, to = r[to >= 0], to[to >= 0]
            node_of_row[r] = to
            keep = np.zeros(len(nodes), dtype=bool)
            keep[next_open] = True
            keep[list(sibling_of)] = True            # pure siblings: counted once more
            rows = r[keep[node_of_row[r]]]
            open_ids = next_open
        return cls(nodes, subset, tuple(data.feature_names))

    # ------------------------------------------------------------------ prediction
    def _compiled(self) -> tuple[np.ndarray, np.ndarray]:
        """(child table [node, code] -> child or -1, tested column per node or -1)."""
        if self._tables is None:
            width = max((c for n in self.nodes for c in n.codes), default=-1) + 1
            table = np.full((len(self.nodes), max(width, 1)), -1, dtype=np.int64)
            for i, n in enumerate(self.nodes):
                for c, child in zip(n.codes, n.children):
                    if c >= 0:          # from_nodes marks values without a code as -2
                        table[i, c] = child
            column = np.array([-1 if n.is_leaf else n.column for n in self.nodes],
                              dtype=np.int64)
            self._tables = (table, column)
        return self._tables

    def _reached(self, codes: np.ndarray) -> np.ndarray:
        """Index of the node where each row stops (all rows descend one level per pass)."""
        codes = np.asarray(codes, dtype=np.int64)
        if codes.ndim != 2 or codes.shape[1] != len(self.feature_names):
            raise ValueError(f"expected codes of shape (n, {len(self.feature_names)}), "
                             f"got {codes.shape}")
        table, column = self._compiled()
        at = np.zeros(codes.shape[0], dtype=np.int64)
        active = np.arange(codes.shape[0])
        while active.size:
            col = column[at[active]]
            active = active[col >= 0]                 # rows standing at an inner node
            if not active.size:
                break
            node = at[active]
            value = codes[active, column[node]]
            ok = (value >= 0) & (value < table.shape[1])
            child = np.full(active.size, -1, dtype=np.int64)
            child[ok] = table[node[ok], value[ok]]
            moved = child >= 0                        # no branch: stop at this node
            at[active[moved]] = child[moved]
            active = active[moved]
        return at

    def predict(self, codes: np.ndarray) -> np.ndarray:
        """
        Predict labels (0/1) for rows of integer codes coded like the training ``Dataset``.

        Rows as in ``Dataset.X`` or ``Dataset.encode(rows)``; -1 marks an unseen value.
        """
        labels = np.array([n.label for n in self.nodes], dtype=np.int64)
        return labels[self._reached(codes)]

    def predict_proba(self, codes: np.ndarray) -> np.ndarray:
        """Positive fraction of the training instances at the node where each row stops."""
        frac = np.array([n.positive_fraction for n in self.nodes], dtype=float)
        return frac[self._reached(codes)]

    def accuracy(self, codes: np.ndarray, y: np.ndarray) -> float:
        """Share of rows whose predicted label equals ``y`` (1.0 for no rows)."""
        y = np.asarray(y)
        if y.size == 0:
            return 1.0
        return float(np.mean(self.predict(codes) == y))

    def predict_values(self, rows: Sequence[Sequence[Hashable]]) -> np.ndarray:
        """
        Labels for raw rows ordered like ``feature_names``; values compare as text.

        Works for every tree, including one rebuilt by :meth:`from_nodes`.
        """
        return np.array([self.nodes[self._reached_value(row)].label for row in rows],
                        dtype=np.int64)

    def predict_proba_values(self, rows: Sequence[Sequence[Hashable]]) -> np.ndarray:
        """Positive fraction of the node where each raw row stops (see :meth:`predict_values`)."""
        return np.array([self.nodes[self._reached_value(row)].positive_fraction for row in rows],
                        dtype=float)

    def _reached_value(self, row: Sequence[Hashable]) -> int:
        if len(row) != len(self.feature_names):
            raise ValueError(f"row has {len(row)} values, expected {len(self.feature_names)}")
        i = 0
        while not self.nodes[i].is_leaf:
            node = self.nodes[i]
            value = str(row[node.column])
            if value not in node.values:
                break
            i = node.children[node.values.index(value)]
        return i

    # ------------------------------------------------------------------ messages
    def to_nodes(self) -> list[dict[str, Any]]:
        """Breadth-first list of ``pbd_msgs/DecisionNode`` fields; element 0 is the root."""
        return [{"feature": n.feature, "branch_values": list(n.values),
                 "children": list(n.children), "label": int(n.label),
                 "positive_fraction": float(n.positive_fraction), "samples": int(n.samples)}
                for n in self.nodes]

    @classmethod
    def from_nodes(cls, nodes: Sequence[dict[str, Any]], feature_names: Sequence[str],
                   data: "Dataset | None" = None) -> "DecisionTree":
        """
        Rebuild a tree from ``DecisionNode`` dictionaries (or objects with those fields).

        ``feature_names`` are the columns of the rows it will be applied to. Pass the
        ``data`` whose code books :meth:`predict` should use; without it only
        :meth:`predict_values` is available for branch lookups (``predict`` then treats
        every value as unseen).
        """
        feature_names = tuple(feature_names)
        lookup = {name: j for j, name in enumerate(feature_names)}
        books: dict[int, dict[str, int]] = {}
        built: list[Node] = []
        used: list[str] = []
        for k, raw in enumerate(nodes):
            get = raw.get if isinstance(raw, dict) else (lambda key, r=raw: getattr(r, key))
            feature = str(get("feature"))
            values = [str(v) for v in get("branch_values")]
            children = [int(c) for c in get("children")]
            if len(values) != len(children):
                raise ValueError(f"node {k}: {len(values)} branch values but "
                                 f"{len(children)} children")
            if any(not k < c < len(nodes) for c in children):
                raise ValueError(f"node {k}: child index out of range or not after its parent")
            node = Node(label=int(get("label")), positive_fraction=float(get("positive_fraction")),
                        samples=int(get("samples")), feature=feature)
            if children:
                if feature not in lookup:
                    raise ValueError(f"node {k} tests unknown feature {feature!r}")
                node.column = lookup[feature]
                if feature not in used:
                    used.append(feature)
                if data is not None:
                    if node.column not in books:
                        books[node.column] = {str(v): c for c, v in
                                              enumerate(data.values(node.column))}
                    node.codes = [books[node.column].get(v, -2) for v in values]
                else:
                    node.codes = [-2] * len(values)
                node.values, node.children = values, children
            built.append(node)
        if not built:
            raise ValueError("a tree needs at least one node")
        return cls(built, tuple(used), feature_names)

    # ------------------------------------------------------------------ display
    def to_text(self) -> str:
        """Indented, human-readable form, e.g. ``object.color = red -> 1 (4/4)``."""
        lines: list[str] = []

        def show(i: int, depth: int) -> None:
            node = self.nodes[i]
            pad = "  " * depth
            if node.is_leaf:
                lines.append(f"{pad}-> {node.label}  ({_frac(node)})")
                return
            for value, child in zip(node.values, node.children):
                sub = self.nodes[child]
                if sub.is_leaf:
                    lines.append(f"{pad}{node.feature} = {value} -> {sub.label}  ({_frac(sub)})")
                else:
                    lines.append(f"{pad}{node.feature} = {value}:")
                    show(child, depth + 1)
            lines.append(f"{pad}{node.feature} = (other) -> {node.label}")

        show(0, 0)
        return "\n".join(lines)

    @property
    def depth(self) -> int:
        def d(i: int) -> int:
            n = self.nodes[i]
            return 0 if n.is_leaf else 1 + max(d(c) for c in n.children)
        return d(0)

    def __repr__(self) -> str:
        return f"DecisionTree(subset={list(self.subset)}, nodes={len(self.nodes)})"


def _frac(node: Node) -> str:
    return f"{round(node.positive_fraction * node.samples)}/{node.samples} positive"
