"""
Scenarios of the teaching console, each a list of (label, page view) at chosen moments.

A scenario drives a real :class:`TeachingSession` against the fake world and learner of
test_console_requests.py (no HTTP, no DDS) and asks ``view(session, has_image)`` for the
page's document at each moment. tests/console/page_views.jsonl holds the documents the
console sent before its view-building left ``TeachingSession`` (captured at commit c4aa241
with ``TeachingSession.snapshot``); test_page_view.py replays the scenarios with
:func:`pbd_sim.console.page_view.page_view` and wants the same JSON text, key order
included, since that is what the page's script reads.

The scenarios follow test_console_requests.py (a demonstration with a move the world
refuses and an undo, the wait, the robot's question, an execution with a wrong and an
unmoved block, corrections, Wrong, a verdict given elsewhere, the proposal, the wait
that times out, Stop) and add what those tests do not look at: the pictures (keys,
size, pixels of every object, a picture resized) and which pictures the store still has.
"""
from __future__ import annotations

from pbd_sim.console.teaching_session import ConsoleError, TeachingSession
from pbd_sim.matching_task import demonstrate, PAPER_TASK, scene_from_seed
from test_console_requests import FakeGraph, HISTORY, PLACEMENT_QUESTION


def to_pixels(points, width, height):
    """Stand in for the camera: table x, y (m) to pixels (any mapping does here)."""
    return [(width * (0.5 + p[0]) + 0.04321, height * (0.5 - p[1]) - 0.0678) for p in points]


def poses(scene):
    """Give every object of ``scene`` a position, none two alike."""
    objects = [*scene.blocks, *scene.places]
    return {o.id: (0.1 * k - 0.3 + 0.00123, 0.07 * k - 0.2, 0.02) for k, o in enumerate(objects)}


