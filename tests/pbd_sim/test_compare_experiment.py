"""The comparison experiment (``./pbd compare``): its runs, control and summary."""
import json
from pathlib import Path
import subprocess

import numpy as np

from pbd_sim import matching_task as mt
from pbd_sim.experiments import beyond


def test_shuffled_columns_change_the_tie_break_not_the_ambiguity():
    """
    The set of minimum consistent subsets does not depend on column order.

    So the control sees exactly the same uniqueness; only which subset is reported may
    differ.
    """
    differ = 0
    for seed in range(6):
        plain = beyond.run_passive("exact", "task1", seed, 4)
        shuffled = beyond.run_passive("exact-shuffled", "task1", seed, 4)
        assert plain.unique == shuffled.unique
        # once unique the reported subset is the same whatever the order
        for u, a, b in zip(plain.unique, plain.reported, shuffled.reported):
            if u:
                assert a == b
        differ += plain.reported != shuffled.reported
    assert differ > 0        # ... and before that the order does change the reported subset


def test_runs_are_deterministic_and_the_summary_counts_them():
    runs = [beyond.run_passive(name, task, seed, 5)
            for name in ("exact", "exact-shuffled") for task in ("task1", "task3")
            for seed in range(3)]
    again = [beyond.run_passive(r.learner, r.task, r.seed, 5) for r in runs]
    assert [(r.exact, r.reported) for r in runs] == [(r.exact, r.reported) for r in again]
    summary = beyond.summarize(runs)
    for name in ("exact", "exact-shuffled"):
        rs = [r for r in runs if r.learner == name]
        s = summary[name]
        assert s["runs"] == 6
        assert s["rate_after"][2] == np.mean([r.exact[1] for r in rs])
        assert s["reported_rate_after"][2] == np.mean([r.reported[1] for r in rs])
        settled = [r.demos_to_reported for r in rs if r.demos_to_reported is not None]
        assert s["reported"]["median"] == np.median(settled)
        assert s["reported"]["not_reached"] == 6 - len(settled)
    table = beyond.markdown_table(summary, 3, ("task1", "task3"))
    assert "The reported subset alone" in table and "| exact-shuffled |" in table


def test_settled_is_the_first_demonstration_that_stays_right():
    assert beyond._settled([False, True, True]) == 2
    assert beyond._settled([True, False, True]) == 3
    assert beyond._settled([True, True, False]) is None
    assert beyond._settled([True, True]) == 1


def test_compare_command_writes_every_output(tmp_path):
    # through the built tool, as a user runs it (the bootstrap is a no-op when current)
    pbd = Path(__file__).resolve().parents[2] / "pbd"
    out = tmp_path / "beyond"
    done = subprocess.run([str(pbd), "compare", "--seeds", "2", "--demos", "3",
                           "--active-demos", "2", "--learner", "exact,exact-shuffled",
                           "--jobs", "1", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "beyond.json").read_text())
    assert len(data["runs"]) == 2 * 2 * len(mt.TASKS)
    assert set(data["summary"]) == {"exact", "exact-shuffled"}
    assert (out / "beyond.png").stat().st_size > 0
    assert "| exact-shuffled |" in (out / "beyond.md").read_text()
    bad = subprocess.run([str(pbd), "compare", "--learner", "nonsense",
                          "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "unknown learner nonsense" in bad.stderr
