"""
The console's request handling without a browser or ROS: a fake world behind the session.

The fake graph is an independent model of the world: it keeps where each block is and
refuses what the real world refuses. Each bad request must get its sentence (HTTP 400
through the real server) and leave both the session and the fake world unchanged.
"""
from __future__ import annotations

import contextlib
import json
import threading
import urllib.error
import urllib.request

import numpy as np
import pytest

from pbd_sim.console.images import ImageStore, png_bytes, top_view_pixels
from pbd_sim.console.server import ConsoleServer
from pbd_sim.console.teaching_session import TeachingSession
from pbd_sim.matching_task import demonstrate, PAPER_TASK, scene_from_seed


class FakeGraph:
    """World + observer + executor + learner: the state a request may change, and a call log."""

    def __init__(self):
        self.scene, self.on, self.calls, self.judged = None, {}, [], {}
        self.refuse_next = 0   # how many coming placements to refuse
        self.refusal = ""      # the learner refuses the next answer or retraction with this

    def reset(self, seed=None, scene=None):
        self.calls.append(("reset", seed if scene is None else scene.scene_id))
        self.scene = scene if scene is not None else scene_from_seed(
            PAPER_TASK, seed, scene_id=f"scene-seed{seed}")
        self.on = {}
        return self.scene

    def place(self, block, place):
        self.calls.append(("place", block, place))
        if self.refuse_next:
            self.refuse_next -= 1
            self.on[block] = None      # the real world may leave a refused block anywhere
            return False, f"place {place} is full"
        self.on[block] = place
        return True, f"{block} placed on {place}"

    def finish(self):
        self.calls.append(("finish",))
        return True, "ok", f"demo-{self.scene.scene_id}"

    def judge(self, execution_id, correct, comment, corrections):
        self.calls.append(("judge", execution_id, correct, list(corrections)))
        self.judged[execution_id] = correct
        return True, (f"execution {execution_id} judged" + (
            f"; {len(corrections)} corrections sent as correction-{execution_id}"
            if corrections else ""))

    def _learner(self, call):
        self.calls.append(call)
        refusal, self.refusal = self.refusal, ""
        return (False, refusal) if refusal else (True, f"{call[0]} done")

    def answer(self, question_id, answer):
        return self._learner(("answer", question_id, answer))

    def retract(self, demonstration_id, block_id, restore):
        return self._learner(("retract", demonstration_id, block_id, restore))

    def cancel(self):
        """Cancel as the executor does: how many goals stop (``running`` of them run now)."""
        stopping, self.running = getattr(self, "running", 0), 0
        if stopping:
            self.calls.append(("cancel",))
        return stopping


