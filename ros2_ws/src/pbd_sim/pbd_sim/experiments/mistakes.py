"""
Teaching with mistakes: the learners when the instructor or the camera gets things wrong.

Every run is one (condition, learner, task, seed). A *condition* is an error model of the
scripted random instructor (:class:`Condition`), from :mod:`pbd_sim.errors`:

- ``mistakes=N``: N wrong placements at random among the first 12 demonstrations;
- ``mistake_rate=P``: each placement wrong with probability P;
- ``misread_rate=P``: each attribute value the observer reads is the other one with
  probability P. The instructor demonstrates on the true scene, the learner gets the
  instances of the scene as read (and so does the robot when it executes).

The *learners* (:data:`LEARNERS`):

``paper``, ``jmi``, ``exact``, ``robust``
    the strategy of that name on the condition's demonstrations (the same ones for all).
``robust+ask``
    ``robust``, and after each demonstration up to ``questions`` (2) answers of the
    scripted instructor, who answers truthfully (it knows which placements it got wrong,
    not what the camera misread): while the newest update has suspects, "was the most
    confident suspect not asked about before a mistake?"; then, while questions are
    left and several subsets are optimal, "does feature F matter?" for the feature that
    splits them most evenly, as ``exact+active+ask`` of :mod:`.beyond` does.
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

Deterministic: every random draw comes from generators seeded by (seed, task): scenes as
in :mod:`.beyond` (``[seed, task]``), placement errors ``[seed, task, 3]``, misreadings
``[seed, task, 4]``, execution scenes ``[seed, task, 5]``; the classifiers have fixed
random states. Nothing depends on the number of worker processes, except the timings.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
import json
from pathlib import Path
import time
from typing import Hashable, Sequence

import numpy as np

from pbd_learner.active import choose_feature_question
from pbd_learner.refinement import IncrementalLearner, Update

from . import beyond
from .. import matching_task as mt
from ..errors import misread, PlacementErrors
from ..execution import plan_execution
from ..instructors import RandomInstructor

STRATEGY_LEARNERS = ("paper", "jmi", "exact", "robust", "robust+ask")
DETECTORS = ("cleanlab", "cleanlab-rf")
LOOPS = ("robust+corrections", "robust+redemonstrate", "exact+corrections",
         "exact+redemonstrate")
LEARNERS = STRATEGY_LEARNERS + DETECTORS + LOOPS
CERTAIN = ("exact", "robust")      # strategies that report their optimal alternatives
WITHIN = 12       # planned mistakes land among the first WITHIN demonstrations
DETECT_AT = 12    # the detectors see (and robust is scored after) this many demonstrations
CHECKPOINTS = beyond.CHECKPOINTS


@dataclass(frozen=True)
class Condition:
    """
    One error model of the instructor and observer, with its learners and run lengths.

    The learners run under it and the demonstrations per run (``demos``; the loops run up to
    ``executions`` executions).
    """

    name: str
    mistakes: int = 0
    mistake_rate: float = 0.0
    misread_rate: float = 0.0
    demos: int = 12
    learners: tuple[str, ...] = LEARNERS
    executions: int = 40

    def describe(self) -> str:
        """Return the error model in words."""
        parts = []
        if self.mistakes:
            parts.append(f"{self.mistakes} wrong placement{'s' * (self.mistakes > 1)} among "
                         f"the first {WITHIN} demonstrations")
        if self.mistake_rate:
            parts.append(f"each placement wrong with probability {self.mistake_rate:g}")
        if self.misread_rate:
            parts.append(f"each attribute value misread with probability "
                         f"{self.misread_rate:g}")
        return "; ".join(parts) or "no errors"


# The conditions of `pbd compare --suite mistakes`.
SUITE = (
    Condition("clean", demos=12, learners=("paper", "jmi", "exact", "robust") + LOOPS),
    Condition("mistakes-1", mistakes=1, demos=12,
              learners=STRATEGY_LEARNERS + DETECTORS),
    Condition("rate-0.05", mistake_rate=0.05, demos=24,
              learners=STRATEGY_LEARNERS + DETECTORS + ("robust+corrections",
                                                        "robust+redemonstrate")),
    Condition("misread-0.005", misread_rate=0.005, demos=12, learners=STRATEGY_LEARNERS),
    Condition("misread-0.01", misread_rate=0.01, demos=12, learners=STRATEGY_LEARNERS),
)


# --------------------------------------------------------------------------- the instructor

class ErringInstructor:
    """
    The random instructor of :mod:`.beyond` with a condition's errors.

    :meth:`next_record` demonstrates the next scene (with this instructor's wrong
    placements) as the observer reads it; :attr:`mistakes` lists every wrong placement so
    far as (demonstration number, demonstration id, block id).
    """

    def __init__(self, condition: Condition, task: str, seed: int):
        self.rule = mt.TASKS[task]
        index = list(mt.TASKS).index(task)
        scenes, _ = beyond.rngs(index, seed)
        self.scenes = RandomInstructor(self.rule, scenes)
        self.errors = PlacementErrors(np.random.default_rng([seed, index, 3]),
                                      mistakes=condition.mistakes,
                                      rate=condition.mistake_rate, within=WITHIN)
        self.camera = np.random.default_rng([seed, index, 4])
        self.misread_rate = condition.misread_rate
        self.mistakes: list[tuple[int, str, str]] = []
        self._scene_of: dict[str, str] = {}          # demonstration id -> scene id
        self.count = 0

    def observe(self, scene: mt.Scene) -> mt.Scene:
        """``scene`` as the observer (the robot's camera) reads it."""
        return misread(scene, self.camera, self.misread_rate)

    def next_record(self) -> dict:
        """Return the next demonstration, as the learner receives it."""
        scene = self.scenes.next_scene()
        placed = self.errors.apply(scene, mt.demonstrate(scene, self.rule), self.count)
        self.count += 1
        record = mt.demonstration_record(self.observe(scene), self.rule, placed)
        self._scene_of[record["demonstration_id"]] = scene.scene_id
        self.mistakes += [(self.count, record["demonstration_id"], b.id) for b in scene.blocks
                          if self.errors.was_mistake(scene.scene_id, b.id)]
        return record

    def was_mistake(self, demonstration_id: str, block_id: str) -> bool:
        """Return the truthful answer to "was that placement a mistake?"."""
        scene_id = self._scene_of.get(demonstration_id)
        return scene_id is not None and self.errors.was_mistake(scene_id, block_id)


# --------------------------------------------------------------------------- learner runs

@dataclass
class Clock:
    """
    The learner updates of a run.

    How many, their total and longest duration (seconds), and which update (1-based) was the
    longest.
    """

    updates: int = 0
    seconds: float = 0.0
    slowest: float = 0.0
    slowest_update: int = 0

    def time(self, call, *args):
        """``call(*args)``, timed."""
        t0 = time.perf_counter()
        out = call(*args)
        took = time.perf_counter() - t0
        self.updates += 1
        self.seconds += took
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
                                and beyond.enumeration_complete(update.steps))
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
                questions: int = 2) -> Run:
    """One of :data:`STRATEGY_LEARNERS` on ``condition.demos`` demonstrations."""
    strategy = learner.split("+")[0]
    teacher = ErringInstructor(condition, task, seed)
    truth = set(teacher.rule.relevant_features)
    model = IncrementalLearner(strategy)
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


