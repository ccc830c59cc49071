"""Bounded memory for long sessions: keep the newest entries of a mapping, drop the rest."""
from __future__ import annotations

from typing import MutableMapping


def keep_newest(mapping: MutableMapping, limit: int) -> list:
    """
    Drop the oldest keys of ``mapping`` beyond ``limit``; return the dropped keys.

    "Oldest" is insertion order (a ``dict``'s): a node that re-inserts a key it updates
    (``pop`` then set) keeps it as the newest. A node that keeps an entry per model or per
    execution calls this after each insertion, so its memory and its state file stay the
    same size however long the session runs.
    """
    dropped = []
    while len(mapping) > limit:
        key = next(iter(mapping))
        del mapping[key]
        dropped.append(key)
    return dropped
