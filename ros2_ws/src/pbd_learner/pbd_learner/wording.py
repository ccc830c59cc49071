"""How messages for people word a count: "1 suspect", "2 suspects"."""


def count(n: int, noun: str) -> str:
    """``n`` and ``noun``, plural unless ``n`` is 1 (regular English plurals only)."""
    return f"{n} {noun}{'' if n == 1 else 's'}"
