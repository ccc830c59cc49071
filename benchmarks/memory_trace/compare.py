"""
What grew between two tracemalloc snapshots of a soak's traced node.

    python benchmarks/memory_trace/compare.py WORK/trace [--first N] [--top 15]

Compares snapshot ``--first`` (default 1: the first after start-up) with the newest one
and prints the allocation sites that grew most, grouped by traceback, with the total
traced size of each snapshot.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import sys
import tracemalloc


def main(argv=None) -> int:
    """Print the growth between two snapshots of a folder; 2 when there are too few."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].strip())
    parser.add_argument("folder", type=Path)
    parser.add_argument("--first", type=int, default=1)
    parser.add_argument("--top", type=int, default=15)
    args = parser.parse_args(argv)
    paths = sorted(args.folder.glob("snapshot-*.pickle"))
    if len(paths) <= args.first:
        print(f"{args.folder}: {len(paths)} snapshots, need more than {args.first}")
        return 2
    first, last = (tracemalloc.Snapshot.load(str(p)) for p in (paths[args.first], paths[-1]))
    keep = tracemalloc.Filter(False, tracemalloc.__file__)
    first, last = first.filter_traces([keep]), last.filter_traces([keep])
    total = [sum(s.size for s in snap.statistics("filename")) / 2 ** 20
             for snap in (first, last)]
    print(f"{paths[args.first].name}: {total[0]:.2f} MB traced; {paths[-1].name}: "
          f"{total[1]:.2f} MB ({total[1] - total[0]:+.2f} MB)")
    for stat in last.compare_to(first, "traceback")[:args.top]:
        print(f"{stat.size_diff / 1024:+9.1f} kB {stat.count_diff:+7d} blocks "
              f"(now {stat.size / 1024:.1f} kB)")
        for line in stat.traceback.format()[-8:]:
            print("    " + line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
