"""
Benchmark of picks at perceived poses (the executor's ``source:=camera``) against true poses.

Each seeded paper-task scene (``scene_from_seed(task1, seed + i)``) is executed twice in
the real pybullet world, with the arm, under the camera preset (``--preset``, default
``realistic``):

* *perceived*: one camera frame of the loaded scene is perceived
  (:func:`pbd_sim.perception.perceive`, pixels and the published calibration only), joined
  to the scene's non-visual sensors (:func:`pbd_sim.seen_execution.look`) and planned by
  the task's rule on the scene as read (:func:`pbd_sim.seen_execution.plan_from_view`);
  every block is picked at its seen top-face center and released over the slot of the
  place as seen (``TabletopWorld.place_block(..., poses=...)``: the physics decides what is
  grasped). After the last move a second frame gives the robot's belief of where each
  block went (:func:`pbd_sim.seen_execution.believed_placements`), set against the world.
* *true*: the scene loaded again, every block moved by the world's own path (picked at
  its true pose, dropped into its place's first free slot), to the place the rule gives.

A pick succeeds when the block meant is grasped and comes to rest on the place meant
(the world's check: ``PlacementResult.success``). Errors against the world's truth, in the
table plane: the pick point (seen top-face center against the block's true center), and
the placement (where the block came to rest against the slot it was meant for, the
layout's slot around the place's true center).

    python benchmarks/bench_picks.py --picks 500 --preset realistic --seed 7000

(from a shell where ``source scripts/env.sh`` has run; tests/pbd_sim/test_seen_execution.py
runs it on one scene). It writes ``picks.json``, ``picks.png`` and ``picks.md`` into
``--out`` (default ``results/perception``); for another ``--preset`` than ``realistic``,
``picks-<preset>.*``.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
import platform
import sys
import time

import numpy as np

from pbd_sim import camera as cam
from pbd_sim import matching_task as mt
from pbd_sim.perception import Calibration, perceive
from pbd_sim.perception.seen_demonstration import sensor_readings, track
from pbd_sim.seen_execution import believed_placements, look, plan_from_view
from pbd_sim.world import TabletopWorld

REPO = Path(__file__).resolve().parents[1]
BLOCKS = 5


def calibration() -> Calibration:
    """Return the camera's published (nominal) calibration, as the perception node has it."""
    camera = cam.NOMINAL_CAMERA
    info = camera.camera_info_fields()
    return Calibration.from_camera_info(info["k"], info["width"], info["height"],
                                        camera.pose())


def distance_mm(a, b) -> float:
    """Return the distance of two points in the table plane (their x and y), in mm."""
    return 1000 * float(np.hypot(a[0] - b[0], a[1] - b[1]))


def perceived_run(world: TabletopWorld, scene, rule, cal) -> dict:
    """Execute ``scene`` from the camera (module docstring): per-pick rows and beliefs."""
    world.load_scene(scene)
    sensors = sensor_readings(scene)
    seen = [perceive(f.rgb, f.depth, cal) for f in [world.camera_frame()]]
    identities, view = look(track(seen)[0], sensors, cal)
    plan, moves = plan_from_view(view, sensors, lambda b, q: float(rule.matches(b, q)))
    true_start = {b.id: world.block_pose(b.id)[0] for b in scene.blocks}
    rows = []
    for k, d in enumerate(plan):
        m = moves.get(d.block_id)
        if m is None:
            rows.append({"block": d.block_id, "success": False, "why": d.reason})
            continue
        r = world.place_block(m.block_id, m.place_id, "robot", True, park=k == len(plan) - 1,
                              poses=(m.pick, m.release))
        index = [q.id for q in scene.places].index(m.place_id)
        slot = world.layout.slots(index)[np.argmin(np.linalg.norm(
            world.layout.slots(index) - m.release[:2], axis=1))]
        rest = world.block_pose(m.block_id)[0]
        rows.append({"block": m.block_id, "place": m.place_id, "success": r.success,
                     "why": "" if r.success else r.message,
                     "pick_error_mm": distance_mm(m.pick, true_start[m.block_id]),
                     "place_error_mm": distance_mm(rest, slot)})
    truth = world.final_places()
    after = perceive(*(lambda f: (f.rgb, f.depth))(world.camera_frame()), cal)
    tracked = track(seen + [after])
    beliefs = believed_placements(identities, tracked[1], cal, truth)
    return {"rows": rows, "disagreements": [b.disagreement for b in beliefs if b.disagreement],
            "planned": {d.block_id: d.place_id for d in plan},
            "rule": mt.demonstrate(scene, rule)}


