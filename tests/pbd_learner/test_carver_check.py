"""
benchmarks/carver_check.py: its count of distinct values, and a run of it, small.

Its figures are in results/mistakes/; here, that ``D`` is the number of distinct rows
of the projection over the placements kept (against a count by Python sets), and that
the script runs as its docstring shows, on a small case, pricing what it prints.
"""
from dataclasses import replace
from pathlib import Path
import re
import subprocess
import sys

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "benchmarks"))

import carver_check  # noqa: E402  (a script of benchmarks/, on the path just above)


def by_sets(X, unit, subset, suspects) -> int:
    return len({tuple(row[j] for j in subset) for row, u in zip(X.tolist(), unit.tolist())
                if u not in suspects})


def test_distinct_values_counts_the_projection_rows_of_the_placements_kept():
    X = np.array([[0, 1, 5], [0, 1, 6], [1, 0, 5], [2, 0, 5], [2, 0, 7]])
    unit = np.array([0, 0, 1, 2, 2])
    # by hand: on columns 0 and 1 the rows are (0,1) (0,1) (1,0) (2,0) (2,0)
    assert carver_check.distinct_values(X, unit, [0, 1], set()) == 3
    assert carver_check.distinct_values(X, unit, [0, 1], {2}) == 2
    assert carver_check.distinct_values(X, unit, [1], {0}) == 1
    rng = np.random.default_rng(3)
    for _ in range(50):
        X = rng.integers(0, 3, size=(40, 6))
        unit = rng.integers(0, 8, size=40)
        subset = sorted(rng.choice(6, size=int(rng.integers(1, 7)), replace=False).tolist())
        suspects = set(rng.choice(8, size=int(rng.integers(0, 4)), replace=False).tolist())
        assert carver_check.distinct_values(X, unit, subset, suspects) == \
            by_sets(X, unit, subset, suspects)


def test_the_least_cost_search_finds_what_trying_every_subset_finds():
    """
    The pruned search against every subset of 10 columns (the 4 true features among them).

    The data are a small run of the mistakes suite (one wrong placement, 4
    demonstrations), cut to those columns so that all 1,023 subsets can be tried.
    """
    from itertools import combinations

    from pbd_sim.experiments.mistakes import SUITE

    condition = replace(next(c for c in SUITE if c.name == "mistakes-1"), demos=4)
    feature, suspect = carver_check.PRICES.feature, carver_check.PRICES.suspect
    for task, seed in (("task1", 0), ("task3", 2), ("task5", 4)):
        data, teacher, _ = carver_check.demonstrations(condition, task, seed)
        true_set = data.index(list(teacher.rule.relevant_features))
        others = [j for j in range(data.X.shape[1]) if j not in true_set][seed:seed + 6]
        columns = sorted(true_set + others)
        X = data.X[:, columns]
        upper = 200.0
        tried = {}
        for k in range(1, 11):
            for subset in combinations(range(10), k):
                budget = int((upper - feature * k) // suspect)
                found = carver_check.cheapest_cover(X, data.y, data.unit, list(subset), budget)
                if found is not None and found[0] <= upper:
                    tried[subset] = found[0]
        least = min(tried.values())
        ties = sorted(s for s, c in tried.items() if abs(c - least) < 1e-6)
        # from a loose bound, and from the least cost itself (where a bound that prunes
        # too much would lose the optimum)
        for start in (upper, least):
            got, subsets = carver_check.optimum_with_distinct(X, data.y, data.unit, start)
            assert got == pytest.approx(least, abs=1e-6), (task, seed, start)
            assert sorted(subsets) == ties, (task, seed, start)


def test_the_check_runs_and_prices_what_it_prints(tmp_path):
    out = tmp_path / "check.md"
    done = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "carver_check.py"), "--condition",
         "mistakes-1", "--runs", "task1:0,task2:1", "--demos", "5", "--out", str(out)],
        capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "[2/2] task2 seed 1: the least +D is " in done.stderr
    text = out.read_text()
    rows = [line.split(" | ") for line in text.splitlines() if re.match(r"\| task\d \|", line)]
    assert [r[0].strip("| ") for r in rows] == ["task1", "task2"]
    feature, suspect = carver_check.PRICES.feature, carver_check.PRICES.suspect
    for r in rows:
        for k, m, d, cost, plus in (r[3:8], r[8:13]):
            k, m, d = int(k), int(m), int(d)
            assert float(cost) == pytest.approx(k * feature + m * suspect, abs=0.06)
            assert float(plus.strip(" |")) == pytest.approx(float(cost) + d, abs=0.11)
    assert re.search(r"Of the 2 runs where today's optimum was searched, it is the true set "
                     r"in \d\.", text)
    # without today's search: the same true set and least cost, today's columns empty
    quick = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "carver_check.py"), "--condition",
         "mistakes-1", "--runs", "task1:0,task2:1", "--demos", "5", "--no-today"],
        capture_output=True, text=True, timeout=600)
    assert quick.returncode == 0, quick.stderr
    assert "Today's optimum was not searched (`--no-today`)." in quick.stdout
    quick_rows = [line.split(" | ") for line in quick.stdout.splitlines()
                  if re.match(r"\| task\d \|", line)]
    assert [r[3] for r in quick_rows] == ["not searched"] * 2
    assert [r[-7:] for r in quick_rows] == [r[-7:] for r in rows]


def test_failures_are_the_robust_runs_of_the_condition_that_ended_without_the_true_set(
        tmp_path):
    import json

    runs = [{"condition": c, "learner": learner, "task": "task1", "seed": seed,
             "reported": reported}
            for c, learner, seed, reported in (("rate-0.05", "robust", 1, "0111"),
                                               ("rate-0.05", "robust", 2, "1110"),
                                               ("rate-0.05", "exact", 3, "0000"),
                                               ("clean", "robust", 4, "0000"),
                                               ("rate-0.05", "robust", 5, "1010"))]
    path = tmp_path / "mistakes.json"
    path.write_text(json.dumps({"runs": runs}))
    assert carver_check.failures(path, "rate-0.05") == [("task1", 2), ("task1", 5)]


def test_it_refuses_a_run_of_one_demonstration():
    done = subprocess.run([sys.executable, str(REPO / "benchmarks" / "carver_check.py"),
                           "--runs", "task1:0", "--demos", "1"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "--demos must be 2 or more" in done.stderr
