"""
From measured features to calibrated scores: one logistic model per (kind, attribute).

Every attribute of Table I that has a look takes two values (``matching_task.BLOCK_VALUES``
and ``PLACE_VALUES``); :mod:`.detect` measures a few numbers (features) that tell them
apart, and the probability of the second value is ``sigmoid(w . features + b)``. The
weights are fitted by ``benchmarks/fit_perception_scores.py`` on frames the project renders
itself (seeds apart from the benchmark's) and live in :mod:`.fitted`; these defaults hold
until a fit has been written.
"""
from __future__ import annotations

import math

from ..matching_task import BLOCK_VALUES, PLACE_VALUES

SEEN_ATTRIBUTES = ("background_color", "bounding_color", "outside_shape", "inside_shape",
                   "size")
VALUES = {"block": {a: BLOCK_VALUES[a] for a in SEEN_ATTRIBUTES},
          "place": {a: PLACE_VALUES[a] for a in SEEN_ATTRIBUTES}}

# (kind, attribute) -> (weights, bias) on the features of detect.FEATURES
DEFAULT_WEIGHTS = {
    ("block", "background_color"): ((15.0,), 0.0),
    ("block", "bounding_color"): ((15.0,), 0.0),
    ("block", "outside_shape"): ((-60.0,), 53.4),
    ("block", "inside_shape"): ((-60.0, 0.0), 53.4),
    ("block", "size"): ((1.5, 0.5), 0.0),
    ("place", "background_color"): ((15.0,), 0.0),
    ("place", "bounding_color"): ((15.0,), 0.0),
    ("place", "outside_shape"): ((-60.0,), 53.4),
    ("place", "inside_shape"): ((-60.0, 0.0), 53.4),
    ("place", "size"): ((0.3, 0.3), 0.0),
}
FLOOR = 1e-6      # no score is exactly 0 or 1


def _weights() -> dict:
    try:
        from .fitted import WEIGHTS
    except ImportError:
        return DEFAULT_WEIGHTS
    return {**DEFAULT_WEIGHTS, **WEIGHTS}


WEIGHTS = _weights()


def probability(kind: str, attribute: str, features, weights=None) -> float:
    """Probability of the second value of ``attribute`` given its ``features``."""
    w, b = (weights or WEIGHTS)[(kind, attribute)]
    z = sum(wi * float(xi) for wi, xi in zip(w, features)) + b
    p = 1.0 / (1.0 + math.exp(-min(max(z, -50.0), 50.0)))
    return min(max(p, FLOOR), 1.0 - FLOOR)


def hypotheses(kind: str, features: dict, weights=None) -> dict[str, dict[str, float]]:
    """Return attribute -> {value: score} (the two sum to 1) from the measured features."""
    out = {}
    for attribute in SEEN_ATTRIBUTES:
        p = probability(kind, attribute, features[attribute], weights)
        first, second = VALUES[kind][attribute]
        out[attribute] = {first: 1.0 - p, second: p}
    return out
