"""
Run the seed paper's experiments (Fig. 4, Fig. 5, Table II) and write JSON, Markdown and PNG.

    pbd experiment all --out results/paper --seeds 100
    pbd experiment table2 --strategy paper --strategy jmi --out /tmp/cmp

Each experiment writes <name>.json (numbers, configuration and this command),
<name>.md (tables) and <name>.png (figure) into --out. --jobs N runs the seeds in N
processes on this machine, --scheduler ADDRESS on the workers of a Dask distributed cluster
(docs/cli.md, "Experiments on a cluster"). Results depend only on the options, not on the
workers.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
import shlex
import sys
import time

from pbd_learner.strategies import available_strategies

from ..experiments.paper import ExperimentConfig, EXPERIMENTS
from ..experiments.report import write_result
from ..experiments.runner import add_worker_arguments, ClusterError, workers_from

CHOICES = ("fig4", "fig5", "table2", "all")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("which", choices=CHOICES, help="experiment to run")
    parser.add_argument("--out", default="results/paper", help="output folder")
    parser.add_argument("--seeds", type=int, default=100, help="seeds per setting (default 100)")
    parser.add_argument("--strategy", action="append", dest="strategies", metavar="NAME",
                        help="strategy to run (repeatable or comma-separated; default paper)")
    parser.add_argument("--columns", default="fixed,shuffled",
                        help="column orders to run: fixed, shuffled or both (default)")
    parser.add_argument("--seed-base", type=int, default=None, help="base of every seed")
    add_worker_arguments(parser, default_jobs="cores")


def main(args: argparse.Namespace) -> int:
    strategies = tuple(s for item in (args.strategies or ["paper"]) for s in item.split(",") if s)
    unknown = [s for s in strategies if s not in available_strategies()]
    if unknown:
        print(f"pbd experiment: unknown strategy {', '.join(unknown)}; choose from "
              f"{', '.join(available_strategies())}", file=sys.stderr)
        return 2
    orders = tuple(o for o in args.columns.split(",") if o)
    if not orders or any(o not in ("fixed", "shuffled") for o in orders):
        print("pbd experiment: --columns takes fixed, shuffled or fixed,shuffled", file=sys.stderr)
        return 2
    if args.seeds < 1:
        print("pbd experiment: --seeds must be at least 1", file=sys.stderr)
        return 2
    try:
        workers = workers_from(args, default_jobs=os.cpu_count() or 1)
    except ValueError as e:
        print(f"pbd experiment: {e}", file=sys.stderr)
        return 2
    options = {"seeds": args.seeds, "strategies": strategies, "column_orders": orders}
    if args.seed_base is not None:
        options["seed_base"] = args.seed_base
    options["jobs"] = workers.processes
    config = ExperimentConfig(**options)
    # The command recorded in the results: every option that changes them, spelt out.
    command = (f"./pbd experiment {args.which} --out {shlex.quote(args.out)} "
               f"--seeds {config.seeds} --strategy {','.join(strategies)} "
               f"--columns {','.join(orders)} --seed-base {config.seed_base}")
    names = list(EXPERIMENTS) if args.which == "all" else [args.which]
    for name in names:
        t0 = time.perf_counter()
        try:
            result = EXPERIMENTS[name](config, workers)
        except ClusterError as e:      # the cluster failed the run: no results written
            print(f"pbd experiment: {e}", file=sys.stderr)
            return 1
        paths = write_result(result, Path(args.out), command)
        print(f"{name}: {time.perf_counter() - t0:.0f} s -> "
              + ", ".join(str(p) for p in paths))
    if workers.note():
        print(workers.note())
    return 0


if __name__ == "__main__":  # python -m pbd_sim.commands.experiment all --out ...
    _parser = argparse.ArgumentParser(prog="pbd experiment", description=__doc__,
                                      formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(_parser)
    sys.exit(main(_parser.parse_args()))
