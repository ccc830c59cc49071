"""
The executor SIGKILLed and restarted with its session: ids never repeat, nothing twice.

The test publishes the task models itself (latched, as the learner does), so the only
nodes are the world and the executor, each its own process. The first executor is killed
while it waits for a world that is not there yet: its execution is interrupted and never
judged; the next one executes the model again under a new id and takes one verdict for
it, the same verdict twice; a third one executes nothing it executed before.
"""
from __future__ import annotations

import json
import os
import re
import subprocess

import pytest

from conftest import node_command, task_records, wait_until

SESSION = "executor-restart"


def _model(revision: int, demonstrations: int, demo_id: str):
    from pbd_learner.nodes.conversions import update_to_msg
    from pbd_learner.refinement import IncrementalLearner

    update = IncrementalLearner.replay(task_records(demonstrations, seed=5), "paper").last
    return update_to_msg(update, strategy="paper", revision=revision,
                         last_demonstration_id=demo_id)


@pytest.fixture
def models(ros_node):
    # The test's latched TaskModel publisher, destroyed after it. One left alive by the
    # test before handed its model to the next test's executors, which executed it: an
    # execution more than that test counted, sometimes before a verdict it checked.
    from pbd_msgs.msg import TaskModel
    from pbd_tools import graph
    from pbd_tools.qos import profile

    publisher = ros_node.create_publisher(TaskModel, graph.MODEL.path, profile(graph.MODEL))
    yield publisher
    ros_node.destroy_publisher(publisher)


def _judge(graph_client, execution_id: str, correct: bool):
    """
    Judge an execution; resent while unanswered.

    After a restart, the first call may go to the dead executor DDS still lists; a
    verdict given again changes nothing.
    """
    from pbd_msgs.srv import Judge
    from pbd_tools import graph
    return graph_client.call(Judge, graph.JUDGE.path,
                             Judge.Request(execution_id=execution_id, correct=correct),
                             timeout=120, resend_every=10)


def test_restarted_executor_never_reuses_an_id_nor_executes_a_model_twice(
        spawn, graph_client, models, tmp_path):
    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    state = tmp_path / "pbd" / "sessions" / SESSION / "executor.json"
    executor_cmd = node_command("pbd_sim", "executor", seed=700, use_arm=False,
                                session=SESSION)
    models.publish(_model(1, 2, "x-demo-2"))

    # 1. No world yet: the execution waits (retrying the reset) and is killed meanwhile.
    first = spawn(executor_cmd, env=env)
    running = wait_until(lambda: state.exists()
                         and json.loads(state.read_text())["running"], 60, "an execution")
    interrupted = running["execution_id"]
    assert re.fullmatch(r"exec-[0-9a-z]{6}-1", interrupted), interrupted
    first.kill()

    # 2. With the world: the interrupted execution is reported, the model executed again.
    world = spawn(node_command("pbd_sim", "world", image_width=0), env=env)
    world.wait_for_output("tabletop ready")
    second = spawn(executor_cmd, env=env)
    warned = graph_client.wait_status(lambda s: s.subject == interrupted, 60)
    assert "interrupted by a restart" in warned.message
    assert graph_client.spin_until(
        lambda: any(r.model_revision == 1 for r in graph_client.executions), 120)
    report = [r for r in graph_client.executions if r.model_revision == 1][-1]
    executed = report.execution_id
    assert executed != interrupted and executed.split("-")[1] != interrupted.split("-")[1]
    assert interrupted not in [r.execution_id for r in graph_client.executions]

    refused = _judge(graph_client, interrupted, True)
    assert not refused.accepted and "interrupted" in refused.message, refused.message
    assert _judge(graph_client, executed, True).accepted
    again = _judge(graph_client, executed, True)     # a retry: accepted, nothing changes
    assert again.accepted and "same verdict" in again.message, again.message
    other = _judge(graph_client, executed, False)
    assert not other.accepted and "already judged" in other.message, other.message

    # 3. Killed and restarted again: model 1 (still latched) is not executed again, its
    # verdict is kept; a new model gets an id of the new process.
    second.kill()
    third = spawn(executor_cmd, env=env)
    third.wait_for_output("model 1 was executed before: not executed again", 60)
    kept = _judge(graph_client, executed, True)
    assert kept.accepted and "same verdict" in kept.message, kept.message
    assert not _judge(graph_client, executed, False).accepted
    models.publish(_model(2, 3, "x-demo-3"))
    assert graph_client.spin_until(
        lambda: any(r.model_revision == 2 for r in graph_client.executions), 120)
    newest = [r for r in graph_client.executions if r.model_revision == 2][-1].execution_id
    tokens = {i.split("-")[1] for i in (interrupted, executed, newest)}
    assert len(tokens) == 3, (interrupted, executed, newest)
    # model 1 was executed once, by the second process, however often it was delivered
    assert {r.execution_id for r in graph_client.executions if r.model_revision == 1} \
        == {executed}
    assert not re.search(r"exec-\S+ \(model 1,", third.output()), third.output()


def test_executor_keeps_only_its_newest_executions_and_models(
        spawn, graph_client, models, tmp_path, pbd_exe):
    """
    With ``executions_kept:=2`` and ``models_kept:=2``, the oldest are forgotten.

    Three executions later the first is forgotten in memory and in executor.json (its
    verdict is refused as unknown, saying why) and so is its model (a goal naming it is
    refused); the newest survive a restart.
    """
    session = "executor-bounds"
    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    state = tmp_path / "pbd" / "sessions" / session / "executor.json"
    executor_cmd = node_command("pbd_sim", "executor", seed=900, use_arm=False,
                                session=session, executions_kept=2, models_kept=2)
    world = spawn(node_command("pbd_sim", "world", image_width=0), env=env)
    world.wait_for_output("tabletop ready")
    executor = spawn(executor_cmd, env=env)
    graph_client.executions.clear()   # the module's first test saw reports too
    executed = []
    for revision in (11, 12, 13):    # one at a time: each model is executed once
        models.publish(_model(revision, revision - 9, f"b-demo-{revision}"))
        assert graph_client.spin_until(
            lambda: any(r.model_revision == revision for r in graph_client.executions), 120)
        executed.append([r.execution_id for r in graph_client.executions
                         if r.model_revision == revision][-1])
    first, second, third = executed

    forgotten = _judge(graph_client, first, True)
    assert not forgotten.accepted, forgotten.message
    assert f"unknown execution id {first!r}" in forgotten.message, forgotten.message
    assert "verdicts for its 2 newest executions" in forgotten.message, forgotten.message
    assert _judge(graph_client, second, True).accepted
    saved = json.loads(state.read_text())
    assert list(saved["executions"]) == [second, third]
    assert saved["executions"][second]["verdict"]["correct"] is True
    assert len(saved["finished"]) == 2

    old = subprocess.run([pbd_exe, "execute", "--revision", "11"], capture_output=True,
                         text=True, timeout=120, env=env)
    assert old.returncode == 1, old
    assert "no model with revision 11 (known: 12, 13; the executor keeps the 2 newest)" \
        in old.stderr, old.stderr

    executor.kill()
    restarted = spawn(executor_cmd, env=env)
    restarted.wait_for_output("restored 2 executions", 60)
    again = _judge(graph_client, second, True)
    assert again.accepted and "same verdict" in again.message, again.message
    assert _judge(graph_client, third, False).accepted
    assert not _judge(graph_client, first, True).accepted
