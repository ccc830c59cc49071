"""
Beyond the paper: paper vs jmi vs exact vs active teaching, many seeds.

For every task of :data:`~pbd_sim.matching_task.TASKS` and every seed, each *learner*
receives demonstrations one at a time and we record, after each, whether its subset is
exactly the rule's true feature set:

``paper``, ``jmi``, ``exact``
    the strategy of that name, fed by the random instructor (the same scenes for all
    three: one generator per (task, seed)).
``exact-shuffled``
    ``exact`` on the same demonstrations with the feature columns in a random order (one
    permutation per (task, seed)): a control for the tie-break. ``exact`` reports the
    first minimum subset in column order, and the true features all come before the
    noise f1..f10 in ``FEATURE_NAMES``; shuffled, the tie-break is blind to that.
``exact+active``
    the ``exact`` strategy, whose robot proposes every scene after the first: from a pool
    of ``pool`` scenes sampled with :func:`~pbd_sim.matching_task.sample_scene`, the one
    that leaves the fewest candidate minimum subsets alive in expectation, each
    candidate's predicted demonstration (its ID3 model's block-to-place assignment) taken
    in turn as the answer (:func:`propose_scene`). The scripted instructor follows the
    proposal. The first scene is the random instructor's.
``exact+active+ask``
    as above, and after each demonstration, while the minimum subset is ambiguous, the
    robot asks up to ``questions`` times "does feature F matter?" for the feature that
    splits the candidates most evenly; the scripted instructor answers truthfully and
    the answer constrains the search (:meth:`ExactStrategy.tell`).

Metrics per learner (over all tasks x seeds): the exact-recovery rate after each number
of demonstrations, and *demonstrations to the exact set*: the first n after which the
subset equals the true set at every later demonstration up to the horizon (runs that
never settle count as "not reached", reported separately, and are excluded from the
median). For the ``exact`` learners a demonstration counts as exact only when the
reported subset is the true set *and* the minimum consistent subset is unique (the
information limit: no other subset of that size fits the demonstrations); the rate of
the reported subset alone, which a lucky tie-break can inflate (the true features come
early in column order), is kept as ``reported_rate_after``.

Deterministic: every random draw comes from :func:`.runner.task_rng` of the (seed, task):
its scenes (``default_rng([seed, task])``), proposal pool (``[seed, task, 1]``) and column
order (``[seed, task, 2]``). The jobs run on :class:`.runner.Workers`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import json
from pathlib import Path
import time
from typing import Sequence

import numpy as np

from pbd_learner.active import choose_feature_question
from pbd_learner.dataset import Dataset
from pbd_learner.refinement import IncrementalLearner
from pbd_learner.strategies import make_strategy

from .recovery import CHECKPOINTS, enumeration_complete
from .runner import task_rng, Workers
from .. import matching_task as mt
from ..active_teaching import propose_scene
from ..instructors import RandomInstructor

LEARNERS = ("paper", "jmi", "exact", "exact-shuffled", "exact+active", "exact+active+ask")
PASSIVE = {"paper": "paper", "jmi": "jmi", "exact": "exact", "exact-shuffled": "exact"}


@dataclass
class Run:
    learner: str
    task: str
    seed: int
    # Headline: after demonstration 1..n, the subset is the true set. For the exact
    # learners it must also be *certain* (the only minimum consistent subset), so a lucky
    # tie-break among alternatives does not count.
    exact: list[bool]
    reported: list[bool] = field(default_factory=list)  # subset == truth (tie-break incl.)
    unique: list[bool] = field(default_factory=list)    # exact learners: min subset unique
    questions: int = 0                    # feature questions asked (…+ask)
    seconds: float = 0.0

    @property
    def demos_to_exact(self) -> int | None:
        """First n from which the subset is the true set up to the horizon (None: never)."""
        return _settled(self.exact)

    @property
    def demos_to_reported(self) -> int | None:
        """As demos_to_exact, for the reported subset alone (tie-break included)."""
        return _settled(self.reported)


def _settled(flags: Sequence[bool]) -> int | None:
    """First n from which every flag up to the end is True (None: the last is False)."""
    n = len(flags)
    for i in range(n, 0, -1):
        if not flags[i - 1]:
            return i + 1 if i < n else None
    return 1


def run_passive(learner_name: str, task: str, seed: int, n_demos: int) -> Run:
    """One passive learner (see :data:`PASSIVE`) on the random instructor's scenes."""
    strategy = PASSIVE[learner_name]
    rule = mt.TASKS[task]
    truth = set(rule.relevant_features)
    order = (task_rng(seed, task, "column order").permutation(len(mt.FEATURE_NAMES))
             if learner_name.endswith("-shuffled") else np.arange(len(mt.FEATURE_NAMES)))
    instructor = RandomInstructor(rule, task_rng(seed, task))
    learner = IncrementalLearner(strategy)
    run = Run(learner_name, task, seed, [])
    t0 = time.perf_counter()
    for _ in range(n_demos):
        rec = mt.demonstration_record(instructor.next_scene(), rule)
        update = learner.add_demonstration([rec["features"][j] for j in order],
                                           [[row[j] for j in order] for row in rec["instances"]],
                                           rec["labels"])
        hit = set(update.subset) == truth
        run.reported.append(hit)
        if strategy == "exact":
            run.unique.append(not update.alternatives and enumeration_complete(update))
            hit = hit and run.unique[-1]
        run.exact.append(hit)
    run.seconds = time.perf_counter() - t0
    return run


