"""
The question policy: when the robot asks the instructor, which question, under which id.

Two kinds of question, decided after every update (:meth:`QuestionPolicy.question`):

- **placement**: "In demonstration D you put b0 on p2; everything else says p1. Was that
  a mistake?", about the most confident suspect of a strategy that suspects placements
  (``robust``); when equally cheap explanations suspect different placements, the
  question names them (:func:`placement_question_text`). Answers: ``mistake`` (the
  placement is left out), ``intended`` (it is kept as hard evidence, never suspected
  again), ``skip``.
- **feature**: "Does feature F matter?" while several feature subsets fit every
  demonstration, for the feature that splits them most evenly
  (:func:`pbd_learner.active.choose_feature_question`). Answers: ``yes``, ``no``,
  ``skip``.

The policy, in one place:

- suspects first (``ask_suspects``, on by default: one wrong placement can spoil
  everything the robot learnt), then features (``ask_features``, off by default); only
  when the strategy takes that kind of answer; never twice about the same placement or
  feature (a skipped one included);
- at most ``max_questions`` answers after each demonstration, so a session cannot ask
  forever (0 asks none);
- the policy decides *what* to ask; the session gives it its id (``question-NNN``,
  recorded in the store when first asked, never given to another question; see
  :meth:`pbd_learner.learning_session.LearningSession.question`).

Answers are kept with the demonstrations (:mod:`pbd_learner.learning_session`), so a
replay asks and answers the same way.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, TYPE_CHECKING

from .active import choose_feature_question
from .demonstration_store import AboutSubject
from .wording import count

if TYPE_CHECKING:
    from .demonstration_store import StoredAnswer
    from .refinement import IncrementalLearner
    from .strategies import Suspect

FEATURE, PLACEMENT = "feature", "placement"
ANSWERS = {FEATURE: ("yes", "no", "skip"), PLACEMENT: ("mistake", "intended", "skip")}


@dataclass(frozen=True)
class Question(AboutSubject):
    """An open question; the placement fields are set for a placement question."""

    question_id: str
    kind: str
    text: str
    reason: str
    feature: str = ""
    demonstration_id: str = ""
    block_id: str = ""
    place_id: str = ""
    suggested_place_id: str = ""
    confidence: float = 0.0


RIVALS_NAMED = 3   # a tie's question names at most this many other placements


def _evidence(s: "Suspect") -> str:
    return (f"everything else says {s.suggested_place_id}" if s.suggested_place_id
            else "nothing else names a place for it")


def placement_question_text(s: "Suspect", suspects: Sequence["Suspect"]) -> str:
    """
    Word the question about suspect ``s``, naming its rivals when explanations tie.

    With no rival: "In demonstration D you put b0 on p2; everything else says p1. Was that
    a mistake?". With rivals (equally cheap explanations that suspect other placements
    instead), the question says that one of them is wrong, and asks about ``s``: "One of
    these placements is wrong: in demonstration D you put b0 on p1 (everything else says
    p0), or in demonstration E you put b4 on p0 (everything else says p1). Was it b0 on
    p1 in D?".
    """
    if not s.rivals:
        return (f"In demonstration {s.demonstration_id} you put {s.block_id} on "
                f"{s.place_id}; {_evidence(s)}. Was that a mistake?")
    by_key = {(r.demonstration_id, r.block_id): r for r in suspects}
    rivals = [by_key[k] for k in s.rivals if k in by_key]
    named = [f"in demonstration {r.demonstration_id} you put {r.block_id} on {r.place_id} "
             f"({_evidence(r)})" for r in [s] + rivals[:RIVALS_NAMED]]
    more = len(rivals) - RIVALS_NAMED
    listed = ", or ".join(named) + (f", or {count(more, 'other placement')}" if more > 0
                                    else "")
    return (f"One of these placements is wrong: {listed}. Was it {s.block_id} on "
            f"{s.place_id} in {s.demonstration_id}?")


@dataclass(frozen=True)
class QuestionPolicy:
    """When to ask (see the module docstring)."""

    ask_features: bool = False
    ask_suspects: bool = True
    max_questions: int = 2

    def __post_init__(self):
        if int(self.max_questions) < 0:
            raise ValueError(f"max_questions cannot be negative, got {self.max_questions}")

    def question(self, learner: "IncrementalLearner", answers: Sequence["StoredAnswer"],
                 n_demonstrations: int) -> Question | None:
        """Return the question to ask now (with no id yet), or None (see the module docstring)."""
        update = learner.last
        if update is None:
            return None
        if sum(a.after_demonstrations == n_demonstrations for a in answers) >= self.max_questions:
            return None
        asked = {(a.kind, a.subject) for a in answers}
        question_id = ""   # given by the session
        if self.ask_suspects and learner.strategy.takes_placement_answers:
            for s in update.suspects:
                if (PLACEMENT, (s.demonstration_id, s.block_id)) in asked:
                    continue
                return Question(
                    question_id, PLACEMENT, placement_question_text(s, update.suspects),
                    (f"equally cheap explanations of the demonstrations suspect different "
                     f"placements (confidence {s.confidence:.2f})" if s.rivals else
                     f"the cheapest explanation of the demonstrations suspects it "
                     f"(confidence {s.confidence:.2f})"),
                    demonstration_id=s.demonstration_id, block_id=s.block_id,
                    place_id=s.place_id, suggested_place_id=s.suggested_place_id,
                    confidence=s.confidence)
        if (self.ask_features and update.alternatives
                and learner.strategy.takes_feature_answers):
            feature = choose_feature_question(
                [update.subset, *update.alternatives], learner.data.feature_names,
                {a.feature for a in answers if a.kind == FEATURE})
            if feature is not None:
                n = len(update.alternatives) + 1
                return Question(question_id, FEATURE, f"Does {feature} matter?",
                                f"{n} subsets fit every demonstration; the answer about "
                                f"{feature} tells them apart best", feature=feature)
        return None
