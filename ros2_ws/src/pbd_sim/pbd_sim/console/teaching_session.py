"""
The teaching console's state: what the world shows, the instructor's moves, the robot's view.

One :class:`TeachingSession` serves every open page. Requests (move, undo, finish, new
scene, correct, judge, answer, retract) are checked before anything is touched
(:mod:`pbd_sim.console.request_checks`); a refused request raises :class:`ConsoleError`
with the sentence the page shows, and changes nothing. They run one at a time (an action
lock), so two tabs cannot interleave half-done moves. What arrives from the graph (scene,
placements, model, executions, judgments, proposal, pictures) is recorded under a short
state lock, so it never waits for a running action; what the world shows is kept in a
:class:`~pbd_sim.console.shown_world.ShownWorld`. :meth:`TeachingSession.snapshot` is the
page's document (:mod:`pbd_sim.console.page_view` builds it).

The session talks to the graph through ``graph``, a
:class:`~pbd_sim.console.console_graph.ConsoleGraph` (the node's clients, or a test's fake).

Undo reloads the demonstration scene and replays the remaining moves: the observer
treats every scene message as a reload and keeps only the placements made after it.
A move the world refuses is undone the same way, so the world always matches ``moves``.

While the robot executes, the executor's action feedback is the ``progress`` line
(block i of n, the block, its place, the arm's phase); Stop cancels the execution, which
ends after the current block with a report like any other (it can be judged).

Corrections are kept here, per execution, until the verdict: the person marks where
misplaced blocks of the robot's execution belong (the world is not touched), and Wrong
sends them with the judgment. The executor turns them into a demonstration of their
own (:func:`pbd_sim.matching_task.correction_id`), so after such a verdict the page
waits for the robot's execution of what it learnt from them, as after Finish, instead
of loading a new scene (which that execution would replace).
"""
from __future__ import annotations

from collections import deque, OrderedDict
import threading
import time
from typing import Callable

from pbd_learner.questions import ANSWERS

from .console_graph import ConsoleGraph, GraphError
from .page_view import CAMERA_FRAMES_KEPT, LOW_CONFIDENCE, page_view
from .request_checks import ConsoleError, RequestChecks
from .shown_world import ShownWorld
from ..matching_task import correction_id, Scene


