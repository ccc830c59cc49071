"""
Two sessions in ONE namespace: every message naming the other session is refused, WARN.

Two graphs in one namespace hear each other (issue 27: each store held one of the
other's demonstrations, each executor ran the other's models). Demonstrations, models,
execution reports and verdicts name their teaching session (``session_id``); a node of
session A refuses one of session B with a WARN that names both, and keeps nothing of it.
Here a learner and an executor of session ``sess-a`` run as real processes, and the
test's node speaks for session ``sess-b`` in the same namespace (/pbd).
"""
from __future__ import annotations

import os
import sqlite3
import time

from conftest import demonstration_msg, node_command, task_records


def test_messages_of_another_session_are_refused_and_nothing_crosses(
        spawn, tmp_path, graph_client, ros_node):
    from pbd_msgs.msg import Judgment, NodeStatus, TaskModel
    from pbd_tools import graph
    from pbd_tools.qos import profile

    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    learner = spawn(node_command("pbd_learner", "learner", session="sess-a", strategy="exact",
                                 task="task1"), env=env)
    executor = spawn(node_command("pbd_sim", "executor", session="sess-a", use_arm=False,
                                  auto_execute=False), env=env)
    learner.wait_for_output("stored demonstrations")
    records = task_records(2)

    def refused(subject: str, session: str = "sess-b") -> NodeStatus:
        status = graph_client.wait_status(lambda s: s.subject == subject
                                          and f"of session '{session}'" in s.message)
        assert status.level == NodeStatus.WARN, status
        assert "not of this one (sess-a)" in status.message, status.message
        return status

    theirs = demonstration_msg("demo-b-1", records[0])
    theirs.session_id = "sess-b"
    graph_client.demo_pub.publish(theirs)
    refused("demo-b-1")
    ours = demonstration_msg("demo-a-1", records[1])
    ours.session_id = "sess-a"
    graph_client.demo_pub.publish(ours)
    model = graph_client.wait_model(lambda m: m.last_demonstration_id == "demo-a-1")
    assert model.demonstrations == 1 and model.session_id == "sess-a"

    # the executor: another session's model is never taken, nor its verdict
    models = ros_node.create_publisher(TaskModel, graph.MODEL.path, profile(graph.MODEL))
    models.publish(TaskModel(revision=99, session_id="sess-b", strategy="exact"))
    refused("model 99")
    verdicts = ros_node.create_publisher(Judgment, graph.JUDGMENTS.path, profile(graph.JUDGMENTS))
    verdicts.publish(Judgment(execution_id="exec-b-1", correct=True, session_id="sess-b"))
    refused("judgment of exec-b-1")

    # session A's store holds its own demonstration only
    store = tmp_path / "pbd" / "sessions" / "sess-a" / "learner.sqlite3"
    db = sqlite3.connect(f"{store.as_uri()}?mode=ro", uri=True)
    try:
        stored = [row[0] for row in db.execute("SELECT demonstration_id FROM demonstrations")]
    finally:
        db.close()
    assert stored == ["demo-a-1"]
    assert "model 99 received" not in executor.output()   # never taken as a model
    for node in (learner, executor):
        assert node.popen.poll() is None and "Traceback" not in node.output()


