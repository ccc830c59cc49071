"""
Model revisions never repeat: a learner SIGKILLed and restarted goes on counting.

A module of its own: the test publisher's latched history must hold only these
demonstrations, since a restarted learner is re-sent all of it.
"""
from __future__ import annotations


from conftest import demonstration_msg, fresh_learner_taught, node_command, task_records


def _content(model) -> tuple:
    return (model.last_demonstration_id, model.demonstrations, tuple(model.subset),
            model.open_question_id)


def test_revisions_continue_after_a_restart_and_a_republished_model_keeps_its_own(
        spawn, graph_client, tmp_path):
    records = task_records(4, seed=13)
    ids = [f"revision-{k}" for k in range(4)]
    db = tmp_path / "demos.sqlite3"
    first, before = fresh_learner_taught(spawn, graph_client, db, list(zip(ids, records))[:2])
    assert before.revision == 2

    first.kill()
    seen_before = len(graph_client.models)

    spawn(node_command("pbd_learner", "learner", database=db, fresh_start=False))
    restored = graph_client.wait_status(lambda s: s.message.startswith("restored"))
    assert restored.subject == ids[1]
    # The restarted learner republishes the same model under the same revision ...
    again = graph_client.wait_model(lambda m: len(graph_client.models) > seen_before
                                    and m.last_demonstration_id == ids[1])
    assert again.revision == before.revision and _content(again) == _content(before)
    # ... and a new model gets the next revision, never one used before.
    for demo_id, record in zip(ids[2:], records[2:]):
        graph_client.demo_pub.publish(demonstration_msg(demo_id, record))
    last = graph_client.wait_model(lambda m: m.last_demonstration_id == ids[3])
    assert last.demonstrations == 4
    by_revision: dict[int, set] = {}
    for model in graph_client.models:
        by_revision.setdefault(model.revision, set()).add(_content(model))
    assert all(len(contents) == 1 for contents in by_revision.values()), by_revision
    assert sorted(by_revision) == list(range(1, last.revision + 1)), sorted(by_revision)
    assert last.revision == 4
