"""
How long a search may run: a deadline in seconds, or a number of steps.

Every search of the learning core that can be stopped early takes one of these: the
FOCUS search of the clean minimum (:mod:`pbd_learner.focus`), the search by levels of
:mod:`pbd_learner.explanations` and the integer program of
:mod:`pbd_learner.explanation_milp`. One budget is shared by all the searches of an
update, so an update stops at its deadline wherever it is. A search that runs out raises
:class:`OutOfBudget`; the caller then answers with what it has, marked not certain.
"""
from __future__ import annotations

import time
from typing import Callable


class Budget:
    """
    How long a search may run: a deadline in seconds on a clock.

    ``seconds`` None is no deadline. ``clock`` (default :func:`time.monotonic`) may be any
    callable giving seconds. A :class:`SolveBudget` counts steps instead (search nodes, or
    solves of the integer program), so it does not depend on timing: the tests and the
    sweeps (``RobustStrategy(search_steps=...)``) use it.
    """

    def __init__(self, seconds: float | None, clock: Callable[[], float] = time.monotonic):
        self.clock = clock
        self.end = None if seconds is None else clock() + float(seconds)

    def expired(self) -> bool:
        return self.end is not None and self.clock() >= self.end

    def time_limit(self) -> float | None:
        """Seconds left for the next solve (None: unlimited)."""
        return None if self.end is None else max(self.end - self.clock(), 1e-3)

    def spend(self) -> None:
        """Count one step (a deadline in seconds counts time instead)."""


class SolveBudget(Budget):
    """A budget of ``solves`` steps, none of them timed (deterministic)."""

    def __init__(self, solves: int):
        super().__init__(None)
        self.solves = self.left = int(solves)

    @property
    def spent(self) -> int:
        """Return the steps counted so far."""
        return self.solves - self.left

    def expired(self) -> bool:
        return self.left <= 0

    def spend(self) -> None:
        self.left -= 1


class OutOfBudget(Exception):
    """The budget ran out during a search."""
