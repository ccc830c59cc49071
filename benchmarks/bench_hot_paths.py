r"""
Benchmarks of the backward step and ID3 at 10,000 x 1,000 (not tests: timings vary by machine).

1. ``redundancy_analysis`` (SU tables by popcounts or small codes) against
   ``redundancy_analysis_reference`` over all 1,000 features, binary and 4-valued.
2. ``backward_select`` (trials join prefix and suffix groupings) against
   ``backward_select_reference`` on subsets of 50 and 200 features; the fast one also on
   all 1,000 (the reference would take minutes there).
3. ``DecisionTree.fit`` (one-byte cell codes, a reused index buffer, the largest child's
   counts by subtraction) against ``DecisionTree.fit_reference`` on 50 and 1,000 features.
4. No regression at 30 features: bench_learner.py's loop update for ``paper``, ``jmi``
   and ``exact`` with this tree's pbd_learner and with the one of ``--baseline``,
   alternately in subprocesses of the same run (bench_cmim.py's helper).

Each row of 1-3 runs new and reference in the same process and checks equal results:
the same Redundancy (floats included), BackwardSelection (steps included) or tree.

Run from the repository top:

    source .venv/bin/activate
    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \\
        python benchmarks/bench_hot_paths.py --out results/speed/hot-paths.md
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
import platform
import shlex
import sys

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_cmim import (  # noqa: E402
    add_regression_arguments, bench_no_regression, make_data, regression_section, timed)

#: The commit before these fast paths: what "no regression" is measured against.
BASELINE = "6bb2973"


def dataset(n: int, d: int, values: int):
    """Return (Dataset, names) of bench_cmim's data (label depends on columns 0-2)."""
    from pbd_learner.dataset import Dataset

    X, y = make_data(n, d, values, seed=n + d)
    names = [f"x{j}" for j in range(d)]
    data = Dataset.empty(names)
    data.append(names, X.tolist(), y.tolist())
    return data, names


def same_analysis(a, b) -> bool:
    """Return whether two Redundancy results are equal, float for float (nan = nan)."""
    return (a.features == b.features and a.c_correlation == b.c_correlation
            and a.blanket == b.blanket
            and np.array_equal(a.f_correlation, b.f_correlation, equal_nan=True))


def bench_rows(values: int, repeats: int) -> list[dict]:
    from pbd_learner.backward_selection import (backward_select, backward_select_reference,
                                                redundancy_analysis,
                                                redundancy_analysis_reference)
    from pbd_learner.id3 import DecisionTree

    data, names = dataset(10_000, 1_000, values)
    rows = []

    def row(what, m, fast, ref, same, detail):
        med, best, got = timed(lambda: fast(names[:m]), repeats)
        entry = {"what": what, "values": values, "features": m, "fast_s": med, "best_s": best,
                 "reference_s": None, "ratio": None, "same": None, "detail": detail(got)}
        if ref is not None:
            ref_s, _, want = timed(lambda: ref(names[:m]), 1)
            entry.update(reference_s=ref_s, ratio=ref_s / med, same=same(got, want))
        rows.append(entry)

    row("SU redundancy analysis", 1_000, lambda s: redundancy_analysis(data, s),
        lambda s: redundancy_analysis_reference(data, s), same_analysis,
        lambda r: f"{sum(1 for b in r.blanket if b)} blanketed")
    for m in (50, 200, 1_000):
        row("backward step", m, lambda s: backward_select(data, s),
            None if m > 200 else (lambda s: backward_select_reference(data, s)),
            lambda a, b: a == b, lambda r: f"{len(r.removed)} removed")
    for m in (50, 1_000):
        row("ID3 fit", m, lambda s: DecisionTree.fit(data, s),
            lambda s: DecisionTree.fit_reference(data, s),
            lambda a, b: a.to_nodes() == b.to_nodes(), lambda t: f"{len(t.nodes)} nodes")
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of the fast code")
    add_regression_arguments(parser, BASELINE)
    args = parser.parse_args(argv)

    load = os.getloadavg()[0]
    rows = bench_rows(2, args.repeats) + bench_rows(4, args.repeats)
    loop = bench_no_regression(args.baseline, args.seeds, 3, args.rounds)
    load_end = os.getloadavg()[0]

    cmd = ("python benchmarks/bench_hot_paths.py "
           + shlex.join(sys.argv[1:] if argv is None else argv))
    lines = ["# The backward step and ID3 at 10,000 x 1,000", "",
             "Command (from the repository top):", "",
             "    source .venv/bin/activate",
             "    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \\",
             f"        {cmd}", "",
             f"Machine: {platform.processor() or platform.machine()}, Python "
             f"{platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} cores, "
             f"1-minute load average {load:.2f} at the start and {load_end:.2f} at the end "
             "(the machine is shared: the ratios, measured in one run, are what counts).", "",
             "Data: 10,000 instances x 1,000 features of bench_cmim.py's `make_data` (uniform "
             "codes, label = [X0 + X1 + X2 + noise > 2 (values - 1)]), in a `Dataset`; a "
             "subset of m features is the first m.", "",
             "## New against reference, same process", "",
             f"New: median (best) of {args.repeats} runs; reference (the code before, kept as "
             "`redundancy_analysis_reference`, `backward_select_reference`, "
             "`DecisionTree.fit_reference`): one run. Same = equal results (Redundancy "
             "float for float, BackwardSelection with its steps, the tree's nodes). The "
             "backward step includes its redundancy analysis.", "",
             "| what | values | features | new (s) | reference (s) | speed-up | same | result |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ref = "-" if r["reference_s"] is None else f"{r['reference_s']:.3f}"
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:.1f}x"
        same = "-" if r["same"] is None else str(r["same"])
        lines.append(f"| {r['what']} | {r['values']} | {r['features']:,} | {r['fast_s']:.3f} "
                     f"({r['best_s']:.3f}) | {ref} | {ratio} | {same} | {r['detail']} |")
    lines += regression_section(args, loop)
    report = "\n".join(lines) + "\n"
    print(report)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(report)
    return 0 if all(r["same"] is not False for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
