"""
The corrections loop: the robot executes, and after a wrong execution the instructor corrects.

The paper's loop with the ``corrections`` or ``redemonstrate`` instructor (see the loop
learners in :mod:`pbd_sim.experiments.mistakes`), and the instructor's effort it records.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from pbd_learner.refinement import IncrementalLearner, Update

from .conditions import Condition
from .instructor import ErringInstructor
from .learner_runs import Clock
from ..runner import task_rng
from ... import matching_task as mt
from ...execution import plan_execution


@dataclass
class LoopRun:
    """
    One teaching loop.

    The instructor's effort (demonstrations, corrections, placements, executions so far) when the
    robot first executed correctly (``first_correct``) and when the reported subset was first the
    true set (``first_true``); None: not within ``executions`` executions.
    """

    condition: str
    learner: str
    task: str
    seed: int
    first_correct: dict | None = None
    first_true: dict | None = None
    executions: int = 0
    clock: Clock = field(default_factory=Clock)


def model_score(tree):
    """
    ``score(block, place)`` for :func:`plan_execution` from a learner's ID3 tree.

    The positive fraction of the node the pair reaches (the executor node's ``tree_score`` without
    the message).
    """
    def score(block: mt.SceneObject, place: mt.SceneObject) -> float:
        row = ([block.attributes[a] for a in mt.ATTRIBUTES]
               + [place.attributes[a] for a in mt.ATTRIBUTES])
        return float(tree.predict_proba_values([row])[0])
    return score


def run_loop(condition: Condition, learner: str, task: str, seed: int) -> LoopRun:
    """
    One of :data:`LOOPS`.

    Demonstrate once, then execute in fresh scenes until the robot has executed correctly and
    reported the true set (or ``condition.executions`` executions); after a wrong execution correct
    its wrong blocks or demonstrate anew.
    """
    strategy, mode = learner.split("+")
    teacher = ErringInstructor(condition, task, seed)
    rule, truth = teacher.rule, set(teacher.rule.relevant_features)
    fresh = task_rng(seed, task, "execution scenes")
    model = IncrementalLearner(strategy, **condition.strategy_params(strategy))
    run = LoopRun(condition.name, learner, task, seed)
    effort = {"demonstrations": 0, "corrections": 0, "placements": 0, "executions": 0}

    def learn(record: dict, kind: str) -> Update:
        effort[kind] += 1
        effort["placements"] += len(set(record["blocks"]))
        update = run.clock.time(model.add_record, record)
        if run.first_true is None and set(update.subset) == truth:
            run.first_true = dict(effort)
        return update

    update = learn(teacher.next_record(), "demonstrations")
    for n in range(condition.executions):
        if run.first_correct is not None and run.first_true is not None:
            break
        scene = mt.sample_scene(rule, fresh, scene_id=f"execution-{n:03d}")
        seen = teacher.observe(scene)
        placed = {d.block_id: d.place_id for d in plan_execution(seen, model_score(update.model))}
        effort["executions"] += 1
        wrong = [b for b, ok, _ in mt.judge(scene, rule, placed) if not ok]
        if not wrong:
            run.first_correct = run.first_correct or dict(effort)
        elif mode == "corrections":
            right = mt.demonstrate(scene, rule)
            for b in wrong:
                record = mt.correction_record(seen, {b: (right[b], placed[b])},
                                              f"correction-{effort['corrections'] + 1}")
                update = learn(record, "corrections")
        else:
            update = learn(teacher.next_record(), "demonstrations")
    run.executions = effort["executions"]
    return run
