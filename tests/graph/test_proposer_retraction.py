"""
The proposer scores on what the learner learns from: a retraction leaves its data too.

A learner and a proposer, each its own process; the test sends demonstrations of task1
and retracts one through the learner's service. Each proposal's status says how many
demonstrations it was scored on: without the first after it is retracted, with it again
after it is restored. (Before, the proposer kept every demonstration it had heard of,
so a mistake taken back still steered the proposals.)

A module of its own: its test publisher's latched demonstrations must be these only.
"""
from __future__ import annotations

from conftest import demonstration_msg, node_command, task_records


def test_a_retracted_demonstration_no_longer_counts_for_the_proposals(
        spawn, graph_client, tmp_path):
    from pbd_msgs.srv import RetractDemonstration
    from pbd_tools import graph

    records = task_records(4, seed=11)
    ids = [r["demonstration_id"] for r in records]
    learner = spawn(node_command("pbd_learner", "learner", database=tmp_path / "demos.sqlite3",
                                 fresh_start=True, strategy="exact"))
    proposer = spawn(node_command("pbd_sim", "proposer"))
    learner.wait_for_output("stored demonstrations")

    def proposal_for(index: int) -> str:
        """Send demonstration ``index``; return the status of the proposal after it."""
        graph_client.demo_pub.publish(demonstration_msg(ids[index], records[index]))
        status = graph_client.wait_status(
            lambda s: s.node.endswith("proposer") and s.subject == ids[index]
            and s.message.startswith("proposal after"), 120)
        return status.message

    def retract(demo_id: str, restore: bool = False):
        before = len(graph_client.models)
        answer = graph_client.call(RetractDemonstration, graph.RETRACT_DEMONSTRATION.path,
                                   RetractDemonstration.Request(demonstration_id=demo_id,
                                                                restore=restore))
        assert answer.accepted, answer.message
        graph_client.spin_until(lambda: len(graph_client.models) > before, 60)  # relearnt

    assert "(scored on 1 demonstration)" in proposal_for(0)
    assert "(scored on 2 demonstrations)" in proposal_for(1)
    retract(ids[0])
    assert "(scored on 2 demonstrations)" in proposal_for(2)     # ids[1] and ids[2]
    retract(ids[0], restore=True)
    assert "(scored on 4 demonstrations)" in proposal_for(3)
    assert proposer.popen.poll() is None and "Traceback" not in proposer.output()
