"""
The peers of robust's suspects: cleanlab's flagged placements on the same demonstrations.

See the ``cleanlab`` and ``cleanlab-rf`` learners in :mod:`pbd_sim.experiments.mistakes`.
sklearn and cleanlab are imported only when a detector runs.
"""
from __future__ import annotations

from typing import Hashable, Sequence

import numpy as np

from .conditions import Condition, DETECT_AT, DETECTORS
from .instructor import ErringInstructor
from .learner_runs import Run
from ... import matching_task as mt


def one_hot(rows: Sequence[Sequence[str]]) -> np.ndarray:
    """One-hot encode the 30 features of each instance over their two values (60 columns)."""
    from sklearn.preprocessing import OneHotEncoder
    categories = ([list(mt.BLOCK_VALUES[a]) for a in mt.ATTRIBUTES]
                  + [list(mt.PLACE_VALUES[a]) for a in mt.ATTRIBUTES])
    return OneHotEncoder(categories=categories, sparse_output=False).fit_transform(
        np.asarray(rows, dtype=object))


def classifier(name: str):
    """Return the probabilistic classifier of a detector (see the module docstring)."""
    from sklearn.ensemble import GradientBoostingClassifier, RandomForestClassifier
    if name == "cleanlab":
        return GradientBoostingClassifier(max_depth=4, random_state=0)
    if name == "cleanlab-rf":
        return RandomForestClassifier(n_estimators=100, random_state=0)
    raise ValueError(f"unknown detector {name!r}; choose one of {', '.join(DETECTORS)}")


def rank_placements(placement_of: Sequence[Hashable], ranked: Sequence[int]) -> list:
    """
    Return the placements of the flagged instances ``ranked``, each once.

    ``ranked`` holds indices, most suspicious first; the placements come in the order of their
    best-ranked instance; ``placement_of[i]`` is instance i's placement.
    """
    return list(dict.fromkeys(placement_of[int(i)] for i in ranked))


def cleanlab_placements(records: Sequence[dict], name: str = "cleanlab", folds: int = 5
                        ) -> list[tuple[str, str]]:
    """
    Return the placements that cleanlab flags in ``records``, most suspicious first.

    Each placement is (demonstration id, block id).
    """
    from cleanlab.filter import find_label_issues
    from sklearn.model_selection import cross_val_predict
    rows = [row for r in records for row in r["instances"]]
    labels = np.array([v for r in records for v in r["labels"]])
    placement_of = [(r["demonstration_id"], b) for r in records for b in r["blocks"]]
    probabilities = cross_val_predict(classifier(name), one_hot(rows), labels, cv=folds,
                                      method="predict_proba")
    ranked = find_label_issues(labels, probabilities,
                               return_indices_ranked_by="self_confidence", n_jobs=1)
    return rank_placements(placement_of, ranked)


def run_detector(condition: Condition, name: str, task: str, seed: int) -> Run:
    """
    Run a detector on the first :data:`DETECT_AT` demonstrations.

    Fewer if the condition has fewer.
    """
    teacher = ErringInstructor(condition, task, seed)
    run = Run(condition.name, name, task, seed)
    records = [teacher.next_record() for _ in range(min(DETECT_AT, condition.demos))]
    run.flagged = [list(p) for p in run.clock.time(cleanlab_placements, records, name)]
    run.mistakes = [list(m) for m in teacher.mistakes]
    return run