# --------------------------------------------------------------------------- cleanlab

def one_hot(rows: Sequence[Sequence[str]]) -> np.ndarray:
    """One-hot encode the 30 features of each instance over their two values (60 columns)."""
    from sklearn.preprocessing import OneHotEncoder
    categories = ([list(mt.BLOCK_VALUES[a]) for a in mt.ATTRIBUTES]
                  + [list(mt.PLACE_VALUES[a]) for a in mt.ATTRIBUTES])
    return OneHotEncoder(categories=categories, sparse_output=False).fit_transform(
        np.asarray(rows, dtype=object))


def classifier(name: str):
    """Return the probabilistic classifier of a detector (see the module docstring)."""
    from sklearn.ensemble import GradientBoostingClassifier, RandomForestClassifier
    if name == "cleanlab":
        return GradientBoostingClassifier(max_depth=4, random_state=0)
    if name == "cleanlab-rf":
        return RandomForestClassifier(n_estimators=100, random_state=0)
    raise ValueError(f"unknown detector {name!r}; choose one of {', '.join(DETECTORS)}")


def rank_placements(placement_of: Sequence[Hashable], ranked: Sequence[int]) -> list:
    """
    Return the placements of the flagged instances ``ranked``, each once.

    ``ranked`` holds indices, most suspicious first; the placements come in the order of their
    best-ranked instance; ``placement_of[i]`` is instance i's placement.
    """
    return list(dict.fromkeys(placement_of[int(i)] for i in ranked))


