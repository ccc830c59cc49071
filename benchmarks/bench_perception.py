"""
Benchmark of perception (pbd_sim.perception) on the world camera's frames, per camera preset.

For each seeded scene: load it under the preset, put 0 to 3 blocks (drawn at random) on
random places by hand, render one camera frame, perceive it, and score the detections
against the world's truth (the scene's attributes and the bodies' poses; perception itself
sees only the pixels and the published calibration). Detections are matched to objects of
their kind by table distance (Hungarian; at most 20 mm for a block, 40 mm for a place);
an object left unmatched is *missed*, a detection left unmatched is *false*.

Measured per frame, in the same process: perception alone; the baseline, one plain
``cv2.cvtColor`` (RGB to grey) + ``cv2.threshold`` + ``cv2.findContours`` pass over the same
frame, and the ratio of the two; the render alone with the renderer the frames come from
(``--renderer``, default ``auto``: EGL where it loads) and, every fifth scene of an EGL
run, with TinyRenderer in the same client (TinyRenderer against EGL).

    python benchmarks/bench_perception.py --scenes 1000 --presets realistic

(from a shell where ``source scripts/env.sh`` has run). Each preset writes
``<preset>.json``, ``<preset>.png`` and two sample frames with the detections drawn; the
README of the folder is rewritten from every ``<preset>.json`` there. ``--fit`` instead
renders scenes of its own seeds (apart from the benchmark's), fits the score models and
writes ``pbd_sim/perception/fitted.py``.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
import platform
import sys
import time

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment, minimize
from scipy.stats import rankdata

from pbd_sim import bodies
from pbd_sim import camera as cam
from pbd_sim import matching_task as mt
from pbd_sim.experiments.runner import Workers
from pbd_sim.perception import Calibration, perceive, read_features, SEEN_ATTRIBUTES
from pbd_sim.perception import scores as score_models
from pbd_sim.render import write_png
from pbd_sim.world import TabletopWorld

REPO = Path(__file__).resolve().parents[1]
FITTED = REPO / "ros2_ws" / "src" / "pbd_sim" / "pbd_sim" / "perception" / "fitted.py"
GATE_MM = {"block": 20.0, "place": 40.0}
FIT_STREAM = 100          # the fitting scenes: default_rng([seed, FIT_STREAM + preset index, i])
CHUNK = 20                # scenes a worker renders with one world
SAMPLES = 2               # sample frames drawn per preset
LOW = 0.9                 # a reading scored below this is drawn as doubtful
BINS = 10


def scene_for(seed: int, stream: int, index: int):
    """Return the scene and the blocks placed by hand (block id, place id) of one index."""
    rng = np.random.default_rng([seed, stream, index])
    scene = mt.scene_from_seed(mt.PAPER_TASK, mt.draw_seed(rng))
    n = int(rng.integers(0, 4))
    blocks = rng.permutation(len(scene.blocks))[:n]
    places = rng.integers(0, len(scene.places), size=n)
    return scene, [(scene.blocks[b].id, scene.places[q].id) for b, q in zip(blocks, places)]


def calibration_of(camera) -> Calibration:
    """Return what perception is told: the published (nominal) calibration."""
    info = camera.camera_info_fields()
    return Calibration.from_camera_info(info["k"], info["width"], info["height"],
                                        camera.pose())


def truth(world) -> list[tuple]:
    """(object, kind, (x, y, top z)) of every block and place, from the world's state."""
    out = []
    for obj, body in world.pieces():
        (x, y, z), _ = world.bc.getBasePositionAndOrientation(body)
        top = z - bodies.rest_height(obj, world.geometry) + bodies.top_height(obj, world.geometry)
        out.append((obj, obj.kind, (x, y, top)))
    return out


