"""
``jmi``: interaction-aware forward selection plus the paper's backward selection.

The loop of Fig. 2 is the paper's, unchanged
(:class:`~pbd_learner.strategies.paper.PaperStrategy`): the subset is grown when the previous
model failed on the new demonstration (or on the
first one) and pruned by the paper's SU/Markov-blanket SBS while training accuracy stays at
100%. Only the forward criterion differs:
:func:`~pbd_learner.interaction_selection.interaction_forward_select` adds complementary
*pairs* that CMIM cannot see.
"""
from __future__ import annotations

from .paper import PaperStrategy
from ..interaction_selection import interaction_forward_select


class JMIStrategy(PaperStrategy):
    """Pair-aware SFS / SU-SBS refinement (``--strategy jmi``)."""

    name = "jmi"
    forward = staticmethod(interaction_forward_select)
