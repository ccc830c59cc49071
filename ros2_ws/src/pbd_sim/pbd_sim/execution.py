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
from typing import Callable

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


def execute(world, plan: list[Decision], use_arm: bool = True, go_home: bool = True
            ) -> ExecutionReport:
    """
    Carry out ``plan`` in ``world`` (a loaded TabletopWorld) with ``placed_by="robot"``.

    Blocks are handled in plan order; a failed placement is recorded and the execution goes
    on with the next block. The arm returns home at the end (``go_home``) so the table can
    be seen.
    """
    scene = world.scene
    if scene is None:
        raise RuntimeError("the world has no scene loaded")
    ids = [b.id for b in scene.blocks]
    if sorted(d.block_id for d in plan) != sorted(ids):
        raise ValueError(f"the plan covers blocks {[d.block_id for d in plan]}, the scene "
                         f"{scene.scene_id!r} has {ids}")
    report = ExecutionReport(list(plan))
    for d in plan:
        if d.place_id is not None:
            report.results[d.block_id] = world.place_block(d.block_id, d.place_id,
                                                           placed_by="robot", use_arm=use_arm)
    if go_home and use_arm:
        world.arm.go_home()
    report.final_places = world.final_places()
    return report