@contextlib.contextmanager
def serving(session, join_s: float = 30.0):
    """Serve ``session`` on a free port from a thread until the block ends; yield the server."""
    server = ConsoleServer(session, ImageStore(), port=0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield server
    finally:
        server.stop()
        thread.join(timeout=join_s)


@pytest.fixture
def console():
    graph = FakeGraph()
    session = TeachingSession(graph, seed=3)
    with serving(session) as server:
        yield graph, session, server.url


def post(url, action, body=None, raw=None):
    data = raw if raw is not None else json.dumps(body or {}).encode()
    request = urllib.request.Request(url + "api/" + action, data=data, method="POST",
                                     headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(request, timeout=10) as reply:
            return reply.status, json.load(reply)
    except urllib.error.HTTPError as err:
        return err.code, json.load(err)


def state(url):
    with urllib.request.urlopen(url + "api/state", timeout=10) as reply:
        return json.load(reply)


def refused(url, graph, action, body, expected, raw=None):
    """Post a bad request; check its message and that nothing changed anywhere."""
    before_state = {k: v for k, v in state(url).items() if k != "version"}
    before_world = (graph.scene, dict(graph.on), len(graph.calls))
    code, reply = post(url, action, body, raw)
    assert code == 400 and reply["ok"] is False, reply
    assert expected in reply["error"], reply["error"]
    assert {k: v for k, v in state(url).items() if k != "version"} == before_state
    assert (graph.scene, graph.on, len(graph.calls)) == before_world


def test_bad_requests_are_refused_with_a_message_and_change_nothing(console):
    graph, session, url = console
    refused(url, graph, "move", {"block": "b0", "place": "p0"}, "no demonstration in progress")
    refused(url, graph, "finish", {}, "no demonstration in progress")
    refused(url, graph, "judge", {"execution_id": "exec-1", "correct": True},
            "unknown execution 'exec-1' (known: none yet)")

    assert post(url, "new_scene")[0] == 200
    scene = graph.scene
    assert state(url)["scene"]["scene_id"] == scene.scene_id == "scene-seed3"
    target = demonstrate(scene, PAPER_TASK)
    first, second, *_ = target.items()
    session.on_scene(scene, stamp=10)   # the world's scene message arrives

    refused(url, graph, "finish", {}, "no block has been placed yet")
    refused(url, graph, "undo", {}, "nothing to undo")
    refused(url, graph, "move", {"block": "b0", "place": "p7"}, "there is no place 'p7'")
    refused(url, graph, "move", {"block": "b9", "place": "p0"}, "there is no block 'b9'")
    refused(url, graph, "move", {"block": 3, "place": "p0"}, "needs a block id and a place id")
    refused(url, graph, "move", None, "not JSON", raw=b"{block")
    refused(url, graph, "move", None, "must be a JSON object", raw=b"[1, 2]")

    assert post(url, "move", {"block": first[0], "place": first[1]})[0] == 200
    assert graph.on == {first[0]: first[1]}
    refused(url, graph, "move", {"block": first[0], "place": second[1]},
            f"{first[0]} is already on {first[1]}")
    refused(url, graph, "finish", {}, "place every block first; not placed: ")

    # A move the world refuses is reported and undone: the world is back as it was.
    graph.refuse_next = 1
    code, reply = post(url, "move", {"block": second[0], "place": second[1]})
    assert code == 400 and "the world refused the move: place" in reply["error"]
    assert graph.on == {first[0]: first[1]}
    assert state(url)["moves"] == [{"block": first[0], "place": first[1]}]


def test_undo_reloads_the_scene_and_replays_the_other_moves(console):
    graph, session, url = console
    post(url, "new_scene")
    session.on_scene(graph.scene, stamp=10)
    moves = list(demonstrate(graph.scene, PAPER_TASK).items())[:3]
    for block, place in moves:
        post(url, "move", {"block": block, "place": place})
    del graph.calls[:]
    code, reply = post(url, "undo")
    assert code == 200 and reply["message"] == f"undid {moves[2][0]} -> {moves[2][1]}"
    assert graph.calls == ([("reset", graph.scene.scene_id)]
                           + [("place", b, q) for b, q in moves[:2]])
    assert graph.on == dict(moves[:2])
    assert [(m["block"], m["place"]) for m in state(url)["moves"]] == moves[:2]


def test_finish_then_execution_then_judgment_then_a_new_scene(console):
    graph, session, url = console
    post(url, "new_scene")
    session.on_scene(graph.scene, stamp=10)
    for block, place in demonstrate(graph.scene, PAPER_TASK).items():
        post(url, "move", {"block": block, "place": place})
    code, reply = post(url, "finish")
    assert code == 200 and state(url)["phase"] == "waiting"
    refused(url, graph, "new_scene", {}, "still working on demonstration demo-scene-seed3")
    refused(url, graph, "move", {"block": "b0", "place": "p0"}, "still working on")

    session.on_model({"revision": 4, "last_demonstration_id": "demo-scene-seed3",
                      "has_tree": True})
    assert state(url)["phase"] == "waiting"
    exec_scene = scene_from_seed(PAPER_TASK, 1001, scene_id="scene-seed1001")
    graph.scene = exec_scene
    session.on_scene(exec_scene, stamp=20)
    session.on_execution({"execution_id": "exec-1", "scene_id": exec_scene.scene_id,
                          "model_revision": 4, "success": True, "message": "5/5 blocks placed",
                          "placements": []})
    shown = state(url)
    assert shown["phase"] == "judging" and shown["pending_execution"] == "exec-1"
    refused(url, graph, "judge", {"execution_id": "exec-1", "correct": "yes"},
            "needs correct: true or false")
    code, reply = post(url, "judge", {"execution_id": "exec-1", "correct": False})
    assert code == 200 and "judged wrong" in reply["message"]
    assert graph.judged == {"exec-1": False}
    # the next scene is loaded (seed 3 + 1) and the execution cannot be judged again
    after = state(url)
    assert after["phase"] == "demonstrating" and graph.scene.scene_id == "scene-seed4"
    refused(url, graph, "judge", {"execution_id": "exec-1", "correct": True},
            "execution exec-1 was already judged wrong")


def test_a_model_with_an_open_question_is_waited_on_until_the_answer(console):
    """
    The robot asks before it acts: the page says which question to answer.

    Then it waits for the execution of the model that follows the answer.
    """
    graph, session, url = console
    post(url, "new_scene")
    session.on_scene(graph.scene, stamp=10)
    for block, place in demonstrate(graph.scene, PAPER_TASK).items():
        post(url, "move", {"block": block, "place": place})
    post(url, "finish")
    session.on_model({"revision": 4, "last_demonstration_id": "demo-scene-seed3", "has_tree": True,
                      "open_question_id": "question-001"})
    shown = state(url)
    assert shown["phase"] == "waiting"
    assert "the robot asks question-001 before it acts" in shown["notice"]
    session.on_model({"revision": 5, "last_demonstration_id": "demo-scene-seed3", "has_tree": True,
                      "open_question_id": ""})
    session.on_execution({"execution_id": "exec-1", "scene_id": "scene-seed1001",
                          "model_revision": 5, "success": True, "message": "5/5 blocks placed",
                          "placements": []})
    assert state(url)["phase"] == "judging"


def test_the_page_and_its_files_are_served_and_nothing_else(console):
    _, _, url = console
    with urllib.request.urlopen(url, timeout=10) as reply:
        page = reply.read().decode()
    assert '<script src="/static/console.js"' in page and "http" not in page.replace(
        "http-equiv", "")   # nothing from the internet
    for name in ("console.js", "console.css"):
        with urllib.request.urlopen(url + "static/" + name, timeout=10) as reply:
            assert reply.status == 200
    for bad in ("static/../session.py", "static/%2e%2e/session.py", "image/12.png", "nope"):
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(url + bad, timeout=10)
        assert err.value.code == 404


def test_projected_pixels_fall_on_the_rendered_objects():
    """A pixel top_view_pixels gives for a block differs from the empty table's pixel."""
    from pbd_sim.world import TabletopWorld

    scene = scene_from_seed(PAPER_TASK, 5)
    w, h = 320, 200
    with TabletopWorld() as world:
        world.load_scene(scene)
        full = world.render("top", w, h)
        points = [world.block_pose(b.id)[0] for b in scene.blocks]
        points += [(*world.place_center(q.id), 0.0) for q in scene.places]
        world.load_scene(scene.__class__(scene.scene_id, scene.seed, (), ()))
        empty = world.render("top", w, h)
    uv = top_view_pixels(np.array(points), w, h)
    for (u, v) in uv:
        assert 0 <= u < w and 0 <= v < h
        assert np.abs(full[int(v), int(u)].astype(int) - empty[int(v), int(u)]).sum() > 30


def test_png_bytes_round_trip():
    from PIL import Image
    import io

    rgb = np.random.default_rng(0).integers(0, 256, size=(7, 5, 3), dtype=np.uint8)
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(png_bytes(rgb)))), rgb)


