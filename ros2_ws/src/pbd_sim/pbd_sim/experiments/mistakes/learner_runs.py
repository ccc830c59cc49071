"""
One learning strategy on one (condition, task, seed): its runs, timed updates and questions.

:func:`run_learner` feeds the erring instructor's demonstrations to a strategy and records,
after each, whether the reported subset is the true set (and certain), the suspects and the
answers given (``robust+ask``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import time

from pbd_learner.active import choose_feature_question
from pbd_learner.refinement import IncrementalLearner, Update

from .conditions import CERTAIN, Condition, DETECT_AT
from .instructor import ErringInstructor
from ..recovery import enumeration_complete
from ... import matching_task as mt


@dataclass
class Clock:
    """
    The learner updates of a run.

    How many, their total and longest duration (seconds), which update (1-based) was the
    longest, and how many were cut short (stopped at the search limit: not ``certain``).
    """

    updates: int = 0
    seconds: float = 0.0
    slowest: float = 0.0
    slowest_update: int = 0
    cut_short: int = 0

    def time(self, call, *args):
        """``call(*args)``, timed."""
        t0 = time.perf_counter()
        out = call(*args)
        took = time.perf_counter() - t0
        self.updates += 1
        self.seconds += took
        self.cut_short += not getattr(out, "certain", True)
        if took > self.slowest:
            self.slowest, self.slowest_update = took, self.updates
        return out


@dataclass
class Run:
    """
    One learner (or detector) on one (condition, task, seed).

    Per demonstration n (index n - 1): ``reported`` (the subset is the true set),
    ``certain`` (``exact``/``robust``: and no other subset is optimal, the enumeration
    complete), ``suspects`` and ``false_suspects`` (robust: suspected placements; those that
    were not mistakes). ``clock``: every learner update (demonstrations and answers).
    ``mistakes``: [demonstration number, demonstration id, block id] of every wrong
    placement; ``flagged``: the detector's flagged placements after :data:`DETECT_AT`
    demonstrations, most suspicious first (None: not a detector).
    """

    condition: str
    learner: str
    task: str
    seed: int
    reported: list[bool] = field(default_factory=list)
    certain: list[bool] = field(default_factory=list)
    suspects: list[int] = field(default_factory=list)
    false_suspects: list[int] = field(default_factory=list)
    clock: Clock = field(default_factory=Clock)
    mistakes: list[list] = field(default_factory=list)
    flagged: list[list[str]] | None = None
    placement_questions: int = 0
    feature_questions: int = 0

    def observe(self, update: Update, truth: set[str], wrong: set[tuple[str, str]],
                certain: bool) -> None:
        """Record the state after one demonstration (and its answers)."""
        self.reported.append(set(update.subset) == truth)
        if certain:
            self.certain.append(self.reported[-1] and not update.alternatives
                                and enumeration_complete(update))
        if self.learner.startswith("robust"):      # the others never suspect
            self.suspects.append(len(update.suspects))
            self.false_suspects.append(sum((s.demonstration_id, s.block_id) not in wrong
                                           for s in update.suspects))


@dataclass
class Asked:
    """What the robot has asked about: placements (demonstration id, block id), features."""

    placements: set = field(default_factory=set)
    features: set = field(default_factory=set)


def run_learner(condition: Condition, learner: str, task: str, seed: int, *,
                questions: int = 2, observer=None) -> Run:
    """
    One of :data:`STRATEGY_LEARNERS` on ``condition.demos`` demonstrations.

    ``observer``: how the demonstrations are seen (:class:`.instructor.ErringInstructor`).
    """
    strategy = learner.split("+")[0]
    teacher = ErringInstructor(condition, task, seed, observer)
    truth = set(teacher.rule.relevant_features)
    model = IncrementalLearner(strategy, **condition.strategy_params(strategy))
    run = Run(condition.name, learner, task, seed)
    asked = Asked()
    for n in range(1, condition.demos + 1):
        update = run.clock.time(model.add_record, teacher.next_record())
        if learner.endswith("+ask"):
            update = answer_questions(model, update, teacher, run, asked, questions)
        wrong = {(d, b) for _, d, b in teacher.mistakes}
        run.observe(update, truth, wrong, strategy in CERTAIN)
        if learner == "robust" and n == min(DETECT_AT, condition.demos):
            run.flagged = [[s.demonstration_id, s.block_id] for s in update.suspects]
    run.mistakes = [list(m) for m in teacher.mistakes]
    return run


def answer_questions(model: IncrementalLearner, update: Update, teacher: ErringInstructor,
                     run: Run, asked: Asked, budget: int) -> Update:
    """
    Give up to ``budget`` truthful answers after one demonstration; return the newest update.

    First about the most confident suspect not asked about before (while there is one), then about
    the feature that splits the optimal subsets most evenly (while several are optimal).
    """
    truth = set(teacher.rule.relevant_features)
    for _ in range(budget):
        suspect = next((s for s in update.suspects
                        if (s.demonstration_id, s.block_id) not in asked.placements), None)
        if suspect is not None:
            key = (suspect.demonstration_id, suspect.block_id)
            asked.placements.add(key)
            update = run.clock.time(model.tell_placement, *key, teacher.was_mistake(*key))
            run.placement_questions += 1
            continue
        if not update.alternatives:
            break
        feature = choose_feature_question([update.subset, *update.alternatives],
                                          mt.FEATURE_NAMES, asked.features)
        if feature is None:
            break
        asked.features.add(feature)
        update = run.clock.time(model.tell, feature, feature in truth)
        run.feature_questions += 1
    return update
