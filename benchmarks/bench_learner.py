r"""
Benchmarks of the learning core (not tests: timings depend on the machine).

1. One update of the incremental loop (strategy ``paper``) on the 30-feature matching task
   after 24 demonstrations, for the random and the deliberate instructor: median and
   worst over seeds. Target: well under 10 ms.
2. Selecting 10 of 200 features by CMIM from 2000 samples: our vectorised
   ``cmim_select`` against scikit-feature's ``CMIM`` in the same process, with a check that
   both select the same features. Target: at least 50x faster.

Run from the repository top:

    source .venv/bin/activate
    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \
        python benchmarks/bench_learner.py [--out results/paper/benchmarks.md]
"""
from __future__ import annotations

import argparse
import copy
import os
from pathlib import Path
import platform
import statistics
import sys
import time

import numpy as np


def bench_loop_update(seeds: int, repeats: int, strategy: str = "paper") -> list[dict]:
    from pbd_sim import matching_task as mt
    from pbd_sim.instructors import DeliberateInstructor, RandomInstructor
    from pbd_learner.refinement import IncrementalLearner
    from pbd_sim.progress import track

    rows = []
    for instructor in (RandomInstructor, DeliberateInstructor):
        times = []
        for seed in track(range(seeds), seeds, instructor.__name__, unit="seed"):
            rng = np.random.default_rng(seed)
            teacher = instructor(mt.PAPER_TASK, rng)
            records = [mt.demonstration_record(teacher.next_scene(), mt.PAPER_TASK)
                       for _ in range(25)]
            learner = IncrementalLearner.replay(records[:24], strategy)
            best = float("inf")
            for _ in range(repeats):   # best of a few: the update's own cost, not noise
                trial = copy.deepcopy(learner)
                t0 = time.perf_counter()
                trial.add_record(records[24])
                best = min(best, time.perf_counter() - t0)
            times.append(best * 1e3)
        rows.append({"instructor": instructor.__name__, "seeds": seeds,
                     "median_ms": statistics.median(times), "max_ms": max(times)})
    return rows


def bench_cmim(n: int, d: int, k: int, seed: int) -> dict:
    from skfeature.function.information_theoretical_based.CMIM import cmim as skfeature_cmim
    from pbd_learner.forward_selection import cmim_select

    rng = np.random.default_rng(seed)
    X = rng.integers(0, 4, (n, d))
    y = ((X[:, 0] + X[:, 1] + X[:, 2] + rng.integers(0, 3, n)) > 5).astype(np.int64)
    t0 = time.perf_counter()
    ours = cmim_select(X, y, k).indices
    t_ours = time.perf_counter() - t0
    reps = max(1, int(0.5 / max(t_ours, 1e-6)))   # re-time ours over ~0.5 s for a stable figure
    t0 = time.perf_counter()
    for _ in range(reps):
        cmim_select(X, y, k)
    t_ours = (time.perf_counter() - t0) / reps
    t0 = time.perf_counter()
    peer = [int(i) for i in skfeature_cmim(X, y, mode="index", n_selected_features=k)]
    t_peer = time.perf_counter() - t0
    return {"n": n, "d": d, "k": k, "ours_s": t_ours, "skfeature_s": t_peer,
            "ratio": t_peer / t_ours, "same_selection": list(ours) == peer}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", type=Path, help="also write a Markdown report here")
    args = parser.parse_args(argv)

    load = os.getloadavg()[0]   # the machine may be shared: say how busy it was
    loop = bench_loop_update(args.seeds, args.repeats)
    cm = bench_cmim(2000, 200, 10, seed=0)
    lines = ["# Learning-core benchmarks", "",
             "Command (from the repository top):", "",
             "    source .venv/bin/activate",
             "    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \\",
             "        python benchmarks/bench_learner.py --out results/paper/benchmarks.md", "",
             f"Machine: {platform.processor() or platform.machine()}, Python "
             f"{platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} cores, "
             f"1-minute load average {load:.2f} at the start.", "",
             "## One loop update after 24 demonstrations (30 features, strategy `paper`)", "",
             "Time of the 25th `add_demonstration` (best of "
             f"{args.repeats} repeats per seed), over {args.seeds} seeds. "
             "Target: well under 10 ms.",
             "", "| instructor | seeds | median (ms) | worst seed (ms) |", "|---|---|---|---|"]
    for r in loop:
        lines.append(f"| {r['instructor']} | {r['seeds']} | {r['median_ms']:.2f} | "
                     f"{r['max_ms']:.2f} |")
    lines += ["", f"## CMIM: select {cm['k']} of {cm['d']} features from {cm['n']} samples", "",
              "Same data, same process; scikit-feature is `skfeature-chappers` "
              "`skfeature.function.information_theoretical_based.CMIM.cmim`. Target: >= 50x.", "",
              "| ours (s) | scikit-feature (s) | speed-up | same features selected |",
              "|---|---|---|---|",
              f"| {cm['ours_s']:.4f} | {cm['skfeature_s']:.2f} | {cm['ratio']:.0f}x | "
              f"{cm['same_selection']} |", ""]
    report = "\n".join(lines)
    print(report)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(report)
    ok = all(r["max_ms"] < 10 for r in loop) and cm["ratio"] >= 50 and cm["same_selection"]
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
