"""
Correcting a wrong execution with ``pbd judge --wrong --correct B=P``, in the real graph.

World, executor (no arm: faster, same decisions) and an ``exact`` learner as processes;
the test sends one demonstration of task1, the robot executes, and a person judges with
the command line. A correction that names a block or a place not in that execution, or
that "corrects" a block to where the robot put it, is refused with the reason and
changes nothing (the execution can still be judged); an accepted one reaches the learner
as the partial demonstration ``correction-exec-1`` (the right place positive, the
robot's choice negative), listed by ``pbd demos``.

A module of its own: its test publisher's latched demonstration history must hold only
this demonstration.
"""
from __future__ import annotations

import re

import yaml

from conftest import demonstration_msg, judging_graph, run_pbd, task_records


def _said(out, where: str) -> str:
    """
    Return what the command told the person.

    That is the service's message (the YAML response on stdout), or the usage error on
    stderr.
    """
    return yaml.safe_load(out.stdout)["message"] if where == "stdout" else out.stderr


def test_a_correction_is_checked_then_learnt_as_a_partial_demonstration(
        spawn, graph_client, tmp_path):
    from pbd_msgs.msg import Judgment
    from pbd_tools import graph
    from pbd_tools.qos import profile

    judgments: list = []
    graph_client.node.create_subscription(Judgment, graph.JUDGMENTS.path, judgments.append,
                                          profile(graph.JUDGMENTS, 50))
    judging_graph(spawn, tmp_path / "demos.sqlite3")
    record = task_records(1, seed=5)[0]
    graph_client.demo_pub.publish(demonstration_msg("c-demo-1", record))
    model = graph_client.wait_model(lambda m: m.last_demonstration_id == "c-demo-1")
    assert graph_client.spin_until(
        lambda: any(r.model_revision == model.revision for r in graph_client.executions), 180)
    report = [r for r in graph_client.executions if r.model_revision == model.revision][-1]
    execution = report.execution_id   # exec-<the executor's token>-1
    assert re.fullmatch(r"exec-[0-9a-z]{6}-1", execution), execution
    robot = {p.block_id: p.place_id for p in report.placements}
    block = sorted(robot)[0]
    other = sorted({p.place_id for p in report.placements} - {robot[block]})[0]

    n_models = len(graph_client.models)
    for args, code, text, where in (
            (("--wrong", "--correct", "b9=p1"), 1, "has no blocks ['b9']", "stdout"),
            (("--wrong", "--correct", f"{block}=p9"), 1, "has no place 'p9'", "stdout"),
            (("--wrong", "--correct", f"{block}={robot[block]}"), 1,
             f"{block} is on {robot[block]} already: that corrects nothing", "stdout"),
            (("--wrong", "--correct", f"{block}={other}", "--correct", f"{block}={other}"), 1,
             "a block is corrected twice", "stdout"),
            (("--correct", f"{block}={other}"), 2, "give it with --wrong", "stderr"),
            (("--wrong", "--correct", "b0"), 2, "expected BLOCK=PLACE", "stderr"),
            (("--correct", "--wrong"), 2, "contradict each other", "stderr")):
        out = run_pbd("judge", execution, *args)
        assert out.returncode == code and text in _said(out, where), (args, out)
    graph_client.spin_until(lambda: False, 1.0)    # let a wrongly sent message arrive
    assert not judgments and len(graph_client.models) == n_models   # nothing changed

    done = run_pbd("judge", execution, "--wrong", "--correct", f"{block}={other}")
    assert done.returncode == 0, done
    assert f"1 correction sent as correction-{execution}" in _said(done, "stdout"), done.stdout
    learnt = graph_client.wait_model(
        lambda m: m.last_demonstration_id == f"correction-{execution}")
    assert learnt.demonstrations == 2
    assert graph_client.spin_until(lambda: judgments, 30)
    assert [(c.block_id, c.place_id) for c in judgments[-1].corrections] == [(block, other)]
    listed = run_pbd("demos")
    line = [row for row in listed.stdout.splitlines() if row.startswith(f"correction-{execution}")]
    assert line and "correction" in line[0].split()[1], listed.stdout
    shown = run_pbd("demos", "show", f"correction-{execution}")
    # one placement: the right place the instructor named (the robot's is a negative)
    assert f"  {block:4s} on {other}" in shown.stdout, shown.stdout
    twice = run_pbd("judge", execution, "--correct")
    assert twice.returncode == 1 and f"{execution} was already judged" in _said(twice, "stdout")
