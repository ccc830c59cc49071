"""The strategy interface: how the incremental loop asks for a refined feature subset.

The loop (:mod:`pbd_learner.refinement`) owns the demonstrations and the bookkeeping of
Fig. 2 of the paper (test accuracy of the previous model on each new demonstration,
convergence). A strategy owns only the choice of the next subset and model. New
strategies register themselves with :func:`register` and become selectable by name in
``./pbd learn --strategy NAME``, in the learner node's ``strategy`` parameter and in the
experiments, without touching their callers.
"""
from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

if TYPE_CHECKING:  # imported for annotations only, to keep this module dependency-free
    from .dataset import Dataset
    from .id3 import DecisionTree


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


@dataclass(frozen=True)
class Refinement:
    """What a strategy returns after one demonstration."""

    subset: tuple[str, ...]
    scores: tuple[float, ...]          # one per subset entry
    model: "DecisionTree"              # ID3 (or other) classifier over ``subset``
    train_accuracy: float
    steps: tuple[Step, ...] = ()
    # Other subsets of the same size that fit every demonstration equally well
    # (reported by strategies that can know it, such as ``exact``).
    alternatives: tuple[tuple[str, ...], ...] = field(default=())


class Strategy(abc.ABC):
    """Chooses the promising subset and model from all demonstrations so far."""

    name: ClassVar[str]

    @abc.abstractmethod
    def refine(self, data: "Dataset", previous: Refinement | None,
               test_accuracy: float | None) -> Refinement:
        """Return the refined subset and model.

        Parameters
        ----------
        data : Dataset
            Every instance seen so far, the newest demonstration included.
        previous : Refinement or None
            The result of the previous call, None on the first demonstration.
        test_accuracy : float or None
            ``previous.model``'s accuracy on the newest demonstration alone, before
            it was learnt from; None on the first demonstration.
        """


_REGISTRY: dict[str, type[Strategy]] = {}


def register(cls: type[Strategy]) -> type[Strategy]:
    """Class decorator: make a strategy selectable by its ``name``."""
    if not getattr(cls, "name", ""):
        raise TypeError(f"{cls.__name__} needs a non-empty class attribute 'name'")
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise ValueError(f"strategy name {cls.name!r} is taken by {_REGISTRY[cls.name].__name__}")
    _REGISTRY[cls.name] = cls
    return cls


def available_strategies() -> list[str]:
    """Names of every registered strategy, sorted."""
    _load_builtin()
    return sorted(_REGISTRY)


def make_strategy(name: str, **params: Any) -> Strategy:
    """Instantiate a strategy by name; ValueError lists the valid names."""
    _load_builtin()
    try:
        cls = _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown strategy {name!r}; choose one of "
                         f"{', '.join(sorted(_REGISTRY))}") from None
    return cls(**params)


def _load_builtin() -> None:
    # The built-in strategies register on import; importing here (not at module top)
    # avoids a cycle, since they import this module.
    from . import strategies  # noqa: F401
