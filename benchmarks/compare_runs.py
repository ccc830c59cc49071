r"""
Compare two sets of bench_scaling.py tables, e.g. the same benchmark on NumPy 2 and 1.26.

    python benchmarks/compare_runs.py \\
        --baseline "NumPy 2" results/numpy126/runs/numpy2-round*.md \\
        --other "NumPy 1.26" results/numpy126/runs/numpy126-round*.md \\
        --out results/numpy126/comparison.md

Each set is several rounds of the same command (rounds of the two sets alternated, so that
the load of a shared machine falls on both alike). For every strategy and feature count the
median over the rounds of each table's "median ms/update" and "mean ms/update" is taken,
and the ratio is other / baseline: below 1 the other set is faster, above 1 slower. Beside
them: the fewest updates a round finished within its budget, and the answers of the rounds
to "true set at the end" (the same code learns the same subsets; a round cut short by its
budget can answer differently, since its unfinished seeds are left out).
"""
from __future__ import annotations

import argparse
from pathlib import Path
import statistics
import sys


def read_table(path: Path) -> dict[tuple[str, int], dict[str, str]]:
    """Read the rows of a bench_scaling.py Markdown table, keyed by (strategy, features)."""
    lines = [line for line in path.read_text(encoding="utf-8").splitlines()
             if line.startswith("|")]
    if len(lines) < 3:
        raise ValueError(f"{path}: no bench_scaling.py table")
    header = [cell.strip() for cell in lines[0].strip("|").split("|")]
    rows = {}
    for line in lines[2:]:
        row = dict(zip(header, (cell.strip() for cell in line.strip("|").split("|"))))
        rows[row["strategy"], int(row["features"])] = row
    return rows


def summarize(paths: list[Path]) -> dict[tuple[str, int], dict[str, object]]:
    """Take the median over the rounds of the median and mean ms/update, and more."""
    tables = [read_table(p) for p in paths]
    out = {}
    for key in tables[0]:
        rows = [t[key] for t in tables if key in t]
        out[key] = {
            "rounds": len(rows),
            "median": statistics.median(float(r["median ms/update"]) for r in rows),
            "mean": statistics.median(float(r["mean ms/update"]) for r in rows),
            "updates": min(int(r["updates run"]) for r in rows),
            "true set": ", ".join(sorted({r["true set at the end"] for r in rows})),
        }
    return out


def comparison(baseline: str, base_paths: list[Path], other: str,
               other_paths: list[Path]) -> str:
    """Return the Markdown table of the ratios other / baseline."""
    base, oth = summarize(base_paths), summarize(other_paths)
    lines = [f"| strategy | features | rounds | {baseline}: median ms/update | {other}: median "
             f"ms/update | ratio of medians ({other} / {baseline}) | {baseline}: mean "
             f"ms/update | {other}: mean ms/update | ratio of means | fewest updates in a "
             f"round | true set at the end |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for key, b in base.items():
        if key not in oth:
            continue
        o = oth[key]
        lines.append(
            f"| {key[0]} | {key[1]} | {b['rounds']} + {o['rounds']} | {b['median']:.1f} | "
            f"{o['median']:.1f} | x{o['median'] / b['median']:.2f} | {b['mean']:.1f} | "
            f"{o['mean']:.1f} | x{o['mean'] / b['mean']:.2f} | {b['updates']} / "
            f"{o['updates']} | {b['true set']} / {o['true set']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--baseline", nargs="+", required=True, metavar=("LABEL", "TABLE"))
    parser.add_argument("--other", nargs="+", required=True, metavar=("LABEL", "TABLE"))
    parser.add_argument("--out", help="write the Markdown table here")
    args = parser.parse_args(argv)
    if len(args.baseline) < 2 or len(args.other) < 2:
        parser.error("--baseline and --other each take a label and at least one table")
    try:
        text = comparison(args.baseline[0], [Path(p) for p in args.baseline[1:]],
                          args.other[0], [Path(p) for p in args.other[1:]])
    except (OSError, ValueError, KeyError) as err:
        print(f"compare_runs: {err}", file=sys.stderr)
        return 1
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
