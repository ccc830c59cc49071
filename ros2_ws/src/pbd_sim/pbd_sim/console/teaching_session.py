"""
The teaching console's state: what the world shows, the instructor's moves, the robot's view.

One :class:`TeachingSession` serves every open page. Requests (move, undo, finish, new
scene, correct, judge, answer, retract) are checked before anything is touched; a refused
request raises
:class:`ConsoleError` with the sentence the page shows, and changes nothing. They run one
at a time (an action lock), so two tabs cannot interleave half-done moves. What arrives
from the graph (scene, placements, model, executions, judgments, proposal, pictures) is
recorded under a short state lock, so it never waits for a running action.

The session talks to the graph through ``graph``, any object with

    reset(seed=None, scene=None) -> Scene    sample scene ``seed``, or load ``scene``
    place(block_id, place_id) -> (ok, message)    the instructor's move (by hand)
    finish() -> (ok, message, demonstration_id)   the finish button
    judge(execution_id, correct, comment, corrections) -> (accepted, message)
        corrections: [(block_id, place_id), ...], with a wrong verdict only
    answer(question_id, answer) -> (accepted, message)    the robot's open question
    retract(demonstration_id, block_id, restore) -> (accepted, message)
        block_id "": the whole demonstration; restore: undo a retraction
    cancel() -> int    cancel the robot's running execution: how many goals stop

raising :class:`GraphError` when the graph cannot answer. The ROS node passes service
clients; tests pass a fake.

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
of loading a new scene
(which that execution would replace). Correct with corrections pending is refused: the
two contradict each other, and silently dropping what the person marked would lose it.
"""
from __future__ import annotations

from collections import OrderedDict
import math
import threading
import time
from typing import Callable

from pbd_learner.questions import ANSWERS
from pbd_learner.wording import known

from ..matching_task import ATTRIBUTES, correction_id, Scene


class ConsoleError(ValueError):
    """A request refused because of bad input or the wrong moment; nothing was changed."""


class GraphError(RuntimeError):
    """The graph did not answer or failed (a service missing, a reset refused)."""


PHASE_TEXT = {
    "no_scene": "Press New scene to start a demonstration.",
    "demonstrating": "Demonstrate: choose a block, then the place it belongs on; "
                     "Finish when every block is placed.",
    "waiting": "The robot is learning from your demonstration and executing it...",
    "judging": "Judge the robot's execution: Correct, or Wrong (move misplaced blocks to "
               "where they belong first, to tell the robot).",
}
ASKING_TEXT = ("The robot asks you a question before it acts: "
               "answer it under What the robot believes.")


def _object_view(obj, pixel=None) -> dict:
    return {"id": obj.id, "attributes": dict(obj.attributes),
            "pixel": (None if pixel is None
                      else [round(float(pixel[0]), 1), round(float(pixel[1]), 1)])}