def test_the_next_scene_is_the_robots_proposal_once(console):
    graph, session, url = console
    proposal = scene_from_seed(PAPER_TASK, 77, scene_id="proposal-1")
    session.on_proposal(proposal)
    assert state(url)["proposal"]["scene_id"] == "proposal-1"
    code, reply = post(url, "new_scene")
    assert code == 200 and "the robot's proposal" in reply["message"]
    assert graph.calls[-1] == ("reset", "proposal-1") and graph.scene == proposal
    post(url, "new_scene")   # the proposal was used: back to the console's seeds
    assert graph.calls[-1] == ("reset", 3) and state(url)["proposal"]["used"] is True


def test_a_verdict_given_elsewhere_shows_and_blocks_a_second_one(console):
    graph, session, url = console
    session.on_execution({"execution_id": "exec-7", "scene_id": "s", "model_revision": 1,
                          "success": True, "message": "", "placements": []})
    assert state(url)["pending_execution"] == "exec-7"
    session.on_judgment("exec-7", True, "from pbd judge")    # the judgments topic
    shown = state(url)
    assert shown["pending_execution"] is None
    assert shown["executions"][0]["verdict"] == {"correct": True, "comment": "from pbd judge"}
    refused(url, graph, "judge", {"execution_id": "exec-7", "correct": False},
            "execution exec-7 was already judged correct")


