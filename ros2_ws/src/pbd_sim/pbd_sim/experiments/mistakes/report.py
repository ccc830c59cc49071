"""
The mistakes suite's report: mistakes.json, the markdown tables and the figure.

matplotlib is imported only when the figure is drawn (with the headless Agg backend).
"""
from __future__ import annotations

from dataclasses import asdict
import json
from pathlib import Path
from typing import Sequence

import numpy as np

from .conditions import Condition, DETECT_AT
from .summary import headline, summarize


def _pct(v) -> str:
    return "—" if v is None else f"{100 * v:.1f}%"


def _iqr(s: dict) -> str:
    return "—" if not s.get("n") else f"{s['median']:g} [{s['q1']:g}–{s['q3']:g}]"


def markdown(summary: dict, heads: list[dict], config: dict) -> str:
    """Return the report: the headline numbers with their targets, then one table per part."""
    lines = ["# Teaching with mistakes", "", "Command:", "", f"    {config['command']}", "",
             f"{config['seeds']} seeds x {len(config['tasks'])} tasks, random instructor, "
             f"30 features; wall time {config['wall_seconds']} s with {config['jobs']} "
             "workers" + (f" of the Dask cluster at {config['scheduler']}"
                          if config.get("scheduler") else "") + ".", "",
             "## Headline numbers", "",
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
            short = f" ({t['cut_short']} cut short)" if t["cut_short"] else ""
            lines.append(f"| {learner} | " + " | ".join(cells) + f" | {certain} | {fs} | {q} "
                         f"| {t['mean']:.3f} / {t['max']:.2f}{short} |")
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
