"""The learner's session: stored demonstrations and answers, the learner rebuilt from them,
and the question it asks.

This is what the learner node adapts to ROS 2 (messages in, models out); it imports no
rclpy, so tests and tools use it directly. Every accepted demonstration and answer is
written to the :class:`~pbd_learner.demonstration_store.DemonstrationStore` before it
counts, and :meth:`LearningSession.rebuild` replays the store in order, so a restarted
session (or one whose strategy changed) has the same model and the same open question.
"""
from __future__ import annotations

from typing import Sequence

from .dataset import DatasetError
from .demonstration_store import DemonstrationStore
from .questions import Answer, Question, QuestionPolicy
from .refinement import IncrementalLearner, Update
from .strategies import make_strategy


class QuestionError(ValueError):
    """An answer to a question that is not the open one; nothing changed."""


class LearningSession:
    """See the module docstring. ``strategy`` is a strategy name (ValueError if unknown)."""

    def __init__(self, store: DemonstrationStore, strategy: str = "paper",
                 policy: QuestionPolicy = QuestionPolicy()):
        self.store = store
        self.policy = policy
        self.rebuild(strategy)

    # ------------------------------------------------------------------ state
    @property
    def update(self) -> Update | None:
        """The newest update (None before the first demonstration)."""
        return self.learner.last

    @property
    def strategy(self) -> str:
        return self.learner.strategy_name

    def answers(self) -> list[Answer]:
        return [Answer(n, f, m) for n, f, m in self.store.answers()]

    def rebuild(self, strategy: str) -> None:
        """A learner fed every stored demonstration and answer, in their order (answers
        are skipped by strategies that take none); ValueError (nothing changed) for an
        unknown strategy."""
        make_strategy(strategy)
        stored = list(self.store)
        answers_after: dict[int, list[Answer]] = {}
        for a in self.answers():
            answers_after.setdefault(a.after_demonstrations, []).append(a)
        learner = IncrementalLearner(strategy)
        for n, d in enumerate(stored, start=1):
            learner.add_demonstration(d.feature_names, d.rows, d.labels)
            if learner.strategy.takes_feature_answers:
                for a in answers_after.get(n, []):
                    learner.tell(a.feature, a.matters)
        self.learner = learner
        self.last_demonstration_id = stored[-1].demonstration_id if stored else ""
        self.question = self._question()

    def set_policy(self, policy: QuestionPolicy) -> bool:
        """Ask under ``policy`` from now on; True when that opens, changes or withdraws the
        open question."""
        self.policy = policy
        before, self.question = self.question, self._question()
        return before != self.question

    def _question(self) -> Question | None:
        return self.policy.question(self.learner, self.answers(), len(self.store))

    # ------------------------------------------------------------------ input
    def add_demonstration(self, demonstration_id: str, feature_names: Sequence[str],
                          rows: Sequence[Sequence[str]], labels: Sequence[int]) -> Update | None:
        """Learn from a demonstration and store it; None when its id was learnt before
        (a demonstration delivered twice counts once). DatasetError (nothing changed)
        for a malformed one."""
        if not demonstration_id:
            raise DatasetError("a demonstration needs an id")
        if demonstration_id in self.store:
            return None
        update = self.learner.add_demonstration(feature_names, rows, labels)
        self.store.add(demonstration_id, feature_names, rows, labels)
        self.last_demonstration_id = demonstration_id
        self.question = self._question()
        return update

    def answer(self, question_id: str, matters: bool) -> Update:
        """The instructor's answer to the open question; QuestionError (nothing changed)
        when ``question_id`` is not the open question, ValueError when the learner
        cannot use it."""
        open_q = self.question
        if open_q is None or question_id != open_q.question_id:
            raise QuestionError(f"no open question {question_id or '(empty id)'}"
                                + (f" (open: {open_q.question_id})" if open_q
                                   else " (none is open)"))
        update = self.learner.tell(open_q.feature, matters)
        self.store.add_answer(open_q.feature, matters)
        self.question = self._question()
        return update
