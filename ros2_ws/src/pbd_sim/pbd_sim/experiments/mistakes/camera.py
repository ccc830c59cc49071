"""
The mistakes suite seen through the camera: the same runs, the camera observer beside the truth.

``pbd compare --observer camera --camera-noise PRESET`` runs the learners of
:data:`CAMERA_LEARNERS` under the conditions of :data:`CAMERA_CONDITIONS` (clean, and one
wrong placement) twice on the same (task, seed): with the world's truth as the observer
(the suite as it runs without a camera) and with the camera observer of
:mod:`..camera_rig` (every demonstration rendered under the preset, perceived, observed).
One job is one (task, seed): it renders each demonstration once, whatever the condition
(a demonstration without a mistake looks the same in both) and the learner, and feeds it
to every learner (:class:`..camera_rig.SharedRecords`).

Scored as the suite scores: after each demonstration, the reported subset is the true set
(``paper``, ``jmi``), and certain (``exact``, ``robust``: the only optimal subset, the
enumeration complete). *Demonstrations to the true set*: the first n from which that holds
up to the horizon; runs that never settle are counted as not reached, and the percentiles
take them as beyond the horizon. The report (:func:`write_outputs`) puts the two observers
side by side, with what perception got wrong in the demonstrations it read.
"""
from __future__ import annotations

from dataclasses import asdict
import json
from pathlib import Path
from typing import Sequence

import numpy as np

from .conditions import CERTAIN, Condition
from .learner_runs import run_learner
from .summary import learner_summary
from ..camera_rig import percentiles, Seen, SharedRecords
from ..runner import Workers
from ... import matching_task as mt

CAMERA_LEARNERS = ("paper", "jmi", "exact", "robust")
CAMERA_CONDITIONS = (Condition("clean", demos=6, learners=CAMERA_LEARNERS),
                     Condition("mistakes-1", mistakes=1, demos=6, learners=CAMERA_LEARNERS))
OBSERVERS = ("truth", "camera")
WITHIN_DEMOS = 4           # the headline: the true set (and certain) after this many
TRANSPORTER_DEMOS = 10     # Zeng et al. (CoRL 2020): 100 % on place-red-in-green from 10


def _one(job: tuple) -> dict:
    conditions, task, seed, preset, renderer, questions = job
    shared = SharedRecords(preset, renderer)
    runs = []
    for observer in OBSERVERS:
        for c in conditions:
            for learner in c.learners:
                run = run_learner(c, learner, task, seed, questions=questions,
                                  observer=shared.observe if observer == "camera" else None)
                runs.append((observer, run))
    return {"task": task, "seed": seed, "runs": runs, "seen": list(shared.seen.values())}


def jobs_of(conditions: Sequence[Condition], seeds: int, preset: str, *, renderer: str = "auto",
            tasks: Sequence[str] = tuple(mt.TASKS), questions: int = 2) -> list[tuple]:
    """Every (task, seed) job."""
    return [(tuple(conditions), t, s, preset, renderer, questions)
            for t in tasks for s in range(seeds)]


def run_all(conditions: Sequence[Condition], seeds: int, preset: str, *,
            renderer: str = "auto", tasks: Sequence[str] = tuple(mt.TASKS),
            questions: int = 2, workers: Workers | None = None) -> list[dict]:
    """Every job of :func:`jobs_of` on ``workers``; the jobs' results in job order."""
    return (workers or Workers(1)).run(
        _one, jobs_of(conditions, seeds, preset, renderer=renderer, tasks=tasks,
                      questions=questions), desc=f"camera-{preset}", unit="scene")


def settled(flags: Sequence[bool]) -> int | None:
    """Return the first n from which every flag to the end is True (None: the last is False)."""
    n = len(flags)
    for i in range(n, 0, -1):
        if not flags[i - 1]:
            return i + 1 if i < n else None
    return 1


def _right(run) -> list[bool]:
    """After each demonstration: the true set (and certain, for the learners that can be)."""
    return run.certain if run.learner.split("+")[0] in CERTAIN else run.reported


def to_true_set(runs) -> dict:
    """Demonstrations to the true set: median, 90th percentile, not reached (beyond horizon)."""
    horizon = len(_right(runs[0]))
    values = [settled(_right(r)) for r in runs]
    v = np.array([horizon + 1 if x is None else x for x in values], dtype=float)
    med, p90 = np.percentile(v, [50, 90], method="inverted_cdf")
    show = lambda x: None if x > horizon else int(x)        # noqa: E731
    return {"median": show(med), "p90": show(p90), "horizon": horizon,
            "not_reached": sum(x is None for x in values)}


