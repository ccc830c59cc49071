"""
How the suites score a learner's subset against the rule's true set: shared by every suite.

:data:`CHECKPOINTS` are the numbers of demonstrations after which recovery rates are reported;
:func:`enumeration_complete` says whether an ``exact``/``robust`` update enumerated every
optimal alternative, which a subset needs to count as *certain* (the only optimal one). An
update that stopped at its deadline (``certain`` false) enumerated nothing to the end.
"""
from __future__ import annotations

CHECKPOINTS = (1, 2, 3, 4, 8, 12, 24)


def enumeration_complete(update) -> bool:
    """
    Whether the strategy enumerated every alternative of ``update``.

    ``update`` is a :class:`~pbd_learner.refinement.Update` or a ``Refinement``: both carry
    ``certain`` (false when the search stopped at its deadline) and the ``steps``, where a
    capped enumeration says "capped" in its "alternatives" step.
    """
    return update.certain and not any(s.criterion == "alternatives" and "capped" in s.reason
                                      for s in update.steps)
