"""
The page's document, built from a teaching session's state, without HTTP or DDS.

The scenarios (page_view_scenarios.py) must give, moment by moment, the JSON text of
page_views.jsonl: what the console sent before its view-building moved out of
``TeachingSession``, key order included, with three later changes: a proposal says whether it
was ``demonstrated`` (not only loaded, ``used``), the asking text names the heading
"The robot asks", and the document ends with what the robot sees (``seen``: None in these
scenarios, which have no camera). The other tests work small cases out by hand.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
import sys

import numpy as np
import pytest

from pbd_sim.console.images import FrameGate, ImageStore
from pbd_sim.console.page_view import finite_or_none, page_view, robot_places, seen_view
from pbd_sim.console.teaching_session import TeachingSession
from pbd_sim.matching_task import ATTRIBUTES, BLOCK_VALUES, PLACE_VALUES, Scene, SceneObject

sys.path.insert(0, str(Path(__file__).parent))
from page_view_scenarios import SCENARIOS  # noqa: E402, I100

CAPTURED = Path(__file__).parent / "page_views.jsonl"
NO_SCENE = "Press New scene to start a demonstration."


def captured(name):
    lines = [json.loads(line) for line in CAPTURED.read_text().splitlines()]
    return [(d["moment"], d["view"]) for d in lines if d["scenario"] == name]


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_each_moment_of_a_scenario_gives_the_captured_document(name):
    expected = captured(name)
    assert expected, f"no captured documents of {name}"
    shown = SCENARIOS[name](page_view)
    assert [label for label, _ in shown] == [label for label, _ in expected]
    for (label, doc), (_, want) in zip(shown, expected):
        assert json.dumps(doc) == json.dumps(dict(want, seen=None)), label
    # the server's way in: the session's snapshot, under its lock, is the same document
    snapshots = SCENARIOS[name](lambda session, has_image: session.snapshot(has_image))
    assert json.dumps(snapshots) == json.dumps(shown)


def test_a_new_session_shows_no_scene_and_offers_only_new_scene():
    doc = page_view(TeachingSession(graph=None))
    assert list(doc) == ["version", "phase", "phase_text", "notice", "scene", "image",
                         "image_size", "moves", "demonstrations_sent", "awaiting", "model",
                         "proposal", "executions", "pending_execution", "question",
                         "progress", "demonstration_history", "can", "seen"]
    assert doc == {
        "version": 0, "phase": "no_scene", "phase_text": NO_SCENE, "notice": "",
        "scene": None, "image": None, "image_size": None, "moves": [],
        "demonstrations_sent": [], "awaiting": None, "model": None, "proposal": None,
        "executions": [], "pending_execution": None, "question": None, "progress": None,
        "demonstration_history": [],
        "can": {"move": False, "undo": False, "finish": False, "new_scene": True,
                "judge": False, "correct": False, "answer": False, "stop": False},
        "seen": None}


def _object(kind, oid, **values):
    table = BLOCK_VALUES if kind == "block" else PLACE_VALUES
    return SceneObject(oid, kind, {a: values.get(a, table[a][0]) for a in ATTRIBUTES})


def _attributes(kind, **values):
    table = BLOCK_VALUES if kind == "block" else PLACE_VALUES
    return {a: values.get(a, table[a][0]) for a in ATTRIBUTES}


SMALL = Scene("small", 9, (_object("block", "b0"), _object("block", "b1", size="2")),
              (_object("place", "p0"), _object("place", "p1", size="2")))
POSES = {"b0": (0.25, 0.5, 0.0), "b1": (0.5, 0.1, 0.0),
         "p0": (0.75, 0.2, 0.0), "p1": (0.9, 0.9, 0.0)}


def camera(points, width, height):
    return [(x * width + 0.26, y * height - 0.04) for x, y, _ in points]


def test_an_execution_being_judged_shows_where_the_robot_put_each_block_and_the_corrections():
    """b0 moved onto p1, b1 left where it was and marked as belonging on p1."""
    session = TeachingSession(graph=None)
    session.on_image("7", 100, 50)
    session.on_scene(SMALL, 5, POSES, camera)
    placements = [{"block_id": "b0", "place_id": "p1", "decision": "unique",
                   "confidence": 1.0, "moved": True, "error": ""},
                  {"block_id": "b1", "place_id": "p0", "decision": "ambiguous",
                   "confidence": 0.5, "moved": False, "error": "no place free"}]
    session.on_placement("small", "b0", "robot", True, 6, (0.9, 0.9, 0.01), camera)
    session.on_execution({"execution_id": "exec-1", "scene_id": "small", "model_revision": 2,
                          "success": True, "message": "1/2 blocks placed",
                          "placements": placements})
    session.correct("exec-1", "b1", "p1")
    doc = page_view(session, has_image=lambda key: key == "5")   # the after picture is gone
    # pixel: (x * 100 + 0.26, y * 50 - 0.04) rounded to 0.1; b0 moved onto p1's spot
    assert doc["scene"] == {
        "scene_id": "small", "seed": 9, "is_demonstration": False, "correcting": "exec-1",
        "attributes": list(ATTRIBUTES),
        "blocks": [{"id": "b0", "attributes": _attributes("block"), "pixel": [90.3, 45.0],
                    "on": "p1", "corrected": None},
                   {"id": "b1", "attributes": _attributes("block", size="2"),
                    "pixel": [50.3, 5.0], "on": None, "corrected": "p1"}],
        "places": [{"id": "p0", "attributes": _attributes("place"), "pixel": [75.3, 10.0],
                    "holds": []},
                   {"id": "p1", "attributes": _attributes("place", size="2"),
                    "pixel": [90.3, 45.0], "holds": ["b0"]}]}
    assert (doc["image"], doc["image_size"]) == ("7", (100, 50))
    assert doc["executions"] == [{
        "execution_id": "exec-1", "scene_id": "small", "model_revision": 2, "success": True,
        "message": "1/2 blocks placed", "placements": placements,
        "verdict": None, "corrections": {"b1": "p1"}, "before": "5", "after": None,
        "scene": {"blocks": [{"id": "b0", "attributes": _attributes("block"), "pixel": None},
                             {"id": "b1", "attributes": _attributes("block", size="2"),
                              "pixel": None}],
                  "places": [{"id": "p0", "attributes": _attributes("place"), "pixel": None},
                             {"id": "p1", "attributes": _attributes("place", size="2"),
                              "pixel": None}]}}]
    assert list(doc["executions"][0]) == ["execution_id", "scene_id", "model_revision",
                                          "success", "message", "placements", "verdict",
                                          "corrections", "before", "after", "scene"]
    assert doc["phase"] == "judging" and doc["pending_execution"] == "exec-1"
    assert doc["can"] == {"move": False, "undo": False, "finish": False, "new_scene": True,
                          "judge": True, "correct": True, "answer": False, "stop": False}
    assert page_view(session)["executions"][0]["after"] == "6"

    # A bigger picture: each pixel is worked out again for it.
    session.on_image("8", 200, 100)
    assert [b["pixel"] for b in page_view(session)["scene"]["blocks"]] == [[180.3, 90.0],
                                                                           [100.3, 10.0]]


def test_the_document_keeps_what_the_session_changes_in_place_afterwards():
    """It is made into JSON after the lock is released: corrections and progress are copies."""
    session = TeachingSession(graph=None)
    session.on_scene(SMALL, 5)
    session.on_execution({"execution_id": "exec-1", "scene_id": "small", "model_revision": 2,
                          "success": True, "message": "", "placements": []})
    session.on_progress({"execution_id": "exec-2", "model_revision": 3, "index": 1,
                         "total": 2, "block_id": "b0", "place_id": "p0", "phase": "reach"})
    doc = page_view(session)
    assert doc["can"]["stop"] and doc["can"]["correct"]
    session.correct("exec-1", "b0", "p0")
    session.progress["stopping"] = True    # what Stop does to the running execution
    assert doc["executions"][0]["corrections"] == {}
    assert doc["progress"]["stopping"] is False
    later = page_view(session)
    assert later["executions"][0]["corrections"] == {"b0": "p0"}
    assert later["progress"]["stopping"] is True and not later["can"]["stop"]


def test_robot_places_counts_an_unmoved_block_as_left_where_it_was():
    execution = {"placements": [
        {"block_id": "b0", "place_id": "p1", "moved": True},
        {"block_id": "b1", "place_id": "p0", "moved": False}]}
    assert robot_places(execution) == {"b0": "p1", "b1": None}


@pytest.mark.parametrize("x, shown", [(0.25, 0.25), (3, 3.0), (-0.0, -0.0), (1e308, 1e308),
                                      (math.nan, None), (math.inf, None), (-math.inf, None)])
def test_finite_or_none_gives_json_a_number_or_nothing(x, shown):
    got = finite_or_none(x)
    assert got == shown and (got is None or type(got) is float)
    json.dumps(got, allow_nan=False)   # never NaN or Infinity in the JSON


def test_a_proposal_only_loaded_is_not_shown_as_demonstrated():
    session = TeachingSession(graph=None)
    session.proposal = SMALL
    assert page_view(session)["proposal"]["used"] is False
    assert page_view(session)["proposal"]["demonstrated"] is False
    session.used_proposals.add(SMALL.scene_id)          # loaded into the world
    shown = page_view(session)["proposal"]
    assert (shown["used"], shown["demonstrated"]) == (True, False)
    session.demonstrated.append(f"demo-{SMALL.scene_id}")   # finished and sent
    assert page_view(session)["proposal"]["demonstrated"] is True
    script = (Path(page_view.__code__.co_filename).parent / "static" / "console.js").read_text()
    assert 'p.demonstrated ? " (demonstrated)" : p.used ? " (loaded, not demonstrated yet)"' \
        in script


def test_the_page_sends_the_person_to_the_heading_the_question_stands_under():
    from pbd_sim.console.page_view import ASKING_TEXT
    page = (Path(page_view.__code__.co_filename).parent / "static" / "index.html").read_text()
    heading = ASKING_TEXT.split("answer it under ")[1].rstrip(".")
    assert heading == "The robot asks"
    # the question's box is the first thing under that heading
    assert f'<h2>{heading}</h2>\n    <div id="question"' in page


def _reading(attribute, value, score):
    return {"attribute": attribute, "value": value, "score": score, "runner_up": "x"}


def test_what_the_robot_sees_marks_a_low_confidence_reading_and_its_object():
    session = TeachingSession(graph=None)
    session.on_camera_frame("100", 640, 480)
    assert page_view(session)["seen"] == {"frame": "100", "size": [640, 480], "read": False,
                                          "objects": [], "uncertain": [], "warning": ""}
    sure = {"id": "block-1", "kind": "block", "box": [10, 20, 30, 40],
            "position": [0.4, 0.1, 0.02], "readings": [_reading("size", "large", 0.99)]}
    unsure = dict(sure, id="block-2", readings=[_reading("size", "large", 0.99),
                                                _reading("inside_shape", "circle", 0.6)])
    session.on_detections("100", [sure, unsure])
    session.on_camera_frame("200", 640, 480)      # a newer frame, not read yet
    session.on_camera_frame("150", 640, 480)      # an older one: passed over
    seen = page_view(session)["seen"]
    assert (seen["frame"], seen["read"]) == ("100", True)   # the frame the boxes belong to
    assert [(o["id"], o["low"]) for o in seen["objects"]] == [("block-1", False),
                                                              ("block-2", True)]
    assert [r["low"] for r in seen["objects"][1]["readings"]] == [False, True]
    for k in range(8):                               # frame 100 leaves the kept frames
        session.on_camera_frame(str(300 + k), 640, 480)
    seen = page_view(session)["seen"]
    assert (seen["frame"], seen["read"], seen["objects"]) == ("307", False, [])


def test_the_uncertain_readings_are_named_before_finish_under_the_sessions_threshold():
    session = TeachingSession(graph=None, low_confidence=0.7)
    session.on_camera_frame("100", 640, 480)
    objects = [{"id": "block-1", "kind": "block", "box": [1, 2, 3, 4], "position": [0, 0, 0],
                "readings": [_reading("size", "large", 0.69),
                             _reading("inside_shape", "circle", 0.7)]},
               {"id": "place-2", "kind": "place", "box": [1, 2, 3, 4], "position": [0, 0, 0],
                "readings": [dict(_reading("outside_shape", "square", 0.41), runner_up="")]}]
    session.on_detections("100", objects)
    seen = page_view(session)["seen"]
    # 0.7 is not below the threshold 0.7; the least sure comes first
    assert [(u["id"], u["attribute"]) for u in seen["uncertain"]] == [
        ("place-2", "outside_shape"), ("block-1", "size")]
    assert seen["warning"] == ("The robot is not sure of place-2's outside_shape (square, 41%) "
                               "and block-1's size (large, 69%; maybe x) (marked ? under What "
                               "the robot sees).")
    # while the person demonstrates, the sentence asks them to look before Finish
    assert seen_view(session.camera_frames, session.detections, 0.7, "demonstrating")[
        "warning"].startswith("Before you finish, look: the robot is not sure of place-2's")
    many = [dict(objects[0], id=f"block-{k}") for k in range(5)]
    session.on_detections("100", many)
    warning = page_view(session)["seen"]["warning"]
    assert warning.count("'s size (") == 5 and "size" in warning
    assert seen_view(session.camera_frames, {"stamp": "100", "objects": many * 2}, 0.7)[
        "warning"].endswith("and 4 more (marked ? under What the robot sees).")
    assert seen_view(session.camera_frames, session.detections, 0.0)["warning"] == ""


def test_the_frame_gate_takes_at_most_rate_frames_a_second_and_keeps_the_newest():
    now = [0.0]
    gate = FrameGate(2.0, clock=lambda: now[0])      # one frame every 0.5 s
    assert gate.offer("f1") == "f1"
    now[0] = 0.1
    assert gate.offer("f2") is None and gate.due() is None     # held: not its turn
    assert gate.offer("f3") is None and gate.dropped == 1       # f2 replaced by the newer
    now[0] = 0.5
    assert gate.due() == "f3" and gate.due() is None
    now[0] = 0.6
    assert gate.offer("f4") is None
    assert gate.release(lambda f: f == "f5") is None           # not the one asked for
    assert gate.release(lambda f: f == "f4") == "f4"           # its detections came: now
    assert FrameGate(0).offer("a") == "a" and FrameGate(0).offer("b") == "b"
    with pytest.raises(ValueError):
        FrameGate(-1)


def test_camera_frames_are_jpeg_and_served_as_such():
    import cv2

    from pbd_sim.console.images import jpeg_bytes

    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[:, :32] = (200, 30, 10)
    data = jpeg_bytes(rgb)
    assert data[:2] == b"\xff\xd8"                              # a JPEG's start of image
    back = cv2.cvtColor(cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR),
                        cv2.COLOR_BGR2RGB)
    assert np.abs(back.astype(int) - rgb).mean() < 3            # the same picture
    store = ImageStore(2, "jpg")
    assert (store.suffix, store.content_type) == ("jpg", "image/jpeg")
    with pytest.raises(ValueError):
        ImageStore(2, "gif")