def test_world_proposer_and_console_refuse_another_sessions_messages(
        spawn, tmp_path, graph_client, ros_node):
    """
    The world, the proposer and the console of session A refuse B's messages (WARN).

    The world: B's report naming the execution that owns A's world does not end that
    ownership (a reset by anyone else is still refused as busy), nor does B's
    demonstration end A's demonstration in progress. The proposer: B's demonstration and
    model are never scored on or proposed for. The console: B's model, report and verdict
    never show on its page. Each refusal is a WARN that names both sessions.
    """
    import json
    import re
    import urllib.request

    from pbd_msgs.msg import ExecutionReport, Judgment, NodeStatus, TaskModel
    from pbd_msgs.srv import PlaceBlock, ResetScene
    from pbd_tools import graph
    from pbd_tools.qos import profile

    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    world = spawn(node_command("pbd_sim", "world", session="sess-a", image_width=0,
                               image_height=0), env=env)
    proposer = spawn(node_command("pbd_sim", "proposer", session="sess-a"), env=env)
    console = spawn(node_command("pbd_sim", "console", session="sess-a", port=0,
                                 camera=False), env=env)
    url = re.search(r"teaching console: (http://127\.0\.0\.1:\d+/)",
                    console.wait_for_output("teaching console: http", timeout=60)).group(1)

    def refused(subject: str, node: str) -> NodeStatus:
        status = graph_client.wait_status(lambda s: s.subject == subject and s.node == f"/pbd/{node}"
                                          and "of session 'sess-b'" in s.message)
        assert status.level == NodeStatus.WARN, status
        assert "not of this one (sess-a)" in status.message, status.message
        return status

    # The world: the executor of A owns it; a report of B about that execution is refused.
    answer = graph_client.call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(
        seed=3, requester="executor", request_id="exec-a-1"))
    assert answer.success, answer.message
    scene_id = answer.scene.scene_id
    reports = ros_node.create_publisher(ExecutionReport, graph.EXECUTIONS.path,
                                        profile(graph.EXECUTIONS))
    reports.publish(ExecutionReport(execution_id="exec-a-1", scene_id=scene_id,
                                    session_id="sess-b"))
    refused("execution report exec-a-1", "world")
    refused("execution report exec-a-1", "console")
    busy = graph_client.call(ResetScene, "/pbd/world/reset_scene",
                             ResetScene.Request(seed=4, requester="console"))
    assert not busy.success and busy.busy, busy.message        # A's execution still owns it
    reports.publish(ExecutionReport(execution_id="exec-a-1", scene_id=scene_id,
                                    session_id="sess-a"))      # A's own report ends it
    end = time.monotonic() + 30     # the world hears the report on a topic: it may lag
    while not graph_client.call(ResetScene, "/pbd/world/reset_scene",
                                ResetScene.Request(seed=5, requester="instructor")).success:
        assert time.monotonic() < end, "A's own report did not end A's execution's ownership"

    # A demonstration in progress in A's world is not ended by B's demonstration of it.
    scene = graph_client.call(ResetScene, "/pbd/world/reset_scene",
                              ResetScene.Request(seed=6, requester="instructor")).scene
    block, place = scene.blocks[0].id, scene.places[0].id
    placed = graph_client.call(PlaceBlock, "/pbd/world/place_block", PlaceBlock.Request(
        block_id=block, place_id=place, placed_by="instructor", requester="instructor"))
    assert placed.success, placed.message
    theirs = demonstration_msg("demo-b-1", task_records(1)[0])
    theirs.scene_id, theirs.session_id = scene.scene_id, "sess-b"
    graph_client.demo_pub.publish(theirs)
    refused("demonstration demo-b-1", "world")
    refused("demonstration 'demo-b-1'", "proposer")     # its name, as the learner says it
    busy = graph_client.call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(
        seed=7, requester="executor", request_id="exec-a-2"))
    assert not busy.success and "in progress" in busy.message, busy.message

    # The proposer and the console: B's model is never taken.
    models = ros_node.create_publisher(TaskModel, graph.MODEL.path, profile(graph.MODEL))
    models.publish(TaskModel(revision=77, session_id="sess-b", strategy="exact",
                             last_demonstration_id="demo-b-1", demonstrations=1))
    refused("model 77", "proposer")
    refused("model 77", "console")
    verdicts = ros_node.create_publisher(Judgment, graph.JUDGMENTS.path, profile(graph.JUDGMENTS))
    verdicts.publish(Judgment(execution_id="exec-b-1", correct=True, session_id="sess-b"))
    refused("judgment of exec-b-1", "console")
    with urllib.request.urlopen(url + "api/state", timeout=10) as reply:
        page = json.loads(reply.read())
    assert page["model"] is None, page["model"]                      # B's never shows
    assert [e["execution_id"] for e in page["executions"]] == ["exec-a-1"]   # A's own does
    for node in (world, proposer, console):
        assert node.popen.poll() is None and "Traceback" not in node.output()
