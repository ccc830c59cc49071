"""
The listing of pbd demos and its view of one demonstration.

The live command against a real learner is in tests/graph/test_retraction.py.
"""
import subprocess

from pbd_learner.commands.demos import format_demonstration, format_history
from pbd_msgs.msg import DemonstrationHistory, DemonstrationRecord, PlacementRecord


def _history():
    return DemonstrationHistory(demonstrations=[
        DemonstrationRecord(demonstration_id="demo-1", instructor="random", scene_id="s1",
                            placements=[PlacementRecord(block_id="b0", place_id="p1"),
                                        PlacementRecord(block_id="b1", place_id="p0",
                                                        suspected=True, suggested_place_id="p2",
                                                        confidence=0.95)]),
        DemonstrationRecord(demonstration_id="demo-2", instructor="human", scene_id="s2",
                            retracted=True,
                            placements=[PlacementRecord(block_id="b0", place_id="p3",
                                                        retracted=True)]),
        DemonstrationRecord(demonstration_id="correction-exec-1", instructor="correction",
                            placements=[PlacementRecord(block_id="b2", place_id="p1",
                                                        answer="mistake")]),
    ])


def test_the_listing_marks_suspects_answers_and_retractions():
    assert format_history(_history()) == (
        f"{'demo-1':32s} {'random':12s} b0->p1 b1->p0*\n"
        f"{'demo-2':32s} {'human':12s} b0->p3~ RETRACTED\n"
        f"{'correction-exec-1':32s} {'correction':12s} b2->p1!\n"
        "* suspected of being a mistake (pbd demos show ID)\n"
        "! a mistake, the instructor said (left out; pbd demos show ID)\n"
        "~ retracted (pbd demos restore ID [--block B])\n")
    assert format_history(DemonstrationHistory()) == "no demonstrations yet\n"
    plain = DemonstrationHistory(demonstrations=_history().demonstrations[:1])
    plain.demonstrations[0].placements[1].suspected = False
    assert "\n*" not in format_history(plain) and "\n~" not in format_history(plain)


def test_one_demonstration_says_what_the_learner_thinks_of_each_placement():
    first, second, third = _history().demonstrations
    assert format_demonstration(first) == (
        "demonstration demo-1 (instructor random, scene s1)\n"
        "  b0   on p1\n"
        "  b1   on p0   suspected: the rest of the evidence says p2 (confidence 0.95)\n")
    assert format_demonstration(second).splitlines() == [
        "demonstration demo-2 (instructor human, scene s2): retracted", "  b0   on p3   retracted"]
    assert format_demonstration(third).endswith("  b2   on p1   instructor: mistake\n")


def test_without_a_learner_it_says_so(pbd_exe):
    out = subprocess.run([pbd_exe, "demos", "--wait", "1"], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2 and "no history on /pbd/history" in out.stderr
    usage = subprocess.run([pbd_exe, "demos", "show"], capture_output=True, text=True,
                           timeout=60)
    assert usage.returncode == 2 and "needs a demonstration id" in usage.stderr