class TeachingSession(RequestChecks):
    """Shared state of the console; see the module docstring."""

    def __init__(self, graph: ConsoleGraph, *, seed: int = 1, wait_timeout: float = 300.0,
                 history: int = 20, clock: Callable[[], float] = time.monotonic,
                 low_confidence: float = LOW_CONFIDENCE):
        self.graph = graph
        self.low_confidence = float(low_confidence)   # a reading scored below is uncertain
        self.seed = int(seed)
        self.wait_timeout = wait_timeout
        self.history = history
        self.clock = clock
        self._action = threading.Lock()       # one request at a time
        self._state = threading.RLock()       # short: guards every field below
        self._listeners: list[Callable[[], None]] = []
        self.version = 0
        self.world = ShownWorld(history)   # its scene, recent scenes, pictures, pixels
        # the demonstration
        self.demo_scene: Scene | None = None
        self.moves: list[tuple[str, str]] = []
        self.seeded_scenes = 0                   # scenes sampled from seed + k so far
        self.demonstrated: list[str] = []        # demonstration ids sent from here
        self.awaiting: str | None = None         # demonstration id the robot is working on
        self.awaiting_since, self.awaiting_revision = 0.0, None   # since when; its model
        # the robot
        self.model: dict | None = None
        self.proposal: Scene | None = None
        self.used_proposals: set[str] = set()
        self.executions: OrderedDict[str, dict] = OrderedDict()
        self.progress: dict | None = None      # the running execution's feedback (None: idle)
        self.question: dict | None = None      # the learner's open question (None: none)
        self.demonstration_history: list[dict] = []   # the learner's stored demonstrations
        # what the robot sees: the camera's newest frames ((key, (w, h)), newest last) and
        # the perception node's newest detections ({"stamp": key, "objects": [...]})
        self.camera_frames: deque = deque(maxlen=CAMERA_FRAMES_KEPT)
        self.detections: dict | None = None
        self.notice = ""

    # ------------------------------------------------------------------ listeners
    def add_listener(self, callback: Callable[[], None]) -> None:
        """Call ``callback()`` after every change (the server pushes a new snapshot)."""
        self._listeners.append(callback)

    def _changed(self) -> None:
        with self._state:
            self.version += 1
        for callback in list(self._listeners):
            callback()

    # ------------------------------------------------------------------ phase
    def phase(self) -> str:
        """
        Return the moment: no_scene, demonstrating, waiting (for the robot) or judging.

        Call it under the state lock.
        """
        # A robot that never executes (a node died) must not lock the page forever.
        if self.awaiting is not None and self.clock() - self.awaiting_since > self.wait_timeout:
            self.notice = (f"no execution of demonstration {self.awaiting} within "
                           f"{self.wait_timeout:.0f} s; you may start a new scene")
            self.awaiting = None
        if self.awaiting is not None:
            return "waiting"
        if (self.demo_scene is not None and self.world.scene is not None
                and self.world.scene.scene_id == self.demo_scene.scene_id
                and self.demo_scene.scene_id not in self._demonstrated_scenes()):
            return "demonstrating"
        if self.unjudged():
            return "judging"
        return "no_scene"

    def _demonstrated_scenes(self) -> set[str]:
        return {d.removeprefix("demo-") for d in self.demonstrated}

    def unjudged(self) -> list[str]:
        """Return the ids of the executions that await their verdict, oldest first."""
        return [k for k, e in self.executions.items() if e["verdict"] is None]

    # ------------------------------------------------------------------ actions
    def move(self, block_id, place_id) -> str:
        """Put a block on a place (the instructor's hand); returns what happened."""
        with self._action:
            self.check_move(block_id, place_id)
            ok, message = self.graph.place(block_id, place_id)
            if not ok:
                self._restore(self.moves)   # the world may have left it anywhere
                raise ConsoleError(f"the world refused the move: {message}")
            return self._moved(self.moves + [(block_id, place_id)],
                               f"{block_id} placed on {place_id}")

    def undo(self) -> str:
        with self._action:
            self.check_undo()
            keep = self.moves[:-1]
            block, place = self.moves[-1]
            self._restore(keep)
            return self._moved(keep, f"undid {block} -> {place}")

    def _moved(self, moves: list[tuple[str, str]], notice: str) -> str:
        """Record that the world shows the demonstration's ``moves`` now."""
        with self._state:
            self.moves, self.notice = moves, notice
        self._changed()
        return notice

    def finish(self) -> str:
        with self._action:
            self.check_finish()
            ok, message, demo_id = self.graph.finish()
            if not ok:
                raise ConsoleError(f"the observer refused the demonstration: {message}")
            with self._state:
                self.demonstrated.append(demo_id)
                self._await(demo_id)
                self.notice = f"demonstration {demo_id} sent: {message}"
            self._changed()
            return self.notice

    def _await(self, demonstration_id: str) -> None:
        """Wait for the robot's execution of the model learnt from ``demonstration_id``."""
        self.awaiting, self.awaiting_since = demonstration_id, self.clock()
        self.awaiting_revision = None
        # a model for it may already be here (topics race the service answer)
        if self.model is not None and self.model["last_demonstration_id"] == demonstration_id:
            self._model_arrived(self.model)

    def correct(self, execution_id, block_id, place_id) -> str:
        """Mark where a block of the robot's execution belongs (sent with Wrong)."""
        with self._action:
            self.check_correction(execution_id, block_id, place_id)
            with self._state:
                self.executions[execution_id]["corrections"][block_id] = place_id
                self.notice = (f"{block_id} belongs on {place_id}: press Wrong to tell the "
                               f"robot (Clear corrections to take it back)")
            self._changed()
            return self.notice

    def clear_corrections(self, execution_id) -> str:
        with self._action:
            self.check_clear_corrections(execution_id)
            with self._state:
                self.executions[execution_id]["corrections"].clear()
                self.notice = f"corrections of {execution_id} cleared"
            self._changed()
            return self.notice

    def answer(self, question_id, answer) -> str:
        """Answer the robot's open question; the learner's reply is the notice."""
        with self._action:
            self.check_answer(question_id, answer)
            accepted, message = self.graph.answer(question_id, answer)
            if not accepted:
                raise ConsoleError(f"the robot refused the answer: {message}")
            with self._state:
                # The next question (or none) comes on the question topic; until then
                # this one is answered and must not be answered twice.
                if self.question is not None and self.question["question_id"] == question_id:
                    self.question = None
                self.notice = f"{question_id} answered {answer}: {message}"
            self._changed()
            return self.notice

    def retract(self, demonstration_id, block_id="", restore=False) -> str:
        """
        Take a demonstration (or one block of it) back, or restore it.

        The learner relearns and its history topic shows the result.
        """
        with self._action:
            self.check_retract(demonstration_id, block_id, restore)
            accepted, message = self.graph.retract(demonstration_id, block_id, restore)
            if not accepted:
                raise ConsoleError(f"the robot refused: {message}")
            with self._state:
                self.notice = message
            self._changed()
            return self.notice

    def stop(self) -> str:
        """Stop the robot's execution after the current block (the Stop button)."""
        with self._action:
            with self._state:
                running = self.progress
            if running is None:
                raise ConsoleError("nothing to stop: the robot is not executing")
            if not self.graph.cancel():
                raise ConsoleError("nothing to stop: the execution has just ended")
            with self._state:
                if self.progress is not None:
                    self.progress["stopping"] = True
                self.notice = (f"stopping {running['execution_id']} after the current block "
                               f"({running['block_id']})")
            self._changed()
            return self.notice

    def new_scene(self) -> str:
        with self._action:
            self.check_new_scene()
            return self._new_scene()

    def judge(self, execution_id, correct, comment: str = "") -> str:
        with self._action:
            self.check_judge(execution_id, correct)
            corrections = list(self.executions[execution_id]["corrections"].items())
            accepted, message = self.graph.judge(execution_id, correct, str(comment or ""),
                                                 corrections)
            if not accepted:
                raise ConsoleError(f"the judgment was refused: {message}")
            with self._state:
                self._record_verdict(execution_id, correct, comment)
                n = len(self.demonstrated)
                if correct:
                    self.notice = (f"execution {execution_id} judged correct: the robot has "
                                   f"learned the task after {n} demonstration{'s' * (n != 1)}")
                elif corrections:
                    self._await(correction_id(execution_id))
                    self.notice = f"{message}: the robot relearns and executes again"
                else:
                    self.notice = f"execution {execution_id} judged wrong: demonstrate again"
            notice = self.notice
            self._changed()
            # The paper's loop: after the verdict the instructor demonstrates again.
            if self.phase() != "waiting":
                try:
                    self._new_scene()
                except GraphError as err:   # the verdict stands; say why no scene followed
                    notice += f"; the next scene could not be loaded ({err}): press New scene"
                with self._state:
                    self.notice = notice
                self._changed()
            return notice

    def _new_scene(self) -> str:
        with self._state:
            proposal = self.proposal
            use_proposal = (proposal is not None and proposal.scene_id not in self.used_proposals
                            and proposal.scene_id not in self._demonstrated_scenes())
            seed = self.seed + self.seeded_scenes
        if use_proposal:
            scene = self.graph.reset(scene=proposal)
        else:
            scene = self.graph.reset(seed=seed)
        with self._state:
            if use_proposal:
                self.used_proposals.add(proposal.scene_id)
            else:
                self.seeded_scenes += 1
            self.demo_scene, self.moves = scene, []
            self.world.show(scene, None)   # do not wait for the topic to show it
            self.notice = (f"scene {scene.scene_id} loaded"
                           + (" (the robot's proposal)" if use_proposal else ""))
        self._changed()
        return self.notice

    def _restore(self, moves) -> None:
        """Reload the demonstration scene and replay ``moves``; GraphError if that fails."""
        self.graph.reset(scene=self.demo_scene)
        for block, place in moves:
            ok, message = self.graph.place(block, place)
            if not ok:
                raise GraphError(f"could not replay {block} -> {place}: {message}")

    # ------------------------------------------------------------------ from the graph
    def on_scene(self, scene: Scene, stamp: int, poses: dict | None = None,
                 to_pixels: Callable | None = None) -> None:
        """Handle a scene message: the world (re)loaded ``scene`` at ``stamp`` (ns)."""
        with self._state:
            if not self.world.load(scene, stamp, poses, to_pixels):
                return
        self._changed()

    def on_placement(self, scene_id: str, block_id: str, placed_by: str, success: bool,
                     stamp: int, position=None, to_pixels: Callable | None = None) -> None:
        with self._state:
            self.world.placed(scene_id, block_id, placed_by, stamp, position, to_pixels)
        self._changed()

    def on_image(self, key: str, width: int, height: int) -> None:
        """Handle a picture stored under ``key`` (the stamp in ns, as text)."""
        with self._state:
            self.world.picture(key, width, height)
        self._changed()

    def on_camera_frame(self, key: str, width: int, height: int) -> None:
        """Handle a camera frame stored under ``key`` (its stamp in ns, as text)."""
        with self._state:
            if self.camera_frames and int(key) <= int(self.camera_frames[-1][0]):
                return   # the same frame again (sent to a new reader), or an older one
            self.camera_frames.append((key, (int(width), int(height))))
        self._changed()

    def on_detections(self, key: str, objects: list[dict]) -> None:
        """
        Handle the detections of the camera frame stamped ``key``.

        ``objects``: see :func:`pbd_sim.nodes.console_node.detections_view`.
        """
        with self._state:
            self.detections = {"stamp": key, "objects": objects}
        self._changed()

    def on_model(self, model: dict) -> None:
        """Handle a TaskModel as a dict (see :func:`pbd_sim.nodes.console_node.model_view`)."""
        with self._state:
            self.model = model
            if self.awaiting is not None and model["last_demonstration_id"] == self.awaiting:
                self._model_arrived(model)
        self._changed()

    def _model_arrived(self, model: dict) -> None:
        self.awaiting_revision = model["revision"]
        if not model["has_tree"]:
            self.notice = (f"the model after {self.awaiting} has no decision tree: "
                           "nothing to execute")
            self.awaiting = None
        elif any(e["model_revision"] == model["revision"] for e in self.executions.values()):
            self.awaiting = None
        elif model.get("open_question_id"):   # the robot asks before it acts
            self.notice = (f"the robot asks {model['open_question_id']} before it acts: "
                           f"answer it under The robot asks")

    def on_progress(self, progress: dict | None) -> None:
        """
        Show the running execution's feedback, or no progress (None: none runs).

        The feedback as a dict: execution_id, index, total, block_id, place_id, phase.
        """
        with self._state:
            if progress is None:
                self.progress = None
            elif progress["execution_id"] not in self.executions:   # not a late one
                stopping = (self.progress is not None and self.progress["stopping"]
                            and self.progress["execution_id"] == progress["execution_id"])
                self.progress = dict(progress, stopping=stopping)
        self._changed()

    def on_proposal(self, scene: Scene) -> None:
        with self._state:
            self.proposal = scene
        self._changed()

    def on_execution(self, report: dict) -> None:
        """
        Handle an ExecutionReport as a dict.

        Keys: execution_id, scene_id, model_revision, success, message, placements: [{block_id,
        place_id, decision, confidence, moved, error}].
        """
        with self._state:
            if report["execution_id"] in self.executions:
                return   # latched and re-delivered
            running = self.progress
            if running is not None and running["execution_id"] == report["execution_id"]:
                self.progress = None
            self.executions[report["execution_id"]] = dict(report, verdict=None,
                                                           corrections={},
                                                           received=self.clock())
            while len(self.executions) > self.history:
                self.executions.popitem(last=False)
            if self.awaiting is not None and report["model_revision"] == self.awaiting_revision:
                self.awaiting = None
        self._changed()

    def on_judgment(self, execution_id: str, correct: bool, comment: str) -> None:
        """Handle a verdict given anywhere (this page, another tab, ``pbd judge``)."""
        with self._state:
            if (execution_id in self.executions
                    and self.executions[execution_id]["verdict"] is None):
                self._record_verdict(execution_id, correct, comment)
        self._changed()

    def _record_verdict(self, execution_id, correct, comment) -> None:
        self.executions[execution_id]["verdict"] = {"correct": bool(correct),
                                                    "comment": str(comment or "")}

    def on_question(self, question: dict | None) -> None:
        """
        Handle the learner's open question, None when none is open.

        The question is a dict (see :func:`pbd_sim.nodes.console_node.question_view`: question_id,
        kind, text, reason, the placement's fields). The answers the page offers are the learner's
        own for that kind.
        """
        with self._state:
            self.question = None if question is None else dict(
                question, answers=list(ANSWERS[question["kind"]]))
        self._changed()

    def on_history(self, demonstrations: list[dict]) -> None:
        """
        Handle the learner's stored demonstrations.

        See :func:`pbd_sim.nodes.console_node.history_view`.
        """
        with self._state:
            self.demonstration_history = list(demonstrations)
        self._changed()

    # ------------------------------------------------------------------ the page
    def snapshot(self, has_image: Callable[[str], bool] = lambda key: True) -> dict:
        """Everything a page shows, JSON-able (see :func:`pbd_sim.console.page_view.page_view`)."""
        with self._state:
            return page_view(self, has_image)
