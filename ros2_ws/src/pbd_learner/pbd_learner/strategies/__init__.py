"""
The refinement strategies, selectable by name.

``paper`` (:mod:`.paper`) is the seed paper's method; ``jmi`` (:mod:`.jmi`) and ``exact``
(:mod:`.exact`) go past it; ``robust`` (:mod:`.robust`) survives the instructor's mistakes.
The interface is :class:`Strategy` (:mod:`._base`). The table :data:`STRATEGIES` is the one
registration: a name used by ``pbd learn
--strategy``, the learner node's ``strategy`` parameter and the experiments. A strategy
of your own needs no registration to be used from Python: pass an instance to
:class:`~pbd_learner.refinement.IncrementalLearner`.
"""
from __future__ import annotations

from typing import Any

from ._base import Refinement, Strategy, Suspect
from .exact import ExactStrategy
from .jmi import JMIStrategy
from .paper import PaperStrategy
from .robust import RobustStrategy

__all__ = ["Refinement", "Strategy", "Suspect", "STRATEGIES", "available_strategies",
           "make_strategy", "ExactStrategy", "JMIStrategy", "PaperStrategy", "RobustStrategy"]

STRATEGIES: dict[str, type[Strategy]] = {
    cls.name: cls for cls in (PaperStrategy, JMIStrategy, ExactStrategy, RobustStrategy)}


def available_strategies() -> list[str]:
    """Names of every strategy, sorted."""
    return sorted(STRATEGIES)


def make_strategy(name: str, **params: Any) -> Strategy:
    """Instantiate a strategy by name; ValueError lists the valid names."""
    try:
        cls = STRATEGIES[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown strategy {name!r}; choose one of "
                         f"{', '.join(available_strategies())}") from None
    return cls(**params)
