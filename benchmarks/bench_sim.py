"""
Benchmark (not a test) of the pybullet world in DIRECT mode.

Measures wall time per pick-and-place with the arm and per full 5-block execution of a
correct model, over scenes of a seeded random instructor, and expresses both as ratios of a
baseline measured in the same process: 1000 bare physics steps of the same loaded world
(so the ratios say how many "physics steps' worth" a placement costs on any machine).

    cd /work/main && source .venv/bin/activate && \
    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \
    python benchmarks/bench_sim.py --scenes 10 --markdown results/sim_benchmark.md

Target: well under 2 s per 5-block execution.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from pbd_sim import matching_task as mt
from pbd_sim.execution import execute, plan_execution
from pbd_sim.instructors import RandomInstructor
from pbd_sim.progress import track
from pbd_sim.world import TabletopWorld


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--scenes", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--markdown", default=None, help="also write the table to this file")
    args = ap.parse_args(argv)

    load_before = os.getloadavg()[0]
    rule = mt.PAPER_TASK
    inst = RandomInstructor(rule, np.random.default_rng(args.seed))
    scenes = [inst.next_scene() for _ in range(args.scenes)]
    score = lambda b, q: float(rule.matches(b, q))  # noqa: E731  a correct model
    base, pick, full, hand, steps = [], [], [], [], []
    with TabletopWorld() as world:
        for scene in track(scenes, len(scenes), "scenes", unit="scene"):
            world.load_scene(scene)
            t = time.perf_counter()
            for _ in range(1000):
                world.bc.stepSimulation()
            base.append(time.perf_counter() - t)

            world.load_scene(scene)
            t = time.perf_counter()
            report = execute(world, plan_execution(scene, score))
            full.append(time.perf_counter() - t)
            if report.failures:
                raise SystemExit(f"benchmark scene {scene.scene_id}: {report.failures}")

            world.load_scene(scene)
            for d in plan_execution(scene, score):
                t = time.perf_counter()
                r = world.place_block(d.block_id, d.place_id, "robot", use_arm=True)
                pick.append(time.perf_counter() - t)
                steps.append(r.steps)

            world.load_scene(scene)
            for d in plan_execution(scene, score):
                t = time.perf_counter()
                world.place_block(d.block_id, d.place_id, "instructor", use_arm=False)
                hand.append(time.perf_counter() - t)

    b = statistics.median(base)
    rows = [
        ("1000 bare physics steps (baseline)", b, 1.0),
        ("pick-and-place with the arm", statistics.median(pick), statistics.median(pick) / b),
        ("full 5-block execution (plan + arm + home)", statistics.median(full),
         statistics.median(full) / b),
        ("placement by hand (instructor, no arm)", statistics.median(hand),
         statistics.median(hand) / b),
    ]
    lines = [
        f"# Simulator benchmark (pybullet DIRECT, {args.scenes} scenes of seed {args.seed})",
        "",
        f"Machine: {platform.processor() or platform.machine()}, Python "
        f"{platform.python_version()}, {os.cpu_count()} cores, 1-minute load average "
        f"{load_before:.1f} before and {os.getloadavg()[0]:.1f} after the run (other "
        f"processes share the machine; the ratios are steadier than the seconds).",
        "Medians of wall time; ratio = time / baseline.",
        "",
        "| what | median wall time [s] | ratio to baseline |",
        "|---|---:|---:|",
    ] + [f"| {name} | {t:.4f} | {r:.2f} |" for name, t, r in rows] + [
        "",
        f"Physics steps per pick-and-place: median {int(statistics.median(steps))}, "
        f"max {max(steps)} (time step 1/240 s).",
        f"Slowest full execution: {max(full):.3f} s (target: well under 2 s).",
        "",
        "Command: `PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim "
        "python benchmarks/bench_sim.py --scenes 10 --markdown results/sim_benchmark.md`",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as fh:
            fh.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
