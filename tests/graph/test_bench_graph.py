"""
The graph latency benchmark runs end to end on the real graph and writes its tables.

Not a timing test: it checks that a short run (2 demonstrations, no arm) of
benchmarks/bench_graph.py, with the real nodes in separate processes, ends cleanly and
writes every step's times, the bare round trips and ratios that are those times' quotient,
whatever the numbers are.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
import re

REPO = Path(__file__).resolve().parents[2]
BENCH = REPO / "benchmarks" / "bench_graph.py"
NUMBER = r"([0-9]+(?:\.[0-9]+)?)"


def table_rows(text: str, heading: str) -> list[list[str]]:
    """Return the cells of the Markdown table under ``## heading`` (header rows left out)."""
    section = text.split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("|")]
    return [[c.strip() for c in line.strip("|").split("|")] for line in rows[2:]]


def test_two_demonstrations_give_every_step_a_time_a_baseline_and_a_ratio(spawn, tmp_path):
    out, logs = tmp_path / "graph.md", tmp_path / "logs"
    sessions = Path(os.environ["ROS_HOME"]) / "pbd" / "sessions"
    before = set(sessions.iterdir()) if sessions.is_dir() else set()
    child = spawn.python(str(BENCH), "--demonstrations", "2", "--arm", "without",
                         "--round-trips", "2", "--settle", "0", "--timeout", "60",
                         "--markdown", str(out), "--logs", str(logs))
    assert child.wait(timeout=170) == 0, child.output()
    text = out.read_text()
    # the graph's session is kept with the logs, and none is added to the user's ROS_HOME
    assert [p.name for p in (logs / "ros_home" / "pbd" / "sessions").iterdir()], child.output()
    assert (set(sessions.iterdir()) if sessions.is_dir() else set()) == before

    steps = table_rows(text, "Steps")
    assert [(r[0], r[1].split(" → ")[0]) for r in steps] == [
        ("no arm", "Finish call"), ("no arm", "Demonstration received"),
        ("no arm", "TaskModel received"), ("no arm", "Finish call")], steps
    for executor, step, median, p90, kind, rt, ratio in steps:
        median, p90, rt = float(median), float(p90), float(rt)
        assert 0 <= median <= p90 and rt > 0, (step, median, p90, rt)
        # the ratio is the step's median over the bare round trip (both printed rounded)
        assert math.isclose(float(ratio.removeprefix("x")), median / rt, rel_tol=0.02,
                            abs_tol=0.1), step

    # the execution's baseline is its own exchanges made bare, not one message
    assert [r[4] for r in steps] == ["demonstration", "model", "execution",
                                     "demonstration + model"], steps
    baseline = {r[0]: r for r in table_rows(text, "Bare DDS baseline (same run)")}
    for kind in ("demonstration", "model", "report"):
        size, rt_median, rt_p90 = (float(v) for v in baseline[kind][1:4])
        assert size > 0 and 0 < rt_median <= rt_p90, baseline[kind]
    (exchanges,) = [r for k, r in baseline.items() if k.startswith("execution without the arm")]
    report_rt, execution_rt = float(baseline["report"][2]), float(exchanges[2])
    assert execution_rt == float(steps[2][5]) and execution_rt > report_rt / 2, exchanges

    # each floor is the step's bare exchanges plus our in-process work for it, so above them
    floors = table_rows(text, "The steps against bare DDS plus our own work in-process")
    assert [(r[0], r[1]) for r in floors] == [("no arm", "learn"), ("no arm", "execute")]
    for (_, step, median, floor, above, ratio), bare in zip(
            floors, (float(baseline["model"][2]), execution_rt)):
        median, floor, above = float(median), float(floor), float(above)
        assert floor > bare and median == float(steps[1 if step == "learn" else 2][2]), step
        assert math.isclose(above, median - floor, abs_tol=0.11), step
        assert math.isclose(float(ratio.removeprefix("x")), median / floor, rel_tol=0.02,
                            abs_tol=0.1), step

    targets = text.split("## Targets\n", 1)[1].split("\n## ", 1)[0]
    for target in (rf"Finish → model median {NUMBER} ms, target under 50 ms",
                   rf"model → report median {NUMBER} ms, target under 100 ms",
                   rf"largest step / bare round trip x{NUMBER}, target at most x3"):
        assert re.search(target + ": (met|missed)", targets), (target, targets)
    per_demo = [line for line in text.splitlines() if re.match(r"\| no arm \| [12] \|", line)]
    assert len(per_demo) == 2, text
