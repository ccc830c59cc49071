"""
Time per update of each strategy as noise features grow: 30, 100, 300, 1000 features.

    cd /work/main && source .venv/bin/activate && \
    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \
    python benchmarks/bench_scaling.py --out results/beyond/scaling.md

    # robust, on demonstrations with one wrong placement among the first 12
    python benchmarks/bench_scaling.py --learners "robust,exact (focus)" --mistakes 1 \
        --features 30,300 --seeds 0,1,2,3,4 --out results/mistakes/scaling.md

    # robust up to 3,000 features, one mistake, then each placement wrong with p = 0.05
    python benchmarks/bench_scaling.py --mistakes 1 --features 30,300,3000 --seeds 0,1,2 \
        --learners "robust,robust (200 ms deadline),exact (focus)" --budget 60 \
        --out results/mistakes/scaling-3000-one-mistake.md
    python benchmarks/bench_scaling.py --mistake-rate 0.05 --features 30,300,3000 --seeds 0,1,2 \
        --learners "robust,robust (200 ms deadline),exact (focus)" --budget 60 \
        --out results/mistakes/scaling-3000-five-percent.md

    # exact against its code before issue 15 (tests/pbd_learner/exact_reference.py)
    python benchmarks/bench_scaling.py --learners "exact (focus),exact (before)" \
        --features 30,300,3000,10000 --seeds 0,1,2 --out results/speed/exact-scaling.md

The paper's matching task (task1) with the random instructor; to reach d features every
block and every place also gets (d - 30) / 2 extra random binary attributes, i.e. extra
``object.xK`` / ``place.xK`` noise features of the same kind as f1..f10. Each learner
gets the same 24 demonstrations and every ``add_demonstration`` call is timed (testing
accuracy, refinement and the ID3 fit included), each learner in a child process stopped
after ``--budget`` seconds, the learners in turn on each seed. Ratios are against the
30-feature run of the same strategy in the same invocation, and against a baseline on
the same demonstrations ("vs baseline": the baseline's mean over the updates both
finished in their budget divided by this strategy's mean over the same updates): ``exact
(focus)`` (the default formulation) against its code before issue 15 (``exact
(before)``, the same answers, kept in tests/pbd_learner/exact_reference.py) when that
ran, else against the MILP formulation; ``robust`` against ``exact``, which it costs
more than (it also weighs suspected placements). ``--mistakes N`` puts N blocks on a
wrong place, at random among the first 12 demonstrations, and ``--mistake-rate P`` each
block with probability P (:class:`pbd_sim.errors.PlacementErrors`): the settings ``robust``
is for. This measures cost, not accuracy; ``--seeds`` picks the seeds.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import shlex
import statistics
import sys
import time

from pbd_learner.refinement import IncrementalLearner
from pbd_sim import matching_task as mt
from pbd_sim.progress import track

REPO = Path(__file__).resolve().parents[1]
# the widened task and the old exact live beside the tests that check the learners on them
sys.path.insert(0, str(REPO / "tests" / "pbd_learner"))
from wide_demonstrations import noisy_demonstrations  # noqa: E402

#: The strategy name of the reference learner (not a registered strategy).
REFERENCE_EXACT = "exact, before issue 15"

# (label, strategy name, parameters)
LEARNERS = (
    ("paper", "paper", {}),
    ("jmi", "jmi", {}),
    ("exact (focus)", "exact", {}),
    ("exact (milp)", "exact", {"method": "milp"}),
    # the subset only: enumeration stops at the first minimum subset (no uniqueness proof)
    ("exact (best only)", "exact", {"max_alternatives": 1}),
    ("robust", "robust", {}),
    # as the learner node runs it (deadline_ms 200): the best explanation found by then
    ("robust (200 ms deadline)", "robust", {"deadline": 0.2}),
    # exact as it was before issue 15: the reference the fast paths are checked against
    ("exact (before)", REFERENCE_EXACT, {}),
)
#: "true set at the end", from whether it was there (None: no run reached its end)
AT_THE_END = {True: "yes", False: "no", None: "no run finished"}
# label: the labels of its baselines on the same demonstrations, the first that ran counts
BASELINES = {"exact (focus)": ("exact (before)", "exact (milp)"), "robust": ("exact (focus)",),
             "robust (200 ms deadline)": ("robust",)}


def make_learner(strategy: str, params: dict) -> IncrementalLearner:
    """Return a learner of ``strategy``, or the reference learner of the old ``exact``."""
    if strategy == REFERENCE_EXACT:
        from exact_reference import ReferenceLearner
        return ReferenceLearner(**params)
    return IncrementalLearner(strategy, **params)


def _child(strategy, params, demos, queue):
    learner = make_learner(strategy, params)
    truth = set(mt.PAPER_TASK.relevant_features)
    for names, rows, labels, blocks, places in demos:
        t0 = time.perf_counter()
        update = learner.add_demonstration(names, rows, labels, blocks=blocks, places=places)
        queue.put((time.perf_counter() - t0, set(update.subset) == truth))
    queue.put(None)


def time_learner(strategy: str, params: dict, demos, budget: float = float("inf")
                 ) -> tuple[list[float], bool]:
    """
    Seconds of each update, and whether the last finished subset is the true set.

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
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--features", default="30,100,300,1000")
    parser.add_argument("--demos", type=int, default=24)
    parser.add_argument("--seeds", default="0",
                        help="comma-separated seeds; the times of all are pooled")
    parser.add_argument("--learners", default=",".join(lbl for lbl, strategy, _ in LEARNERS
                                                       if strategy != REFERENCE_EXACT),
                        help="comma-separated labels; default: all but the reference "
                             "'exact (before)'")
    parser.add_argument("--budget", type=float, default=120.0,
                        help="wall seconds per strategy, size and seed; the run is stopped "
                             "then (the table says how many updates finished)")
    parser.add_argument("--mistakes", type=int, default=0,
                        help="wrong placements among the first 12 demonstrations")
    parser.add_argument("--mistake-rate", type=float, default=0.0,
                        help="each placement wrong with this probability")
    parser.add_argument("--out", default=None, help="write the Markdown table here")
    args = parser.parse_args(argv)
    sizes = [int(v) for v in args.features.split(",")]
    seeds = [int(v) for v in args.seeds.split(",")]
    wanted = args.learners.split(",")
    learners = [entry for entry in LEARNERS if entry[0] in wanted]
    rows, base, per_seed = [], {}, {}
    for d in sizes:
        demo_sets = [noisy_demonstrations(d, args.demos, seed, mistakes=args.mistakes,
                                          mistake_rate=args.mistake_rate)
                     for seed in seeds]
        # seed by seed, every learner in turn: a change of the machine's load falls on
        # all of them, not on the one that happened to run then
        runs_of = {label: [] for label, _, _ in learners}
        for demos in track(demo_sets, len(demo_sets), f"{d} features", unit="seed"):
            for label, strategy, params in learners:
                runs_of[label].append(time_learner(strategy, params, demos, args.budget))
        for label, strategy, params in learners:
            runs = runs_of[label]
            per_seed[label, d] = [[1000 * t for t in times] for times, _ in runs]
            ms = [t for times in per_seed[label, d] for t in times]
            # None when no run got through all its demonstrations in its budget
            finished = [done for times, done in runs if len(times) == args.demos]
            ok = all(finished) if finished else None
            if not ms:
                rows.append((label, d, 0, float("nan"), float("nan"), float("nan"),
                             float("nan"), float("nan"), None, ""))
                print(f"{label:14s} d={d:5d} no update finished within {args.budget:g} s",
                      flush=True)
                continue
            mean = statistics.fmean(ms)
            base.setdefault(label, mean)
            last10 = statistics.median([t for times in per_seed[label, d] for t in times[-10:]])
            row = (label, d, len(ms), statistics.median(ms), mean, max(ms), last10,
                   mean / base[label], ok, "")
            rows.append(row)
            print(f"{label:14s} d={d:5d} updates {len(ms):3d} median {row[3]:9.1f} ms  "
                  f"mean {row[4]:9.1f} ms  max {row[5]:9.1f} ms  last-10 median {last10:8.1f} ms"
                  f"  x{row[7]:7.1f} vs 30  true set at the end: {ok}", flush=True)
    # each strategy against its baseline, on the updates both finished (same demonstrations)
    for i, r in enumerate(rows):
        baseline = next((b for b in BASELINES.get(r[0], ()) if (b, r[1]) in per_seed), None)
        if (baseline, r[1]) in per_seed and (r[0], r[1]) in per_seed:
            pairs = [(b, t) for ms_b, ms_t in zip(per_seed[baseline, r[1]], per_seed[r[0], r[1]])
                     for b, t in zip(ms_b, ms_t)]
            if pairs:
                ratio = sum(b for b, _ in pairs) / sum(t for _, t in pairs)
                rows[i] = r[:9] + (f"x{ratio:.2f} vs {baseline} ({len(pairs)} updates)",)
    table = ["| strategy | features | updates run | median ms/update | mean ms/update "
             "| max ms/update | median of the last 10 | mean vs 30 features "
             "| true set at the end | vs baseline (its time / this time) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    table += [f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.1f} | {r[4]:.1f} | {r[5]:.1f} | "
              f"{r[6]:.1f} | x{r[7]:.1f} | {AT_THE_END[r[8]]} | {r[9]} |" for r in rows]
    text = "\n".join(table) + "\n"
    if args.out:
        cmd = ("PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim python "
               "benchmarks/bench_scaling.py " + shlex.join(sys.argv[1:] if argv is None else argv))
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(
            f"# Scaling: time per update, {args.demos} demonstrations (seeds {args.seeds}"
            + (f", {args.mistakes} wrong placement{'' if args.mistakes == 1 else 's'} among "
               f"the first 12" if args.mistakes else "")
            + (f", each placement wrong with probability {args.mistake_rate:g}"
               if args.mistake_rate else "")
            + ")\n\n"
            f"Command (from /work/main, venv active):\n\n    {cmd}\n\n{text}")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