def cleanlab_placements(records: Sequence[dict], name: str = "cleanlab", folds: int = 5
                        ) -> list[tuple[str, str]]:
    """
    Return the placements that cleanlab flags in ``records``, most suspicious first.

    Each placement is (demonstration id, block id).
    """
    from cleanlab.filter import find_label_issues
    from sklearn.model_selection import cross_val_predict
    rows = [row for r in records for row in r["instances"]]
    labels = np.array([v for r in records for v in r["labels"]])
    placement_of = [(r["demonstration_id"], b) for r in records for b in r["blocks"]]
    probabilities = cross_val_predict(classifier(name), one_hot(rows), labels, cv=folds,
                                      method="predict_proba")
    ranked = find_label_issues(labels, probabilities,
                               return_indices_ranked_by="self_confidence", n_jobs=1)
    return rank_placements(placement_of, ranked)


def run_detector(condition: Condition, name: str, task: str, seed: int) -> Run:
    """
    Run a detector on the first :data:`DETECT_AT` demonstrations.

    Fewer if the condition has fewer.
    """
    teacher = ErringInstructor(condition, task, seed)
    run = Run(condition.name, name, task, seed)
    records = [teacher.next_record() for _ in range(min(DETECT_AT, condition.demos))]
    run.flagged = [list(p) for p in run.clock.time(cleanlab_placements, records, name)]
    run.mistakes = [list(m) for m in teacher.mistakes]
    return run


# --------------------------------------------------------------------------- the loop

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
    fresh = np.random.default_rng([seed, list(mt.TASKS).index(task), 5])
    model = IncrementalLearner(strategy)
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


# --------------------------------------------------------------------------- all runs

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
            processes: int = 2, progress=None) -> list:
    """Every job of :func:`jobs_of`, on ``processes`` workers; the runs in job order."""
    return beyond.map_jobs(_one, jobs_of(conditions, seeds, tasks=tasks,
                                         questions=questions),
                           processes=processes, progress=progress, chunksize=1)


# --------------------------------------------------------------------------- summaries

def _spread(values: Sequence[float]) -> dict:
    """Median, quartiles and max of ``values`` (empty: n = 0 only)."""
    v = np.asarray(values, dtype=float)
    if not v.size:
        return {"n": 0}
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"n": int(v.size), "median": float(med), "q1": float(q1), "q3": float(q3),
            "max": float(v.max())}


def update_seconds(runs: Sequence) -> dict:
    """Mean and longest learner update over ``runs``; the (task, seed, update) of the longest."""
    slow = max(runs, key=lambda r: r.clock.slowest)
    return {"mean": (sum(r.clock.seconds for r in runs)
                     / max(1, sum(r.clock.updates for r in runs))),
            "max": slow.clock.slowest,
            "slowest": [slow.task, slow.seed, slow.clock.slowest_update]}


def learner_summary(runs: Sequence[Run]) -> dict:
    """
    True-set rates (reported, certain), suspects and update times of one learner's runs.

    The runs of one condition.
    """
    horizon = len(runs[0].reported)
    points = sorted({n for n in CHECKPOINTS if n <= horizon} | {horizon})
    rate = lambda flags, n: float(np.mean([f[n - 1] for f in flags]))   # noqa: E731
    s = {"runs": len(runs), "horizon": horizon,
         "rate_after": {n: rate([r.reported for r in runs], n) for n in points},
         "curve": [rate([r.reported for r in runs], n) for n in range(1, horizon + 1)],
         "update_seconds": update_seconds(runs)}
    if runs[0].certain:
        s["certain_rate_after"] = {n: rate([r.certain for r in runs], n) for n in points}
        s["certain_curve"] = [rate([r.certain for r in runs], n)
                              for n in range(1, horizon + 1)]
    if runs[0].learner.startswith("robust"):
        later = [f for r in runs for f in r.false_suspects[2:]]
        s["false_suspect_share"] = float(np.mean([f > 0 for f in later])) if later else None
        s["suspects_at_end"] = float(np.mean([r.suspects[-1] for r in runs]))
    if runs[0].learner.endswith("+ask"):
        s["placement_questions"] = _spread([r.placement_questions for r in runs])
        s["feature_questions"] = _spread([r.feature_questions for r in runs])
    return s


