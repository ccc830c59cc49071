"""
A learner killed with SIGKILL comes back with the same model and loses nothing.

A module of its own: the test publisher's latched history must hold only these
demonstrations, since a restarted learner is re-sent all of it.
"""
from __future__ import annotations


from conftest import demonstration_msg, fresh_learner_taught, node_command, task_records


def test_sigkill_and_restart_republishes_same_model_and_loses_nothing(
        spawn, graph_client, tmp_path):
    from pbd_learner.refinement import IncrementalLearner

    records = task_records(4, seed=11)
    ids = [f"restart-{k}" for k in range(4)]
    db = tmp_path / "demos.sqlite3"
    first, before = fresh_learner_taught(spawn, graph_client, db, list(zip(ids, records))[:3])
    assert before.demonstrations == 3

    first.kill()
    # Sent while the learner is down: the latched history delivers it after the restart.
    graph_client.demo_pub.publish(demonstration_msg(ids[3], records[3]))

    second = spawn(node_command("pbd_learner", "learner", database=db, fresh_start=False))
    after = graph_client.wait_model(lambda m: m.last_demonstration_id == ids[3])
    # Before anything is re-sent, the new process restores and republishes the old model.
    restored = graph_client.wait_status(lambda s: s.message.startswith("restored"))
    assert restored.message == f"restored 3 demonstrations: subset {list(before.subset)}"
    assert restored.subject == ids[2]
    assert "3 stored demonstrations" in second.output()
    # The re-sent ids 0..2 were counted once; id 3, sent while it was down, was learnt.
    assert after.demonstrations == 4
    assert all(m.demonstrations <= 4 for m in graph_client.models)
    # An independent in-process replay of the same four demonstrations agrees.
    reference = IncrementalLearner.replay(records, "paper").last
    assert list(after.subset) == list(reference.subset)
    assert after.train_accuracy == reference.train_accuracy
