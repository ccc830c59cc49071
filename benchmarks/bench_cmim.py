r"""
Benchmarks of the fast CMIM (not tests: timings depend on the machine).

1. ``cmim_select`` (lazy evaluation, bit-plane popcount or bincount tables) against
   ``cmim_select_reference`` (one vectorised CMI pass per addition) in the same process,
   select 50: 500 x 40,000 binary (Fleuret's 2004 setting; target <= 0.1 s),
   10,000 x 1,000 binary (target <= 0.2 s), and 10,000 x 1,000 with 4 values per feature
   (the bincount path; no target). Each row checks that both select the same columns
   with the same scores.
2. scikit-feature's CMIM (``skfeature-chappers``) at 2,000 x 200, select 10, on 4-valued
   data (the data of bench_learner.py) and on binary data: ratio, target >= 1,000x.
3. No regression at 30 features: one loop update (as in bench_learner.py) for the
   strategies ``paper``, ``jmi`` and ``exact``, with this tree's pbd_learner and with
   the one of ``--baseline`` (a git revision, exported with ``git archive``), alternately
   in subprocesses of the same run.

Run from the repository top:

    source .venv/bin/activate
    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \\
        python benchmarks/bench_cmim.py --out results/speed/cmim.md
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import platform
import shlex
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

REPO = Path(__file__).resolve().parents[1]

#: The commit before the fast CMIM: what "no regression" is measured against.
BASELINE = "09e8448"


def make_data(n: int, d: int, values: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (X, y): uniform codes (uint8) and a label that depends on columns 0-2."""
    rng = np.random.default_rng(seed)
    X = rng.integers(0, values, (n, d)).astype(np.uint8)
    noise = rng.integers(0, values, n)
    y = (X[:, :3].sum(axis=1, dtype=np.int64) + noise > 2 * (values - 1)).astype(np.int64)
    return X, y


def timed(fn, repeats: int) -> tuple[float, float, object]:
    """Return (median s, best s, last result) of ``repeats`` calls of ``fn``."""
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), result


def bench_against_reference(n: int, d: int, values: int, k: int, repeats: int) -> dict:
    from pbd_learner.forward_selection import cmim_select, cmim_select_reference

    X, y = make_data(n, d, values, seed=n + d)
    fast_med, fast_best, fast = timed(lambda: cmim_select(X, y, k), repeats)
    ref_s, _, ref = timed(lambda: cmim_select_reference(X, y, k), 1)
    diff = float(np.max(np.abs(np.subtract(fast.scores, ref.scores)))) if k else 0.0
    return {"n": n, "d": d, "values": values, "k": k, "fast_median_s": fast_med,
            "fast_best_s": fast_best, "reference_s": ref_s, "ratio": ref_s / fast_med,
            "same_selection": fast.indices == ref.indices, "max_score_diff": diff}


def bench_against_skfeature(n: int, d: int, values: int, k: int) -> dict:
    from skfeature.function.information_theoretical_based.CMIM import cmim as skfeature_cmim
    from pbd_learner.forward_selection import cmim_select, cmim_select_reference

    X, y = make_data(n, d, values, seed=0)
    X = X.astype(np.int64)      # scikit-feature's own input type; ours takes it as it is
    once = time.perf_counter()
    cmim_select(X, y, k)
    reps = max(5, int(0.5 / max(time.perf_counter() - once, 1e-6)))
    fast_med, fast_best, fast = timed(lambda: cmim_select(X, y, k), reps)
    ref_med, _, _ = timed(lambda: cmim_select_reference(X, y, k), 5)
    peer_s, _, peer = timed(lambda: skfeature_cmim(X, y, mode="index",
                                                   n_selected_features=k), 1)
    return {"n": n, "d": d, "values": values, "k": k, "fast_median_s": fast_med,
            "fast_best_s": fast_best, "reference_s": ref_med, "skfeature_s": peer_s,
            "ratio": peer_s / fast_med, "ratio_reference": peer_s / ref_med,
            "same_selection": list(fast.indices) == [int(i) for i in peer]}


def export_baseline(rev: str, into: Path) -> Path:
    """Write the pbd_learner and pbd_sim sources of git revision ``rev`` under ``into``."""
    archive = subprocess.run(["git", "-C", str(REPO), "archive", rev, "ros2_ws/src/pbd_learner",
                              "ros2_ws/src/pbd_sim"], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into / "ros2_ws" / "src"


def loop_update_in(src: Path, strategy: str, seeds: int, repeats: int) -> list[dict]:
    """Run bench_learner's loop update with the packages under ``src``, in a subprocess."""
    code = ("import json, sys; sys.path.insert(0, 'benchmarks'); import bench_learner; "
            f"print(json.dumps(bench_learner.bench_loop_update({seeds}, {repeats}, "
            f"{strategy!r})))")
    env = dict(os.environ, PYTHONPATH=f"{src / 'pbd_learner'}{os.pathsep}{src / 'pbd_sim'}")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def bench_no_regression(baseline: str, seeds: int, repeats: int, rounds: int) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"baseline": export_baseline(baseline, Path(tmp)),
                 "this tree": REPO / "ros2_ws" / "src"}
        for strategy in ("paper", "jmi", "exact"):
            runs: dict[str, list[list[dict]]] = {name: [] for name in trees}
            for _ in range(rounds):               # alternate, so load hits both alike
                for name, src in trees.items():
                    runs[name].append(loop_update_in(src, strategy, seeds, repeats))
            for i, instructor in enumerate(r["instructor"] for r in runs["baseline"][0]):
                med = {name: statistics.median(run[i]["median_ms"] for run in runs[name])
                       for name in trees}
                worst = {name: max(run[i]["max_ms"] for run in runs[name]) for name in trees}
                rows.append({"strategy": strategy, "instructor": instructor,
                             "baseline_ms": med["baseline"], "new_ms": med["this tree"],
                             "baseline_max_ms": worst["baseline"],
                             "new_max_ms": worst["this tree"],
                             "ratio": med["baseline"] / med["this tree"]})
    return rows


