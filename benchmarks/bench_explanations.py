"""
``robust``'s search with a deadline (or the integer program) against the reference.

    cd /work/main && source .venv/bin/activate && \
    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \
    python benchmarks/bench_explanations.py --runs task3:39 --deadline 0.2 \
        --reference-budget 300 --out results/speed/explanations-hard.md

The demonstrations of the mistakes suite (:mod:`pbd_sim.experiments.mistakes`: the
erring random instructor of a condition, task and seed, ``--condition``, default
``rate-0.05``; ``--runs task:seed,...`` or every ``--tasks`` x ``--seeds``), fed one at
a time to two :class:`pbd_learner.explanations.ExplanationSearch` objects on the same
data: the reference (``levels``, no deadline) and the measured one (``--solver``, levels
or milp, with ``--deadline`` seconds per update or none). Each update of each is timed
(the search alone: no tree, no confidences). Whenever the reference finished the update
within ``--reference-budget`` seconds (one past it is stopped by an alarm, and the
reference sits the rest of that run out: its incremental state is gone), a certain
answer's minimum cost and tied explanations are compared with the reference's, and a
cut-short one's lower bound and cost are checked to bracket the reference's optimum.
Ratios are the reference's time over the measured one's, on the updates both finished,
in this one invocation.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import json
from pathlib import Path
import shlex
import signal
import sys
import time

import numpy as np

from pbd_learner.dataset import Dataset
from pbd_learner.explanations import ExplanationSearch, NoExplanation, Prices
from pbd_learner.search_budget import Budget
from pbd_learner.strategies.exact import feature_groups
from pbd_sim.experiments.mistakes import ErringInstructor, SUITE

REPO = Path(__file__).resolve().parents[1]
PRICES = Prices.from_rates(0.005, 0.05)        # robust's defaults


class Alarm(Exception):
    """The reference ran past its budget."""


def _alarm(signum, frame):
    raise Alarm


@dataclass
class Update:
    """One update of one run: times (None: over budget), costs and whether they agree."""

    task: str
    seed: int
    n: int
    mistakes: int
    ref_s: float | None
    got_s: float
    same_cost: bool | None = None
    same_ties: bool | None = None       # None: a list incomplete, or no reference
    certain: bool = True
    ties: int = 0
    cost: float = 0.0
    lower_bound: float = 0.0
    ref_cost: float | None = None
    bound_holds: bool | None = None     # not certain: lower bound <= optimum <= cost


@dataclass
class RunResult:
    updates: list[Update] = field(default_factory=list)


def groups_of(names) -> list[int]:
    groups = feature_groups(names)
    ids = {g: i for i, g in enumerate(dict.fromkeys(groups))}
    return [ids[g] for g in groups]


def run(condition, task: str, seed: int, reference_budget: float,
        deadline: float | None, solver: str) -> RunResult:
    teacher = ErringInstructor(condition, task, seed)
    data, ref, prog, out = None, None, None, RunResult()
    ref_alive = reference_budget > 0
    for n in range(1, condition.demos + 1):
        rec = teacher.next_record()
        if data is None:
            data = Dataset.empty(rec["features"])
            groups = groups_of(data.feature_names)
            ref = ExplanationSearch(groups, PRICES, solver="levels")
            prog = ExplanationSearch(groups, PRICES, solver=solver)
        data.append(rec["features"], rec["instances"], rec["labels"],
                    demonstration_id=rec["demonstration_id"], blocks=rec.get("blocks"),
                    places=rec.get("places"))
        args = (data.X, data.y, data.unit, data.demo)
        t0 = time.perf_counter()
        got = prog.update(*args, budget=Budget(deadline))
        got_s = time.perf_counter() - t0
        ref_s = want = None
        if ref_alive:
            signal.setitimer(signal.ITIMER_REAL, reference_budget)
            t0 = time.perf_counter()
            try:
                want = ref.update(*args)
                ref_s = time.perf_counter() - t0
            except Alarm:
                ref_alive = False
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
        u = Update(task, seed, n, len(teacher.mistakes), ref_s, got_s, certain=got.certain,
                   ties=len(got.explanations))
        if want is not None:
            u.ref_cost = want.cost
            if got.certain:
                u.same_cost = abs(want.cost - got.cost) < 1e-6
            else:
                u.bound_holds = got.lower_bound <= want.cost + 1e-9 <= got.cost + 2e-9
            if want.complete and got.complete:
                u.same_ties = set(want.explanations) == set(got.explanations)
        u.cost, u.lower_bound = got.cost, got.lower_bound
        out.updates.append(u)
    return out


def percentile(values, q) -> float:
    return float(np.percentile(np.asarray(values), q)) if values else float("nan")


def report(updates: list[Update], command: str, condition: str, solver: str,
           deadline: float | None) -> str:
    both = [u for u in updates if u.ref_s is not None]
    got = [u.got_s * 1000 for u in updates]
    ref_both = sum(u.ref_s for u in both)
    got_both = sum(u.got_s for u in both)
    name = f"{solver}" + (f", deadline {deadline:g} s" if deadline else ", no deadline")
    lines = [f"# `robust`'s search: {name}, against the reference ({condition})", "",
             "Command (from the repository, venv active, "
             "PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim):", "",
             f"    {command}", "",
             "| solver | updates | mean ms | p50 ms | p99 ms | longest ms |",
             "|---|---|---|---|---|---|"]
    for label, vals in ((f"{name} (all updates)", got),
                        (f"{name} (updates the reference finished)",
                         [u.got_s * 1000 for u in both]),
                        ("levels, the reference (updates it finished)",
                         [u.ref_s * 1000 for u in both])):
        if vals:
            lines.append(f"| {label} | {len(vals)} | {np.mean(vals):.1f} | "
                         f"{percentile(vals, 50):.1f} | {percentile(vals, 99):.1f} | "
                         f"{max(vals):.1f} |")
    over = sum(1 for u in updates if u.ref_s is None)
    checked = [u for u in both if u.same_cost is not None]
    ties = [u for u in both if u.same_ties is not None]
    lines += ["",
              f"- time ratio, reference / measured, over the {len(both)} updates both finished: "
              f"x{ref_both / got_both:.1f} ({ref_both:.1f} s against {got_both:.1f} s)"
              if got_both else "- no update finished by both",
              f"- same minimum cost: {sum(u.same_cost for u in checked)} of {len(checked)} "
              f"certain updates checked against the reference",
              f"- not certain (stopped at the deadline): "
              f"{sum(not u.certain for u in updates)} of {len(updates)} updates; of those "
              f"checked, lower bound <= the reference's optimum <= the reported cost in "
              f"{sum(bool(u.bound_holds) for u in both if u.bound_holds is not None)} of "
              f"{sum(u.bound_holds is not None for u in both)}; the reported cost is the "
              f"optimum in {sum(abs(u.cost - u.ref_cost) < 1e-6 for u in both if not u.certain)}",
              f"- same set of tied explanations: {sum(u.same_ties for u in ties)} of "
              f"{len(ties)} updates where both enumerations were complete",
              f"- updates the reference did not finish within its budget (or sat out): {over}",
              "",
              "Slowest updates of the reference (task, seed, demonstration: reference s, "
              "measured s):",
              ""]
    for u in sorted(both, key=lambda u: -u.ref_s)[:10]:
        lines.append(f"- {u.task} seed {u.seed} demonstration {u.n} ({u.mistakes} mistakes so "
                     f"far): {u.ref_s:.2f} s, {u.got_s:.3f} s")
    lines += ["", "Slowest updates of the measured search:", ""]
    for u in sorted(updates, key=lambda u: -u.got_s)[:5]:
        ref = "over budget" if u.ref_s is None else f"{u.ref_s:.2f} s"
        lines.append(f"- {u.task} seed {u.seed} demonstration {u.n}: {u.got_s:.3f} s "
                     f"(reference {ref})")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--condition", default="rate-0.05",
                    choices=[c.name for c in SUITE])
    ap.add_argument("--runs", default="", help="task:seed,... (default: --tasks x --seeds)")
    ap.add_argument("--tasks", default="task1,task2,task3,task4,task5")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--reference-budget", type=float, default=30.0,
                    help="seconds per reference update (0: no reference)")
    ap.add_argument("--solver", default="levels", choices=["levels", "milp"],
                    help="the search measured against the reference (levels, no deadline)")
    ap.add_argument("--deadline", type=float, default=None,
                    help="seconds per update of the measured search (default: none)")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    condition = next(c for c in SUITE if c.name == args.condition)
    if args.runs:
        runs = [(r.split(":")[0], int(r.split(":")[1])) for r in args.runs.split(",")]
    else:
        runs = [(t, int(s)) for t in args.tasks.split(",") for s in args.seeds.split(",")]
    signal.signal(signal.SIGALRM, _alarm)
    updates: list[Update] = []
    for i, (task, seed) in enumerate(runs, 1):
        t0 = time.perf_counter()
        try:
            result = run(condition, task, seed, args.reference_budget, args.deadline,
                         args.solver)
        except NoExplanation as err:
            print(f"{task} seed {seed}: {err}", file=sys.stderr)
            continue
        updates += result.updates
        done = [u for u in result.updates if u.ref_s is not None]
        print(f"[{i}/{len(runs)}] {task} seed {seed}: {time.perf_counter() - t0:.1f} s, "
              f"measured {sum(u.got_s for u in result.updates):.2f} s, reference "
              f"{sum(u.ref_s for u in done):.1f} s over {len(done)} updates, "
              f"same cost {sum(bool(u.same_cost) for u in done)}/{len(done)}",
              file=sys.stderr, flush=True)
    command = "python benchmarks/bench_explanations.py " + shlex.join(
        argv if argv is not None else sys.argv[1:])
    text = report(updates, command, args.condition, args.solver, args.deadline)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)
        args.out.with_suffix(".json").write_text(json.dumps(
            [u.__dict__ for u in updates], indent=0) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