def run_active(task: str, seed: int, n_demos: int, *, pool: int = 32, questions: int = 0
               ) -> Run:
    """``exact`` with scene proposals (and, with ``questions > 0``, feature questions)."""
    rule = mt.TASKS[task]
    truth = set(rule.relevant_features)
    rng, pool_rng = task_rng(seed, task), task_rng(seed, task, "proposal pool")
    strategy = make_strategy("exact")
    data = Dataset.empty(mt.FEATURE_NAMES)
    scene = RandomInstructor(rule, rng).next_scene()
    run = Run("exact+active" + ("+ask" if questions else ""), task, seed, [])
    asked: set[str] = set()
    t0 = time.perf_counter()
    for n in range(n_demos):
        rec = mt.demonstration_record(scene, rule)
        data.append(rec["features"], rec["instances"], rec["labels"])
        ref = strategy.refine(data, None, None)
        for _ in range(questions):
            if not ref.alternatives:
                break
            f = choose_feature_question([ref.subset, *ref.alternatives], mt.FEATURE_NAMES,
                                        asked)
            if f is None:
                break
            asked.add(f)
            strategy.tell(f, f in truth)   # the scripted instructor answers truthfully
            run.questions += 1
            ref = strategy.refine(data, None, None)
        run.reported.append(set(ref.subset) == truth)
        run.unique.append(not ref.alternatives and enumeration_complete(ref))
        run.exact.append(run.reported[-1] and run.unique[-1])
        if n + 1 < n_demos:
            scenes = [mt.sample_scene(rule, pool_rng, scene_id=f"proposal-{n + 1:03d}-{i:02d}")
                      for i in range(pool)]
            idx, _ = propose_scene(data, [ref.subset, *ref.alternatives], scenes)
            scene = scenes[idx]
    run.seconds = time.perf_counter() - t0
    return run


def _one(job):
    learner, task, seed, n_demos, n_active, pool, questions = job
    if learner in PASSIVE:
        return run_passive(learner, task, seed, n_demos)
    return run_active(task, seed, n_active, pool=pool,
                      questions=questions if learner.endswith("+ask") else 0)


def run_all(seeds: int, *, tasks: Sequence[str] = tuple(mt.TASKS), n_demos: int = 24,
            n_active: int = 12, pool: int = 32, questions: int = 2,
            learners: Sequence[str] = LEARNERS, processes: int = 2,
            workers: Workers | None = None) -> list[Run]:
    """
    Every learner on every task x seed (seeds 0..seeds-1), on ``workers``.

    Default: ``processes`` local worker processes.
    """
    jobs = [(lr, t, s, n_demos, n_active, pool, questions)
            for lr in learners for t in tasks for s in range(seeds)]
    return (workers or Workers(processes)).run(_one, jobs, desc="beyond", chunksize=8)


def summarize(runs: Sequence[Run]) -> dict:
    """Rates at the checkpoints and the spread of demonstrations-to-exact per learner."""
    out = {}
    for learner in dict.fromkeys(r.learner for r in runs):
        rs = [r for r in runs if r.learner == learner]
        horizon = len(rs[0].exact)
        rates = {n: float(np.mean([r.exact[n - 1] for r in rs]))
                 for n in CHECKPOINTS if n <= horizon}
        reported = {n: float(np.mean([r.reported[n - 1] for r in rs]))
                    for n in CHECKPOINTS if n <= horizon}
        reached = np.array([r.demos_to_exact for r in rs if r.demos_to_exact is not None])
        s = {"runs": len(rs), "horizon": horizon, "rate_after": rates,
             "reported_rate_after": reported,
             "curve": [float(np.mean([r.exact[i] for r in rs])) for i in range(horizon)],
             "reported_curve": [float(np.mean([r.reported[i] for r in rs]))
                                for i in range(horizon)],
             "not_reached": int(len(rs) - reached.size),
             "seconds_per_run": float(np.mean([r.seconds for r in rs]))}
        if reached.size:
            q1, med, q3 = np.percentile(reached, [25, 50, 75])
            s.update(median=float(med), q1=float(q1), q3=float(q3), max=int(reached.max()),
                     histogram={int(k): int(v) for k, v in
                                zip(*np.unique(reached, return_counts=True))})
        if rs[0].unique:
            settled = np.array([r.demos_to_reported for r in rs
                                if r.demos_to_reported is not None])
            if settled.size:
                q1, med, q3 = np.percentile(settled, [25, 50, 75])
                s["reported"] = {"median": float(med), "q1": float(q1), "q3": float(q3),
                                 "max": int(settled.max()),
                                 "not_reached": int(len(rs) - settled.size)}
            first_unique = [next((i + 1 for i, u in enumerate(r.unique) if u), None) for r in rs]
            fu = np.array([v for v in first_unique if v is not None])
            s["unique_median"] = float(np.median(fu)) if fu.size else None
            s["unique_max"] = int(fu.max()) if fu.size else None
            s["unique_but_wrong"] = int(sum(u and not e for r in rs
                                            for u, e in zip(r.unique, r.exact)))
        if learner.endswith("+ask"):
            q = np.array([r.questions for r in rs])
            s["questions_median"], s["questions_max"] = float(np.median(q)), int(q.max())
        out[learner] = s
    return out


