"""
A model that reaches the proposer before its demonstration is proposed for once it comes.

The two topics are not ordered: the learner publishes the model after storing the
demonstration, but the proposer may hear the model first. The test publishes a model (as
the learner would, latched) naming a demonstration the proposer has not heard yet, then
the demonstrations; the proposal follows.
"""
from __future__ import annotations

from conftest import demonstration_msg, node_command, task_records


def test_a_model_heard_before_its_demonstration_is_proposed_for(spawn, graph_client, ros_node):
    from pbd_learner.nodes.conversions import update_to_msg
    from pbd_learner.refinement import IncrementalLearner
    from pbd_msgs.msg import TaskModel
    from pbd_tools import graph
    from pbd_tools.qos import profile

    records = task_records(2, seed=12)
    last = records[-1]["demonstration_id"]
    model = update_to_msg(IncrementalLearner.replay(records, "exact").last, strategy="exact",
                          revision=1, last_demonstration_id=last)
    proposer = spawn(node_command("pbd_sim", "proposer"))
    models = ros_node.create_publisher(TaskModel, graph.MODEL.path, profile(graph.MODEL))
    models.publish(model)       # latched: the proposer hears it as soon as it matches
    assert not graph_client.spin_until(
        lambda: any(s.node.endswith("proposer") and s.message.startswith("proposal after")
                    for s in graph_client.statuses), 5)    # nothing to score on yet
    for r in records:
        graph_client.demo_pub.publish(demonstration_msg(r["demonstration_id"], r))
    status = graph_client.wait_status(
        lambda s: s.node.endswith("proposer") and s.subject == last
        and s.message.startswith("proposal after"), 60)
    assert "(scored on 2 demonstrations)" in status.message, status.message
    assert proposer.popen.poll() is None and "Traceback" not in proposer.output()
