"""
Teaching with mistakes: the learners when the instructor or the camera gets things wrong.

Every run is one (condition, learner, task, seed). A *condition* is an error model of the
scripted random instructor (:class:`Condition`), from :mod:`pbd_sim.errors`:

- ``mistakes=N``: N wrong placements at random among the first 12 demonstrations;
- ``mistake_rate=P``: each placement wrong with probability P;
- ``misread_rate=P``: each attribute value the observer reads is the other one with
  probability P. The instructor demonstrates on the true scene, the learner gets the
  instances of the scene as read (and so does the robot when it executes).

A condition may also limit ``robust``'s search (``search_steps=N``): each update stops
after N steps, not certain, and the next one carries on; counted in the runs' clocks
(``cut_short``). A limit in steps, not seconds, keeps the results the same everywhere.

The *learners* (:data:`LEARNERS`):

``paper``, ``jmi``, ``exact``, ``robust``
    the strategy of that name on the condition's demonstrations (the same ones for all).
``robust+ask``
    ``robust``, and after each demonstration up to ``questions`` (2) answers of the
    scripted instructor, who answers truthfully (it knows which placements it got wrong,
    not what the camera misread): while the newest update has suspects, "was the most
    confident suspect not asked about before a mistake?"; then, while questions are
    left and several subsets are optimal, "does feature F matter?" for the feature that
    splits them most evenly, as ``exact+active+ask`` of :mod:`..beyond` does.
``cleanlab``, ``cleanlab-rf``
    no learner but a peer for robust's suspects: on the instances of the first 12
    demonstrations (:data:`DETECT_AT`) with the 30 features one-hot encoded, out-of-sample
    predicted probabilities from ``sklearn.model_selection.cross_val_predict`` (5 folds,
    sklearn's default for classifiers: stratified, not shuffled, so with the instances in
    demonstration order each fold is about a fifth of the demonstrations) and
    ``cleanlab.filter.find_label_issues`` ranked by self-confidence; a placement is
    flagged when any of its instances is, ranked by its best-ranked instance
    (:func:`rank_placements`). ``cleanlab`` uses gradient-boosted trees of depth 4
    (``GradientBoostingClassifier(max_depth=4, random_state=0)``: the rule is a
    conjunction of two equalities of binary attributes, a depth-4 interaction);
    ``cleanlab-rf`` a ``RandomForestClassifier(n_estimators=100, random_state=0)``.
    The robust strategy's flagged placements are its suspects after demonstration 12,
    ranked by confidence.
``robust+corrections``, ``robust+redemonstrate``, ``exact+corrections``, ``exact+redemonstrate``
    the paper's loop (:func:`run_loop`): one demonstration, then the robot executes in
    fresh scenes (:func:`~pbd_sim.execution.plan_execution` on the model's tree; judged by
    :func:`~pbd_sim.matching_task.judge`); after a wrong execution the instructor either
    *corrects* each wrongly placed block (a partial demonstration: the block on its right
    place positive, on the robot's place negative,
    :func:`~pbd_sim.matching_task.correction_record`) or demonstrates a whole new scene.
    Placement errors of the condition apply to the demonstrations, not to corrections.

Deterministic: every random draw comes from :func:`..runner.task_rng` of the (seed, task):
scenes as in :mod:`..beyond` (``[seed, task]``), placement errors ``[seed, task, 3]``,
misreadings ``[seed, task, 4]``, execution scenes ``[seed, task, 5]``; the classifiers have
fixed random states. Nothing depends on the workers (local processes or a Dask cluster),
except the timings.

The parts: :mod:`.conditions` (the learners' names, :class:`Condition`, :data:`SUITE`),
:mod:`.instructor` (the erring instructor), :mod:`.learner_runs` (the strategies),
:mod:`.peers` (cleanlab), :mod:`.corrections` (the loop), :mod:`.summary` (the summary and
headline), :mod:`.report` (mistakes.json, .md, .png). This module makes the jobs and runs
them on :class:`..runner.Workers`; its names are the suite's interface.
"""
from __future__ import annotations

from typing import Sequence

from .conditions import (CERTAIN, Condition, DETECT_AT, DETECTORS, LEARNERS,
                         LOOPS, STRATEGY_LEARNERS, SUITE, WITHIN)
from .corrections import LoopRun, model_score, run_loop
from .instructor import ErringInstructor
from .learner_runs import answer_questions, Asked, Clock, Run, run_learner
from .peers import classifier, cleanlab_placements, one_hot, rank_placements, run_detector
from .report import markdown, plot, run_dict, write_outputs
from .summary import (detection_summary, headline, learner_summary, loop_summary, summarize,
                      TARGETS, update_seconds)
from ..recovery import CHECKPOINTS
from ..runner import Workers
from ... import matching_task as mt

__all__ = [
    "answer_questions", "Asked", "CERTAIN", "CHECKPOINTS", "classifier", "cleanlab_placements",
    "Clock", "Condition", "DETECT_AT", "detection_summary", "DETECTORS", "ErringInstructor",
    "headline", "jobs_of", "learner_summary", "LEARNERS", "loop_summary", "LoopRun", "LOOPS",
    "markdown", "model_score", "one_hot", "plot", "rank_placements", "Run", "run_all",
    "run_detector", "run_dict", "run_learner", "run_loop", "STRATEGY_LEARNERS", "SUITE",
    "summarize", "TARGETS", "update_seconds", "WITHIN", "write_outputs"]


def _one(job):
    condition, learner, task, seed, questions = job
    if learner in DETECTORS:
        return run_detector(condition, learner, task, seed)
    if learner in LOOPS:
        return run_loop(condition, learner, task, seed)
    return run_learner(condition, learner, task, seed, questions=questions)


def jobs_of(conditions: Sequence[Condition], seeds: int, *,
            tasks: Sequence[str] = tuple(mt.TASKS), questions: int = 2) -> list[tuple]:
    """Every (condition, learner, task, seed) job, the slow robust ones first."""
    jobs = [(c, lr, t, s, questions) for c in conditions for lr in c.learners
            for t in tasks for s in range(seeds)]
    return sorted(jobs, key=lambda j: not j[1].startswith("robust"))


def run_all(conditions: Sequence[Condition], seeds: int, *,
            tasks: Sequence[str] = tuple(mt.TASKS), questions: int = 2,
            processes: int = 2, workers: Workers | None = None) -> list:
    """
    Every job of :func:`jobs_of`, on ``workers``; the runs in job order.

    Default: ``processes`` local worker processes.
    """
    return (workers or Workers(processes)).run(
        _one, jobs_of(conditions, seeds, tasks=tasks, questions=questions), desc="mistakes")
