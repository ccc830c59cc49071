"""
Taking demonstrations back and answering about suspects, in the real graph.

A ``robust`` learner process is sent five demonstrations of task1, one block of one of
them put on a wrong place on purpose. It suspects that placement and asks about it; a
person works with ``pbd demos`` and ``pbd answer``: bad requests are refused with the
reason and change nothing, a retraction is stored before the model is relearnt (a
SIGKILL right after it loses nothing), restoring brings the model of before back.

A module of its own: its test publisher's latched demonstration history must hold only
these demonstrations.
"""
from __future__ import annotations


from conftest import demonstration_msg, node_command, run_pbd, task_records

SEED = 3   # the mistake: b4 of the third demonstration (checked below, not assumed)


def _reference(records, retract=(), answers=()):
    """Replay the same requests independently: the same session in this process."""
    from pbd_learner.demonstration_store import DemonstrationStore
    from pbd_learner.learning_session import LearningSession

    session = LearningSession(DemonstrationStore(":memory:"), "robust")
    for r in records:
        session.add_demonstration(r["demonstration_id"], r["features"], r["instances"],
                                  r["labels"], blocks=r["blocks"], places=r["places"],
                                  instructor="test", scene_id=r["scene_id"])
    for args in retract:
        session.retract(*args)
    for qid, answer in answers:
        session.answer(qid, answer)
    return session


def _suspects(model):
    return [(s.demonstration_id, s.block_id) for s in model.suspects]


def test_retract_restore_and_answer_with_the_command_line(spawn, graph_client, tmp_path):
    records, errors = task_records(5, seed=SEED, mistakes=1, within=3)
    (scene_id, block), = errors.wrong
    mistaken = f"demo-{scene_id}"
    db = tmp_path / "demos.sqlite3"
    learner = spawn(node_command("pbd_learner", "learner", database=db, fresh_start=True,
                                 strategy="robust"))
    learner.wait_for_output("stored demonstrations")
    for r in records:
        graph_client.demo_pub.publish(demonstration_msg(r["demonstration_id"], r))
    last = records[-1]["demonstration_id"]
    asking = graph_client.wait_model(lambda m: m.last_demonstration_id == last)
    reference = _reference(records)
    assert _suspects(asking) == [(mistaken, block)] == \
        [(s.demonstration_id, s.block_id) for s in reference.update.suspects]
    assert list(asking.subset) == list(reference.update.subset)
    assert asking.open_question_id == "question-001"

    # pbd demos: every demonstration, the suspect marked
    listed = run_pbd("demos")
    assert listed.returncode == 0, listed.stderr
    rows = {line.split()[0]: line for line in listed.stdout.splitlines()[:5]}
    assert set(rows) == {r["demonstration_id"] for r in records}
    assert f" {block}->" in rows[mistaken] and "*" in rows[mistaken]
    assert sum("*" in row for row in rows.values()) == 1
    shown = run_pbd("demos", "show", mistaken)
    suggested = asking.suspects[0].suggested_place_id
    assert shown.returncode == 0 and f"suspected: the rest of the evidence says {suggested}" \
        in shown.stdout, shown.stdout

    # bad requests: refused with the reason, nothing changes
    n_models = len(graph_client.models)
    for args, code, text in (
            (("demos", "retract", "demo-nope"), 1, "refused: unknown demonstration 'demo-nope'"),
            (("demos", "retract", mistaken, "--block", "b9"), 1, "has no block 'b9'"),
            (("demos", "restore", last), 1, f"{last} was never retracted: nothing to restore"),
            (("answer", "question-999", "--mistake"), 1, "no open question question-999"),
            (("answer", "question-001", "--yes"), 1, "does not answer question-001 (a placement")):
        out = run_pbd(*args)
        assert out.returncode == code and text in out.stdout, (args, out.stdout, out.stderr)
    missing = run_pbd("demos", "retract")
    assert missing.returncode == 2 and "needs a demonstration id" in missing.stderr
    assert len(graph_client.models) == n_models   # no new model: nothing changed

    # retract the mistaken placement, then SIGKILL the learner at once
    done = run_pbd("demos", "retract", mistaken, "--block", block)
    assert done.returncode == 0 and f"{block} of {mistaken} retracted" in done.stdout, done.stdout
    learner.kill()
    graph_client.models.clear()
    spawn(node_command("pbd_learner", "learner", database=db, fresh_start=False,
                       strategy="robust"))
    restarted = graph_client.wait_model(lambda m: m.last_demonstration_id == last)
    retracted = _reference(records, retract=[(mistaken, block)])
    assert _suspects(restarted) == [] and not restarted.open_question_id
    assert list(restarted.subset) == list(retracted.update.subset)
    assert restarted.demonstrations == 5           # a placement out, not a demonstration

    # the same retraction again: idempotent, and it says so
    again = run_pbd("demos", "retract", mistaken, "--block", block)
    assert again.returncode == 0 and "retracted already: nothing changed" in again.stdout
    listed = run_pbd("demos")
    assert f"{block}->" in listed.stdout and "~" in listed.stdout     # marked retracted

    # a whole demonstration out, then back: the model of before each step comes back
    whole = records[0]["demonstration_id"]
    n_models = len(graph_client.models)
    assert run_pbd("demos", "retract", whole).returncode == 0
    fewer = graph_client.wait_model(lambda m: m.demonstrations == 4)
    assert list(fewer.subset) == list(_reference(records, retract=[(mistaken, block), (whole,)])
                                      .update.subset)
    assert "RETRACTED" in run_pbd("demos").stdout
    assert run_pbd("demos", "restore", whole).returncode == 0
    assert run_pbd("demos", "restore", mistaken, "--block", block).returncode == 0
    back = graph_client.wait_model(lambda m: m.revision > fewer.revision and m.suspects)
    assert len(graph_client.models) > n_models
    assert _suspects(back) == [(mistaken, block)] and back.demonstrations == 5

    # the question comes back too, under its id (it was never answered), and a
    # "mistake" answer leaves the placement out
    qid = back.open_question_id
    assert qid == "question-001"
    answered = run_pbd("answer", qid, "--mistake")
    assert answered.returncode == 0 and "was a mistake (left out)" in answered.stdout
    after = graph_client.wait_model(lambda m: m.revision > back.revision)
    assert _suspects(after) == [] and list(after.subset) == list(retracted.update.subset)
    closed = run_pbd("answer", qid, "--mistake")
    assert closed.returncode == 1 and "none is open" in closed.stdout
    shown = run_pbd("demos", "show", mistaken)
    assert "instructor: mistake" in shown.stdout, shown.stdout
