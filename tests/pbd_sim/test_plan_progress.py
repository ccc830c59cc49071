"""
The executor's block-by-block progress of one plan (pbd_sim.execution.PlanProgress).

The plan of every test: b0 -> p1, b1 stays, b2 -> p0, b3 stays. The world makes two moves
(b0, then b2) and reports each one's phases, then ``done`` with its outcome.
"""
from __future__ import annotations

import pytest

from pbd_sim.execution import Decision, DONE, outcome_message, PlanProgress


def decision(block: str, place: str | None, positives=(), score=None) -> Decision:
    scores = (("p0", 0.1), ("p1", 0.9 if place == "p1" else 0.2), ("p2", 0.3))
    reason = f"{block} -> {place}" if place else f"{block} stays: no place scores above 0.5"
    return Decision(block, place, score, tuple(positives), scores, reason)


PLAN = [decision("b0", "p1", ("p1",), 0.9), decision("b1", None),
        decision("b2", "p0", ("p0", "p1"), 0.8), decision("b3", None)]


@pytest.fixture
def reported() -> list:
    return []


@pytest.fixture
def progress(reported) -> PlanProgress:
    return PlanProgress(PLAN, lambda i, phase, outcome: reported.append((i, phase, outcome)))


def test_each_block_is_done_once_in_plan_order_as_the_moves_are_reported(progress, reported):
    assert progress.moves == [0, 2]
    progress.moved(1, "pick")
    progress.moved(1, DONE, "outcome of b0")
    progress.moved(2, "pick")
    progress.moved(2, DONE, "outcome of b2")
    assert reported == [(0, "pick", None), (0, DONE, "outcome of b0"), (2, "pick", None),
                        (1, DONE, None), (2, DONE, "outcome of b2")]
    progress.finish()
    assert reported[-1] == (3, DONE, None) and len(reported) == 6
    assert progress.outcomes == ["outcome of b0", None, "outcome of b2", None]


def test_a_resent_goal_answered_again_reports_nothing_twice(progress, reported):
    progress.moved(1, DONE, "first")
    progress.moved(1, "pick")            # the resent goal, from its start
    progress.moved(1, DONE, "again")
    progress.moved(7, DONE, "no such move")
    assert reported == [(0, DONE, "first")]


def test_the_result_completes_what_the_feedback_did_not(progress, reported):
    progress.moved(2, DONE, "b2 before b0")   # b0's done lost: b2's waits for the result
    assert reported == []
    progress.moved(1, DONE, "fed back")
    progress.ended(["from the result", "b2 from the result"])
    assert reported == [(0, DONE, "fed back"), (1, DONE, None), (2, DONE, "b2 from the result")]
    progress.ended(["from the result", "b2 from the result"])   # nothing new
    assert len(reported) == 3


def test_a_canceled_goal_ends_after_the_moves_made(progress, reported):
    progress.ended(["b0 moved"])          # canceled after one move: finish is not called
    assert reported == [(0, DONE, "b0 moved")]
    assert progress.moves_done() == 1


def test_each_decision_says_its_case_and_confidence():
    assert [d.kind for d in PLAN] == ["unique", "no_place", "most_confident", "no_place"]
    assert [d.confidence for d in PLAN] == [0.9, 0.3, 0.8, 0.3]   # staying: its best place's


def test_the_report_line_says_what_happened():
    assert outcome_message(PLAN, 2, ["b0", "b1", "b2", "b3"], [], False) == (
        "2/4 blocks placed; b1 stays: no place scores above 0.5; "
        "b3 stays: no place scores above 0.5")
    assert outcome_message(PLAN, 0, ["b0", "b1"], ["b0 slipped"], True) == (
        "canceled after 2/4 blocks; 0/2 blocks placed; failures: b0 slipped; "
        "b1 stays: no place scores above 0.5")
    assert outcome_message(PLAN, 0, [], [], True) == "canceled after 0/4 blocks; nothing moved"