def summarize(results: Sequence[dict], conditions: Sequence[Condition]) -> dict:
    """Per condition, learner and observer: the suite's summary and the demonstrations needed."""
    runs = [pair for r in results for pair in r["runs"]]
    out = {}
    for c in conditions:
        out[c.name] = {}
        for learner in c.learners:
            out[c.name][learner] = {}
            for observer in OBSERVERS:
                mine = [run for o, run in runs
                        if o == observer and run.condition == c.name and run.learner == learner]
                s = learner_summary(mine)
                s.pop("update_seconds")
                flags = [_right(r)[min(WITHIN_DEMOS, c.demos) - 1] for r in mine]
                s["within"] = float(np.mean(flags))
                s["to_true_set"] = to_true_set(mine)
                out[c.name][learner][observer] = s
    return out


def perception_summary(results: Sequence[dict]) -> dict:
    """Count what perception got wrong in the demonstrations it read, and what it cost."""
    seen: list[Seen] = [s for r in results for s in r["seen"]]
    readings, wrong = sum(s.readings for s in seen), sum(s.wrong for s in seen)
    render = [ms for s in seen for ms in s.render_ms]
    perceive = [ms for s in seen for ms in s.perceive_ms]
    return {"demonstrations": len(seen), "frames": len(render),
            "renderers": sorted({s.renderer for s in seen}),
            "readings": readings, "wrong_readings": wrong,
            "demonstrations_with_a_wrong_reading": sum(s.wrong > 0 for s in seen),
            "blocks": 5 * len(seen), "blocks_misplaced": sum(s.misplaced for s in seen),
            "blocks_left_out": sum(s.left_out for s in seen),
            "render_ms": percentiles(render), "perceive_ms": percentiles(perceive)}


def run_dict(observer: str, run) -> dict:
    """One run as the JSON file holds it."""
    return {"observer": observer, "condition": run.condition, "learner": run.learner,
            "task": run.task, "seed": run.seed, "reported": run.reported,
            "certain": run.certain, "mistakes": run.mistakes}


def _pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def _spread(t: dict) -> str:
    show = lambda v: str(v) if v is not None else f"> {t['horizon']}"   # noqa: E731
    return f"{show(t['median'])} / {show(t['p90'])}"


def headline(summary: dict, preset: str) -> list[list[str]]:
    """Return the clean condition's must-show rows: (what, truth, camera, target, met)."""
    rows = []
    clean = summary.get("clean", {})
    for learner in ("exact", "robust"):
        if learner not in clean:
            continue
        t, c = clean[learner]["truth"]["within"], clean[learner]["camera"]["within"]
        target = (c >= 0.99 and c >= t - 0.01) if preset == "realistic" else None
        rows.append([f"{learner}: true set and certain after {WITHIN_DEMOS}", _pct(t), _pct(c),
                     ">= 99%, at most 1 point below the truth" if preset == "realistic"
                     else "—", "" if target is None else ("yes" if target else "no")])
    if preset != "realistic" and {"exact", "robust"} <= set(clean):
        loss = {lr: clean[lr]["truth"]["within"] - clean[lr]["camera"]["within"]
                for lr in ("exact", "robust")}
        rows.append([f"points lost to the camera after {WITHIN_DEMOS}: exact / robust",
                     "—", f"{100 * loss['exact']:.1f} / {100 * loss['robust']:.1f}",
                     "robust loses less than exact (or neither loses)",
                     "yes" if loss["robust"] < loss["exact"] or max(loss.values()) <= 0
                     else "no"])
    return rows