def detection_summary(runs: Sequence[Run], seen: int = DETECT_AT) -> dict:
    """
    Measure how well flagged placements find the mistakes.

    Among the ``seen`` demonstrations the detector saw: pooled precision and recall, and the share
    of runs with a mistake whose top flag is one (``top_hit``).
    """
    tp = fp = fn = top = with_mistakes = 0
    for r in runs:
        wrong = {(d, b) for n, d, b in r.mistakes if n <= seen}
        flagged = [tuple(p) for p in r.flagged]
        hits = len(wrong & set(flagged))
        tp, fp, fn = tp + hits, fp + len(flagged) - hits, fn + len(wrong) - hits
        if wrong:
            with_mistakes += 1
            top += bool(flagged) and flagged[0] in wrong
    return {"runs": len(runs), "after": seen, "runs_with_mistakes": with_mistakes,
            "true_positives": tp,
            "false_positives": fp, "missed": fn,
            "precision": tp / (tp + fp) if tp + fp else None,
            "recall": tp / (tp + fn) if tp + fn else None,
            "top_hit": top / with_mistakes if with_mistakes else None,
            "flagged_per_run": (tp + fp) / len(runs)}


def loop_summary(runs: Sequence[LoopRun]) -> dict:
    """
    Median/IQR of the instructor's effort to the first correct execution and to the true set.

    Over the runs that got there (the others counted as ``not_reached``).
    """
    out = {"runs": len(runs), "update_seconds": update_seconds(runs)}
    for event in ("first_correct", "first_true"):
        reached = [getattr(r, event) for r in runs if getattr(r, event) is not None]
        out[event] = {k: _spread([e[k] for e in reached])
                      for k in ("demonstrations", "corrections", "placements", "executions")}
        out[event]["not_reached"] = len(runs) - len(reached)
    return out


def summarize(runs: Sequence, conditions: Sequence[Condition]) -> dict:
    """
    Summarize the runs per condition.

    Each condition gets ``learners`` (:func:`learner_summary`), ``detection``
    (:func:`detection_summary` of the detectors and of ``robust``) and ``loops``
    (:func:`loop_summary`).
    """
    out = {}
    for c in conditions:
        mine = [r for r in runs if r.condition == c.name]
        entry = {"describe": c.describe(), "demos": c.demos, "learners": {},
                 "detection": {}, "loops": {}}
        for learner in c.learners:
            rs = [r for r in mine if r.learner == learner]
            if not rs:
                continue
            if learner in LOOPS:
                entry["loops"][learner] = loop_summary(rs)
                continue
            if learner not in DETECTORS:
                entry["learners"][learner] = learner_summary(rs)
            if rs[0].flagged is not None:
                entry["detection"][learner] = detection_summary(rs, min(DETECT_AT, c.demos))
        out[c.name] = entry
    return out


TARGETS = {  # (condition, number) -> (">=" or "<=", bound): the issue's targets
    ("mistakes-1", "robust: true set after 12"): (">=", 0.95),
    ("mistakes-1", "robust: the mistake is the top flag"): (">=", 0.90),
    ("mistakes-1", "robust+ask: true set after 12"): (">=", 0.99),
    ("rate-0.05", "robust: true set after 24"): (">=", 0.90),
    ("clean", "robust: exact within 4 (true set and certain after 4)"): (">=", 0.99),
    ("clean", "robust: updates from the 3rd on with a false suspect"): ("<=", 0.02),
}


def headline(summary: dict) -> list[dict]:
    """
    Return the numbers the issue asks for, each with its target from :data:`TARGETS`.

    ``met`` is None where there is no target.
    """
    items = []

    def add(condition, what, value, fmt="pct"):
        if value is None:
            return
        op, bound = TARGETS.get((condition, what), (None, None))
        met = None if op is None else bool(value >= bound if op == ">=" else value <= bound)
        items.append({"condition": condition, "what": what, "value": value,
                      "target": None if op is None else [op, bound], "met": met,
                      "format": fmt})

    for name, entry in summary.items():
        horizon = entry["demos"]
        for learner, s in entry["learners"].items():
            add(name, f"{learner}: true set after {horizon}", s["rate_after"][horizon])
        for detector, d in entry["detection"].items():
            add(name, f"{detector}: the mistake is the top flag", d["top_hit"])
            add(name, f"{detector}: precision of flagged placements", d["precision"])
            add(name, f"{detector}: recall of flagged placements", d["recall"])
    clean = summary.get("clean", {}).get("learners", {})
    for learner in ("robust", "exact"):
        if learner in clean:
            add("clean", f"{learner}: exact within 4 (true set and certain after 4)",
                clean[learner]["certain_rate_after"].get(4))
    if "robust" in clean:
        add("clean", "robust: updates from the 3rd on with a false suspect",
            clean["robust"]["false_suspect_share"])
    for name, entry in summary.items():
        s = entry["learners"].get("robust")
        if s:
            add(name, "robust: mean / max seconds per update",
                (s["update_seconds"]["mean"], s["update_seconds"]["max"]), fmt="seconds")
    return items


