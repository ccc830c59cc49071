"""
The robot asks whether a feature matters, a person answers with ``pbd answer``.

The model carries the open question (``open_question_id``) and the executor acts only on
a model with none: after the answer, after ``ask_features`` is turned off (the question
is withdrawn), or once ``max_questions`` were asked after the demonstration.

A module of its own: its test publisher's latched demonstration history must hold only
these demonstrations.
"""
from __future__ import annotations

import re

from conftest import demonstration_msg, node_command, run_pbd, task_records


def test_questions_are_asked_answered_used_and_replayed(spawn, graph_client, tmp_path):
    from pbd_tools import graph
    from pbd_tools.qos import profile
    from pbd_msgs.msg import Question

    questions: list = []
    graph_client.node.create_subscription(Question, graph.QUESTION.path,
                                          questions.append, profile(graph.QUESTION, 10))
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

    wrong_id = run_pbd("answer", "question-999", "--yes")
    assert (wrong_id.returncode == 1
            and "no open question question-999 (open: question-001)" in wrong_id.stdout)
    # Answer truthfully for task1.
    from pbd_sim.matching_task import PAPER_TASK
    matters = question.feature in PAPER_TASK.relevant_features
    answered = run_pbd("answer", question.question_id, "--yes" if matters else "--no")
    assert answered.returncode == 0 and "accepted: true" in answered.stdout, answered.stdout
    after = graph_client.wait_model(lambda m: m.revision > before.revision)
    assert after.demonstrations == before.demonstrations == 1
    kept = [c for c in candidates if (question.feature in c) == matters]
    assert len(after.alternatives) + 1 == len(kept)
    assert set(after.subset) in kept
    again = run_pbd("answer", question.question_id, "--yes")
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


def _asking_graph(spawn, graph_client, tmp_path, **learner_params):
    """
    World, executor and a fresh ``exact`` learner that asks; the list of questions seen.

    The learner is taught this module's demonstration q-demo-1 (again: the learner keeps
    one copy). Models and executions seen before are forgotten (earlier tests' nodes).
    """
    from pbd_tools import graph
    from pbd_tools.qos import profile
    from pbd_msgs.msg import Question

    del graph_client.models[:], graph_client.executions[:]
    questions: list = []
    graph_client.node.create_subscription(Question, graph.QUESTION.path,
                                          questions.append, profile(graph.QUESTION, 10))
    world = spawn(node_command("pbd_sim", "world"))
    executor = spawn(node_command("pbd_sim", "executor"))
    learner = spawn(node_command("pbd_learner", "learner", database=tmp_path / "demos.sqlite3",
                                 fresh_start=True, strategy="exact", ask_features=True,
                                 **learner_params))
    world.wait_for_output("tabletop ready")
    learner.wait_for_output("stored demonstrations")
    graph_client.demo_pub.publish(demonstration_msg("q-demo-1", task_records(1, seed=3)[0]))
    return executor, questions


def _execution_of(graph_client, model, timeout: float = 180.0):
    ok = graph_client.spin_until(
        lambda: any(r.model_revision == model.revision for r in graph_client.executions), timeout)
    assert ok, f"model {model.revision} was not executed; reports: " \
               f"{[(r.execution_id, r.model_revision) for r in graph_client.executions]}"
    return [r for r in graph_client.executions if r.model_revision == model.revision][-1]


def test_the_robot_acts_after_ask_features_is_turned_off(spawn, graph_client, tmp_path):
    executor, _ = _asking_graph(spawn, graph_client, tmp_path)
    asking = graph_client.wait_model(lambda m: m.last_demonstration_id == "q-demo-1")
    assert asking.open_question_id == "question-001" and asking.tree
    # The model that waits for an answer is not executed (the robot asks before it acts).
    executor.wait_for_output(f"model {asking.revision} waits for the answer to question-001")
    assert "exec-" not in executor.output()

    turned_off = run_pbd("param", "set", "/pbd/learner", "ask_features", "false")
    assert turned_off.returncode == 0, turned_off.stdout + turned_off.stderr
    # The question is withdrawn: the same model again, as a new revision with none open.
    acting = graph_client.wait_model(lambda m: m.revision > asking.revision)
    assert acting.open_question_id == "" and acting.last_demonstration_id == "q-demo-1"
    assert list(acting.subset) == list(asking.subset)
    assert [a.features for a in acting.alternatives] == [a.features for a in asking.alternatives]
    report = _execution_of(graph_client, acting)
    assert re.fullmatch(r"exec-[0-9a-z]{6}-1", report.execution_id), report.execution_id
    withdrawn = run_pbd("answer", "question-001", "--yes")
    assert withdrawn.returncode == 1 and "none is open" in withdrawn.stdout, withdrawn.stdout


def test_max_questions_bounds_the_questions_per_demonstration(spawn, graph_client, tmp_path):
    from pbd_sim.matching_task import PAPER_TASK

    executor, questions = _asking_graph(spawn, graph_client, tmp_path, max_questions=1)
    asking = graph_client.wait_model(lambda m: m.last_demonstration_id == "q-demo-1")
    assert asking.open_question_id == "question-001"
    assert graph_client.spin_until(
        lambda: any(q.question_id == "question-001" for q in questions), 30)
    feature = [q for q in questions if q.question_id == "question-001"][-1].feature
    executor.wait_for_output(f"model {asking.revision} waits for the answer to question-001")

    answered = run_pbd("answer", "question-001",
                       "--yes" if feature in PAPER_TASK.relevant_features else "--no")
    assert answered.returncode == 0 and "accepted: true" in answered.stdout, answered.stdout
    # Subsets are still ambiguous, but the one question allowed was asked: none is open.
    after = graph_client.wait_model(lambda m: m.revision > asking.revision)
    assert after.alternatives and after.open_question_id == ""
    assert after.last_demonstration_id == "q-demo-1"
    report = _execution_of(graph_client, after)
    # the model that waited was never executed
    assert re.fullmatch(r"exec-[0-9a-z]{6}-1", report.execution_id), report.execution_id
    assert graph_client.spin_until(lambda: questions[-1].question_id == "", 30)
