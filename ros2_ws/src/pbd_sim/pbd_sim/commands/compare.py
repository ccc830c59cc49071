"""Compare paper, jmi, exact and active teaching over many seeds and write a report.

    pbd compare --seeds 100 --out results/beyond

Runs every learner of pbd_sim.experiments.beyond on the 5 tasks x --seeds seeds with the
random instructor (active learners: scenes proposed by the robot from a pool), and writes
beyond.json (every run and the summary), beyond.md (the table) and beyond.png (the
exact-recovery curves and the distribution of demonstrations to the exact set) into --out.
Results depend only on the options, not on --jobs.
"""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from .. import matching_task as mt
from ..experiments import beyond


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="results/beyond", help="output folder")
    parser.add_argument("--seeds", type=int, default=100, help="seeds per task (default 100)")
    parser.add_argument("--demos", type=int, default=24,
                        help="demonstrations per passive run (default 24)")
    parser.add_argument("--active-demos", type=int, default=12,
                        help="demonstrations per active run (default 12)")
    parser.add_argument("--pool", type=int, default=32,
                        help="candidate scenes the robot chooses each proposal from (default 32)")
    parser.add_argument("--questions", type=int, default=2,
                        help="feature questions per demonstration for exact+active+ask "
                             "(default 2)")
    parser.add_argument("--learner", action="append", dest="learners", metavar="NAME",
                        help="learner to run (repeatable or comma-separated; default all)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")


def main(args: argparse.Namespace) -> int:
    learners = tuple(s for item in (args.learners or [",".join(beyond.LEARNERS)])
                     for s in item.split(",") if s)
    unknown = [s for s in learners if s not in beyond.LEARNERS]
    if unknown:
        print(f"pbd compare: unknown learner {', '.join(unknown)}; choose from "
              f"{', '.join(beyond.LEARNERS)}", file=sys.stderr)
        return 2
    for name in ("seeds", "demos", "active_demos", "pool"):
        if getattr(args, name) < 1:
            print(f"pbd compare: --{name.replace('_', '-')} must be at least 1", file=sys.stderr)
            return 2
    if args.questions < 0:
        print("pbd compare: --questions cannot be negative", file=sys.stderr)
        return 2
    command = (f"./pbd compare --seeds {args.seeds} --out {shlex.quote(args.out)} "
               f"--demos {args.demos} --active-demos {args.active_demos} --pool {args.pool} "
               f"--questions {args.questions} --learner {','.join(learners)}")
    tasks = tuple(mt.TASKS)
    t0 = time.perf_counter()

    def progress(done, total):
        if done == total or done % 100 == 0:
            print(f"  {done}/{total} runs, {time.perf_counter() - t0:.0f} s", file=sys.stderr)

    runs = beyond.run_all(args.seeds, tasks=tasks, n_demos=args.demos,
                          n_active=args.active_demos, pool=args.pool,
                          questions=args.questions, learners=learners,
                          processes=max(1, args.jobs), progress=progress)
    config = {"command": command, "seeds": args.seeds, "tasks": list(tasks),
              "demos": args.demos, "active_demos": args.active_demos, "pool": args.pool,
              "questions": args.questions, "learners": list(learners),
              "wall_seconds": round(time.perf_counter() - t0, 1)}
    beyond.write_outputs(runs, Path(args.out), seeds=args.seeds, tasks=tasks, config=config)
    print((Path(args.out) / "beyond.md").read_text())
    print(f"wrote {args.out}/beyond.json, beyond.md, beyond.png "
          f"in {config['wall_seconds']} s")
    return 0
