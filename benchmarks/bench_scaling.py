"""Time per update of each strategy as noise features grow: 30, 100, 300, 1000 features.

    cd /work/main && source .venv/bin/activate && \
    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \
    python benchmarks/bench_scaling.py --out results/beyond/scaling.md

The paper's matching task (task1) with the random instructor; to reach d features every
block and every place also gets (d - 30) / 2 extra random binary attributes, i.e. extra
``object.xK`` / ``place.xK`` noise features of the same kind as f1..f10. Each learner gets
the same 24 demonstrations and every ``add_demonstration`` call is timed (testing
accuracy, refinement and the ID3 fit included), each learner in a child process stopped
after ``--budget`` seconds. Ratios are against the 30-feature run of the same strategy
in the same invocation. Single seed: this measures cost, not accuracy.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from pbd_learner.refinement import IncrementalLearner
from pbd_sim import matching_task as mt

# (label, strategy name, parameters)
LEARNERS = (
    ("paper", "paper", {}),
    ("jmi", "jmi", {}),
    ("exact (auto)", "exact", {}),
    ("exact (milp)", "exact", {"method": "milp"}),
    # the subset only: enumeration stops at the first minimum subset (no uniqueness proof)
    ("exact (best only)", "exact", {"max_alternatives": 1}),
)


def noisy_demonstrations(d: int, n_demos: int, seed: int, rule=mt.PAPER_TASK):
    """``n_demos`` demonstrations of ``rule`` over ``d >= 30`` features (see module doc)."""
    if d < len(mt.FEATURE_NAMES):
        raise ValueError(f"d must be at least {len(mt.FEATURE_NAMES)}")
    rng = np.random.default_rng(seed)
    extra = d - len(mt.FEATURE_NAMES)
    n_obj = extra // 2
    names = (list(mt.FEATURE_NAMES) + [f"object.x{i}" for i in range(n_obj)]
             + [f"place.x{i}" for i in range(extra - n_obj)])
    demos = []
    for _ in range(n_demos):
        scene = mt.sample_scene(rule, rng)
        rec = mt.demonstration_record(scene, rule)
        n_places = len(scene.places)
        block_noise = rng.integers(0, 2, (len(scene.blocks), n_obj)).astype(str)
        place_noise = rng.integers(0, 2, (n_places, extra - n_obj)).astype(str)
        rows = [list(r) + block_noise[i // n_places].tolist() + place_noise[i % n_places].tolist()
                for i, r in enumerate(rec["instances"])]
        demos.append((names, rows, rec["labels"]))
    return demos


def _child(strategy, params, demos, queue):
    learner = IncrementalLearner(strategy, **params)
    truth = set(mt.PAPER_TASK.relevant_features)
    for names, rows, labels in demos:
        t0 = time.perf_counter()
        update = learner.add_demonstration(names, rows, labels)
        queue.put((time.perf_counter() - t0, set(update.subset) == truth))
    queue.put(None)


def time_learner(strategy: str, params: dict, demos, budget: float = float("inf")
                 ) -> tuple[list[float], bool]:
    """Seconds of each update, and whether the last finished subset is the true set.

    Runs in a child process that is stopped once ``budget`` seconds of wall time have
    passed, so one very slow update cannot stall the benchmark: fewer times than
    demonstrations are then returned.
    """
    import multiprocessing as mp
    import queue as queue_module
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    child = ctx.Process(target=_child, args=(strategy, params, demos, q), daemon=True)
    deadline = time.monotonic() + budget
    child.start()
    times, ok = [], False
    while True:
        try:
            item = q.get(timeout=max(0.01, deadline - time.monotonic()))
        except queue_module.Empty:
            break
        if item is None:
            break
        times.append(item[0])
        ok = item[1]
    if child.is_alive():
        child.terminate()
    child.join()
    return times, ok


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--features", default="30,100,300,1000")
    parser.add_argument("--demos", type=int, default=24)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--learners", default=",".join(lbl for lbl, _, _ in LEARNERS))
    parser.add_argument("--budget", type=float, default=120.0,
                        help="wall seconds per strategy and size; the run is stopped then "
                             "(the table says how many updates finished)")
    parser.add_argument("--out", default=None, help="write the Markdown table here")
    args = parser.parse_args(argv)
    sizes = [int(v) for v in args.features.split(",")]
    wanted = args.learners.split(",")
    learners = [entry for entry in LEARNERS if entry[0] in wanted]
    rows, base = [], {}
    for d in sizes:
        demos = noisy_demonstrations(d, args.demos, args.seed)
        for label, strategy, params in learners:
            if label == "exact (milp)" and d > 64:
                continue   # "auto" already is the MILP above 64 features
            times, ok = time_learner(strategy, params, demos, args.budget)
            if not times:
                rows.append((label, d, 0, float("nan"), float("nan"), float("nan"),
                             float("nan"), float("nan"), False))
                print(f"{label:14s} d={d:5d} no update finished within {args.budget:g} s",
                      flush=True)
                continue
            ms = [1000 * t for t in times]
            mean = statistics.fmean(ms)
            base.setdefault(label, mean)
            last10 = statistics.median(ms[-10:])
            row = (label, d, len(ms), statistics.median(ms), mean, max(ms), last10,
                   mean / base[label], ok)
            rows.append(row)
            print(f"{label:14s} d={d:5d} updates {len(ms):2d} median {row[3]:9.1f} ms  "
                  f"mean {row[4]:9.1f} ms  max {row[5]:9.1f} ms  last-10 median {last10:8.1f} ms"
                  f"  x{row[7]:7.1f} vs 30  true set at the end: {ok}", flush=True)
    table = ["| strategy | features | updates run | median ms/update | mean ms/update "
             "| max ms/update | median of the last 10 | mean vs 30 features "
             "| true set at the end |", "|---|---|---|---|---|---|---|---|---|"]
    table += [f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.1f} | {r[4]:.1f} | {r[5]:.1f} | "
              f"{r[6]:.1f} | x{r[7]:.1f} | {'yes' if r[8] else 'no'} |" for r in rows]
    text = "\n".join(table) + "\n"
    if args.out:
        cmd = ("PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim python "
               "benchmarks/bench_scaling.py " + " ".join(sys.argv[1:] if argv is None else argv))
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(
            f"# Scaling: time per update, {args.demos} demonstrations (seed {args.seed})\n\n"
            f"Command (from /work/main, venv active):\n\n    {cmd}\n\n{text}")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