class Clock:
    """A clock the scenario sets (the wait's timeout without waiting)."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def model(revision, demonstration_id, question_id=""):
    """Make a TaskModel as the console node gives it (see console_node.model_view)."""
    return {"revision": revision, "last_demonstration_id": demonstration_id, "has_tree": True,
            "open_question_id": question_id, "n_demonstrations": revision - 3,
            "subset": [{"feature": "object.size", "score": 0.5},
                       {"feature": "place.size", "score": None}],
            "train_accuracy": 1.0, "test_accuracy": None}


def execution(execution_id, scene, revision, robot, unmoved=(), message="5/5 blocks placed"):
    """Make the ExecutionReport of the robot putting each block of ``robot`` on its place."""
    return {"execution_id": execution_id, "scene_id": scene.scene_id if scene else "gone",
            "model_revision": revision, "success": True, "message": message,
            "placements": [{"block_id": b, "place_id": q, "decision": "unique",
                            "confidence": 1.0, "moved": b not in unmoved, "error": ""}
                           for b, q in robot.items()]}


def teach_correct_and_judge(view):
    """Demonstrate, answer the robot, correct its execution, press Wrong, judge a second one."""
    graph, clock = FakeGraph(), Clock()
    session = TeachingSession(graph, seed=3, clock=clock)
    shown = [("nothing yet", view(session, lambda key: True))]
    session.on_image("5", 320, 200)
    session.new_scene()
    shown.append(("a scene loaded, its message not yet here", view(session, lambda key: True)))
    scene = graph.scene
    session.on_scene(scene, 10, poses(scene), to_pixels)
    moves = list(demonstrate(scene, PAPER_TASK).items())
    for k, (block, place) in enumerate(moves[:3]):
        session.move(block, place)
        session.on_placement(scene.scene_id, block, "human", True, 11 + k,
                             (0.01 * k, 0.2, 0.02), to_pixels)
    graph.refuse_next = 1
    try:
        session.move(*moves[3])
    except ConsoleError:   # the world refused it: the session undid it
        pass
    shown.append(("three moves, a fourth refused", view(session, lambda key: True)))
    session.undo()
    session.on_image("12", 320, 200)
    shown.append(("one undone", view(session, lambda key: True)))
    for block, place in moves[2:]:
        session.move(block, place)
    session.finish()
    shown.append(("waiting for the robot", view(session, lambda key: True)))
    session.on_history(HISTORY)
    session.on_model(model(4, "demo-scene-seed3", "question-002"))
    session.on_question(PLACEMENT_QUESTION)
    shown.append(("the robot asks first", view(session, lambda key: True)))
    session.answer("question-002", "mistake")
    session.on_question(None)
    session.on_model(model(5, "demo-scene-seed3"))
    exec_scene = scene_from_seed(PAPER_TASK, 1001, scene_id="scene-seed1001")
    right = demonstrate(exec_scene, PAPER_TASK)
    robot = dict(right, b0=next(q.id for q in exec_scene.places if q.id != right["b0"]))
    session.on_scene(exec_scene, 20, poses(exec_scene), to_pixels)
    session.on_image("21", 640, 400)   # a bigger picture: every pixel is computed again
    session.on_progress({"execution_id": "exec-1", "model_revision": 5, "index": 2, "total": 5,
                         "block_id": "b1", "place_id": right["b1"], "phase": "carry"})
    shown.append(("the robot executes", view(session, lambda key: True)))
    session.on_placement(exec_scene.scene_id, "b0", "robot", True, 30,
                         (0.3, -0.1, 0.02), to_pixels)
    session.on_execution(execution("exec-1", exec_scene, 5, robot, unmoved=("b1",),
                                   message="4/5 blocks placed"))
    shown.append(("to judge, its after picture gone", view(session, lambda key: key != "30")))
    session.correct("exec-1", "b0", right["b0"])
    session.correct("exec-1", "b1", right["b1"])
    shown.append(("two blocks corrected", view(session, lambda key: True)))
    session.judge("exec-1", False)
    shown.append(("Wrong with corrections: waiting", view(session, lambda key: key == "20")))
    session.on_model(model(6, "correction-exec-1"))
    session.on_execution(execution("exec-2", None, 6, right))
    shown.append(("an execution of a scene no longer kept", view(session, lambda key: False)))
    session.on_judgment("exec-2", True, "from pbd judge")
    shown.append(("judged correct elsewhere", view(session, lambda key: True)))
    return shown


def proposal_and_timeout(view):
    """Take the robot's proposal as the next scene once; time out a robot that never executes."""
    graph, clock = FakeGraph(), Clock()
    session = TeachingSession(graph, seed=3, clock=clock, wait_timeout=60.0)
    proposal = scene_from_seed(PAPER_TASK, 77, scene_id="proposal-1")
    session.on_proposal(proposal)
    shown = [("a proposal", view(session, lambda key: True))]
    session.new_scene()
    session.on_scene(proposal, 10)
    shown.append(("the proposal is the scene", view(session, lambda key: True)))
    for block, place in demonstrate(proposal, PAPER_TASK).items():
        session.move(block, place)
    session.finish()
    clock.now += 61.0
    shown.append(("no execution in time", view(session, lambda key: True)))
    session.new_scene()
    shown.append(("back to the seeds, the proposal used", view(session, lambda key: True)))
    return shown


def stop(view):
    """Press Stop: the progress line says stopping until the execution's report arrives."""
    graph = FakeGraph()
    session = TeachingSession(graph, seed=3, clock=Clock())
    step = {"execution_id": "exec-1", "model_revision": 1, "index": 2, "total": 5,
            "block_id": "b1", "place_id": "p3", "phase": "carry"}
    session.on_progress(step)
    shown = [("executing", view(session, lambda key: True))]
    graph.running = 1
    session.stop()
    session.on_progress(dict(step, phase="release"))
    shown.append(("stopping", view(session, lambda key: True)))
    session.on_execution({"execution_id": "exec-1", "scene_id": "s", "model_revision": 1,
                          "success": False, "message": "canceled after 3/5 blocks",
                          "placements": []})
    shown.append(("stopped", view(session, lambda key: True)))
    return shown


SCENARIOS = {f.__name__: f for f in (teach_correct_and_judge, proposal_and_timeout, stop)}
