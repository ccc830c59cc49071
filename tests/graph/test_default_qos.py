"""
Default-QoS publishers on the latched topics: what ``ros2 topic pub`` sends is taken.

``/pbd/demonstrations`` and ``/pbd/judgments`` are latched (transient_local), which a
volatile publisher cannot serve; the learner and the executor also listen with a
volatile subscription. The publishers here are plain rclpy ones with the default QoS
(``create_publisher(T, name, 10)``: reliable, volatile), no project code: the real
(``exact``) learner learns their demonstration (once, though it is sent twice), and the real
executor takes their verdict on its execution, whose correction the learner then learns.

A module of its own: the graph_client's latched demonstration history is not used.
"""
from __future__ import annotations

from conftest import demonstration_msg, judging_graph, task_records


def _published_when_heard(ros_node, publisher, msg, what: str) -> None:
    """
    Publish ``msg`` once a subscriber has matched.

    A volatile sample sent before that reaches nobody.
    """
    assert ros_node.spin_until(lambda: publisher.get_subscription_count() > 0, 60), \
        f"nobody subscribes the {what} of a default-QoS publisher"
    publisher.publish(msg)


def test_default_qos_demonstration_and_judgment_are_taken(spawn, graph_client, tmp_path):
    from pbd_msgs.msg import Correction, Demonstration, Judgment

    node = graph_client.node
    demo_pub = node.create_publisher(Demonstration, "/pbd/demonstrations", 10)
    judgment_pub = node.create_publisher(Judgment, "/pbd/judgments", 10)
    learner = judging_graph(spawn, tmp_path / "demos.sqlite3")

    demo = demonstration_msg("volatile-demo-1", task_records(1, seed=5)[0])
    _published_when_heard(node, demo_pub, demo, "demonstrations")
    demo_pub.publish(demo)   # a repeat: learnt once
    model = graph_client.wait_model(lambda m: m.last_demonstration_id == "volatile-demo-1")
    assert model.demonstrations == 1 and model.tree
    assert "incompatible QoS" not in learner.output()   # heard, so nothing to warn of

    assert graph_client.spin_until(
        lambda: any(r.model_revision == model.revision for r in graph_client.executions), 180)
    report = [r for r in graph_client.executions if r.model_revision == model.revision][-1]
    robot = {p.block_id: p.place_id for p in report.placements if p.moved}
    block = sorted(robot)[0]
    other = sorted(set(robot.values()) - {robot[block]})[0]
    verdict = Judgment(execution_id=report.execution_id, correct=False,
                       comment="from a default-QoS publisher",
                       corrections=[Correction(block_id=block, place_id=other)])
    _published_when_heard(node, judgment_pub, verdict, "judgments")
    learnt = graph_client.wait_model(
        lambda m: m.last_demonstration_id == f"correction-{report.execution_id}")
    assert learnt.demonstrations == 2
    executor_said = graph_client.wait_status(
        lambda s: s.node == "/pbd/executor" and s.subject == report.execution_id)
    assert "judged wrong" in executor_said.message
    assert "from a default-QoS" in executor_said.message

    # Once per execution, as through the judge service: a second verdict is refused, said why.
    judgment_pub.publish(Judgment(execution_id=report.execution_id, correct=True))
    refused = graph_client.wait_status(lambda s: s.node == "/pbd/executor"
                                       and s.message.startswith("judgment refused"))
    assert "already judged" in refused.message and refused.subject == report.execution_id
    # its own verdict, republished on judgments, came back to it and was not refused
    assert [s.message for s in graph_client.statuses
            if s.message.startswith("judgment refused")] == [refused.message]
