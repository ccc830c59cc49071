"""
How the suites score a learner's subset against the rule's true set: shared by every suite.

:data:`CHECKPOINTS` are the numbers of demonstrations after which recovery rates are reported;
:func:`enumeration_complete` says whether an ``exact``/``robust`` update enumerated every
optimal alternative, which a subset needs to count as *certain* (the only optimal one).
"""
from __future__ import annotations

CHECKPOINTS = (1, 2, 3, 4, 8, 12, 24)


def enumeration_complete(steps) -> bool:
    """Whether the strategy enumerated every alternative (no "capped" alternatives step)."""
    return not any(s.criterion == "alternatives" and "capped" in s.reason for s in steps)
