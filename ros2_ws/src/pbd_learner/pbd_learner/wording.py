"""How messages for people word a count: "1 suspect", "2 suspects"."""


def count(n: int, noun: str) -> str:
    """``n`` and ``noun``, plural unless ``n`` is 1 (regular English plurals only)."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def known(items, most: int = 8) -> str:
    """
    List ``items`` for a refusal's "(known: ...)": all of them, or the first and last few.

    A node that keeps dozens of ids names a handful and how many there are, so the
    message stays readable on one status line. "none yet" when there are none.
    """
    items = [str(i) for i in items]
    if not items:
        return "none yet"
    if len(items) <= most:
        return ", ".join(items)
    half = most // 2
    return (", ".join(items[:half]) + f", ... ({len(items) - 2 * half} more), "
            + ", ".join(items[-half:]))
