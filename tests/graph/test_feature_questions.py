"""The robot asks whether a feature matters, a person answers with ``pbd answer``.

A module of its own: its test publisher's latched demonstration history must hold only
these demonstrations.
"""
from __future__ import annotations

import subprocess

from conftest import REPO, demonstration_msg, node_command, task_records


def _pbd(*args):
    return subprocess.run([str(REPO / "pbd"), *args], capture_output=True, text=True, timeout=120)


def test_questions_are_asked_answered_used_and_replayed(spawn, graph_client, tmp_path):
    from pbd_learner.nodes import graph
    from pbd_msgs.msg import FeatureQuestion

    questions: list = []
    graph_client.node.create_subscription(FeatureQuestion, "/pbd/" + graph.FEATURE_QUESTION,
                                          questions.append, graph.latched(10))
    db = tmp_path / "demos.sqlite3"
    learner = spawn(node_command("pbd_learner", "learner", database=db, fresh_start=True,
                                 strategy="exact", ask_features=True))
    learner.wait_for_output("stored demonstrations")
    record = task_records(1, seed=3)[0]
    graph_client.demo_pub.publish(demonstration_msg("q-demo-1", record))
    before = graph_client.wait_model(lambda m: m.last_demonstration_id == "q-demo-1")
    assert before.alternatives, "one demonstration should leave several subsets"
    assert graph_client.spin_until(lambda: any(q.question_id for q in questions), 30)
    question = [q for q in questions if q.question_id][-1]
    assert question.question_id == "question-001"
    candidates = [set(before.subset)] + [set(a.features) for a in before.alternatives]
    # The feature asked about splits the candidates: some contain it, some do not.
    assert 0 < sum(question.feature in c for c in candidates) < len(candidates)

    wrong_id = _pbd("answer", "question-999", "--yes")
    assert wrong_id.returncode == 1 and "no open question question-999 (open: question-001)" in wrong_id.stdout
    # Answer truthfully for task1.
    from pbd_sim.matching_task import PAPER_TASK
    matters = question.feature in PAPER_TASK.relevant_features
    answered = _pbd("answer", question.question_id, "--yes" if matters else "--no")
    assert answered.returncode == 0 and "accepted: true" in answered.stdout, answered.stdout
    after = graph_client.wait_model(lambda m: m.revision > before.revision)
    assert after.demonstrations == before.demonstrations == 1
    kept = [c for c in candidates if (question.feature in c) == matters]
    assert len(after.alternatives) + 1 == len(kept)
    assert set(after.subset) in kept
    again = _pbd("answer", question.question_id, "--yes")
    assert again.returncode == 1                       # answered questions are closed

    # A restarted learner replays the answer with the demonstration: the same model.
    learner.stop()
    n_seen = len(graph_client.models)
    spawn(node_command("pbd_learner", "learner", database=db, fresh_start=False,
                       strategy="exact", ask_features=True))
    assert graph_client.spin_until(lambda: len(graph_client.models) > n_seen, 60)
    restored = graph_client.models[-1]
    assert list(restored.subset) == list(after.subset)
    assert [a.features for a in restored.alternatives] == [a.features for a in after.alternatives]
