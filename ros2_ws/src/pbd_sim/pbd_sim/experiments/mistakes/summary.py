"""The summary of the mistakes suite's runs, and the headline numbers with their targets."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .conditions import Condition, DETECT_AT, DETECTORS, LOOPS
from .corrections import LoopRun
from .learner_runs import Run
from ..recovery import CHECKPOINTS


def _spread(values: Sequence[float]) -> dict:
    """Median, quartiles and max of ``values`` (empty: n = 0 only)."""
    v = np.asarray(values, dtype=float)
    if not v.size:
        return {"n": 0}
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"n": int(v.size), "median": float(med), "q1": float(q1), "q3": float(q3),
            "max": float(v.max())}


def update_seconds(runs: Sequence) -> dict:
    """
    Mean and longest learner update over ``runs``; the (task, seed, update) of the longest.

    ``cut_short``: the updates stopped at the search limit (``Condition.search_steps``).
    """
    slow = max(runs, key=lambda r: r.clock.slowest)
    return {"mean": (sum(r.clock.seconds for r in runs)
                     / max(1, sum(r.clock.updates for r in runs))),
            "max": slow.clock.slowest,
            "slowest": [slow.task, slow.seed, slow.clock.slowest_update],
            "cut_short": sum(r.clock.cut_short for r in runs)}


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


TARGETS = {  # (condition, number) -> (">=" or "<=", bound): the targets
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
