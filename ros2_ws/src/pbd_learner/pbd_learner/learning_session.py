"""
The learner's session.

The stored record of teaching, the learner rebuilt from it, and the question it asks.

This is what the learner node adapts to ROS 2 (messages in, models out); it imports no
rclpy, so tests and tools use it directly. Every accepted demonstration, every answer
and every retraction is written to the
:class:`~pbd_learner.demonstration_store.DemonstrationStore` before it counts, and
:meth:`LearningSession.rebuild` replays the store in order: a restarted session (or one
whose strategy changed, or after a retraction) has the same model and the same open
question as one that saw it all live.

Replay: the demonstrations in arrival order, without what is retracted now (a whole
demonstration, or the instances of one placement), each followed by the answers given
after it: a feature answer goes to the strategy's ``tell``, a placement answer to its
``tell_placement`` (``mistake``: left out; ``intended``: kept as hard evidence), a skip
only marks the question as asked. Answers a strategy cannot use are kept for one that
can.

A strategy with a deadline (``takes_deadline``: ``robust``) gets the session's
``deadline`` for every update, replays included; an update that reached it reports its
model as not certain, and a replay may then carry on further than the live update did.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Sequence

from pbd_tools.bounded import cut, quote, QUOTE_CHARS

from .dataset import DatasetError
from .demonstration_store import (DemonstrationStore, StoredAnswer, StoredDemonstration,
                                  without_retracted)
from .questions import ANSWERS, FEATURE, PLACEMENT, Question, QuestionPolicy
from .refinement import IncrementalLearner, Update
from .strategies import make_strategy
from .wording import count


class QuestionError(ValueError):
    """An answer to a question that is not open, or not an answer to it; nothing changed."""


class RetractionError(ValueError):
    """A retraction or restoration that cannot be done; nothing changed."""


@dataclass(frozen=True)
class PlacementView:
    """One block of a demonstration as the session sees it."""

    block_id: str
    place_id: str
    retracted: bool
    suspected: bool
    suggested_place_id: str = ""
    confidence: float = 0.0
    answer: str = ""              # the instructor's answer about it, if asked


@dataclass(frozen=True)
class DemonstrationView:
    """A stored demonstration: retracted or not, and its placements."""

    demonstration_id: str
    instructor: str
    scene_id: str
    retracted: bool
    placements: tuple[PlacementView, ...]


class LearningSession:
    """See the module docstring. ``strategy`` is a strategy name (ValueError if unknown)."""

    def __init__(self, store: DemonstrationStore, strategy: str = "paper",
                 policy: QuestionPolicy = QuestionPolicy(), deadline: float | None = None):
        self.store = store
        self.policy = policy
        self.deadline = deadline
        self.rebuild(strategy)

    # ------------------------------------------------------------------ state
    @property
    def update(self) -> Update | None:
        """Return the newest update, or None before the first demonstration learnt."""
        return self.learner.last

    @property
    def strategy(self) -> str:
        return self.learner.strategy_name

    def rebuild(self, strategy: str) -> None:
        """
        Rebuild the learner by replaying the store (see the module docstring).

        ValueError (nothing changed) for an unknown strategy.
        """
        params = ({"deadline": self.deadline}
                  if make_strategy(strategy).takes_deadline else {})
        answers = self.store.answers()
        retracted = self.store.retracted()
        learner = IncrementalLearner(strategy, **params)
        last_id = ""
        for n, demo_id in enumerate(self.store.ids(), start=1):
            # One retracted whole is not read at all: the store keeps every retracted
            # demonstration, so reading them made each rebuild's peak memory grow with
            # the store. It still counts for the answers given after it (n).
            d = None if (demo_id, "") in retracted else self.store.get(demo_id)
            record = None if d is None else without_retracted(d, retracted)
            if record is not None:
                learner.add_demonstration(d.feature_names, record[0], record[1],
                                          demonstration_id=d.demonstration_id,
                                          blocks=record[2], places=record[3])
                last_id = d.demonstration_id
            for a in answers:
                if a.after_demonstrations == n and learner.last is not None:
                    _tell(learner, a)
        self.learner = learner
        self.last_demonstration_id = last_id
        self.question = self._question()

    def set_deadline(self, deadline: float | None) -> None:
        """Give the strategy ``deadline`` seconds per update from now on (if it takes one)."""
        self.deadline = deadline
        if self.learner.strategy.takes_deadline:
            self.learner.strategy.deadline = deadline

    def set_policy(self, policy: QuestionPolicy) -> bool:
        """
        Ask under ``policy`` from now on.

        True when that opens, changes or withdraws the open question.
        """
        self.policy = policy
        before, self.question = self.question, self._question()
        return before != self.question

    def _question(self) -> Question | None:
        """
        Return the policy's question now, under its id.

        A question id names one question for good, so an answer can never reach another
        question than the one it was given for. A question about a subject (a feature,
        a placement) asked before and not answered comes back under its old id (after a
        new model, a retraction, a restart); any other question gets the next id,
        recorded in the store before anyone can see it.
        """
        answers = self.store.answers()
        q = self.policy.question(self.learner, answers, len(self.store))
        if q is None:
            return None
        answered = {a.question_id for a in answers}
        for asked in reversed(self.store.questions()):
            if asked.subject == q.subject and asked.kind == q.kind \
                    and asked.question_id not in answered:
                return dataclasses.replace(q, question_id=asked.question_id)
        record = self.store.add_question(q.kind, feature=q.feature,
                                         demonstration_id=q.demonstration_id,
                                         block_id=q.block_id)
        return dataclasses.replace(q, question_id=record.question_id)

    # ------------------------------------------------------------------ input
    def add_demonstration(self, demonstration_id: str, feature_names: Sequence[str],
                          rows: Sequence[Sequence[str]], labels: Sequence[int], *,
                          blocks: Sequence[str] | None = None,
                          places: Sequence[str] | None = None, instructor: str = "",
                          scene_id: str = "") -> Update | None:
        """
        Learn from a demonstration and store it.

        None when its id was learnt before (a demonstration delivered twice counts once).
        DatasetError (nothing changed) for a malformed one, and for a second demonstration
        of a scene (another id, the same non-empty ``scene_id``): a copy of a stored
        demonstration under a new id would count twice. A scene stays demonstrated when
        its demonstration is retracted (restore it, or demonstrate a new scene: every
        reset of the world gives a new scene id), and across restarts (the store keeps
        it), as the observer has it.
        """
        if not demonstration_id:
            raise DatasetError("a demonstration needs an id")
        if demonstration_id in self.store:
            return None
        if scene_id and (other := self.store.demonstration_of_scene(scene_id)) is not None:
            retracted = " (retracted; restore it instead)" if (
                (other, "") in self.store.retracted()) else ""
            raise DatasetError(f"scene {scene_id} is demonstrated already, by {other}"
                               f"{retracted}: one demonstration per scene")
        update = self.learner.add_demonstration(feature_names, rows, labels,
                                                demonstration_id=demonstration_id,
                                                blocks=blocks, places=places)
        self.store.add(demonstration_id, feature_names, rows, labels, blocks=blocks,
                       places=places, instructor=instructor, scene_id=scene_id)
        self.last_demonstration_id = demonstration_id
        self.question = self._question()
        return update

    def answer(self, question_id: str, answer: str) -> tuple[Update | None, str]:
        """
        Take the instructor's answer to the open question.

        Returns the new update (None for a skip) and a sentence saying what changed. QuestionError
        (nothing changed) when ``question_id`` is not open or ``answer`` is not one of its answers.
        """
        q = self.question
        if q is None or question_id != q.question_id:
            asked = cut(question_id, QUOTE_CHARS) if question_id else "(empty id)"
            raise QuestionError(f"no open question {asked}"
                                + (f" (open: {q.question_id})" if q else " (none is open)"))
        if answer not in ANSWERS[q.kind]:
            raise QuestionError(f"{quote(answer)} does not answer {q.question_id} (a {q.kind} "
                                f"question): answer {', '.join(ANSWERS[q.kind])}")
        record = StoredAnswer(len(self.store), q.question_id, q.kind, answer, q.feature,
                              q.demonstration_id, q.block_id)
        update = _tell(self.learner, record) if answer != "skip" else None
        self.store.add_answer(q.question_id, q.kind, answer, feature=q.feature,
                              demonstration_id=q.demonstration_id, block_id=q.block_id)
        self.question = self._question()
        what = (f"{q.feature} {'matters' if answer == 'yes' else 'does not matter'}"
                if q.kind == FEATURE and answer != "skip" else
                f"{q.block_id} of {q.demonstration_id} was "
                f"{'a mistake (left out)' if answer == 'mistake' else 'intended (kept)'}"
                if answer != "skip" else f"{q.question_id} skipped")
        if update is not None:
            what += (f"; now subset [{', '.join(update.subset)}], "
                     f"{count(len(update.alternatives), 'alternative')}, "
                     f"{count(len(update.suspects), 'suspect')}")
        return update, what

    def retract(self, demonstration_id: str, block_id: str = "", *,
                restore: bool = False) -> tuple[bool, str]:
        """
        Retract a demonstration (``block_id`` "") or one placement of it, or restore it.

        The store keeps the record and the learner is rebuilt. Returns (changed, a sentence saying
        what happened).

        Idempotent: retracting what is retracted already (or a placement of a retracted
        demonstration), or restoring what was restored already, changes nothing and says
        so (``changed`` False). RetractionError (nothing changed) for an unknown id or
        block, and for restoring what was never retracted.
        """
        stored = self.store.get(demonstration_id)
        if stored is None:
            known = len(self.store)
            raise RetractionError(f"unknown demonstration {quote(demonstration_id)} ("
                                  + (f"{known} stored: pbd demos lists them)" if known
                                     else "none stored)"))
        blocks = set(stored.blocks or ())
        if block_id and block_id not in blocks:
            raise RetractionError(f"demonstration {demonstration_id} has no block "
                                  f"{quote(block_id)} (blocks: "
                                  f"{', '.join(sorted(blocks)) or 'none'})")
        what = f"{block_id} of {demonstration_id}" if block_id else demonstration_id
        now = self.store.retracted()
        if restore:
            if (demonstration_id, block_id) not in now:
                ever = any((r.demonstration_id, r.block_id) == (demonstration_id, block_id)
                           for r in self.store.retractions())
                if not ever:
                    raise RetractionError(f"{what} was never retracted: nothing to restore")
                return False, f"{what} is restored already: nothing changed"
        else:
            if (demonstration_id, block_id) in now:
                return False, f"{what} is retracted already: nothing changed"
            if block_id and (demonstration_id, "") in now:
                return False, (f"the whole of {demonstration_id} is retracted already: "
                               "nothing changed")
        self.store.add_retraction(demonstration_id, block_id, not restore)
        self.rebuild(self.strategy)
        return True, f"{what} {'restored' if restore else 'retracted'}"

    # ------------------------------------------------------------------ views
    def history(self) -> list[DemonstrationView]:
        """
        Every stored demonstration with its placements.

        Retracted, suspected (with the suggestion and confidence), and the instructor's answer
        about it.
        """
        retracted = self.store.retracted()
        suspects = {(s.demonstration_id, s.block_id): s
                    for s in (self.update.suspects if self.update else ())}
        answered = {(a.demonstration_id, a.block_id): a.answer
                    for a in self.store.answers() if a.kind == PLACEMENT}
        out = []
        for d in self.store.outlines():
            whole = (d.demonstration_id, "") in retracted
            placements = []
            for block, place in _placements(d):
                key = (d.demonstration_id, block)
                s = suspects.get(key)
                placements.append(PlacementView(
                    block, place, whole or key in retracted, s is not None,
                    s.suggested_place_id if s else "", s.confidence if s else 0.0,
                    answered.get(key, "")))
            out.append(DemonstrationView(d.demonstration_id, d.instructor, d.scene_id, whole,
                                         tuple(placements)))
        return out


def _tell(learner: IncrementalLearner, a: StoredAnswer) -> Update | None:
    """Give ``learner`` a stored answer it can use (None when it cannot)."""
    if a.answer == "skip":
        return None
    if a.kind == FEATURE and learner.strategy.takes_feature_answers:
        return learner.tell(a.feature, a.answer == "yes")
    if (a.kind == PLACEMENT and learner.strategy.takes_placement_answers
            and learner.data.unit_of(a.demonstration_id, a.block_id) is not None):
        return learner.tell_placement(a.demonstration_id, a.block_id, a.answer == "mistake")
    return None


def _placements(d: StoredDemonstration) -> list[tuple[str, str]]:
    """(block id, the place it was put on) of every block of ``d``, in order."""
    if d.blocks is None:
        return []
    put: dict[str, str] = {}
    for i, block in enumerate(d.blocks):
        put.setdefault(block, "")
        if d.labels[i] == 1 and d.places is not None:
            put[block] = d.places[i]
    return list(put.items())
