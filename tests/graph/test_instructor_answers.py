"""
The scripted instructor answers the robot's feature questions, in the real graph.

World, observer, learner (strategy ``exact``, ``ask_features``), proposer, executor and
the instructor (``answer_questions``, following the proposals), every node its own
process over DDS. The model for a demonstration carries its open question; the
executor acts only on the model after the last answer, so every demonstration is
executed exactly once, and the instructor judges that execution.

What is checked comes from the nodes' own output (every line is written before the step
that follows it), not from samples of latched topics, whose writers keep only the newest.
"""
from __future__ import annotations

import re

from conftest import node_command

# task3 taught from seed 1: questions after two demonstrations, answered "yes" and "no".
TASK, SEED, MAX_QUESTIONS = "task3", 1, 2


def test_instructor_answers_truthfully_and_each_demonstration_is_executed_once(
        spawn, graph_client, tmp_path):
    from pbd_sim.matching_task import TASKS

    rule = TASKS[TASK]
    world = spawn(node_command("pbd_sim", "world", task=TASK))
    spawn(node_command("pbd_sim", "observer"))
    learner = spawn(node_command("pbd_learner", "learner", database=tmp_path / "demos.sqlite3",
                                 fresh_start=True, strategy="exact", ask_features=True,
                                 max_questions=MAX_QUESTIONS))
    spawn(node_command("pbd_sim", "proposer", task=TASK))
    executor = spawn(node_command("pbd_sim", "executor"))
    world.wait_for_output("tabletop ready")
    learner.wait_for_output("stored demonstrations")

    instructor = spawn(node_command("pbd_sim", "instructor", task=TASK, seed=SEED,
                                    follow_proposals=True, answer_questions=True,
                                    max_demonstrations=12))
    code = instructor.wait(600)
    out = instructor.output()
    assert code == 0, out
    assert f"summary: learned {TASK}" in out and "is the true feature set" in out, out

    # The questions, in order, each answered truthfully, at most MAX_QUESTIONS per
    # demonstration (they are printed before the demonstration's line).
    lines = [line for line in out.splitlines()
             if line.startswith(("question-", "demonstration "))]
    asked = [re.fullmatch(r"(question-\d{3}): Does (\S+) matter\? (yes|no)", line)
             for line in lines if line.startswith("question-")]
    assert asked and all(asked), lines
    asked = [(m[1], m[2], m[3] == "yes") for m in asked]
    assert [qid for qid, _, _ in asked] == [f"question-{k:03d}" for k in range(1, len(asked) + 1)]
    for qid, feature, said_yes in asked:
        assert said_yes == (feature in rule.relevant_features), (qid, feature, said_yes)
    assert {yes for _, _, yes in asked} == {True, False}, asked   # both kinds of answer
    per_demonstration = " ".join("q" if line.startswith("question-") else "|" for line in lines)
    assert all(run.count("q") <= MAX_QUESTIONS for run in per_demonstration.split("|"))
    assert "[answer refused" not in out

    # The learner asked exactly these questions and took these answers.
    for qid, feature, said_yes in asked:
        learner.wait_for_output(f"asking {qid}: Does {feature} matter?")
        learner.wait_for_output(
            f"{feature} {'matters' if said_yes else 'does not matter'}; now subset")

    # One execution per demonstration, none of a model that waited for an answer.
    demonstrations = [line for line in lines if line.startswith("demonstration ")]
    n = len(demonstrations)
    assert n >= 2 and "verdict correct" in demonstrations[-1]
    executor.wait_for_output(f"-{n} judged")
    log = executor.output()
    executed = re.findall(r"exec-[0-9a-z]{6}-(\d+) \(model (\d+),", log)
    assert [int(e) for e, _ in executed] == list(range(1, n + 1)), log
    # A model with an open question is never executed. (The executor keeps only the
    # newest model, so one quickly replaced by the next answer's may never reach it: the
    # models it logs as waiting are some of those the questions held back.)
    waited = re.findall(r"model (\d+) waits for the answer to (question-\d{3})", log)
    assert waited and {qid for _, qid in waited} <= {qid for qid, _, _ in asked}, log
    assert not {rev for rev, _ in waited} & {rev for _, rev in executed}, log
    assert not re.search(rf"exec-[0-9a-z]{{6}}-{n + 1}\b", log)

    final = graph_client.wait_model(lambda m: m.converged)
    assert set(final.subset) == set(rule.relevant_features)
    assert not final.open_question_id