def test_only_local_json_requests_may_act(console):
    graph, _, url = console
    calls = len(graph.calls)
    form = urllib.request.Request(url + "api/new_scene", data=b"x=1", method="POST",
                                  headers={"Content-Type": "application/x-www-form-urlencoded"})
    rebound = urllib.request.Request(url + "api/new_scene", data=b"{}", method="POST",
                                     headers={"Content-Type": "application/json",
                                              "Host": "evil.example:8080"})
    for request, code in ((form, 415), (rebound, 403)):
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(request, timeout=10)
        assert err.value.code == code
    assert len(graph.calls) == calls and state(url)["scene"] is None


# ---------------------------------------------------------------- questions, history, corrections

PLACEMENT_QUESTION = {"question_id": "question-002", "kind": "placement",
                      "text": "In demonstration demo-s you put b0 on p2; everything else says "
                              "p1. Was that a mistake?", "reason": "suspected",
                      "feature": "", "demonstration_id": "demo-s", "block_id": "b0",
                      "place_id": "p2", "suggested_place_id": "p1", "confidence": 0.9}


def test_answers_are_checked_against_the_open_question(console):
    graph, session, url = console
    refused(url, graph, "answer", {"question_id": "question-001", "answer": "yes"},
            "the robot asks nothing now: there is no open question")
    session.on_question(PLACEMENT_QUESTION)
    shown = state(url)["question"]
    assert shown["answers"] == ["mistake", "intended", "skip"] and state(url)["can"]["answer"]
    refused(url, graph, "answer", {"question_id": "question-001", "answer": "mistake"},
            "question 'question-001' is not open (the robot asks question-002)")
    refused(url, graph, "answer", {"question_id": "question-002", "answer": "yes"},
            "'yes' does not answer question-002: answer mistake, intended, skip")
    # the learner's refusal is shown, and nothing changed here
    graph.refusal = "no open question question-002 (open: question-003)"
    code, reply = post(url, "answer", {"question_id": "question-002", "answer": "mistake"})
    assert code == 400 and reply["error"] == ("the robot refused the answer: no open question "
                                              "question-002 (open: question-003)")
    assert state(url)["question"]["question_id"] == "question-002"
    code, reply = post(url, "answer", {"question_id": "question-002", "answer": "mistake"})
    assert code == 200 and reply["message"] == "question-002 answered mistake: answer done"
    assert graph.calls[-1] == ("answer", "question-002", "mistake")
    # answered: not answered twice before the learner's next question arrives
    refused(url, graph, "answer", {"question_id": "question-002", "answer": "mistake"},
            "there is no open question")
    session.on_question(dict(PLACEMENT_QUESTION, question_id="question-003", kind="feature",
                             feature="place.size", text="Does place.size matter?"))
    assert state(url)["question"]["answers"] == ["yes", "no", "skip"]
    session.on_question(None)
    assert state(url)["question"] is None and not state(url)["can"]["answer"]


HISTORY = [{"demonstration_id": "demo-a", "instructor": "human", "scene_id": "a",
            "retracted": False,
            "placements": [{"block_id": "b0", "place_id": "p1", "retracted": False,
                            "suspected": False, "suggested_place_id": "", "confidence": 0.0,
                            "answer": ""}]}]


