"""
Check whether a bit per distinct projection value would stop ``robust``'s carvers.

    cd /work/main && source .venv/bin/activate && \
    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \
    python benchmarks/carver_check.py --failures results/mistakes/mistakes.json \
        --jobs 2 --out results/mistakes/distinct-values.md

At 5% wrong placements, ``robust`` fails in runs with 9 or more mistakes: a subset of 9
features consistent with every placement costs less than the 4 true features with 9
suspects (results/mistakes/learned-error-rate.md). The likelihood of
:mod:`pbd_learner.explanations` is 1 for any consistent subset. A uniform prior over
the rules on ``S`` (each distinct value of the projection ``X[:, S]`` matches or not,
independently, with probability 1/2) makes it ``2 ** -D``, with ``D`` the number of
distinct projection values among the placements kept. The objective would become

    cost'(S, M) = |S| * c_f + |M| * c_m + D(S, M)      (bits)

For each run (the demonstrations of the mistakes suite, ``--condition``, default
``rate-0.05``; ``--runs task:seed,...``, or ``--failures FILE``: the runs of ``robust``
in a results file of ``pbd compare --suite mistakes`` that ended without the true set)
it prices, after the last demonstration, by ``cost'``:

- today's optimum (every tied explanation, :class:`~pbd_learner.explanations.
  ExplanationSearch`, no limit; the one cheapest by ``cost'``);
- the true feature set with its fewest suspects (of its minimum covers, the one with
  the fewest distinct values);
- the optimum of ``cost'`` over every subset (:func:`optimum_with_distinct`), the
  suspects of each being, as for the true set, the minimum cover of its conflicts with
  the fewest distinct values. Other covers are not searched: one with more suspects, or
  other ones, could have fewer distinct values.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
import json
from multiprocessing import Pool
from pathlib import Path
import shlex
import sys

import numpy as np

from bench_explanations import groups_of, PRICES      # robust's grouping and prices
from pbd_learner.dataset import Dataset
from pbd_learner.explanations import (conflict_edges, ExplanationSearch, minimum_covers,
                                      separates_own_places)
from pbd_learner.min_features import projection_keys
from pbd_sim.experiments.mistakes import ErringInstructor, SUITE

MAX_SUSPECTS = 40                               # more than any run of the suite holds
TIE = 1e-6                                      # bits: costs this close are equal


@dataclass(frozen=True)
class Priced:
    """An explanation's size, suspects, distinct values, and its cost today and with D."""

    k: int
    m: int
    distinct: int
    cost: float

    @property
    def new_cost(self) -> float:
        return self.cost + self.distinct


@dataclass(frozen=True)
class Check:
    """One run: its mistakes, today's optimum and the true set, both priced."""

    task: str
    seed: int
    mistakes: int
    found: Priced | None        # None: not searched (--no-today)
    truth: Priced | None        # None: no cover within MAX_SUSPECTS
    same: bool | None           # today's optimum is the true set
    optimum: float | None       # the least cost' (minimum covers)
    optimal_subsets: int        # how many subsets have it
    truth_optimal: bool         # the true set is one of them

    @property
    def truth_cheaper(self) -> bool:
        return (self.found is not None and not self.same and self.truth is not None
                and self.truth.new_cost < self.found.new_cost)

    @property
    def verdict(self) -> str:
        """Return what the least ``cost'`` is: the true set alone, tied, or not it."""
        if not self.truth_optimal:
            return "not the true set"
        return "the true set" + (f", tied with {self.optimal_subsets - 1} more"
                                 if self.optimal_subsets > 1 else "")


def distinct_values(X: np.ndarray, unit: np.ndarray, subset, suspects) -> int:
    """Return D: the distinct values of ``X[:, subset]`` on the placements not suspected."""
    kept = ~np.isin(unit, np.fromiter(suspects, dtype=np.int64, count=len(suspects)))
    return int(np.unique(projection_keys(X[kept][:, list(subset)])).size)


def priced(X, unit, subset, suspects) -> Priced:
    return Priced(len(subset), len(suspects), distinct_values(X, unit, subset, suspects),
                  PRICES.cost(len(subset), len(suspects)))


def truth_priced(X, y, unit, subset) -> Priced | None:
    """Price the true set with its fewest suspects (of those covers, the fewest values)."""
    found = cheapest_cover(X, y, unit, subset, MAX_SUSPECTS)
    return None if found is None else priced(X, unit, subset, found[1])


def _matching(edges) -> int:
    """Return the size of a greedy maximal matching: a lower bound on every vertex cover."""
    used, size = set(), 0
    for a, b in sorted(edges):
        if a == b:
            if a not in used:
                used.add(a)
                size += 1
        elif a not in used and b not in used:
            used.update((a, b))
            size += 1
    return size