# --------------------------------------------------------------------------- outputs

def _pct(v) -> str:
    return "—" if v is None else f"{100 * v:.1f}%"


def _iqr(s: dict) -> str:
    return "—" if not s.get("n") else f"{s['median']:g} [{s['q1']:g}–{s['q3']:g}]"


def markdown(summary: dict, heads: list[dict], config: dict) -> str:
    """Return the report: the headline numbers with their targets, then one table per part."""
    lines = ["# Teaching with mistakes", "", "Command:", "", f"    {config['command']}", "",
             f"{config['seeds']} seeds x {len(config['tasks'])} tasks, random instructor, "
             f"30 features; wall time {config['wall_seconds']} s with {config['jobs']} "
             "workers.", "", "## Headline numbers", "",
             "| condition | number | value | target | met |", "|---|---|---|---|---|"]
    for h in heads:
        if h["format"] == "seconds":
            value = f"{h['value'][0]:.3f} s / {h['value'][1]:.2f} s"
        else:
            value = _pct(h["value"])
        target = ("—" if h["target"] is None
                  else f"{h['target'][0]} {100 * h['target'][1]:g}%")
        met = {None: "", True: "yes", False: "**no**"}[h["met"]]
        lines.append(f"| {h['condition']} | {h['what']} | {value} | {target} | {met} |")
    lines += ["", "## True-set rate after n demonstrations", "",
              "'reported': the subset is the true set; 'certain' (exact, robust): and it is "
              "the only optimal subset.", ""]
    for name, entry in summary.items():
        if not entry["learners"]:
            continue
        points = sorted({n for s in entry["learners"].values() for n in s["rate_after"]})
        lines += [f"**{name}** ({entry['describe']}):", "",
                  "| learner | " + " | ".join(f"after {n}" for n in points)
                  + " | certain after " + str(points[-1])
                  + " | updates with a false suspect (3rd on) | questions: placement / "
                  "feature (median) | s/update mean / max |",
                  "|---" * (len(points) + 5) + "|"]
        for learner, s in entry["learners"].items():
            cells = [_pct(s["rate_after"][n]) for n in points]
            certain = _pct(s.get("certain_rate_after", {}).get(points[-1]))
            fs = _pct(s.get("false_suspect_share"))
            q = (f"{s['placement_questions']['median']:g} / {s['feature_questions']['median']:g}"
                 if "placement_questions" in s else "—")
            t = s["update_seconds"]
            lines.append(f"| {learner} | " + " | ".join(cells) + f" | {certain} | {fs} | {q} "
                         f"| {t['mean']:.3f} / {t['max']:.2f} |")
        lines.append("")
    detect = [(n, e) for n, e in summary.items() if e["detection"]]
    if detect:
        lines += ["## Which placements were wrong: robust's suspects and cleanlab's flags", "",
                  "On the first 12 demonstrations (fewer when a condition has fewer), "
                  "pooled over runs: robust's suspects after them, ranked by confidence, "
                  "and cleanlab's flagged placements. Top hit: share of the runs with a "
                  "mistake whose first flag is a mistake.", "",
                  "| condition | detector | after | precision | recall | top hit "
                  "| flagged per run | true / false positives, missed |",
                  "|---|---|---|---|---|---|---|---|"]
        for name, entry in detect:
            for detector, d in entry["detection"].items():
                lines.append(f"| {name} | {detector} | {d['after']} | {_pct(d['precision'])} "
                             f"| {_pct(d['recall'])} | {_pct(d['top_hit'])} "
                             f"| {d['flagged_per_run']:.2f} | {d['true_positives']} / "
                             f"{d['false_positives']}, {d['missed']} |")
        lines.append("")
    loops = [(n, e) for n, e in summary.items() if e["loops"]]
    if loops:
        lines += ["## Corrections vs re-demonstrating", "",
                  "The instructor's effort until the event, median [IQR] over the runs that "
                  "reached it (the first demonstration included).", "",
                  "| condition | loop | until | demonstrations | corrections | placements "
                  "| executions | not reached |", "|---|---|---|---|---|---|---|---|"]
        for name, entry in loops:
            for loop, s in entry["loops"].items():
                for event, label in (("first_correct", "first correct execution"),
                                     ("first_true", "true set reported")):
                    e = s[event]
                    lines.append(f"| {name} | {loop} | {label} | {_iqr(e['demonstrations'])} "
                                 f"| {_iqr(e['corrections'])} | {_iqr(e['placements'])} "
                                 f"| {_iqr(e['executions'])} | {e['not_reached']} |")
        lines.append("")
    return "\n".join(lines)


