"""The question policy: when the robot asks the instructor, which question, under which id.

While several feature subsets fit every demonstration, the learner may ask "does feature
F matter?" for the feature that splits the candidates most evenly
(:func:`pbd_learner.active.choose_feature_question`). The answer is used at once
(:meth:`~pbd_learner.refinement.IncrementalLearner.tell`) and kept with the
demonstrations, so a replay asks and answers the same way.

The policy, in one place (:meth:`QuestionPolicy.question`):

- ask only when asking is on (``ask_features``), the strategy takes feature answers, the
  newest update has alternatives, and some feature not asked about yet splits them;
- at most ``max_questions`` answers after each demonstration, so a session cannot ask
  forever (0 asks none);
- the id of the next question is ``question-NNN``, NNN = answers so far + 1: a learner
  rebuilt from its store gives an open question the same id again.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

from .active import choose_feature_question

if TYPE_CHECKING:
    from .refinement import IncrementalLearner


@dataclass(frozen=True)
class Answer:
    """A stored answer: after how many demonstrations, about which feature, and what."""

    after_demonstrations: int
    feature: str
    matters: bool


@dataclass(frozen=True)
class Question:
    """An open question: "does ``feature`` matter?"."""

    question_id: str
    feature: str
    reason: str


@dataclass(frozen=True)
class QuestionPolicy:
    """When to ask (see the module docstring)."""

    ask_features: bool = False
    max_questions: int = 2

    def __post_init__(self):
        if int(self.max_questions) < 0:
            raise ValueError(f"max_questions cannot be negative, got {self.max_questions}")

    def question(self, learner: "IncrementalLearner", answers: Sequence[Answer],
                 n_demonstrations: int) -> Question | None:
        """The question to ask now, or None (see the module docstring)."""
        update = learner.last
        if (not self.ask_features or update is None or not update.alternatives
                or not learner.strategy.takes_feature_answers):
            return None
        since_demonstration = sum(a.after_demonstrations == n_demonstrations for a in answers)
        if since_demonstration >= self.max_questions:
            return None
        feature = choose_feature_question([update.subset, *update.alternatives],
                                          learner.data.feature_names,
                                          {a.feature for a in answers})
        if feature is None:
            return None
        n = len(update.alternatives) + 1
        return Question(f"question-{len(answers) + 1:03d}", feature,
                        f"{n} subsets fit every demonstration; the answer about {feature} "
                        f"tells them apart best")