def cheapest_cover(X, y, unit, subset, budget: int):
    """
    Return ``(cost', suspects)`` of ``subset`` with its best minimum cover, or None.

    None when ``subset`` cannot tell a placement's own places apart, or needs more than
    ``budget`` suspects.
    """
    active = np.ones(len(y), dtype=bool)
    if budget < 0 or not separates_own_places(X, y, unit, subset, active):
        return None
    edges = conflict_edges(X, y, unit, subset, active, budget)
    if edges is None or _matching(edges) > budget:
        return None
    tau, covers = minimum_covers(edges, budget)
    if tau is None:
        return None
    # the projection once; a cover's D is then the distinct keys of the rows it keeps
    keys = projection_keys(X[:, list(subset)])
    distinct = {c: int(np.unique(keys[~np.isin(unit, list(c))]).size) for c in covers}
    best = min(covers, key=distinct.__getitem__)
    return PRICES.cost(len(subset), tau) + distinct[best], tuple(sorted(best))


def _refine(codes: np.ndarray, column: np.ndarray, size: int) -> np.ndarray:
    """Renumber the pairs (code, column value) 0, 1, ...: the codes with one more feature."""
    return np.unique(codes * size + column, return_inverse=True)[1].astype(np.int64)


def optimum_with_distinct(X, y, unit, upper: float):
    """
    Return ``(cost', subsets)``: the least ``cost'`` up to ``upper``, and every subset with it.

    ``(None, [])`` when none costs ``upper`` or less.

    A depth-first search over subsets in column order, each subset priced with
    :func:`cheapest_cover`. A subset and all its supersets are passed over when
    ``c_f |S| + max(2, D(S) - max(0, r - c_m) m)`` reaches the best cost so far, a
    lower bound for every set of suspects: ``D(S)`` (all placements kept) only grows
    with ``S``; ``m`` is the most suspects that cost allows; a suspect costs ``c_m`` and
    removes ``r`` instances (the most a placement has), so at most ``r`` values.
    """
    d = X.shape[1]
    bound = [upper + TIE]         # the best cost so far (ties with it are kept)
    best: list[tuple[int, ...]] = []
    saving = max(0.0, int(np.bincount(unit).max()) - PRICES.suspect)
    sizes = X.max(axis=0).astype(np.int64) + 1

    def visit(subset: list[int], codes: np.ndarray) -> None:
        # codes: the projection on ``subset`` of every instance, numbered 0..D(S) - 1
        k = len(subset)
        budget = int((bound[0] - PRICES.feature * k) // PRICES.suspect)
        if budget < 0:
            return
        lower = PRICES.feature * k + max(2, int(codes.max()) + 1 - saving * budget)
        if lower > bound[0]:
            return
        found = cheapest_cover(X, y, unit, subset, budget)
        if found is not None and found[0] <= bound[0]:
            if found[0] < bound[0] - 2 * TIE:
                best.clear()
            bound[0] = min(bound[0], found[0] + TIE)
            best.append(tuple(subset))
        for j in range(subset[-1] + 1, d):
            visit(subset + [j], _refine(codes, X[:, j], sizes[j]))

    for j in range(d):
        visit([j], _refine(np.zeros(len(y), dtype=np.int64), X[:, j], sizes[j]))
    return (bound[0] - TIE, best) if best else (None, [])


def demonstrations(condition, task: str, seed: int, today: bool = True):
    """
    Return a run's data after its demonstrations, its instructor and today's optimum.

    ``(Dataset, ErringInstructor, ExplanationResult)``, the last of robust's search
    (today's objective, no limit; None without ``today``).
    """
    teacher = ErringInstructor(condition, task, seed)
    data, search, result = None, None, None
    for _ in range(condition.demos):
        rec = teacher.next_record()
        if data is None:
            data = Dataset.empty(rec["features"])
            search = ExplanationSearch(groups_of(data.feature_names), PRICES) if today else None
        data.append(rec["features"], rec["instances"], rec["labels"],
                    demonstration_id=rec["demonstration_id"], blocks=rec.get("blocks"),
                    places=rec.get("places"))
        if search is not None:
            result = search.update(data.X, data.y, data.unit, data.demo)
    return data, teacher, result


def check(condition, task: str, seed: int, today: bool = True) -> Check:
    data, teacher, result = demonstrations(condition, task, seed, today)
    X, y, unit = data.X, data.y, data.unit
    true_set = sorted(data.index(list(teacher.rule.relevant_features)))
    truth = truth_priced(X, y, unit, true_set)
    found, same = None, None
    if result is not None:
        options = [(priced(X, unit, e.subset, e.suspects), e) for e in result.explanations]
        found, best = min(options, key=lambda pe: pe[0].new_cost)
        same = list(best.subset) == true_set
    costs = [p.new_cost for p in (found, truth) if p is not None]
    least, subsets = optimum_with_distinct(X, y, unit, min(costs)) if costs else (None, [])
    return Check(task, seed, len(teacher.mistakes), found, truth, same,
                 least, len(subsets), tuple(true_set) in subsets)


def _check(job) -> Check:
    condition, task, seed, today = job
    return check(condition, task, seed, today)


def failures(path: Path, condition: str) -> list[tuple[str, int]]:
    """Return the (task, seed) runs of ``robust`` under ``condition`` that ended wrong."""
    runs = json.loads(path.read_text())["runs"]
    return [(r["task"], r["seed"]) for r in runs
            if r["condition"] == condition and r["learner"] == "robust"
            and r["reported"][-1] != "1"]         # "1": the true set after that demonstration


def _row(p: Priced | None, why: str) -> str:
    if p is None:
        return f"{why} | | | |"
    return f"{p.k} | {p.m} | {p.distinct} | {p.cost:.1f} | {p.new_cost:.1f}"


def report(checks: list[Check], command: str, condition: str) -> str:
    searched = [c for c in checks if c.found is not None]
    same = sum(bool(c.same) for c in searched)
    won = sum(c.truth_cheaper for c in searched)
    alone = sum(c.truth_optimal and c.optimal_subsets == 1 for c in checks)
    tied = sum(c.truth_optimal and c.optimal_subsets > 1 for c in checks)
    margins = sorted(c.found.new_cost - c.truth.new_cost for c in searched
                     if c.truth and not c.same)
    lines = [
        f"# A bit per distinct projection value against robust's optimum ({condition})",
        "",
        f"Made by `{command}` (benchmarks/carver_check.py says what it computes). Prices: "
        f"a feature {PRICES.feature:.2f} bits, a suspect {PRICES.suspect:.2f}; `D`: "
        "distinct projection values among the placements kept; `+D`: today's cost plus D.",
        "",
        (f"Of the {len(searched)} runs where today's optimum was searched, it is the true "
         f"set in {same}. In the other {len(searched) - same}, the true set is cheaper than "
         f"today's optimum under `+D` in **{won}**"
         + (f"; the optimum minus the true set, under `+D`: {margins[0]:.1f} to "
            f"{margins[-1]:.1f} bits (median {float(np.median(margins)):.1f})."
            if margins else ".")) if searched else
        "Today's optimum was not searched (`--no-today`).",
        "",
        f"The least `+D` over every subset (each with its minimum covers of suspects, as "
        f"today) is the true set's alone in **{alone}** of the {len(checks)} runs, tied "
        f"with other subsets in {tied}, and not the true set's in "
        f"{len(checks) - alone - tied}.",
        "",
        "What this does not show: each subset's suspects are its minimum covers (other "
        "covers are not searched); `robust` does not use this objective; the other "
        "conditions (clean, misreadings) and the learner's speed under it are not checked "
        "here.",
        "",
        "| task | seed | mistakes | today's optimum: features | suspects | D | cost | +D "
        "| true set: features | suspects | D | cost | +D | least +D | it is |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in checks:
        least = "-" if c.optimum is None else f"{c.optimum:.1f}"
        lines.append(f"| {c.task} | {c.seed} | {c.mistakes} | {_row(c.found, 'not searched')} | "
                     f"{_row(c.truth, 'no cover')} | {least} | {c.verdict} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].strip())
    ap.add_argument("--condition", default="rate-0.05",
                    choices=[c.name for c in SUITE])
    ap.add_argument("--runs", default="", help="task:seed,... (checked after --failures' runs)")
    ap.add_argument("--failures", type=Path, default=None,
                    help="a results JSON of `pbd compare --suite mistakes`: its robust runs "
                         "that ended without the true set")
    ap.add_argument("--demos", type=int, default=None,
                    help="demonstrations per run (default: the condition's)")
    ap.add_argument("--no-today", dest="today", action="store_false",
                    help="do not search today's optimum (the slow part; only the true set "
                         "and the least +D)")
    ap.add_argument("--jobs", type=int, default=1, help="runs checked at once (processes)")
    ap.add_argument("--out", type=Path, default=None, help="markdown report (default: stdout)")
    args = ap.parse_args(argv)
    condition = next(c for c in SUITE if c.name == args.condition)
    if args.demos is not None:
        if args.demos < 2:
            ap.error("--demos must be 2 or more")
        condition = replace(condition, demos=args.demos)
    runs = failures(args.failures, args.condition) if args.failures else []
    runs += [(t, int(s)) for t, s in (x.split(":") for x in args.runs.split(",") if x)]
    if not runs:
        ap.error("no runs: give --runs or --failures")
    if args.jobs < 1:
        ap.error("--jobs must be 1 or more")
    checks = []
    with Pool(min(args.jobs, len(runs))) as pool:
        done = pool.imap(_check, [(condition, task, seed, args.today) for task, seed in runs])
        for i, ((task, seed), result) in enumerate(zip(runs, done), 1):
            checks.append(result)
            print(f"[{i}/{len(runs)}] {task} seed {seed}: the least +D is "
                  f"{result.verdict}", file=sys.stderr, flush=True)
    command = "python benchmarks/carver_check.py " + shlex.join(argv or sys.argv[1:])
    text = report(checks, command, args.condition)
    if args.out:
        args.out.write_text(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