def match(seen: list, truths: list):
    """Return (seen, truth) index pairs of a kind within the gate, the missed, the false count."""
    pairs, missed, false = [], [], 0
    for kind in ("block", "place"):
        si = [i for i, s in enumerate(seen) if s.kind == kind]
        ti = [j for j, t in enumerate(truths) if t[1] == kind]
        if si and ti:
            cost = np.array([[1000 * np.hypot(seen[i].position[0] - truths[j][2][0],
                                              seen[i].position[1] - truths[j][2][1])
                              for j in ti] for i in si])
            rows, cols = linear_sum_assignment(cost)
            ok = [(si[r], ti[c]) for r, c in zip(rows, cols) if cost[r, c] <= GATE_MM[kind]]
        else:
            ok = []
        pairs += ok
        missed += sorted(set(ti) - {j for _, j in ok})
        false += len(si) - len(ok)
    return pairs, missed, false


def baseline(rgb: np.ndarray) -> float:
    """Seconds of one plain cvtColor + threshold + findContours pass over ``rgb``."""
    t = time.perf_counter()
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    _, binary = cv2.threshold(grey, 128, 255, cv2.THRESH_BINARY)
    cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    return time.perf_counter() - t


def _load(world, seed, stream, index, preset):
    scene, moves = scene_for(seed, stream, index)
    world.load_scene(scene, camera_noise=preset)
    for block_id, place_id in moves:
        world.place_block(block_id, place_id)
    return scene, moves


def frames(preset: str, seed: int, stream: int, indices, renderer: str):
    """
    Yield ``(world, calibration, index, frame, render seconds)`` for scenes ``indices``.

    One world of the preset serves them all (a worker's job); each scene is loaded, its
    blocks put by hand, and one camera frame rendered and timed.
    """
    with TabletopWorld(camera_noise=preset, renderer=renderer) as world:
        calibration = calibration_of(world.camera)
        for index in indices:
            _load(world, seed, stream, index, preset)
            t = time.perf_counter()
            frame = world.camera_frame()
            yield world, calibration, index, frame, time.perf_counter() - t


def run_chunk(job: tuple) -> list[dict]:
    """Benchmark scenes ``indices`` of one preset in one world (a worker's job)."""
    preset, seed, indices, samples, renderer = job
    out = []
    stream = cam.CAMERA_NOISE.index(preset)
    for world, calibration, index, frame, render_s in frames(preset, seed, stream, indices,
                                                             renderer):
        other = {}
        if index % 5 == 0:
            name = "tiny" if frame.renderer == "egl" else "egl"
            if name == "tiny":        # EGL draws only in a client it was loaded into
                c = world.camera
                t = time.perf_counter()
                cam.capture(world.bc, c.width, c.height, c.view_matrix(),
                            c.projection_matrix(name), name)
                other[name] = 1e3 * (time.perf_counter() - t)
        base_s = baseline(frame.rgb)
        t, cpu = time.perf_counter(), time.thread_time()
        seen = perceive(frame.rgb, frame.depth, calibration)
        perceive_s, perceive_cpu = time.perf_counter() - t, time.thread_time() - cpu
        truths = truth(world)
        pairs, missed, false = match(seen, truths)
        readings, position, height = [], [], []
        for i, j in pairs:
            obj, kind, (x, y, z) = truths[j]
            s = seen[i]
            position.append(1000 * float(np.hypot(s.position[0] - x, s.position[1] - y)))
            height.append(1000 * float(s.position[2] - z))
            for a in SEEN_ATTRIBUTES:
                value, score = s.best(a)
                readings.append((kind, a, obj.attributes[a], value, float(score)))
        record = {"index": index, "renderer": frame.renderer, "render_ms": 1e3 * render_s,
                  "other_render_ms": other, "perceive_ms": 1e3 * perceive_s,
                  "perceive_cpu_ms": 1e3 * perceive_cpu,
                  "baseline_ms": 1e3 * base_s, "missed": len(missed), "false": false,
                  "missed_ids": [truths[j][0].id for j in missed],
                  "readings": readings, "position_mm": position, "height_mm": height}
        if index in samples:
            record["sample"] = (frame.rgb, seen)
        out.append(record)
    return out