def markdown(summary: dict, perception: dict, config: dict) -> str:
    """Return the report: headline, the observers side by side, perception, the anchor."""
    preset = config["camera_noise"]
    lines = [f"# The learners from pixels: camera `{preset}` beside the world's truth", "",
             "Command:", "", f"    {config['command']}", "",
             f"{config['seeds']} seeds x {len(config['tasks'])} tasks, random instructor, "
             f"{config['demos']} demonstrations a run; wall time {config['wall_seconds']} s "
             f"with {config['jobs']} worker process{'es' * (config['jobs'] != 1)} "
             f"(renderer {', '.join(perception['renderers']) or '—'}). What the runs are: "
             "`pbd_sim/experiments/mistakes/camera.py`.", "",
             "## Headline", "", "| number | truth | camera | target | met |",
             "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in headline(summary, preset)]
    lines += ["", "## Side by side", "",
              f"True set after n demonstrations (`exact`, `robust`: and certain); "
              f"demonstrations to the true set, median / 90th percentile (\"> {config['demos']}\""
              ": not reached within the horizon).", "",
              f"| condition | learner | truth after {WITHIN_DEMOS} | camera after {WITHIN_DEMOS} "
              f"| truth after {config['demos']} | camera after {config['demos']} | truth: demos "
              "to the true set | camera: demos to the true set | camera: not reached |",
              "|---|---|---|---|---|---|---|---|---|"]
    for cond, learners in summary.items():
        for learner, obs in learners.items():
            t, c = obs["truth"], obs["camera"]
            key = "certain_curve" if "certain_curve" in t else "curve"
            lines.append(f"| {cond} | {learner} | {_pct(t['within'])} | {_pct(c['within'])} "
                         f"| {_pct(t[key][-1])} | {_pct(c[key][-1])} "
                         f"| {_spread(t['to_true_set'])} | {_spread(c['to_true_set'])} "
                         f"| {c['to_true_set']['not_reached']} |")
    p = perception
    ms = lambda v: "—" if v[0] is None else f"{v[0]:.1f} / {v[1]:.1f}"     # noqa: E731
    lines += ["", "## What perception read", "",
              f"Over the {p['demonstrations']} demonstrations rendered ({p['frames']} frames: "
              "each at its start and at Finish; a demonstration shared by conditions or "
              "learners is rendered once):", "",
              "| readings | wrong | demonstrations with a wrong reading | blocks | "
              "placed on another place or left out | render ms median / p95 | "
              "perception ms median / p95 |", "|---|---|---|---|---|---|---|",
              f"| {p['readings']} | {p['wrong_readings']} "
              f"({100 * p['wrong_readings'] / max(1, p['readings']):.3f}%) "
              f"| {p['demonstrations_with_a_wrong_reading']} | {p['blocks']} "
              f"| {p['blocks_misplaced']} (left out {p['blocks_left_out']}) "
              f"| {ms(p['render_ms'])} | {ms(p['perceive_ms'])} |", ""]
    clean = summary.get("clean", {})
    spread = "; ".join(f"`{lr}` {_spread(clean[lr]['camera']['to_true_set'])}"
                       for lr in ("exact", "robust") if lr in clean)
    lines += ["## Against the anchor", "",
              f"Demonstrations from pixels to the true rule (clean, median / 90th "
              f"percentile): {spread}. Transporter Networks (Zeng et al., CoRL 2020) reach "
              f"100 % on place-red-in-green from {TRANSPORTER_DEMOS} demonstrations (84.5 % "
              "from 1). The tasks are not the same: Transporter learns a pick-and-place policy "
              "from RGB-D images and is scored on the task's success over 100 test episodes; "
              "here the robot learns a readable rule (which features of block and place must "
              "match) from perceived objects, and is scored on finding exactly the rule's "
              "features.", "", f"![curves](compare-camera-{preset}.png)", ""]
    return "\n".join(lines)


def plot(summary: dict, path: Path) -> None:
    """Curves per condition: each learner's share of runs right, truth dashed, camera solid."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(summary), figsize=(5.5 * len(summary), 4), squeeze=False)
    for ax, (cond, learners) in zip(axes[0], summary.items()):
        for learner, obs in learners.items():
            key = "certain_curve" if "certain_curve" in obs["truth"] else "curve"
            xs = np.arange(1, len(obs["truth"][key]) + 1)
            line, = ax.plot(xs, 100 * np.array(obs["camera"][key]), marker=".",
                            label=f"{learner}, camera")
            ax.plot(xs, 100 * np.array(obs["truth"][key]), ls="--", color=line.get_color(),
                    label=f"{learner}, truth")
        ax.set_title(cond)
        ax.set_xlabel("demonstrations")
        ax.set_ylabel("runs with the true set (exact, robust: certain) (%)")
        ax.set_ylim(-2, 102)
        ax.grid(alpha=.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_outputs(results: Sequence[dict], conditions: Sequence[Condition], out: Path,
                  config: dict) -> dict:
    """Write compare-camera-PRESET.json, .md and .png into ``out``; return the summary."""
    out.mkdir(parents=True, exist_ok=True)
    preset = config["camera_noise"]
    summary = summarize(results, conditions)
    perception = perception_summary(results)
    data = {"config": config | {"conditions": [asdict(c) | {"describe": c.describe()}
                                               for c in conditions]},
            "summary": summary, "perception": perception,
            # per (task, seed): [readings, wrong, misplaced, left out] of each rendered scene
            "seen": [[r["task"], r["seed"], [[s.readings, s.wrong, s.misplaced, s.left_out]
                                             for s in r["seen"]]] for r in results],
            "runs": [run_dict(o, run) for r in results for o, run in r["runs"]]}
    (out / f"compare-camera-{preset}.json").write_text(json.dumps(data, indent=1) + "\n")
    (out / f"compare-camera-{preset}.md").write_text(markdown(summary, perception, config))
    plot(summary, out / f"compare-camera-{preset}.png")
    return summary