def add_regression_arguments(parser: argparse.ArgumentParser, baseline: str) -> None:
    """Add the options of :func:`bench_no_regression` and the report file to ``parser``."""
    parser.add_argument("--baseline", default=baseline,
                        help="git revision for the no-regression rows (default %(default)s)")
    parser.add_argument("--seeds", type=int, default=10, help="seeds of the loop update")
    parser.add_argument("--rounds", type=int, default=2, help="alternating old/new rounds")
    parser.add_argument("--out", type=Path, help="also write a Markdown report here")


def regression_section(args, loop: list[dict]) -> list[str]:
    """Return the Markdown lines of the no-regression table of :func:`bench_no_regression`."""
    lines: list[str] = []
    lines += ["", f"## No regression at 30 features: one loop update, this tree against "
              f"`{args.baseline}`", "",
              "The 25th demonstration's update after 24 (bench_learner.py's loop update: best "
              f"of 3 repeats per seed, {args.seeds} seeds), {args.rounds} alternating rounds "
              "per tree in subprocesses; median over rounds of the per-round median, worst "
              "seed over all rounds. Ratio = baseline / this tree (>= 1: no slower).", "",
              "| strategy | instructor | baseline median (ms) | this tree median (ms) "
              "| baseline worst (ms) | this tree worst (ms) | ratio |",
              "|---|---|---|---|---|---|---|"]
    for r in loop:
        lines.append(f"| {r['strategy']} | {r['instructor']} | {r['baseline_ms']:.2f} | "
                     f"{r['new_ms']:.2f} | {r['baseline_max_ms']:.2f} | {r['new_max_ms']:.2f} | "
                     f"{r['ratio']:.2f} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of the fast CMIM")
    add_regression_arguments(parser, BASELINE)
    args = parser.parse_args(argv)

    load = os.getloadavg()[0]
    big = [bench_against_reference(500, 40_000, 2, 50, args.repeats),
           bench_against_reference(10_000, 1_000, 2, 50, args.repeats),
           bench_against_reference(10_000, 1_000, 4, 50, args.repeats)]
    peers = [bench_against_skfeature(2_000, 200, 4, 10),
             bench_against_skfeature(2_000, 200, 2, 10)]
    loop = bench_no_regression(args.baseline, args.seeds, 3, args.rounds)
    load_end = os.getloadavg()[0]

    cmd = "python benchmarks/bench_cmim.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    lines = ["# CMIM speed: lazy evaluation and fast counting", "",
             "Command (from the repository top):", "",
             "    source .venv/bin/activate",
             "    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \\",
             f"        {cmd}", "",
             f"Machine: {platform.processor() or platform.machine()}, Python "
             f"{platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} cores, "
             f"1-minute load average {load:.2f} at the start and {load_end:.2f} at the end "
             "(the machine is shared: the ratios, measured in one run, are what counts).", "",
             "Data: uniform codes (uint8), label = [X0 + X1 + X2 + noise > 2 (values - 1)]; "
             "`make_data` in the benchmark.", "",
             "## Fast `cmim_select` against `cmim_select_reference`, select 50", "",
             f"Fast: median (best) of {args.repeats} runs; reference: one run. Same selection "
             "= same columns in the same order; score difference in bits.", "",
             "| n x d | values | fast (s) | reference (s) | speed-up | same selection "
             "| max score difference | target |", "|---|---|---|---|---|---|---|---|"]
    targets = {(500, 40_000, 2): "<= 0.1 s", (10_000, 1_000, 2): "<= 0.2 s"}
    for r in big:
        target = targets.get((r["n"], r["d"], r["values"]), "-")
        lines.append(f"| {r['n']:,} x {r['d']:,} | {r['values']} | {r['fast_median_s']:.3f} "
                     f"({r['fast_best_s']:.3f}) | {r['reference_s']:.2f} | {r['ratio']:.0f}x | "
                     f"{r['same_selection']} | {r['max_score_diff']:.1e} | {target} |")
    lines += ["", "## Against scikit-feature's CMIM, 2,000 x 200, select 10", "",
              "`skfeature.function.information_theoretical_based.CMIM.cmim` "
              "(`skfeature-chappers`), one run; ours: median (best) of repeated runs over "
              "about 0.5 s, the reference of 5. Target: >= 1,000x.", "",
              "| values | fast (s) | reference (s) | scikit-feature (s) | speed-up (fast) "
              "| speed-up (reference) | same selection |", "|---|---|---|---|---|---|---|"]
    for r in peers:
        lines.append(f"| {r['values']} | {r['fast_median_s']:.4f} ({r['fast_best_s']:.4f}) | "
                     f"{r['reference_s']:.4f} | {r['skfeature_s']:.2f} | {r['ratio']:.0f}x | "
                     f"{r['ratio_reference']:.0f}x | {r['same_selection']} |")
    lines += regression_section(args, loop)
    report = "\n".join(lines) + "\n"
    print(report)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(report)
    ok = all(r["same_selection"] for r in big + peers)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