def fit_chunk(job: tuple) -> list[tuple]:
    """(kind, attribute, features, true value index) of every matched object (for --fit)."""
    preset, seed, indices, renderer = job
    out = []
    stream = FIT_STREAM + cam.CAMERA_NOISE.index(preset)
    for world, calibration, _, frame, _ in frames(preset, seed, stream, indices, renderer):
        found = read_features(frame.rgb, frame.depth, calibration)
        truths = truth(world)
        pairs, _, _ = match(found, truths)
        for i, j in pairs:
            obj = truths[j][0]
            for a in SEEN_ATTRIBUTES:
                label = score_models.VALUES[obj.kind][a].index(obj.attributes[a])
                out.append((obj.kind, a, tuple(found[i].features[a]), label))
    return out


# --------------------------------------------------------------------------- statistics

def percentile(values, q) -> float | None:
    return float(np.percentile(values, q)) if len(values) else None


def ece_and_bins(confidence: np.ndarray, correct: np.ndarray):
    """Return the expected calibration error over :data:`BINS` bins of [0.5, 1], and the bins."""
    edges = np.linspace(0.5, 1.0, BINS + 1)
    which = np.clip(np.digitize(confidence, edges) - 1, 0, BINS - 1)
    bins, ece = [], 0.0
    for b in range(BINS):
        inside = which == b
        if inside.any():
            acc, conf = float(correct[inside].mean()), float(confidence[inside].mean())
            ece += inside.mean() * abs(acc - conf)
            bins.append({"low": float(edges[b]), "high": float(edges[b + 1]),
                         "count": int(inside.sum()), "accuracy": acc, "confidence": conf})
    return float(ece), bins


