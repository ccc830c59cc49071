"""
The robot's execution of a learned task: decide a place for every block, then carry it out.

The model is anything that scores a (block, place) pair: ``score(block, place) -> float`` in
[0, 1], the fraction of positive training instances the model assigns to the pair (for a
decision tree, the positive fraction of the leaf the pair falls into). The caller adapts its
learner to that callable, so this module knows no learner.

Decision rule (documented, and repeated in every Decision's ``reason``)
-----------------------------------------------------------------------
For each block, in scene order, the places with ``score > threshold`` (default 0.5, i.e. a
strict majority of positive instances) are its *positive* places.

* exactly one positive place: the block goes there;
* several: the block goes to the most confident one (highest score); equal scores are
  broken by place order in the scene (the first wins);
* none: the block stays where it is and the report says so.

A block then counts as not placed, which the instructor's judgment marks as wrong.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
import threading
from typing import Any, Callable, Sequence

from .matching_task import Scene, SceneObject

Score = Callable[[SceneObject, SceneObject], float]


@dataclass(frozen=True)
class Decision:
    """Where the robot will put one block, and why."""

    block_id: str
    place_id: str | None
    score: float | None                  # the chosen place's score (None when staying)
    positives: tuple[str, ...]           # every place predicted positive, in scene order
    scores: tuple[tuple[str, float], ...]  # (place id, score) for every place, in scene order
    reason: str

    @property
    def kind(self) -> str:
        """Return the rule's case that decided: ``unique``, ``most_confident``, ``no_place``."""
        return ("no_place" if self.place_id is None else
                "unique" if len(self.positives) == 1 else "most_confident")

    @property
    def confidence(self) -> float:
        """Return the chosen place's score; for a block that stays, its best place's."""
        return float(self.score if self.score is not None else max(s for _, s in self.scores))


def plan_execution(scene: Scene, score: Score, threshold: float = 0.5) -> list[Decision]:
    """Return a Decision per block by the rule in the module docstring."""
    if not 0.0 <= threshold < 1.0:
        raise ValueError(f"threshold must be in [0, 1), got {threshold}")
    plan = []
    for b in scene.blocks:
        scores = []
        for q in scene.places:
            s = float(score(b, q))
            if not (math.isfinite(s) and 0.0 <= s <= 1.0):
                raise ValueError(f"score({b.id}, {q.id}) = {s!r}; a model score must be a "
                                 f"fraction in [0, 1]")
            scores.append((q.id, s))
        positives = tuple(pid for pid, s in scores if s > threshold)
        if not positives:
            best_pid, best = max(scores, key=lambda t: t[1])  # max keeps the first of ties
            plan.append(Decision(b.id, None, None, (), tuple(scores),
                                 f"{b.id} stays: no place scores above {threshold} "
                                 f"(best {best_pid} at {best:.2f})"))
            continue
        chosen, s_best = max(((pid, s) for pid, s in scores if s > threshold),
                             key=lambda t: t[1])
        if len(positives) == 1:
            reason = f"{b.id} -> {chosen}: the only positive place (score {s_best:.2f})"
        else:
            tied = [pid for pid, s in scores if s == s_best and pid in positives]
            reason = (f"{b.id} -> {chosen}: most confident of {len(positives)} positive places "
                      f"{list(positives)} (score {s_best:.2f}"
                      + (f", tie with {tied[1:]} broken by place order)" if len(tied) > 1
                         else ")"))
        plan.append(Decision(b.id, chosen, s_best, positives, tuple(scores), reason))
    return plan


DONE = "done"   # the phase of a move, or of a block's turn, that is over


