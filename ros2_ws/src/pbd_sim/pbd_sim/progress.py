"""
Progress bars for the long runs: experiments, comparisons and benchmarks.

One tqdm bar on stderr, shown only while stderr is a terminal (tqdm's ``disable=None``):
a person watching ``pbd experiment table2`` sees how far it is and how long is left, and
a log file, a pipe or a test's captured output gets nothing, so stdout (the results) and
stderr (the errors) of a run read the same as before. Every long command uses these
two (the experiments through :class:`pbd_sim.experiments.runner.Workers`), so they all
look and behave alike.
"""
from __future__ import annotations

import sys
from typing import Iterable, Iterator, TypeVar

from tqdm import tqdm

T = TypeVar("T")


def bar(total: int | None = None, desc: str = "", unit: str = "run") -> tqdm:
    """Make a progress bar on stderr (disabled unless stderr is a terminal); close it after."""
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, disable=None,
                dynamic_ncols=True, leave=True)


def track(items: Iterable[T], total: int | None = None, desc: str = "",
          unit: str = "run") -> Iterator[T]:
    """Yield the items of ``items`` as they come, counted on a :func:`bar` of ``total``."""
    with bar(total, desc, unit) as shown:
        for item in items:
            yield item
            shown.update()
