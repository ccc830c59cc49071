"""
End to end: a person teaches the paper's first task through the console in Chromium.

The real graph runs as processes (``pbd launch pbd_sim console.launch.yaml``: world,
observer, learner, executor, console) in this session's ROS domain; headless Chromium
from Debian (/usr/bin/chromium, driven by Selenium through /usr/bin/chromedriver) opens
two tabs of the page. Tab A teaches task1 by clicking block then place cards (once on
the world's picture, once by dragging cards), with the right place computed from the rule
and the attributes the page shows; the test asserts
on what the page shows: moves in both tabs, refused bad input, the subset and the
number of demonstrations after Finish, the execution with its pictures, and the verdict.
It judges each execution with the rule (as the scripted instructor does) and repeats
until the robot is right. The graph has the perception node (``perception:=true``, with
the hard camera noise): the page shows the camera's frame with a box per block and place
read in it, each attribute as read, and marks the readings of low confidence (those the
server's document marks, none other).
"""
from __future__ import annotations

from pathlib import Path
import sys

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from console_browser import open_tabs, start_graph  # noqa: E402

MAX_DEMONSTRATIONS = 12
# The console's low_confidence here: above its default (0.9), so that the hard camera
# noise leaves readings below it in the first scene for the page to name before Finish.
LOW_CONFIDENCE = 0.99


@pytest.fixture(scope="module")
def tabs(module_spawn, tmp_path_factory):
    url = start_graph(module_spawn, tmp_path_factory.mktemp("console"), perception=True,
                      camera_noise="hard", low_confidence=LOW_CONFIDENCE)
    with open_tabs(url, 2) as (a, b):
        yield a, b


def test_teach_task1_by_clicking_until_the_robot_is_right(tabs, ros_node):
    from pbd_sim.matching_task import PAPER_TASK, demonstrate, judge

    a, b = tabs
    # Bad input before any scene: nothing to finish, no such execution.
    a.click("#finish")
    a.wait(lambda: "no demonstration in progress" in a.message(), "refusal of Finish")
    a.post_from_page("judge", {"execution_id": "exec-42", "correct": True})
    a.wait(lambda: "unknown execution 'exec-42'" in a.message(), "refusal of the judgment")

    a.click("#new-scene")
    a.wait(lambda: a.phase() == "demonstrating" and a.css("#blocks .card"), "the first scene")
    verdicts = []
    for n in range(1, MAX_DEMONSTRATIONS + 1):
        a.wait(lambda: a.phase() == "demonstrating", f"scene {n} ready for demonstrating")
        scene = a.shown_scene()
        assert len(scene.blocks) == 5 and len(scene.places) == 4
        # every Table I attribute (with the ten redundant ones) is on every card
        assert all(len(o.attributes) == 15 for o in scene.blocks + scene.places)
        b.wait(lambda: b.scene_id() == scene.scene_id, "the same scene in the second tab")
        target = demonstrate(scene, PAPER_TASK)
        first, *rest = list(target.items())
        if n == 1:
            what_the_robot_sees(a, len(scene.blocks) + len(scene.places))
            uncertain_before_finish(a, ros_node)

        if n == 1:
            # Finish with no move, a place that does not exist: refused, nothing changes.
            a.click("#finish")
            a.wait(lambda: "no block has been placed yet" in a.message(), "refusal of Finish")
            a.post_from_page("move", {"block": first[0], "place": "p9"})
            a.wait(lambda: "there is no place 'p9'" in a.message(), "refusal of the place")
            assert a.moves() == []
            # A move in tab A appears in tab B; a move made in B appears in A.
            a.move(*first)
            b.wait(lambda: b.moves() == [first], "tab A's move in tab B")
            a.focus()
            a.click(f'#blocks .card[data-id="{first[0]}"]')   # a block already placed
            a.click(f'#places .card[data-id="{rest[0][1]}"]')
            a.wait(lambda: f"{first[0]} is already on {first[1]}" in a.message(),
                   "refusal of a placed block")
            b.move(*rest[0])
            a.wait(lambda: a.moves() == [first, rest[0]], "tab B's move in tab A")
            # Undo the last move (made in B) from A, and B follows.
            a.click("#undo")
            a.wait(lambda: a.moves() == [first], "the undone move gone")
            b.wait(lambda: b.moves() == [first], "the undone move gone in tab B")
            for block, place in rest:
                a.move(block, place)
        else:
            # the second demonstration on the picture, the third by dragging cards
            how = {2: a.move_on_picture, 3: a.move_by_drag}.get(n, a.move)
            for block, place in target.items():
                how(block, place)
        assert sorted(a.moves()) == sorted(target.items())

        a.click("#finish")
        # The model panel updates: the learner counted this demonstration.
        a.wait(lambda: a.demonstrations() == n and a.subset(), f"model after demonstration {n}")
        subset = a.subset()
        b.wait(lambda: b.demonstrations() == n and b.subset() == subset, "the model in tab B")
        assert a.text("#train") == "100 %"
        assert a.text("#tree") not in ("", "(no model yet)")
        # The robot executes in a refreshed scene; the page shows it.
        shown = a.execution_to_judge()
        assert set(shown["placements"]) == {blk.id for blk in shown["scene"].blocks}
        final = dict(shown["placements"])
        right = all(ok for _, ok, _ in judge(shown["scene"], PAPER_TASK, final))
        a.click("#judge-correct" if right else "#judge-wrong")
        verdict = "correct" if right else "wrong"
        a.wait(lambda: f"judged {verdict}" in a.message(), "the judgment accepted")
        b.wait(lambda: b.attribute("#current-execution", "data-execution") == shown["id"]
               and f"judged {verdict}" in b.text("#current-execution .verdict"),
               "the verdict in tab B")
        verdicts.append(verdict)
        if right:
            assert "has learned the task" in a.message()
            break
    assert verdicts[-1] == "correct", f"not learned in {MAX_DEMONSTRATIONS}: {verdicts}"
    print(f"learned after {len(verdicts)} demonstrations (verdicts {verdicts}); "
          f"subset {subset}")
    # A judged execution cannot be judged again.
    a.post_from_page("judge", {"execution_id": shown["id"], "correct": True})
    a.wait(lambda: f"execution {shown['id']} was already judged" in a.message(),
           "refusal of a second judgment")