def plot(summary: dict, path: Path) -> None:
    """
    Plot three panels.

    True-set rate at the horizon per condition and learner; precision, recall and top hit of the
    detectors where there were mistakes; the instructor's placements until the first correct
    execution and the true set, per loop.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6))
    a, b, c = axes
    names = [n for n, e in summary.items() if e["learners"]]
    learners = list(dict.fromkeys(lr for n in names for lr in summary[n]["learners"]))
    width = 0.8 / max(1, len(learners))
    for i, lr in enumerate(learners):
        xs = [k for k, n in enumerate(names) if lr in summary[n]["learners"]]
        ys = [100 * summary[names[k]]["learners"][lr]["rate_after"][summary[names[k]]["demos"]]
              for k in xs]
        a.bar(np.array(xs) + (i - (len(learners) - 1) / 2) * width, ys, width=width, label=lr)
    a.set_xticks(range(len(names)))
    a.set_xticklabels([f"{n}\n(after {summary[n]['demos']})" for n in names], fontsize=8)
    a.set_ylabel("runs whose subset is the true set (%)")
    a.set_ylim(0, 105)
    a.grid(axis="y", alpha=.3)
    a.legend(fontsize=7)
    pairs = [(n, d, v) for n, e in summary.items() for d, v in e["detection"].items()
             if v["recall"] is not None]
    for j, (key, color) in enumerate((("precision", "tab:blue"), ("recall", "tab:orange"),
                                      ("top_hit", "tab:green"))):
        b.bar(np.arange(len(pairs)) + (j - 1) * .27, [100 * (v[key] or 0) for _, _, v in pairs],
              width=.27, color=color, label=key.replace("_", " "))
    b.set_xticks(range(len(pairs)))
    b.set_xticklabels([f"{d}\n{n}" for n, d, _ in pairs], fontsize=7)
    b.set_ylabel(f"flagged placements after {DETECT_AT} demonstrations (%)")
    b.set_ylim(0, 105)
    b.grid(axis="y", alpha=.3)
    b.legend(fontsize=8)
    boxes, labels = [], []
    for n, e in summary.items():
        for loop, s in e["loops"].items():
            for event, tag in (("first_correct", "correct"), ("first_true", "true set")):
                boxes.append(s[event]["placements"])
                labels.append(f"{loop}\n{n}: {tag}")
    for k, s in enumerate(boxes):
        if s.get("n"):
            c.bxp([{"med": s["median"], "q1": s["q1"], "q3": s["q3"], "whislo": s["q1"],
                    "whishi": s["max"], "fliers": [], "label": labels[k]}], positions=[k],
                  vert=False, showfliers=False)
    c.set_yticks(range(len(labels)))
    c.set_yticklabels(labels, fontsize=6)
    c.set_xlabel("instructor's placements until the event (median, IQR, max)")
    c.grid(axis="x", alpha=.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_dict(run) -> dict:
    """
    Return a run as JSON.

    Flags as a string of 0/1 (after demonstration 1, 2, ...), times rounded to microseconds.
    """
    d = asdict(run)
    for k in ("reported", "certain"):
        if k in d:
            d[k] = "".join("01"[bool(v)] for v in d[k])
    for k in ("seconds", "slowest"):
        d["clock"][k] = round(d["clock"][k], 6)
    return d


def write_outputs(runs: Sequence, conditions: Sequence[Condition], out_dir: Path,
                  config: dict) -> dict:
    """
    Write mistakes.json, mistakes.md and mistakes.png in ``out_dir``; return the summary.

    mistakes.json holds the configuration, summary, headline and every run, one a line.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = summarize(runs, conditions)
    heads = headline(summary)
    head = json.dumps({"config": config, "headline": heads, "summary": summary}, indent=1)
    body = ",\n".join(json.dumps(run_dict(r), separators=(",", ":")) for r in runs)
    (out_dir / "mistakes.json").write_text(head[:-2] + ',\n "runs": [\n' + body + "\n ]\n}\n")
    (out_dir / "mistakes.md").write_text(markdown(summary, heads, config))
    plot(summary, out_dir / "mistakes.png")
    return summary