class PlanProgress:
    """
    Which blocks of a plan are done, as the world reports the plan's moves.

    The world makes the moves (the plan's blocks with a place) in plan order, in one goal,
    and reports each move's phases, then :data:`DONE` with its outcome; the goal's result
    holds every outcome again. ``report(i, phase, outcome)`` is told of plan block ``i``
    in plan order, once per phase: a move's phases as they come, and ``DONE`` once per
    block, with the move's outcome (None for a block that stays, done at its turn: before
    the next move's outcome, or by :meth:`finish`). A report of a move done already (a
    resent goal answered again) is dropped. The calls may come from several threads;
    ``report`` is called under a lock, so its messages keep their order.
    """

    def __init__(self, plan: Sequence[Decision], report: Callable[[int, str, Any], None]):
        self.plan = list(plan)
        self.moves = [i for i, d in enumerate(self.plan) if d.place_id is not None]
        self.outcomes: list = []   # per block done, in plan order: its move's outcome or None
        self._report = report
        self._lock = threading.Lock()

    def moves_done(self) -> int:
        return sum(self.plan[i].place_id is not None for i in range(len(self.outcomes)))

    def moved(self, number: int, phase: str, outcome: Any = None) -> None:
        """Take the world's report of move ``number`` (1-based): a phase, or DONE."""
        with self._lock:
            finished = self.moves_done()
            if not finished < number <= len(self.moves):
                return
            if phase != DONE:
                self._report(self.moves[number - 1], phase, None)
            elif number - 1 == finished:
                self._through(self.moves[number - 1], outcome)

    def ended(self, outcomes: Sequence[Any]) -> None:
        """Take the outcomes of the world's result (the moves made, in order)."""
        with self._lock:
            for j in range(self.moves_done(), min(len(outcomes), len(self.moves))):
                self._through(self.moves[j], outcomes[j])

    def finish(self) -> None:
        """Every move made: the blocks after the last one, which stay, are done too."""
        with self._lock:
            self._through(len(self.plan) - 1, None)

    def _through(self, upto: int, outcome: Any) -> None:
        while len(self.outcomes) <= upto:
            i = len(self.outcomes)
            done = outcome if i == upto and self.plan[i].place_id is not None else None
            self.outcomes.append(done)
            self._report(i, DONE, done)


def outcome_message(plan: list[Decision], moved: int, handled: list[str],
                    failures: list[str], canceled: bool) -> str:
    """
    Say what an execution of ``plan`` did, as its report's one line.

    ``handled`` are the blocks done (all of the plan's unless ``canceled``), ``moved`` how
    many of them the arm moved, ``failures`` why moves failed; the reason of every handled
    block that stays follows::

        canceled after 2/5 blocks; 1/2 blocks placed; failures: ...; b3 stays: ...
    """
    return ((f"canceled after {len(handled)}/{len(plan)} blocks; " if canceled else "")
            + (f"{moved}/{len(handled)} blocks placed" if handled else "nothing moved")
            + (f"; failures: {'; '.join(failures)}" if failures else "")
            + "".join(f"; {d.reason}" for d in plan
                      if d.place_id is None and d.block_id in handled))


@dataclass
class ExecutionReport:
    """What happened: the plan, every placement attempt and where the blocks ended."""

    decisions: list[Decision]
    results: dict = field(default_factory=dict)      # block id -> PlacementResult (if tried)
    final_places: dict = field(default_factory=dict)  # block id -> place id or None (physics)

    @property
    def failures(self) -> list[str]:
        """Reasons of the placement attempts that failed (staying blocks are not failures)."""
        return [r.message for r in self.results.values() if not r.success]

    @property
    def unplaced(self) -> list[str]:
        return [d.block_id for d in self.decisions if d.place_id is None]

    def summary(self) -> str:
        lines = []
        for d in self.decisions:
            line = d.reason
            r = self.results.get(d.block_id)
            if r is not None and not r.success:
                line += f" -- FAILED: {r.message}"
            lines.append(line)
        return "\n".join(lines)


def execute(world, plan: list[Decision], use_arm: bool = True) -> ExecutionReport:
    """
    Carry out ``plan`` in ``world`` (a loaded TabletopWorld) with ``placed_by="robot"``.

    Blocks are handled in plan order; a failed placement is recorded and the execution goes
    on with the next block. The last move parks the arm (out of the pictures) before it is
    reported, so the picture of the end shows the whole table.
    """
    scene = world.scene
    if scene is None:
        raise RuntimeError("the world has no scene loaded")
    ids = [b.id for b in scene.blocks]
    if sorted(d.block_id for d in plan) != sorted(ids):
        raise ValueError(f"the plan covers blocks {[d.block_id for d in plan]}, the scene "
                         f"{scene.scene_id!r} has {ids}")
    report = ExecutionReport(list(plan))
    moves = [d for d in plan if d.place_id is not None]
    for k, d in enumerate(moves, 1):
        report.results[d.block_id] = world.place_block(d.block_id, d.place_id,
                                                       placed_by="robot", use_arm=use_arm,
                                                       park=k == len(moves))
    report.final_places = world.final_places()
    return report