def test_retractions_name_a_stored_demonstration_and_wait_for_the_robot(console):
    graph, session, url = console
    refused(url, graph, "retract", {"demonstration_id": "demo-a"},
            "unknown demonstration 'demo-a' (known: none yet)")
    session.on_history(HISTORY)
    assert state(url)["demonstration_history"] == HISTORY
    refused(url, graph, "retract", {"demonstration_id": "demo-x"},
            "unknown demonstration 'demo-x' (known: demo-a)")
    refused(url, graph, "retract", {"demonstration_id": "demo-a", "block": "b7"},
            "demonstration demo-a has no block 'b7' (blocks: b0)")
    refused(url, graph, "retract", {"demonstration_id": "demo-a", "restore": "yes"},
            "restore: true or false")
    code, reply = post(url, "retract", {"demonstration_id": "demo-a"})
    assert code == 200 and reply["message"] == "retract done"
    assert graph.calls[-1] == ("retract", "demo-a", "", False)
    graph.refusal = "demo-a was never retracted: nothing to restore"
    code, reply = post(url, "retract", {"demonstration_id": "demo-a", "block": "b0",
                                        "restore": True})
    assert code == 400 and reply["error"] == ("the robot refused: demo-a was never retracted: "
                                              "nothing to restore")
    assert graph.calls[-1] == ("retract", "demo-a", "b0", True)

    # Not during a demonstration with moves, nor while the robot works on one.
    post(url, "new_scene")
    session.on_scene(graph.scene, stamp=10)
    moves = list(demonstrate(graph.scene, PAPER_TASK).items())
    post(url, "move", {"block": moves[0][0], "place": moves[0][1]})
    refused(url, graph, "retract", {"demonstration_id": "demo-a"},
            "cannot change the demonstrations during a demonstration")
    for block, place in moves[1:]:
        post(url, "move", {"block": block, "place": place})
    post(url, "finish")
    refused(url, graph, "retract", {"demonstration_id": "demo-a"},
            "the robot is still working on demo-scene-seed3")


def _judging(graph, session, url):
    """
    Show an execution of a fake model in scene seed 1001 in the world: exec-1.

    There the robot put b0 on a wrong place and left b1 where it was.
    """
    post(url, "new_scene")
    session.on_scene(graph.scene, stamp=10)
    for block, place in demonstrate(graph.scene, PAPER_TASK).items():
        post(url, "move", {"block": block, "place": place})
    post(url, "finish")
    session.on_model({"revision": 4, "last_demonstration_id": "demo-scene-seed3",
                      "has_tree": True})
    scene = scene_from_seed(PAPER_TASK, 1001, scene_id="scene-seed1001")
    right = demonstrate(scene, PAPER_TASK)
    robot = dict(right, b0=next(q.id for q in scene.places if q.id != right["b0"]))
    session.on_scene(scene, stamp=20)
    session.on_execution({"execution_id": "exec-1", "scene_id": scene.scene_id,
                          "model_revision": 4, "success": True, "message": "4/5 blocks placed",
                          "placements": [{"block_id": b, "place_id": q, "decision": "unique",
                                          "confidence": 1.0, "moved": b != "b1", "error": ""}
                                         for b, q in robot.items()]})
    return scene, right, robot