def what_the_robot_sees(page, objects: int) -> None:
    """Check the camera panel: a loaded frame, a box and a line per object, marks as served."""
    import json

    page.wait(lambda: len(page.seen()["boxes"]) == objects and page.seen()["loaded"],
              "the camera's frame with a box per object")
    seen = page.seen()
    state = json.loads(page.js("return JSON.stringify(state.seen);"))
    assert seen["frame"] == f"/camera/{state['frame']}.jpg" and state["read"]
    assert [b for b, _ in seen["boxes"]] == [o["id"] for o in state["objects"]]
    for (oid, readings), obj in zip(seen["readings"], state["objects"]):
        assert oid == obj["id"] and len(readings) == len(obj["readings"]) == 5
        for (attribute, low, text), served in zip(readings, obj["readings"]):
            assert (attribute, low) == (served["attribute"], served["low"])
            assert text.startswith(f"{attribute} {served['value']} ")
            assert ("(low confidence)" in text) is served["low"]
    assert [low for _, low in seen["boxes"]] == [o["low"] for o in state["objects"]]


def uncertain_before_finish(page, ros_node) -> None:
    """
    Before Finish the page names the uncertain readings: checked against the detections.

    The reference is the perception node's ``detections`` message of the frame shown, read
    here over DDS: every reading whose best score is below the console's
    ``low_confidence`` is uncertain; the page's sentence by the Finish button names the
    least sure six (lowest score first) and counts the rest.
    """
    import json
    import re

    from pbd_msgs.msg import Detections
    from pbd_tools import graph
    from pbd_tools.qos import profile

    frame = json.loads(page.js("return JSON.stringify(state.seen);"))["frame"]
    received = []
    sub = ros_node.create_subscription(Detections, graph.DETECTIONS.path, received.append,
                                       profile(graph.DETECTIONS))

    def of_frame():
        return next((m for m in received if str(m.header.stamp.sec * 1_000_000_000
                                                + m.header.stamp.nanosec) == frame), None)
    try:
        assert ros_node.spin_until(lambda: of_frame() is not None, 30), \
            "no detections of the frame the page shows"
    finally:
        ros_node.destroy_subscription(sub)
    expected = sorted((max(r.results, key=lambda h: h.score).score, d.id, r.attribute)
                      for d in of_frame().detections for r in d.attributes
                      if r.results and max(h.score for h in r.results) < LOW_CONFIDENCE)
    assert expected, "no reading below low_confidence: this check would prove nothing"
    page.wait(lambda: page.seen()["uncertain"], "the sentence on uncertain readings")
    text = page.seen()["uncertain"]
    assert text.startswith("Before you finish, look: the robot is not sure of "), text
    named = re.findall(r"(\S+)'s (\w+) \(", text)
    assert named == [(oid, attribute) for _, oid, attribute in expected[:6]], (named, expected)
    assert (f"and {len(expected) - 6} more" in text) is (len(expected) > 6), text
