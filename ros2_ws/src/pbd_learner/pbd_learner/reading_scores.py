"""
How sure the observer was of a demonstration's readings: optional, checked, summed up.

A demonstration seen by a camera (``observer:=camera``) may carry, for each object of its
scene, the score of each attribute reading: the probability that the attribute has the
value the instances give it (``Demonstration.scores``, the JSONL key ``"scores"``:
object id -> {attribute: score}). The learners of this package do not use it; ``pbd
learn`` checks it and says how sure the least sure reading was. Plain Python.
"""
from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

from pbd_tools.bounded import ID_CHARS, quote

from .dataset import DatasetError

OBJECTS_MAX = 64       # as Demonstration.scores
ATTRIBUTES_MAX = 16    # as ReadingScores.attributes
NAME_CHARS = 64


def check_scores(value: Any, objects: Iterable[str] | None = None
                 ) -> dict[str, dict[str, float]]:
    """
    Return ``value`` as object id -> {attribute: score}, or DatasetError saying why not.

    At most :data:`OBJECTS_MAX` objects of :data:`ATTRIBUTES_MAX` attributes each, every
    score a number in [0, 1]; with ``objects`` (the demonstration's block and place ids)
    every scored object must be one of them.
    """
    if not isinstance(value, Mapping):
        raise DatasetError("'scores' must map object ids to {attribute: score}")
    if len(value) > OBJECTS_MAX:
        raise DatasetError(f"'scores' names {len(value)} objects; at most {OBJECTS_MAX}")
    known = set(objects) if objects is not None else None
    out: dict[str, dict[str, float]] = {}
    for oid, readings in value.items():
        if not isinstance(oid, str) or not oid or len(oid) > ID_CHARS:
            raise DatasetError(f"'scores': the object id {quote(oid)} is not a short text")
        if known is not None and oid not in known:
            raise DatasetError(f"'scores' names {quote(oid)}, which no instance has")
        if not isinstance(readings, Mapping) or len(readings) > ATTRIBUTES_MAX:
            raise DatasetError(f"'scores' of {quote(oid)} must map at most {ATTRIBUTES_MAX} "
                               "attributes to scores")
        row = {}
        for attribute, score in readings.items():
            if not isinstance(attribute, str) or not attribute or len(attribute) > NAME_CHARS:
                raise DatasetError(f"'scores' of {quote(oid)}: the attribute "
                                   f"{quote(attribute)} is not a short text")
            if isinstance(score, bool) or not isinstance(score, (int, float)) \
                    or not math.isfinite(score) or not 0.0 <= score <= 1.0:
                raise DatasetError(f"'scores' of {quote(oid)}: {attribute} is "
                                   f"{quote(score)}; a score is a number in [0, 1]")
            row[attribute] = float(score)
        out[oid] = row
    return out


def summary(scores: Mapping[str, Mapping[str, float]]) -> dict | None:
    """Return {"objects", "least", "least_sure"} of ``scores`` (None when there are none)."""
    readings = [(s, oid, a) for oid, row in scores.items() for a, s in row.items()]
    if not readings:
        return None
    least, oid, attribute = min(readings)
    return {"objects": len(scores), "least": least, "least_sure": f"{oid}.{attribute}"}
