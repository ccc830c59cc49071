"""
Active teaching in the matching domain: which scene the robot should ask to be shown.

The candidates are the subsets still consistent with every demonstration (the model's
subset and its alternatives). Showing a scene reveals the instructor's move, and so the
labels of all its block-place pairs; a candidate survives that answer only if it can
still explain every demonstration. :func:`propose_scene` scores each scene of a pool by
the expected number of surviving candidates (each candidate in turn taken as the truth)
with :func:`pbd_learner.active.choose_query_by_survival` and proposes the best. Used by
the proposer node and by the ``exact+active`` experiments.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from pbd_learner.active import choose_query_by_survival
from pbd_learner.dataset import Dataset
from pbd_learner.id3 import DecisionTree

from . import matching_task as mt


def forced_labels(data: Dataset, subset: Sequence[str], codes: np.ndarray) -> np.ndarray:
    """
    Labels the demonstrations *force* on new rows under a candidate subset.

    A row whose projection onto ``subset`` equals that of a demonstrated instance must get
    its label (1 or 0; the subset is consistent, so the label is unique); any other row
    gets -1: the candidate does not predict it (an ID3 tree would guess).
    """
    cols = data.index(subset)
    seen = {}
    for row, label in zip(map(tuple, data.X[:, cols]), data.y):
        seen[row] = int(label)
    return np.array([seen.get(tuple(r), -1) for r in codes[:, cols]], dtype=np.int64)


def _project_groups(codes: np.ndarray) -> np.ndarray:
    """One-hot (groups x rows) matrix of rows sharing the same projection (codes >= -1)."""
    key = (codes + 1) @ (3 ** np.arange(codes.shape[1], dtype=np.int64))  # base-3 row id
    _, gid = np.unique(key, return_inverse=True)
    return (np.arange(int(gid.max()) + 1)[:, None] == gid[None, :]).astype(np.int64)


def propose_scene(data: Dataset, candidates: Sequence[Sequence[str]],
                  pool: Sequence[mt.Scene]) -> tuple[int, float]:
    """
    Index of the pool scene with the fewest expected surviving candidates, and that score.

    Each candidate ``h`` predicts the instructor's move on a scene with its ID3 model
    (every block to its most probable place), giving labels ``L_h``. Candidate ``g``
    survives that answer unless a row's label is forced by the demonstrations under ``g``
    (:func:`forced_labels`) and differs, or two new rows agree on ``g`` but not in
    ``L_h``. :func:`pbd_learner.active.choose_query_by_survival` picks the scene.
    """
    if len(candidates) < 2:
        return 0, 0.0
    n_places = len(pool[0].places)
    n_blocks = len(pool[0].blocks)
    per_scene = n_blocks * n_places
    rows = []
    for scene in pool:
        assignment = {b.id: scene.places[0].id for b in scene.blocks}  # labels unused
        rows.extend(r[2] for r in mt.instances(scene, assignment))
    codes = data.encode(rows)
    H = len(candidates)
    # labels each candidate predicts for every pool row: (H, rows)
    labels = np.zeros((H, len(rows)), dtype=np.int64)
    for h, subset in enumerate(candidates):
        proba = DecisionTree.fit(data, subset).predict_proba(codes).reshape(-1, n_places)
        labels[h] = np.eye(n_places, dtype=np.int64)[proba.argmax(axis=1)].reshape(-1)
    forced = np.stack([forced_labels(data, g, codes) for g in candidates])
    survives = np.zeros((len(pool), H, H), dtype=bool)
    for q in range(len(pool)):
        sl = slice(q * per_scene, (q + 1) * per_scene)
        L = labels[:, sl]
        for g, subset in enumerate(candidates):
            f = forced[g, sl]
            clash = ((f != -1) & (f != L)).any(axis=1)
            groups = _project_groups(codes[sl][:, data.index(subset)])
            pos = L @ groups.T
            mixed = ((pos > 0) & (pos < groups.sum(axis=1))).any(axis=1)
            survives[q, :, g] = ~(clash | mixed)
    choice = choose_query_by_survival(survives)
    return choice.index, choice.expected_survivors
