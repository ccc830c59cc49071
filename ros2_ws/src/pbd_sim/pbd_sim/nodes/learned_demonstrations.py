"""
The demonstrations the learner learns from, as another node mirrors them.

The proposer scores candidate scenes on the learner's data. It hears the same
demonstrations, and the learner's ``history`` says what of them is left out now: a
demonstration retracted whole, or one placement of it (retracted, or answered
"mistake"). :class:`LearnedDemonstrations` keeps the demonstrations and builds the
:class:`~pbd_learner.dataset.Dataset` of what is left, in arrival order, as the learner's
replay does (:func:`pbd_learner.demonstration_store.without_retracted`): a mistake that
was taken back no longer steers the proposals.

Its memory is bounded by the demonstrations that count: one retracted whole is kept
only among the newest ``retracted_kept`` retracted ones (so that a restoration brings it
back); an older one is forgotten, and restoring it later is reported as not held.
"""
from __future__ import annotations

from typing import Iterable

from pbd_learner.dataset import Dataset, DatasetError
from pbd_learner.demonstration_store import without_retracted
from pbd_learner.schema import DemonstrationInput
from pbd_tools.bounded import keep_newest

RETRACTED_KEPT = 32


class LearnedDemonstrations:
    """See the module docstring."""

    def __init__(self, retracted_kept: int = RETRACTED_KEPT):
        self.retracted_kept = retracted_kept
        self.held: dict[str, DemonstrationInput] = {}        # what counts, in arrival order
        self.retracted: dict[str, DemonstrationInput] = {}   # retracted whole, newest last
        self.forgotten: set[str] = set()     # ids of retracted ones dropped from memory
        self.order: list[str] = []           # the learner's order of its demonstrations
        self.left_out: frozenset[tuple[str, str]] = frozenset()
        self.data: Dataset | None = None

    def __contains__(self, demonstration_id: str) -> bool:
        return demonstration_id in self.held or demonstration_id in self.retracted

    def add(self, demo: DemonstrationInput) -> None:
        """
        Take a new demonstration (its id not taken before).

        DatasetError (nothing changed) when it does not fit the data: other features,
        bad labels; or for a second demonstration of a scene, as the learner refuses it
        (:meth:`pbd_learner.learning_session.LearningSession.add_demonstration`).
        """
        other = next((d.demonstration_id for d in [*self.held.values(), *self.retracted.values()]
                      if demo.scene_id and d.scene_id == demo.scene_id), None)
        if other is not None:
            raise DatasetError(f"scene {demo.scene_id} is demonstrated already, by {other}: "
                               "one demonstration per scene")
        data = self.data if self.data is not None else Dataset.empty(demo.feature_names)
        data.validate(demo.feature_names, demo.rows, demo.labels, demo.blocks, demo.places)
        if (demo.demonstration_id, "") in self.left_out:   # a latched one, after a restart
            self._retract(demo)
            return
        self.held[demo.demonstration_id] = demo
        self.data = self._append(data, demo)

    def follow(self, order: Iterable[str], left_out: Iterable[tuple[str, str]]) -> list[str]:
        """
        Take the learner's history: its demonstrations in order and what is left out now.

        ``left_out`` holds (demonstration id, block id) pairs, block id "" for a whole
        demonstration. Rebuilds the data when that changed. Returns the restored
        demonstrations that were forgotten (the data goes on without them), each once.
        """
        self.order = list(order)
        left_out = frozenset(left_out)
        if left_out == self.left_out:
            return []
        self.left_out = left_out
        whole = {d for d, block in left_out if not block}
        for demo_id in [d for d in self.held if d in whole]:
            self._retract(self.held.pop(demo_id))
        for demo_id in [d for d in self.retracted if d not in whole]:
            self.held[demo_id] = self.retracted.pop(demo_id)
        lost = sorted(d for d in self.forgotten if d not in whole)
        self.forgotten.difference_update(lost)
        self._rebuild()
        return lost

    def _retract(self, demo: DemonstrationInput) -> None:
        """Keep ``demo`` among the retracted ones; forget the oldest beyond the bound."""
        self.retracted[demo.demonstration_id] = demo
        self.forgotten.update(keep_newest(self.retracted, self.retracted_kept))

    def _rebuild(self) -> None:
        """Build the data of what is held, in the learner's order (newer arrivals last)."""
        rank = {d: i for i, d in enumerate(self.order)}
        demos = sorted(self.held.values(),
                       key=lambda d: rank.get(d.demonstration_id, len(rank)))
        # sorted() is stable: demonstrations the history does not list yet keep arrival order
        self.held = {d.demonstration_id: d for d in demos}
        data = None
        for demo in demos:
            data = self._append(data or Dataset.empty(demo.feature_names), demo)
        self.data = data

    def _append(self, data: Dataset, demo: DemonstrationInput) -> Dataset:
        """Append what is left of ``demo`` to ``data`` (all of it may be left out)."""
        record = without_retracted(demo, self.left_out)
        if record is not None:
            rows, labels, blocks, places = record
            data.append(demo.feature_names, rows, labels, demonstration_id=demo.demonstration_id,
                        blocks=blocks, places=places)
        return data