def markdown_table(summary: dict, seeds: int, tasks: Sequence[str]) -> str:
    cps = [n for n in CHECKPOINTS if any(n <= s["horizon"] for s in summary.values())]
    head = ("| learner | runs | " + " | ".join(f"exact after {n}" for n in cps)
            + " | demos to exact: median [IQR] | max | not reached |\n")
    head += "|---" * (len(cps) + 5) + "|\n"
    lines = []
    for learner, s in summary.items():
        cells = [f"{100 * s['rate_after'][n]:.1f}%" if n in s["rate_after"] else "—"
                 for n in cps]
        spread = (f"{s['median']:g} [{s['q1']:g}–{s['q3']:g}]" if "median" in s else "—")
        lines.append(f"| {learner} | {s['runs']} | " + " | ".join(cells)
                     + f" | {spread} | {s.get('max', '—')} | {s['not_reached']} |")
    exact = {k: s for k, s in summary.items() if "reported" in s}
    if exact:
        lines.append("\nThe reported subset alone (tie-break included, certainty not required):\n")
        lines.append("| learner | " + " | ".join(f"after {n}" for n in cps)
                     + " | demos to the true subset: median [IQR] | max | not reached |")
        lines.append("|---" * (len(cps) + 4) + "|")
        for learner, s in exact.items():
            cells = [f"{100 * s['reported_rate_after'][n]:.1f}%"
                     if n in s["reported_rate_after"] else "—" for n in cps]
            r = s["reported"]
            lines.append(f"| {learner} | " + " | ".join(cells)
                         + f" | {r['median']:g} [{r['q1']:g}–{r['q3']:g}] | {r['max']} "
                         f"| {r['not_reached']} |")
    note = (f"\n{seeds} seeds x {len(tasks)} tasks ({', '.join(tasks)}), random instructor, "
            "30 features. 'Demos to exact': first demonstration after which the subset is the "
            "true set at every later one (within the horizon); runs that never settle are "
            "'not reached' and excluded from median/IQR/max.\n")
    return head + "\n".join(lines) + "\n" + note


def plot(summary: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for learner, s in summary.items():
        xs = np.arange(1, s["horizon"] + 1)
        line, = a.plot(xs, 100 * np.array(s["curve"]), marker=".",
                       label=learner + (" (certain)" if "reported" in s else ""))
        if "reported" in s:   # exact learners: also the reported subset alone, dashed
            a.plot(xs, 100 * np.array(s["reported_curve"]), ls="--", color=line.get_color(),
                   label=learner + " (reported)")
    a.set_xlabel("demonstrations")
    a.set_ylabel("runs with exactly the true feature set (%)")
    a.set_ylim(-2, 102)
    a.grid(alpha=.3)
    a.legend(fontsize=8)
    names = list(summary)
    width = 0.8 / len(names)
    for i, learner in enumerate(names):
        h = summary[learner].get("histogram", {})
        ks = np.array(sorted(h), dtype=float)
        total = summary[learner]["runs"]
        if ks.size:
            b.bar(ks + (i - len(names) / 2) * width, [100 * h[k] / total for k in sorted(h)],
                  width=width, label=learner)
    b.set_xlabel("demonstrations to the exact set (settled)")
    b.set_ylabel("runs (%)")
    b.set_xlim(0.3, 24.7)
    b.grid(alpha=.3)
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_outputs(runs: Sequence[Run], out_dir: Path, *, seeds: int,
                  tasks: Sequence[str], config: dict) -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = summarize(runs)
    (out_dir / "beyond.json").write_text(json.dumps(
        {"config": config, "summary": summary,
         "runs": [{"learner": r.learner, "task": r.task, "seed": r.seed,
                   "exact": r.exact, "reported": r.reported, "unique": r.unique,
                   "questions": r.questions,
                   "demos_to_exact": r.demos_to_exact,
                   "demos_to_reported": r.demos_to_reported} for r in runs]}, indent=1))
    (out_dir / "beyond.md").write_text(markdown_table(summary, seeds, tasks))
    plot(summary, out_dir / "beyond.png")
    return summary
