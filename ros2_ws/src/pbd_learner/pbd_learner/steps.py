"""
One inspectable decision of a learner: what it added, removed or kept, and why.

Every selector (forward, backward, pair-aware, exact) reports its work as a sequence of
:class:`Step` entries; the learner node publishes them as ``pbd_msgs/LearningStep`` and
``pbd learn`` prints them, so a user can follow each choice with its score.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any


@dataclass(frozen=True)
class Step:
    """One inspectable decision (mirrors ``pbd_msgs/LearningStep``)."""

    phase: str            # "sfs", "sbs", "exact", "jmi", ...
    action: str           # "add", "remove", "keep", "select", "info"
    feature: str = ""
    criterion: str = ""   # "mi", "cmim", "su", "markov_blanket", "train_accuracy", ...
    score: float = math.nan
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"phase": self.phase, "action": self.action, "feature": self.feature,
                "criterion": self.criterion,
                "score": None if math.isnan(self.score) else self.score,
                "reason": self.reason}