def true_run(world: TabletopWorld, scene, rule) -> list[dict]:
    """Execute ``scene`` by the world's own path (true poses, first free slot)."""
    world.load_scene(scene)
    moves = mt.demonstrate(scene, rule)
    rows = []
    for k, (block_id, place_id) in enumerate(moves.items()):
        r = world.place_block(block_id, place_id, "robot", True, park=k == len(moves) - 1)
        index = [q.id for q in scene.places].index(place_id)
        rest = world.block_pose(block_id)[0]
        error = distance_mm(rest, world.layout.slots(index)[r.slot]) if r.success else None
        rows.append({"block": block_id, "place": place_id, "success": r.success,
                     "why": "" if r.success else r.message, "place_error_mm": error})
    return rows


def stats(values) -> dict:
    """Return the median, p95, max and count of the values that are not None."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if not len(v):
        return {}
    return {"median": float(np.median(v)), "p95": float(np.percentile(v, 95)),
            "max": float(v.max()), "n": int(len(v))}


def summarize(perceived: list[dict], true: list[dict], args, seconds: float) -> dict:
    """Return the result of a run (``picks.json``, and the errors to plot)."""
    prow = [r for run in perceived for r in run["rows"]][:args.picks]
    trow = [r for rows in true for r in rows][:args.picks]
    planned_right = sum(run["planned"] == run["rule"] for run in perceived)
    return {
        "command": " ".join(["python", "benchmarks/bench_picks.py"] + sys.argv[1:]),
        "preset": args.preset, "seed": args.seed, "scenes": len(perceived),
        "python": platform.python_version(), "seconds": round(seconds, 1),
        "perceived": {"picks": len(prow), "success": sum(r["success"] for r in prow),
                      "pick_error_mm": stats(r.get("pick_error_mm") for r in prow),
                      "place_error_mm": stats(r.get("place_error_mm") for r in prow
                                              if r["success"]),
                      "failures": [r["why"][:200] for r in prow if not r["success"]][:20]},
        "true": {"picks": len(trow), "success": sum(r["success"] for r in trow),
                 "place_error_mm": stats(r["place_error_mm"] for r in trow if r["success"]),
                 "failures": [r["why"][:200] for r in trow if not r["success"]][:20]},
        "scenes_planned_as_the_rule": planned_right,
        "belief_disagreements": sum(len(run["disagreements"]) for run in perceived),
        "disagreement_examples": [d for run in perceived for d in run["disagreements"]][:10],
        "_place_errors": {"perceived": [r["place_error_mm"] for r in prow if r["success"]],
                          "true": [r["place_error_mm"] for r in trow if r["success"]]},
    }


def plot(result: dict, path: Path) -> None:
    """Draw the placement errors of both kinds of poses (``picks.png``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    errors = result["_place_errors"]
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    top = max([1.0] + [max(v) for v in errors.values() if v])
    bins = np.linspace(0, top, 30)
    for name, values in errors.items():
        ax.hist(values, bins=bins, alpha=0.6, label=f"{name} poses ({len(values)} picks)")
    ax.set_xlabel("placement error: resting block center to its slot (mm)")
    ax.set_ylabel("picks")
    ax.set_title(f"Picks at perceived against true poses ({result['preset']})")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def markdown(result: dict, name: str = "picks") -> str:
    """Return ``picks.md`` of a result (``picks-<preset>.md`` for another preset)."""
    p, t = result["perceived"], result["true"]

    def rate(part):
        return f"{part['success']}/{part['picks']} ({100 * part['success'] / part['picks']:.1f} %)"

    def err(s):
        return f"{s['median']:.2f} / {s['p95']:.2f} / {s['max']:.2f}" if s else "-"
    met = ("met" if p["success"] >= 0.99 * p["picks"] else "not met") + (
        "" if p["picks"] >= 500 and result["preset"] == "realistic" else
        f" on these {p['picks']} picks at `{result['preset']}` (the target's run is 500 picks "
        f"at `realistic`)")
    lines = [
        "# Picks at perceived poses", "",
        "Written by `benchmarks/bench_picks.py` (its docstring says what is measured and how); "
        f"the numbers are from `{name}.json` beside it."
        + (" The `hard` preset: [picks-hard.md](picks-hard.md)." if name == "picks" else
           " The `realistic` preset: [picks.md](picks.md)."), "",
        "## Reproduce", "", f"    {result['command']}", "",
        f"(from a shell where `source scripts/env.sh` has run; {result['scenes']} scenes, "
        f"{result['seconds']:.0f} s on a shared machine, Python {result['python']})", "",
        "## Result", "",
        "| poses | pick success | placement error median / p95 / max (mm) | pick point error "
        "median / p95 / max (mm) |", "|---|---|---|---|",
        f"| perceived (`{result['preset']}` camera) | {rate(p)} | {err(p['place_error_mm'])} | "
        f"{err(p['pick_error_mm'])} |",
        f"| true (the world's own path) | {rate(t)} | {err(t['place_error_mm'])} | 0 |", "",
        f"Target (issue 25): at least 99 % over 500 picks at `realistic`: "
        f"{met}.", "",
        f"Plans from the scene as read that equal the rule's on the true scene: "
        f"{result['scenes_planned_as_the_rule']} of {result['scenes']} scenes. "
        f"Believed placements (the camera after the execution) that disagree with the "
        f"world: {result['belief_disagreements']}.", "",
        f"![placement error]({name}.png)", "",
    ]
    if p["failures"]:
        lines += ["Failed picks at perceived poses (first 20):", ""]
        lines += [f"- {f}" for f in p["failures"]] + [""]
    if result["disagreement_examples"]:
        lines += ["Disagreements (first 10):", ""]
        lines += [f"- {d}" for d in result["disagreement_examples"]] + [""]
    return "\n".join(lines)


def main(argv=None) -> int:
    """Run the benchmark (module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--picks", type=int, default=500)
    parser.add_argument("--preset", default="realistic", choices=list(cam.CAMERA_NOISE))
    parser.add_argument("--seed", type=int, default=7000)
    parser.add_argument("--renderer", default="tiny")
    parser.add_argument("--out", type=Path, default=REPO / "results" / "perception")
    args = parser.parse_args(argv)
    rule, cal = mt.PAPER_TASK, calibration()
    perceived, true = [], []
    start = time.monotonic()
    scenes = -(-args.picks // BLOCKS)
    with TabletopWorld(camera_noise=args.preset, renderer=args.renderer) as world:
        for i in range(scenes):
            scene = mt.scene_from_seed(rule, args.seed + i)
            perceived.append(perceived_run(world, scene, rule, cal))
            true.append(true_run(world, scene, rule))
            done = sum(r["success"] for run in perceived for r in run["rows"])
            print(f"scene {i + 1}/{scenes}: {done} of {len(perceived) * BLOCKS} perceived "
                  f"picks succeeded ({time.monotonic() - start:.0f} s)", flush=True)
    result = summarize(perceived, true, args, time.monotonic() - start)
    args.out.mkdir(parents=True, exist_ok=True)
    name = "picks" if args.preset == "realistic" else f"picks-{args.preset}"
    plot(result, args.out / f"{name}.png")
    result.pop("_place_errors")
    (args.out / f"{name}.json").write_text(json.dumps(result, indent=1) + "\n")
    (args.out / f"{name}.md").write_text(markdown(result, name))
    print(markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
