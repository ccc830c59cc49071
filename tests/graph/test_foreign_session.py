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