def test_corrections_are_checked_and_kept_until_the_verdict(console):
    graph, session, url = console
    scene, right, robot = _judging(graph, session, url)
    shown = state(url)
    assert shown["phase"] == "judging" and shown["can"]["correct"]
    assert shown["scene"]["correcting"] == "exec-1"
    assert {b["id"]: b["on"] for b in shown["scene"]["blocks"]} == dict(robot, b1=None)
    refused(url, graph, "correct", {"execution_id": "exec-9", "block": "b0", "place": "p0"},
            "unknown execution 'exec-9' (known: exec-1)")
    refused(url, graph, "correct", {"execution_id": "exec-1", "block": "b9", "place": "p0"},
            "there is no block 'b9' in scene scene-seed1001")
    refused(url, graph, "correct", {"execution_id": "exec-1", "block": "b0", "place": "p9"},
            "there is no place 'p9' in scene scene-seed1001")
    refused(url, graph, "correct", {"execution_id": "exec-1", "block": "b0", "place": robot["b0"]},
            f"the robot put b0 on {robot['b0']}: a correction names the place where it belongs")
    refused(url, graph, "clear_corrections", {"execution_id": "exec-1"},
            "no corrections of exec-1 to clear")

    code, reply = post(url, "correct",
                       {"execution_id": "exec-1", "block": "b0", "place": right["b0"]})
    assert code == 200 and reply["message"].startswith(f"b0 belongs on {right['b0']}")
    assert graph.calls[-1][0] == "finish"          # the world was not touched
    refused(url, graph, "judge", {"execution_id": "exec-1", "correct": True},
            f"cannot judge exec-1 correct: you moved b0 to {right['b0']}")
    assert post(url, "clear_corrections", {"execution_id": "exec-1"})[0] == 200
    assert state(url)["executions"][0]["corrections"] == {}
    # a block the robot left in place may be corrected; correcting one again replaces it
    other = next(q.id for q in scene.places if q.id not in (right["b0"], robot["b0"]))
    for block, place in (("b1", right["b1"]), ("b0", other), ("b0", right["b0"])):
        assert post(url, "correct",
                    {"execution_id": "exec-1", "block": block, "place": place})[0] == 200
    assert state(url)["executions"][0]["corrections"] == {"b1": right["b1"], "b0": right["b0"]}


def test_wrong_sends_the_corrections_and_waits_for_what_the_robot_learns_from_them(console):
    graph, session, url = console
    scene, right, robot = _judging(graph, session, url)
    post(url, "correct", {"execution_id": "exec-1", "block": "b0", "place": right["b0"]})
    code, reply = post(url, "judge", {"execution_id": "exec-1", "correct": False})
    assert code == 200 and "1 corrections sent as correction-exec-1" in reply["message"]
    assert graph.calls[-1] == ("judge", "exec-1", False, [("b0", right["b0"])])
    # no new scene: the robot executes the model learnt from the correction first
    shown = state(url)
    assert shown["phase"] == "waiting" and shown["awaiting"] == "correction-exec-1"
    assert graph.calls[-1][0] == "judge"
    session.on_model({"revision": 5, "last_demonstration_id": "correction-exec-1",
                      "has_tree": True})
    session.on_execution({"execution_id": "exec-2", "scene_id": "scene-seed1002",
                          "model_revision": 5, "success": True, "message": "5/5 blocks placed",
                          "placements": []})
    assert state(url)["phase"] == "judging" and state(url)["pending_execution"] == "exec-2"


def test_the_progress_line_follows_the_feedback_and_stop_cancels(console):
    graph, session, url = console
    refused(url, graph, "stop", {}, "nothing to stop: the robot is not executing")
    step = {"execution_id": "exec-1", "model_revision": 1, "index": 2, "total": 5,
            "block_id": "b1", "place_id": "p3", "phase": "carry"}
    session.on_progress(step)
    assert state(url)["progress"] == dict(step, stopping=False) and state(url)["can"]["stop"]
    # the executor answers that nothing runs any more (it just ended): refused, unchanged
    refused(url, graph, "stop", {}, "nothing to stop: the execution has just ended")
    graph.running = 1
    code, reply = post(url, "stop")
    assert code == 200 and "stopping exec-1 after the current block (b1)" in reply["message"]
    assert graph.calls[-1] == ("cancel",) and state(url)["progress"]["stopping"]
    assert not state(url)["can"]["stop"]
    session.on_progress(dict(step, phase="release"))
    assert state(url)["progress"]["stopping"]        # still stopping, at the next feedback
    session.on_execution({"execution_id": "exec-1", "scene_id": "s", "model_revision": 1,
                          "success": False, "message": "canceled after 3/5 blocks",
                          "placements": []})
    assert state(url)["progress"] is None
    session.on_progress(dict(step, phase="done"))    # a late feedback of a reported one
    assert state(url)["progress"] is None