class TeachingSession:
    """Shared state of the console; see the module docstring."""

    def __init__(self, graph, *, seed: int = 1, wait_timeout: float = 300.0,
                 history: int = 20, clock: Callable[[], float] = time.monotonic):
        self.graph = graph
        self.seed = int(seed)
        self.wait_timeout = wait_timeout
        self.history = history
        self.clock = clock
        self._action = threading.Lock()       # one request at a time
        self._state = threading.RLock()       # short: guards every field below
        self._listeners: list[Callable[[], None]] = []
        self.version = 0
        # the world
        self.scene: Scene | None = None       # what the world shows now
        self.scene_stamp = -1
        self.scenes: OrderedDict[str, Scene] = OrderedDict()   # recent scenes by id
        self.scene_stamps: dict[str, int] = {}       # scene id -> stamp of its last load
        self.robot_stamps: dict[str, int] = {}  # scene id -> stamp of the robot's last placement
        self.pixels: dict[str, tuple[float, float]] = {}       # object id -> pixel (current scene)
        self.image_size: tuple[int, int] | None = None
        self._poses: dict = {}                  # object id -> world position (current scene)
        self._to_pixels: Callable | None = None
        self.current_image: str | None = None
        # the demonstration
        self.demo_scene: Scene | None = None
        self.moves: list[tuple[str, str]] = []
        self.seeded_scenes = 0                   # scenes sampled from seed + k so far
        self.demonstrated: list[str] = []        # demonstration ids sent from here
        self.awaiting: str | None = None         # demonstration id the robot is working on
        self.awaiting_since = 0.0
        self.awaiting_revision: int | None = None
        # the robot
        self.model: dict | None = None
        self.proposal: Scene | None = None
        self.used_proposals: set[str] = set()
        self.executions: OrderedDict[str, dict] = OrderedDict()
        self.progress: dict | None = None      # the running execution's feedback (None: idle)
        self.question: dict | None = None      # the learner's open question (None: none)
        self.demonstration_history: list[dict] = []   # the learner's stored demonstrations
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
    def _phase(self) -> str:
        # A robot that never executes (a node died) must not lock the page forever.
        if self.awaiting is not None and self.clock() - self.awaiting_since > self.wait_timeout:
            self.notice = (f"no execution of demonstration {self.awaiting} within "
                           f"{self.wait_timeout:.0f} s; you may start a new scene")
            self.awaiting = None
        if self.awaiting is not None:
            return "waiting"
        if (self.demo_scene is not None and self.scene is not None
                and self.scene.scene_id == self.demo_scene.scene_id
                and self.demo_scene.scene_id not in self._demonstrated_scenes()):
            return "demonstrating"
        if self._unjudged():
            return "judging"
        return "no_scene"

    def _demonstrated_scenes(self) -> set[str]:
        return {d.removeprefix("demo-") for d in self.demonstrated}

    def _unjudged(self) -> list[str]:
        return [k for k, e in self.executions.items() if e["verdict"] is None]

    # ------------------------------------------------------------------ checks
    def _require_demonstrating(self, what: str) -> Scene:
        phase = self._phase()
        if phase == "demonstrating":
            return self.demo_scene
        if phase == "waiting":
            raise ConsoleError(f"cannot {what}: the robot is still working on demonstration "
                               f"{self.awaiting}")
        if self.demo_scene is not None and self.scene is not None \
                and self.scene.scene_id != self.demo_scene.scene_id:
            raise ConsoleError(f"cannot {what}: the world shows scene {self.scene.scene_id}, "
                               f"not your demonstration scene; press New scene")
        raise ConsoleError(f"cannot {what}: no demonstration in progress; press New scene")

    def check_move(self, block_id, place_id) -> None:
        """Raise ConsoleError unless moving ``block_id`` onto ``place_id`` is allowed now."""
        with self._state:
            scene = self._require_demonstrating("move a block")
            _check_block_and_place(scene, block_id, place_id, "a move")
            on = dict(self.moves).get(block_id)
            if on is not None:
                raise ConsoleError(f"{block_id} is already on {on}; undo that move to place "
                                   f"it again")

    def check_undo(self) -> None:
        with self._state:
            self._require_demonstrating("undo")
            if not self.moves:
                raise ConsoleError("nothing to undo: no block has been placed yet")

    def check_finish(self) -> None:
        with self._state:
            scene = self._require_demonstrating("finish")
            if not self.moves:
                raise ConsoleError("cannot finish: no block has been placed yet "
                                   "(choose a block, then a place)")
            placed = dict(self.moves)
            missing = [b.id for b in scene.blocks if b.id not in placed]
            if missing:
                raise ConsoleError("cannot finish: place every block first; not placed: "
                                   + ", ".join(missing))

    def check_new_scene(self) -> None:
        with self._state:
            if self._phase() == "waiting":
                raise ConsoleError(f"cannot load a new scene: the robot is still working on "
                                   f"demonstration {self.awaiting}")

    def _unjudged_execution(self, execution_id) -> dict:
        """Return the record of an execution that awaits its verdict; ConsoleError otherwise."""
        if not isinstance(execution_id, str) or execution_id not in self.executions:
            raise ConsoleError(f"unknown execution {execution_id!r} (known: "
                               f"{known(self.executions)})")
        execution = self.executions[execution_id]
        if execution["verdict"] is not None:
            raise ConsoleError(f"execution {execution_id} was already judged "
                               f"{'correct' if execution['verdict']['correct'] else 'wrong'}")
        return execution

    def check_judge(self, execution_id, correct) -> None:
        with self._state:
            if not isinstance(correct, bool):
                raise ConsoleError("a judgment needs correct: true or false")
            corrections = self._unjudged_execution(execution_id)["corrections"]
            if correct and corrections:
                raise ConsoleError(
                    f"cannot judge {execution_id} correct: you moved "
                    + ", ".join(f"{b} to {q}" for b, q in corrections.items())
                    + " (the robot was wrong, then); press Wrong to send the corrections, "
                    "or Clear corrections")

    def check_correction(self, execution_id, block_id, place_id) -> None:
        """
        Check that ``block_id`` of the execution may be marked as belonging on ``place_id``.

        Raise ConsoleError otherwise.
        """
        with self._state:
            execution = self._unjudged_execution(execution_id)
            scene = self.scenes.get(execution["scene_id"])
            if scene is None:
                raise ConsoleError(f"the console no longer has the scene of {execution_id}: "
                                   f"correct it with pbd judge {execution_id} "
                                   "--wrong --correct B=P")
            _check_block_and_place(scene, block_id, place_id, "a correction")
            robot = _robot_places(execution).get(block_id)
            if place_id == robot:
                raise ConsoleError(f"the robot put {block_id} on {place_id}: a correction names "
                                   f"the place where it belongs instead")

    def check_clear_corrections(self, execution_id) -> None:
        with self._state:
            if not self._unjudged_execution(execution_id)["corrections"]:
                raise ConsoleError(f"no corrections of {execution_id} to clear")

    def check_answer(self, question_id, answer) -> None:
        with self._state:
            q = self.question
            if q is None:
                raise ConsoleError("the robot asks nothing now: there is no open question")
            if question_id != q["question_id"]:
                raise ConsoleError(f"question {question_id!r} is not open (the robot asks "
                                   f"{q['question_id']})")
            if answer not in q["answers"]:
                raise ConsoleError(f"{answer!r} does not answer {q['question_id']}: answer "
                                   + ", ".join(q["answers"]))

    def check_retract(self, demonstration_id, block_id, restore) -> None:
        with self._state:
            if not all(isinstance(x, str) for x in (demonstration_id, block_id)) \
                    or not isinstance(restore, bool):
                raise ConsoleError("a retraction needs a demonstration id and a block id (text, "
                                   '"" for the whole demonstration) and restore: true or false')
            # The robot relearns and executes the changed model at once: that would race
            # the execution it owes, or reset the world under the moves made so far.
            if self._phase() == "waiting":
                raise ConsoleError(f"cannot change the demonstrations now: the robot is still "
                                   f"working on {self.awaiting}; wait for its execution (or "
                                   f"answer its question) first")
            if self._phase() == "demonstrating" and self.moves:
                raise ConsoleError("cannot change the demonstrations during a demonstration: "
                                   "finish it, or undo its moves, first")
            stored = {d["demonstration_id"]: d for d in self.demonstration_history}
            if demonstration_id not in stored:
                raise ConsoleError(f"unknown demonstration {demonstration_id!r} (known: "
                                   f"{known(stored)})")
            blocks = [p["block_id"] for p in stored[demonstration_id]["placements"]]
            if block_id and block_id not in blocks:
                raise ConsoleError(f"demonstration {demonstration_id} has no block {block_id!r} "
                                   f"(blocks: {', '.join(blocks)})")

    # ------------------------------------------------------------------ actions
    def move(self, block_id, place_id) -> str:
        """Put a block on a place (the instructor's hand); returns what happened."""
        with self._action:
            self.check_move(block_id, place_id)
            ok, message = self.graph.place(block_id, place_id)
            if not ok:
                self._restore(self.moves)   # the world may have left it anywhere
                raise ConsoleError(f"the world refused the move: {message}")
            with self._state:
                self.moves.append((block_id, place_id))
                self.notice = f"{block_id} placed on {place_id}"
            self._changed()
            return self.notice

    def undo(self) -> str:
        with self._action:
            self.check_undo()
            keep = self.moves[:-1]
            block, place = self.moves[-1]
            self._restore(keep)
            with self._state:
                self.moves = keep
                self.notice = f"undid {block} -> {place}"
            self._changed()
            return self.notice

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
            if self._phase() != "waiting":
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
            self._scene_arrived(scene, None)   # do not wait for the topic to show it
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
            if not self._scene_arrived(scene, stamp):
                return
            self._poses, self._to_pixels = dict(poses or {}), to_pixels
            if self._poses and to_pixels is not None and self.image_size is not None:
                self._set_pixels(self._poses, to_pixels)
        self._changed()

    def _scene_arrived(self, scene: Scene, stamp: int | None) -> bool:
        """Record the scene the world shows; False for a load older than the last one."""
        if stamp is not None:
            if stamp <= self.scene_stamp:
                return False   # an older load overtaken by a newer one
            self.scene_stamp = stamp
            self.scene_stamps[scene.scene_id] = stamp
        if self.scene is None or self.scene.scene_id != scene.scene_id:
            self.pixels = {}
        self.scene = scene
        self.scenes[scene.scene_id] = scene
        self.scenes.move_to_end(scene.scene_id)
        while len(self.scenes) > 2 * self.history:
            self.scenes.popitem(last=False)
        return True

    def _set_pixels(self, poses: dict, to_pixels: Callable) -> None:
        ids = list(poses)
        if not ids:
            return
        w, h = self.image_size
        uv = to_pixels([poses[i] for i in ids], w, h)
        self.pixels.update({i: (float(u), float(v)) for i, (u, v) in zip(ids, uv)})

    def on_placement(self, scene_id: str, block_id: str, placed_by: str, success: bool,
                     stamp: int, position=None, to_pixels: Callable | None = None) -> None:
        with self._state:
            if placed_by == "robot":
                self.robot_stamps[scene_id] = max(stamp, self.robot_stamps.get(scene_id, -1))
            if (position is not None and self.scene is not None
                    and scene_id == self.scene.scene_id):
                self._poses[block_id] = position
                if to_pixels is not None and self.image_size is not None:
                    self._set_pixels({block_id: position}, to_pixels)
        self._changed()

    def on_image(self, key: str, width: int, height: int) -> None:
        """Handle a picture stored under ``key`` (the stamp in ns, as text)."""
        with self._state:
            if self.current_image is None or int(key) >= int(self.current_image):
                self.current_image = key
                resized = self.image_size != (width, height)
                self.image_size = (width, height)
                if resized and self._poses and self._to_pixels is not None:
                    self._set_pixels(self._poses, self._to_pixels)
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
                           f"answer it under What the robot believes")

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

    # ------------------------------------------------------------------ snapshot
    def snapshot(self, has_image: Callable[[str], bool] = lambda key: True) -> dict:
        """Everything a page shows, JSON-able."""
        with self._state:
            phase = self._phase()
            unjudged = self._unjudged()
            # The world shows the execution to judge: its blocks can be corrected.
            correcting = (unjudged[-1] if phase != "demonstrating" and unjudged
                          and self.scene is not None and self.scene.scene_id
                          == self.executions[unjudged[-1]]["scene_id"] else None)
            corrected = self.executions[correcting]["corrections"] if correcting else {}
            placed = (dict(self.moves) if phase == "demonstrating" else
                      _robot_places(self.executions[correcting]) if correcting else {})
            scene = None
            if self.scene is not None:
                holds: dict[str, list[str]] = {q.id: [] for q in self.scene.places}
                for b, q in placed.items():
                    if q is not None:
                        holds[q].append(b)
                scene = {
                    "scene_id": self.scene.scene_id, "seed": int(self.scene.seed),
                    "is_demonstration": phase == "demonstrating",
                    "correcting": correcting,
                    "attributes": list(ATTRIBUTES),
                    "blocks": [dict(_object_view(b, self.pixels.get(b.id)), on=placed.get(b.id),
                                    corrected=corrected.get(b.id))
                               for b in self.scene.blocks],
                    "places": [dict(_object_view(q, self.pixels.get(q.id)), holds=holds[q.id])
                               for q in self.scene.places],
                }
            executions = []
            for e in reversed(self.executions.values()):
                before = self.scene_stamps.get(e["scene_id"])
                after = self.robot_stamps.get(e["scene_id"])
                ex_scene = self.scenes.get(e["scene_id"])
                executions.append(dict(
                    {k: v for k, v in e.items() if k != "received"},
                    corrections=dict(e["corrections"]),   # a copy: JSON is made unlocked
                    before=str(before) if before is not None and has_image(str(before)) else None,
                    after=str(after) if after is not None and has_image(str(after)) else None,
                    scene=None if ex_scene is None else {
                        "blocks": [_object_view(b) for b in ex_scene.blocks],
                        "places": [_object_view(q) for q in ex_scene.places]}))
            return {
                "version": self.version, "phase": phase,
                "phase_text": (ASKING_TEXT if phase == "waiting" and self.question
                               else PHASE_TEXT[phase]),
                "notice": self.notice, "scene": scene,
                "image": self.current_image, "image_size": self.image_size,
                "moves": ([{"block": b, "place": q} for b, q in self.moves]
                          if phase == "demonstrating" else []),
                "demonstrations_sent": list(self.demonstrated), "awaiting": self.awaiting,
                "model": self.model,
                "proposal": None if self.proposal is None else {
                    "scene_id": self.proposal.scene_id,
                    "blocks": [_object_view(b) for b in self.proposal.blocks],
                    "places": [_object_view(q) for q in self.proposal.places],
                    "used": self.proposal.scene_id in self.used_proposals},
                "executions": executions,
                "pending_execution": unjudged[-1] if unjudged else None,
                "question": self.question,
                "progress": None if self.progress is None else dict(self.progress),
                "demonstration_history": self.demonstration_history,
                "can": {"move": phase == "demonstrating",
                        "undo": phase == "demonstrating" and bool(self.moves),
                        "finish": phase == "demonstrating" and bool(self.moves),
                        "new_scene": phase != "waiting",
                        "judge": bool(unjudged),
                        "correct": correcting is not None,
                        "answer": self.question is not None,
                        "stop": self.progress is not None and not self.progress["stopping"]},
            }


def _check_block_and_place(scene: Scene, block_id, place_id, what: str) -> None:
    """Raise ConsoleError unless ``block_id`` is a block and ``place_id`` a place of ``scene``."""
    if not isinstance(block_id, str) or not isinstance(place_id, str):
        raise ConsoleError(f"{what} needs a block id and a place id (text)")
    blocks = [b.id for b in scene.blocks]
    places = [q.id for q in scene.places]
    if block_id not in blocks:
        raise ConsoleError(f"there is no block {block_id!r} in scene {scene.scene_id} "
                           f"(blocks: {', '.join(blocks)})")
    if place_id not in places:
        raise ConsoleError(f"there is no place {place_id!r} in scene {scene.scene_id} "
                           f"(places: {', '.join(places)})")


def _robot_places(execution: dict) -> dict[str, str | None]:
    """
    Map each block id to the place the robot put it on, as the executor counts it.

    The count is the one of a correction; None: the block stays where it was.
    """
    return {p["block_id"]: p["place_id"] if p["moved"] else None
            for p in execution["placements"]}


def finite_or_none(x: float) -> float | None:
    """JSON has no NaN: NaN and infinities become None."""
    return float(x) if math.isfinite(x) else None
