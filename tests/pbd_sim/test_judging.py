"""
The instructor's verdicts (pbd_sim.judging) on a record of executions, without ROS.

The execution judged: scene 3 of task1 (blocks b0..b4, places p0..p3), where the robot
put b0 on p1, b1 on p2 and b2 on p0 and left b3 and b4 where they stood.
"""
from __future__ import annotations

import json

import pytest

from pbd_sim.execution_record import ExecutionRecord, Verdict
from pbd_sim.judging import ID_CHARS, judge
from pbd_sim.matching_task import ATTRIBUTES, scene_from_seed, TASKS

ROBOT = {"b0": "p1", "b1": "p2", "b2": "p0", "b3": None, "b4": None}
SCENE = scene_from_seed(TASKS["task1"], 3)


@pytest.fixture
def saved() -> list:
    return []


@pytest.fixture
def record(saved) -> ExecutionRecord:
    record = ExecutionRecord("aaaaaa", save=lambda document: saved.append(json.dumps(document)))
    execution_id, _ = record.begin(7)
    record.finish(execution_id, 7, "key-7", SCENE, ROBOT, {"execution_id": execution_id})
    assert execution_id == "exec-aaaaaa-1"
    return record


EXECUTION = "exec-aaaaaa-1"


def test_a_verdict_is_accepted_and_saved(record, saved):
    judged = judge(record, Verdict(EXECUTION, True, "well done", (), (5, 6)))
    assert judged.accepted and judged.changed
    assert judged.message == f"execution {EXECUTION} judged correct"
    assert judged.verdict == Verdict(EXECUTION, True, "well done", (), (5, 6))
    assert judged.correction is None
    kept = json.loads(saved[-1])["executions"][EXECUTION]["verdict"]
    assert kept["correct"] is True and kept["comment"] == "well done"
    assert kept["header"]["stamp"] == {"sec": 5, "nanosec": 6}


def test_a_repeated_identical_verdict_is_answered_the_same_and_changes_nothing(record, saved):
    first = judge(record, Verdict(EXECUTION, False, "", (("b0", "p3"),), (5, 0)))
    saves = len(saved)
    for stamp in ((5, 0), (9, 0)):   # the executor's own heard back; a retry later
        again = judge(record, Verdict(EXECUTION, False, "again", (("b0", "p3"),), stamp))
        assert again.accepted and not again.changed and again.correction is None
        assert again.message == (f"execution {EXECUTION} was already judged wrong: same "
                                 f"verdict, nothing changed")
    assert len(saved) == saves
    assert record.executions[EXECUTION].verdict == first.verdict


@pytest.mark.parametrize("second, taken", [
    (Verdict(EXECUTION, False), "correct"),
    (Verdict(EXECUTION, True, "", ()), "wrong"),
])
def test_a_contradicting_verdict_is_refused_with_the_reason(record, saved, second, taken):
    first = Verdict(EXECUTION, taken == "correct",
                    corrections=() if taken == "correct" else (("b3", "p1"),))
    assert judge(record, first).accepted
    saves = len(saved)
    refused = judge(record, second)
    assert not refused.accepted and not refused.changed
    assert refused.message == (f"execution {EXECUTION} was already judged {taken} (a "
                               f"different verdict is refused)")
    assert record.executions[EXECUTION].verdict == first and len(saved) == saves


def test_other_corrections_than_the_taken_ones_are_a_different_verdict(record):
    assert judge(record, Verdict(EXECUTION, False, "", (("b0", "p3"),))).accepted
    refused = judge(record, Verdict(EXECUTION, False, "", (("b0", "p2"),)))
    assert not refused.accepted and "already judged wrong" in refused.message


def test_an_unknown_execution_id_is_refused_and_a_long_one_is_cut(record):
    refused = judge(record, Verdict("exec-zzzzzz-9", True))
    assert not refused.accepted
    assert refused.message == ("unknown execution id 'exec-zzzzzz-9' (known: exec-aaaaaa-1; "
                               "the executor takes verdicts for its 64 newest executions)")
    long = judge(record, Verdict("x" * 100_000, True))
    assert not long.accepted and len(long.message) < ID_CHARS + 200
    assert f"'{'x' * ID_CHARS}'..." in long.message


def test_an_interrupted_execution_cannot_be_judged(saved):
    before = ExecutionRecord("aaaaaa", save=lambda document: saved.append(document))
    before.begin(3)                  # killed while running
    record = ExecutionRecord("bbbbbb")
    record.restore(saved[-1])
    refused = judge(record, Verdict(EXECUTION, True))
    assert not refused.accepted
    assert refused.message == (f"execution {EXECUTION} was interrupted by a restart of the "
                               f"executor and cannot be judged (model 3 is executed again "
                               f"under a new id)")


@pytest.mark.parametrize("verdict, reason", [
    (Verdict(EXECUTION, False, "", (("b9", "p0"),)),
     f"correction refused: scene '{SCENE.scene_id}' has no blocks ['b9'] (execution "
     f"{EXECUTION})"),
    (Verdict(EXECUTION, False, "", (("b0", "p7"),)),
     f"correction refused: scene '{SCENE.scene_id}' has no place 'p7' (execution {EXECUTION})"),
    (Verdict(EXECUTION, False, "", (("b0", "p1"),)),
     f"correction refused: b0 is on p1 already: that corrects nothing (execution {EXECUTION})"),
    (Verdict(EXECUTION, True, "", (("b0", "p3"),)),
     "corrections come with a wrong verdict (the robot was right, you said)"),
    (Verdict(EXECUTION, False, "", (("b0", "p3"), ("b0", "p2"))),
     "a block is corrected twice: b0, b0"),
])
def test_a_bad_correction_is_refused_and_the_verdict_with_it(record, saved, verdict, reason):
    saves = len(saved)
    refused = judge(record, verdict)
    assert not refused.accepted and refused.message == reason
    assert record.executions[EXECUTION].verdict is None and len(saved) == saves
    assert judge(record, Verdict(EXECUTION, False)).accepted   # still open for a verdict


def test_corrections_become_a_partial_demonstration(record):
    # b0 belongs on p3 (the robot put it on p1); b4, which stayed, belongs on p2
    judged = judge(record, Verdict(EXECUTION, False, "", (("b0", "p3"), ("b4", "p2"))))
    assert judged.accepted
    assert judged.message == (f"execution {EXECUTION} judged wrong; 2 corrections sent as "
                              f"correction-{EXECUTION}")
    demo = judged.correction
    assert demo["demonstration_id"] == f"correction-{EXECUTION}"
    assert demo["scene_id"] == SCENE.scene_id
    assert list(zip(demo["blocks"], demo["places"], demo["labels"])) == [
        ("b0", "p3", 1), ("b0", "p1", 0), ("b4", "p2", 1)]
    b0, p3 = SCENE.block("b0"), SCENE.place("p3")
    assert demo["instances"][0] == ([b0.attributes[a] for a in ATTRIBUTES]
                                    + [p3.attributes[a] for a in ATTRIBUTES])
