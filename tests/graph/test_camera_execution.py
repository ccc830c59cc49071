"""
An execution with ``source:=camera``, perception in the loop, each node its own process.

World, perception node, executor (``source:=camera``, ``auto_execute:=false``, with the
arm) and an ``exact`` learner run over DDS. The learner gets two demonstrations; one
``execute_model`` goal then plans from the perception node's detections, picks at the
seen poses, and its report says, for every block, where the camera sees it after the
execution next to the world's truth. The truth is checked against what the world
published independently on ``/pbd/placements``.
"""
from __future__ import annotations

import math

from conftest import demonstration_msg, node_command, task_records


def test_an_execution_from_the_camera_reports_believed_and_true_placements(
        spawn, graph_client, tmp_path):
    from rclpy.action import ActionClient

    from pbd_msgs.action import ExecuteModel
    from pbd_msgs.msg import Placement

    placements: list = []
    graph_client.node.create_subscription(Placement, "/pbd/placements", placements.append, 100)
    world = spawn(node_command("pbd_sim", "world", image_width=0))
    perception = spawn(node_command("pbd_sim", "perception"))
    executor = spawn(node_command("pbd_sim", "executor", auto_execute=False, source="camera"))
    learner = spawn(node_command("pbd_learner", "learner", fresh_start=True, strategy="exact",
                                 database=tmp_path / "demos.sqlite3"))
    world.wait_for_output("tabletop ready")
    perception.wait_for_output("perception ready")
    learner.wait_for_output("stored demonstrations")
    for i, record in enumerate(task_records(2, seed=5)):
        graph_client.demo_pub.publish(demonstration_msg(f"cam-demo-{i}", record))
    model = graph_client.wait_model(lambda m: m.last_demonstration_id == "cam-demo-1")
    executor.wait_for_output(f"model {model.revision} received", timeout=60)

    client = ActionClient(graph_client.node, ExecuteModel, "/pbd/execute_model")
    spin = graph_client.spin_until
    assert spin(client.server_is_ready, 60), "no execute_model server"
    sent = client.send_goal_async(ExecuteModel.Goal(revision=model.revision))
    assert spin(sent.done, 60) and sent.result().accepted
    result = sent.result().get_result_async()
    assert spin(result.done, 300), "the execution did not end"
    report = result.result().result.report

    assert report.source == "camera"
    assert len(report.placements) == 5
    moved = [p for p in report.placements if p.moved]
    assert moved, report.message

    def seen_events():
        return {(m.block_id, m.place_id) for m in list(placements)
                if m.scene_id == report.scene_id and m.success}

    # The result and the world's placements come on different topics: the last placement
    # can arrive after the result (seen in a fresh clone's run).
    truth = {(p.block_id, p.true_place_id) for p in report.placements if p.true_place_id}
    assert spin(lambda: truth <= seen_events(), 30), (truth, seen_events())
    events = seen_events()
    for p in report.placements:
        assert p.believed_seen, p
        # the world's truth, as it published each placement
        assert bool(p.true_place_id) == ((p.block_id, p.true_place_id) in events)
        if p.moved and not p.error:
            assert p.true_place_id == p.place_id
        # the camera's belief is near the truth (perception's error is a few mm)
        gap = math.dist((p.believed_position.x, p.believed_position.y),
                        (p.true_position.x, p.true_position.y))
        assert gap < 0.01, (p.block_id, gap)
        assert (p.disagreement == "") == (p.believed_place_id == p.true_place_id)
    assert report.disagreements == sum(bool(p.disagreement) for p in report.placements)
    assert report.disagreements == 0, [p.disagreement for p in report.placements]
    assert "failures" not in report.message, report.message