def auroc(score: np.ndarray, positive: np.ndarray) -> float | None:
    """Area under the ROC curve of ``score`` for ``positive`` (Mann-Whitney, ties halved)."""
    n_pos, n_neg = int(positive.sum()), int((~positive).sum())
    if n_pos == 0 or n_neg == 0:
        return None
    ranks = rankdata(score)
    return float((ranks[positive].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def summarize(preset: str, records: list[dict], command: str) -> dict:
    readings = [r for rec in records for r in rec["readings"]]
    kinds = np.array([r[0] for r in readings])
    attrs = np.array([r[1] for r in readings])
    correct = np.array([r[2] == r[3] for r in readings], dtype=bool)
    conf = np.array([r[4] for r in readings], dtype=float)
    accuracy, confusion = {}, {}
    for a in SEEN_ATTRIBUTES:
        sel = attrs == a
        accuracy[a] = float(correct[sel].mean()) if sel.any() else None
        for kind in ("block", "place"):
            values = score_models.VALUES[kind][a]
            table = [[sum(1 for r in readings if r[0] == kind and r[1] == a and r[2] == t
                          and r[3] == p) for p in values] for t in values]
            confusion[f"{kind}.{a}"] = {"values": list(values), "rows_true_columns_read": table}
    ece, bins = ece_and_bins(conf, correct)
    position = [p for rec in records for p in rec["position_mm"]]
    height = [abs(h) for rec in records for h in rec["height_mm"]]
    perceive_ms = [rec["perceive_ms"] for rec in records]
    cpu_ms = [rec["perceive_cpu_ms"] for rec in records]
    base_ms = [rec["baseline_ms"] for rec in records]
    ratio = [p / b for p, b in zip(perceive_ms, base_ms)]
    render = {}
    for rec in records:
        render.setdefault(rec["renderer"], []).append(rec["render_ms"])
        for name, ms in rec["other_render_ms"].items():
            render.setdefault(name, []).append(ms)
    n_objects = sum(len(rec["position_mm"]) + rec["missed"] for rec in records)
    return {
        "preset": preset, "command": command, "scenes": len(records),
        "objects": n_objects, "readings": len(readings),
        "machine": {"python": platform.python_version(), "opencv": cv2.__version__,
                    "numpy": np.__version__, "renderer": records[0]["renderer"]},
        "accuracy": accuracy,
        "accuracy_by_kind": {f"{k}.{a}": float(correct[(attrs == a) & (kinds == k)].mean())
                             for a in SEEN_ATTRIBUTES for k in ("block", "place")
                             if ((attrs == a) & (kinds == k)).any()},
        "wrong_readings": int((~correct).sum()),
        "confusion": confusion,
        "missed": sum(rec["missed"] for rec in records),
        "missed_where": [[rec["index"], rec["missed_ids"]] for rec in records if rec["missed"]],
        "false": sum(rec["false"] for rec in records),
        "position_mm": {"median": percentile(position, 50), "p95": percentile(position, 95),
                        "max": max(position) if position else None},
        "height_error_mm": {"median": percentile(height, 50), "p95": percentile(height, 95)},
        "ece": ece, "reliability": bins,
        "auroc_right_vs_wrong": auroc(conf, correct),
        "time_ms": {
            "perceive": {"median": percentile(perceive_ms, 50),
                         "p95": percentile(perceive_ms, 95)},
            "perceive_cpu": {"median": percentile(cpu_ms, 50), "p95": percentile(cpu_ms, 95)},
            "baseline": {"median": percentile(base_ms, 50), "p95": percentile(base_ms, 95)},
            "ratio": {"median": percentile(ratio, 50), "p95": percentile(ratio, 95)},
            "render": {name: {"median": percentile(ms, 50), "p95": percentile(ms, 95),
                              "frames": len(ms)} for name, ms in sorted(render.items())}},
    }


# --------------------------------------------------------------------------- pictures

def draw(rgb: np.ndarray, seen: list) -> np.ndarray:
    """Draw each detection's box and its readings (doubtful ones in yellow) on the frame."""
    img = np.ascontiguousarray(rgb.copy())
    short = {"background_color": "bg", "bounding_color": "rim", "outside_shape": "out",
             "inside_shape": "in", "size": "size"}
    for s in seen:
        cx, cy, w, h = s.bbox
        doubtful = [a for a in SEEN_ATTRIBUTES if s.best(a)[1] < LOW]
        color = (255, 220, 0) if doubtful else (0, 90, 255)
        cv2.rectangle(img, (int(cx - w / 2), int(cy - h / 2)), (int(cx + w / 2), int(cy + h / 2)),
                      color, 1)
        lines = [f"{short[a]} {s.best(a)[0][:4]}" + ("?" if a in doubtful else "")
                 for a in SEEN_ATTRIBUTES]
        for k, line in enumerate(lines):
            cv2.putText(img, line, (int(cx - w / 2), int(cy - h / 2) + 9 + 9 * k),
                        cv2.FONT_HERSHEY_PLAIN, 0.65, (255, 255, 0) if "?" in line else
                        (255, 255, 255), 1, cv2.LINE_AA)
    return img


def plot(summary: dict, position: list, path: Path) -> None:
    """Accuracy by attribute, the reliability diagram and the position errors, in one PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    ax = axes[0]
    labels = list(summary["accuracy_by_kind"])
    values = [100 * summary["accuracy_by_kind"][k] for k in labels]
    ax.barh(range(len(labels)), values, color="#4477aa")
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    ax.set_xlim(min(values + [99.0]) - 0.5, 100.05)
    ax.axvline(99.9, color="k", ls="--", lw=0.8)
    ax.set_xlabel("accuracy (%)  [dashed: 99.9 % target]")
    ax.set_title(f"{summary['preset']}: readings right, {summary['scenes']} scenes")
    ax = axes[1]
    bins = summary["reliability"]
    ax.plot([0.5, 1], [0.5, 1], "k--", lw=0.8)
    ax.plot([b["confidence"] for b in bins], [b["accuracy"] for b in bins], "o-",
            color="#cc6677")
    for b in bins:
        ax.annotate(str(b["count"]), (b["confidence"], b["accuracy"]), fontsize=7,
                    xytext=(2, -10), textcoords="offset points")
    ax.set_xlabel("score of the value read (bin mean)")
    ax.set_ylabel("fraction right")
    ax.set_title(f"reliability: ECE {summary['ece']:.4f}")
    ax = axes[2]
    ax.hist(position, bins=40, color="#228833")
    ax.set_ylabel("objects")
    ax.set_title(f"position error: median {summary['position_mm']['median']:.2f} mm, "
                 f"p95 {summary['position_mm']['p95']:.2f} mm")
    ax.set_xlabel("table distance, detection to truth (mm)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# --------------------------------------------------------------------------- report

def fmt(v, spec=".2f", none="n/a"):
    return none if v is None else format(v, spec)


def targets(found: dict) -> list[tuple[str, str, bool]]:
    """(target, measured, met) of issue 24's Must show, for the presets in ``found``."""
    rows = []
    real, hard = found.get("realistic"), found.get("hard")
    if real:
        worst = min(SEEN_ATTRIBUTES, key=lambda a: real["accuracy"][a])
        acc = real["accuracy"][worst]
        rows += [("realistic: every attribute >= 99.9 %", f"lowest {100 * acc:.2f} % ({worst})",
                  acc >= 0.999),
                 ("realistic: no missed and no false objects",
                  f"{real['missed']} missed, {real['false']} false",
                  real["missed"] == 0 and real["false"] == 0),
                 ("realistic: median position error <= 3 mm",
                  f"{fmt(real['position_mm']['median'])} mm",
                  (real["position_mm"]["median"] or 99) <= 3.0),
                 ("realistic: ECE <= 0.03", f"{real['ece']:.4f}", real["ece"] <= 0.03)]
    if hard:
        au = hard["auroc_right_vs_wrong"]
        rows.append(("hard: AUROC of the score, right against wrong readings, >= 0.9",
                     fmt(au, ".3f"), au is not None and au >= 0.9))
    for p, s in found.items():
        t, c = s["time_ms"]["perceive"], s["time_ms"]["perceive_cpu"]
        rows.append((f"{p}: perception <= 20 ms a frame, median and p95 (wall clock)",
                     f"{fmt(t['median'])} / {fmt(t['p95'])} ms",
                     t["median"] <= 20 and t["p95"] <= 20))
        rows.append((f"{p}: the same in CPU time",
                     f"{fmt(c['median'])} / {fmt(c['p95'])} ms",
                     c["median"] <= 20 and c["p95"] <= 20))
    return rows


def write_readme(out: Path) -> None:
    """README.md of ``out`` from every ``<preset>.json`` there."""
    found = {p: json.loads((out / f"{p}.json").read_text()) for p in cam.CAMERA_NOISE
             if (out / f"{p}.json").exists()}
    lines = ["# Perception from the world camera's pixels", "",
             "Written by `benchmarks/bench_perception.py` (its docstring says what is "
             "measured and how); every number below is from the `<preset>.json` beside it.",
             "", "## Reproduce", ""]
    for p, s in found.items():
        lines.append(f"    {s['command']}")
    lines += ["", "(from a shell where `source scripts/env.sh` has run; tests/pbd_sim/"
              "test_perception.py runs this command on 3 scenes). The score models were "
              "fitted with the command in `pbd_sim/perception/fitted.py`, on scenes of other "
              "seeds.", "",
              "What a run is: each scene is a seeded paper-task scene with 0 to 3 blocks put "
              "on places by hand, under the preset's look (`pbd_sim/camera.py`: light, "
              "shades, pixel and depth noise, blur, the camera's true pose off its published "
              "calibration by up to 1.5 mm and 0.15 degrees (`realistic`) or 4 mm and 0.4 "
              "degrees (`hard`); `hard` also builds the pieces with sizes 29 and 33 mm and "
              "decals of 0.11 of a block's edge). Perception (`pbd_sim/perception/`) gets the "
              "RGB and depth images and the published calibration only. A reading is one "
              "attribute of one detected object; its score is the one of the value read. "
              "The position error is the table distance between the detection and the "
              "body's center; the height error compares with the top of the decal.", "",
              "## Targets (issue 24)", "",
              "| target | measured | met |", "|---|---|---|"]
    for text, value, ok in targets(found):
        lines.append(f"| {text} | {value} | {'yes' if ok else '**no**'} |")
    lines += ["", "## Readings", "",
              "| preset | scenes | objects | missed | false | wrong readings | "
              + " | ".join(SEEN_ATTRIBUTES) + " | ECE | AUROC right vs wrong |",
              "|---" * (8 + len(SEEN_ATTRIBUTES)) + "|"]
    for p, s in found.items():
        acc = " | ".join(f"{100 * s['accuracy'][a]:.2f} %" for a in SEEN_ATTRIBUTES)
        lines.append(f"| `{p}` | {s['scenes']} | {s['objects']} | {s['missed']} | "
                     f"{s['false']} | {s['wrong_readings']} of {s['readings']} | {acc} | "
                     f"{s['ece']:.4f} | {fmt(s['auroc_right_vs_wrong'], '.3f')} |")
    lines += ["", "## Position", "", "| preset | median (mm) | p95 (mm) | max (mm) | "
              "height error median (mm) |", "|---|---|---|---|---|"]
    for p, s in found.items():
        m = s["position_mm"]
        lines.append(f"| `{p}` | {fmt(m['median'])} | {fmt(m['p95'])} | {fmt(m['max'])} | "
                     f"{fmt(s['height_error_mm']['median'])} |")
    lines += ["", "## Time per 640 x 480 frame", "",
              "Wall clock of one frame, and the CPU time of the thread (the machine is shared: "
              "wall time counts the waits for a core, CPU time does not). The baseline is one "
              "cvtColor + threshold + findContours pass over the same frame; the ratio is "
              "perception's wall time over the baseline's, frame by frame.", "",
              "| preset | perception wall median / p95 (ms) | perception CPU median / p95 (ms) "
              "| baseline median / p95 (ms) | ratio median / p95 | render (ms, median / p95, "
              "frames) |", "|---|---|---|---|---|---|"]
    for p, s in found.items():
        t = s["time_ms"]
        render = "; ".join(f"{name} {fmt(v['median'], '.1f')} / {fmt(v['p95'], '.1f')} "
                           f"({v['frames']})" for name, v in t["render"].items())
        lines.append(f"| `{p}` | {fmt(t['perceive']['median'])} / {fmt(t['perceive']['p95'])} "
                     f"| {fmt(t['perceive_cpu']['median'])} / {fmt(t['perceive_cpu']['p95'])} "
                     f"| {fmt(t['baseline']['median'], '.3f')} / "
                     f"{fmt(t['baseline']['p95'], '.3f')} | "
                     f"x{fmt(t['ratio']['median'], '.1f')} / x{fmt(t['ratio']['p95'], '.1f')} "
                     f"| {render} |")
    lines += ["", "## Confusion tables (rows: true value, columns: value read)", ""]
    for p, s in found.items():
        lines += [f"### `{p}`", "", "| object.attribute | values | true 1st: read 1st, 2nd | "
                  "true 2nd: read 1st, 2nd |", "|---|---|---|---|"]
        for key, c in s["confusion"].items():
            t = c["rows_true_columns_read"]
            lines.append(f"| {key} | {' / '.join(c['values'])} | {t[0][0]}, {t[0][1]} | "
                         f"{t[1][0]}, {t[1][1]} |")
        lines.append("")
    lines += ["## Figures", ""]
    for p in found:
        lines += [f"![{p}]({p}.png)", ""]
        for k in range(SAMPLES):
            if (out / f"{p}-sample-{k}.png").exists():
                lines += [f"![{p} sample {k}]({p}-sample-{k}.png)", ""]
    (out / "README.md").write_text("\n".join(lines).rstrip() + "\n")


# --------------------------------------------------------------------------- fitting

def fit_logistic(x: np.ndarray, y: np.ndarray, ridge: float = 1e-3):
    """Weights and bias minimizing the mean log loss (+ a small ridge on the weights)."""
    scale = np.maximum(np.abs(x).std(axis=0), 1e-6)
    xs = x / scale

    def loss(theta):
        z = xs @ theta[:-1] + theta[-1]
        # log(1 + e^z) - y z, stably, and its gradient
        value = np.mean(np.logaddexp(0, z) - y * z) + ridge * np.sum(theta[:-1] ** 2)
        p = 1 / (1 + np.exp(-z))
        grad = np.append(xs.T @ (p - y) / len(y) + 2 * ridge * theta[:-1], np.mean(p - y))
        return value, grad

    theta = minimize(loss, np.zeros(x.shape[1] + 1), jac=True, method="L-BFGS-B").x
    return tuple(float(w) for w in theta[:-1] / scale), float(theta[-1])


def fit(args, workers: Workers, command: str) -> int:
    jobs = [(preset, args.seed, list(range(k, min(k + CHUNK, args.scenes))), args.renderer)
            for preset in args.presets for k in range(0, args.scenes, CHUNK)]
    rows = [r for chunk in workers.run(fit_chunk, jobs, desc="fit", unit="chunk") for r in chunk]
    weights = {}
    for kind in ("block", "place"):
        for a in SEEN_ATTRIBUTES:
            sel = [r for r in rows if r[0] == kind and r[1] == a]
            x = np.array([r[2] for r in sel], dtype=float)
            y = np.array([r[3] for r in sel], dtype=float)
            weights[(kind, a)] = fit_logistic(x, y)
    body = "\n".join(
        f'    ("{kind}", "{a}"): (({", ".join(f"{w:.4f}" for w in ws)}'
        f'{"," if len(ws) == 1 else ""}), {b:.4f}),'
        for (kind, a), (ws, b) in weights.items())
    FITTED.write_text(
        '"""\nThe fitted score models of :mod:`.scores` (written by the command below; do not '
        "edit).\n\n    " + command + "\n\n"
        f"{len(rows)} readings of {args.scenes} scenes per preset ({', '.join(args.presets)}),\n"
        "seeds apart from the benchmark's.\n\"\"\"\n"
        "WEIGHTS = {\n" + body + "\n}\n")
    print(f"wrote {FITTED.relative_to(REPO)} from {len(rows)} readings")
    return 0


# --------------------------------------------------------------------------- main

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--scenes", type=int, default=50, help="scenes per preset (default 50)")
    ap.add_argument("--presets", default="realistic",
                    help=f"comma-separated, of {','.join(cam.CAMERA_NOISE)}")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--out", default=str(REPO / "results" / "perception"))
    ap.add_argument("--renderer", default="auto", choices=cam.RENDERER_CHOICES,
                    help="the camera's renderer (default auto: EGL where it loads)")
    ap.add_argument("--fit", action="store_true", help="fit the score models instead")
    args = ap.parse_args(argv)
    args.presets = [p for p in args.presets.split(",") if p]
    bad = [p for p in args.presets if p not in cam.CAMERA_NOISE]
    if bad or args.scenes < 1:
        print(f"bench_perception: unknown presets {bad} or --scenes < 1", file=sys.stderr)
        return 2
    command = "python benchmarks/bench_perception.py " + " ".join(
        (argv if argv is not None else sys.argv[1:]))
    workers = Workers(processes=args.jobs)
    if args.fit:
        return fit(args, workers, command.strip())
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for preset in args.presets:
        samples = set(range(SAMPLES))
        jobs = [(preset, args.seed, list(range(k, min(k + CHUNK, args.scenes))), samples,
                 args.renderer) for k in range(0, args.scenes, CHUNK)]
        t = time.perf_counter()
        records = [r for chunk in workers.run(run_chunk, jobs, desc=preset, unit="chunk")
                   for r in chunk]
        summary = summarize(preset, records, command.strip().replace(
            f"--presets {','.join(args.presets)}", f"--presets {preset}"))
        summary["wall_seconds"] = time.perf_counter() - t
        for rec in records:
            if "sample" in rec:
                rgb, seen = rec.pop("sample")
                write_png(draw(rgb, seen), out / f"{preset}-sample-{rec['index']}.png")
        (out / f"{preset}.json").write_text(json.dumps(summary, indent=1) + "\n")
        plot(summary, [p for rec in records for p in rec["position_mm"]], out / f"{preset}.png")
        print(f"{preset}: {summary['scenes']} scenes, wrong {summary['wrong_readings']} of "
              f"{summary['readings']}, missed {summary['missed']}, false {summary['false']}, "
              f"position median {fmt(summary['position_mm']['median'])} mm, "
              f"ECE {summary['ece']:.4f}, AUROC {fmt(summary['auroc_right_vs_wrong'], '.3f')}, "
              f"perceive {fmt(summary['time_ms']['perceive']['median'])} ms "
              f"(x{fmt(summary['time_ms']['ratio']['median'], '.1f')} baseline)")
    write_readme(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
