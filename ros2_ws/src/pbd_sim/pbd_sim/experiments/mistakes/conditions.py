"""
The conditions of the mistakes suite: the learners' names and the error models they run under.

A :class:`Condition` is one error model of the scripted instructor and the observer (see
:mod:`pbd_sim.experiments.mistakes`), with the learners that run under it and how long.
"""
from __future__ import annotations

from dataclasses import dataclass

from pbd_learner.strategies import STRATEGIES

STRATEGY_LEARNERS = ("paper", "jmi", "exact", "robust", "robust+ask")
DETECTORS = ("cleanlab", "cleanlab-rf")
LOOPS = ("robust+corrections", "robust+redemonstrate", "exact+corrections",
         "exact+redemonstrate")
LEARNERS = STRATEGY_LEARNERS + DETECTORS + LOOPS
CERTAIN = ("exact", "robust")      # strategies that report their optimal alternatives
WITHIN = 12       # planned mistakes land among the first WITHIN demonstrations
DETECT_AT = 12    # the detectors see (and robust is scored after) this many demonstrations


@dataclass(frozen=True)
class Condition:
    """
    One error model of the instructor and observer, with its learners and run lengths.

    The learners run under it and the demonstrations per run (``demos``; the loops run up to
    ``executions`` executions). ``search_steps`` limits each update of a strategy with a
    deadline (``robust``) in steps of its search (None: no limit), so that no run can hold
    up a sweep and the results stay the same on every machine.
    """

    name: str
    mistakes: int = 0
    mistake_rate: float = 0.0
    misread_rate: float = 0.0
    misread_attributes: tuple[str, ...] = ()    # only these are misread (empty: all)
    demos: int = 12
    learners: tuple[str, ...] = LEARNERS
    executions: int = 40
    search_steps: int | None = None

    def strategy_params(self, strategy: str) -> dict:
        """Return the parameters ``strategy`` (a name of the strategies table) runs with here."""
        if self.search_steps is not None and STRATEGIES[strategy].takes_deadline:
            return {"search_steps": self.search_steps}
        return {}

    def describe(self) -> str:
        """Return the error model in words."""
        parts = []
        if self.mistakes:
            parts.append(f"{self.mistakes} wrong placement{'s' * (self.mistakes > 1)} among "
                         f"the first {WITHIN} demonstrations")
        if self.mistake_rate:
            parts.append(f"each placement wrong with probability {self.mistake_rate:g}")
        if self.misread_rate:
            which = (f"each {' or '.join(self.misread_attributes)} value" if
                     self.misread_attributes else "each attribute value")
            parts.append(f"{which} misread with probability {self.misread_rate:g}")
        return "; ".join(parts) or "no errors"


# The conditions of `pbd compare --suite mistakes`.
SUITE = (
    Condition("clean", demos=12, learners=("paper", "jmi", "exact", "robust") + LOOPS),
    Condition("mistakes-1", mistakes=1, demos=12,
              learners=STRATEGY_LEARNERS + DETECTORS),
    Condition("rate-0.05", mistake_rate=0.05, demos=24,
              learners=STRATEGY_LEARNERS + DETECTORS + ("robust+corrections",
                                                        "robust+redemonstrate")),
    Condition("misread-0.005", misread_rate=0.005, demos=12, learners=STRATEGY_LEARNERS),
    Condition("misread-0.01", misread_rate=0.01, demos=12, learners=STRATEGY_LEARNERS),
)
