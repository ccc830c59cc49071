"""
A scripted instructor never crashes on a scene it did not load: it says so and goes on.

Issue 27: in two mixed graphs the task2 instructor judged a task1 world's execution and
died of an uncaught ValueError ("block 'b0' has 0 matching places under rule 'task2'").
Here the same mismatch is made on purpose, in one graph of real processes: the world
samples the executor's scenes for task1, the instructor teaches task2. It must report
each execution it cannot judge (a WARN naming it), judge nothing it cannot, and teach on
to its ``max_demonstrations``: exit 1, "not learned", no traceback.
"""
from __future__ import annotations

from conftest import node_command


def test_an_execution_in_a_scene_of_another_rule_is_reported_not_judged(spawn, tmp_path):
    world = spawn(node_command("pbd_sim", "world", task="task1"))
    observer = spawn(node_command("pbd_sim", "observer"))
    learner = spawn(node_command("pbd_learner", "learner", database=tmp_path / "demos.sqlite3",
                                 fresh_start=True, strategy="exact"))
    executor = spawn(node_command("pbd_sim", "executor", use_arm=False))
    world.wait_for_output("tabletop ready")
    learner.wait_for_output("stored demonstrations")

    instructor = spawn(node_command("pbd_sim", "instructor", task="task2", seed=1,
                                    max_demonstrations=2))
    code = instructor.wait(300)
    out = instructor.output()
    assert "Traceback" not in out and "ValueError" not in out, out
    assert code == 1, out
    warned = [line for line in out.splitlines() if "cannot judge execution exec-" in line]
    assert warned and all("WARN" in line and "under task2" in line for line in warned), out
    assert "summary: task2 not learned within 2 demonstrations" in out, out
    # the executions it could not judge were not judged: the executor took no verdict
    assert "verdict" not in executor.output()
    for node in (world, observer, learner, executor):
        assert "Traceback" not in node.output(), node.output()
