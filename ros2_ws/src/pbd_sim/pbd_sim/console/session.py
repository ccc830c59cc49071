"""The teaching console's state: what the world shows, the instructor's moves, the robot's view.

One :class:`TeachingSession` serves every open page. Requests (move, undo, finish, new
scene, judge) are checked before anything is touched; a refused request raises
:class:`ConsoleError` with the sentence the page shows, and changes nothing. They run one
at a time (an action lock), so two tabs cannot interleave half-done moves. What arrives
from the graph (scene, placements, model, executions, judgments, proposal, pictures) is
recorded under a short state lock, so it never waits for a running action.

The session talks to the graph through ``graph``, any object with

    reset(seed=None, scene=None) -> Scene    sample scene ``seed``, or load ``scene``
    place(block_id, place_id) -> (ok, message)    the instructor's move (by hand)
    finish() -> (ok, message, demonstration_id)   the finish button
    judge(execution_id, correct, comment) -> (accepted, message)

raising :class:`GraphError` when the graph cannot answer. The ROS node passes service
clients; tests pass a fake.

Undo reloads the demonstration scene and replays the remaining moves: the observer
treats every scene message as a reload and keeps only the placements made after it.
A move the world refuses is undone the same way, so the world always matches ``moves``.
"""
from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from typing import Callable

from ..matching_task import ATTRIBUTES, Scene


class ConsoleError(ValueError):
    """A request refused because of bad input or the wrong moment; nothing was changed."""


class GraphError(RuntimeError):
    """The graph did not answer or failed (a service missing, a reset refused)."""


PHASE_TEXT = {
    "no_scene": "Press New scene to start a demonstration.",
    "demonstrating": "Demonstrate: choose a block, then the place it belongs on; Finish when every block is placed.",
    "waiting": "The robot is learning from your demonstration and executing it...",
    "judging": "Judge the robot's execution: Correct or Wrong.",
}


def _object_view(obj, pixel=None) -> dict:
    return {"id": obj.id, "attributes": dict(obj.attributes),
            "pixel": None if pixel is None else [round(float(pixel[0]), 1), round(float(pixel[1]), 1)]}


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
        self.robot_stamps: dict[str, int] = {}       # scene id -> stamp of the robot's last placement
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
        self.notice = ""

    # ------------------------------------------------------------------ listeners
    def add_listener(self, callback: Callable[[], None]) -> None:
        """``callback()`` after every change (the server pushes a new snapshot)."""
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
            if not isinstance(block_id, str) or not isinstance(place_id, str):
                raise ConsoleError("a move needs a block id and a place id (text)")
            blocks = [b.id for b in scene.blocks]
            places = [q.id for q in scene.places]
            if block_id not in blocks:
                raise ConsoleError(f"there is no block {block_id!r} in scene {scene.scene_id} "
                                   f"(blocks: {', '.join(blocks)})")
            if place_id not in places:
                raise ConsoleError(f"there is no place {place_id!r} in scene {scene.scene_id} "
                                   f"(places: {', '.join(places)})")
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

    def check_judge(self, execution_id, correct) -> None:
        with self._state:
            if not isinstance(correct, bool):
                raise ConsoleError("a judgment needs correct: true or false")
            if not isinstance(execution_id, str) or execution_id not in self.executions:
                known = ", ".join(self.executions) or "none yet"
                raise ConsoleError(f"unknown execution {execution_id!r} (known: {known})")
            if self.executions[execution_id]["verdict"] is not None:
                raise ConsoleError(f"execution {execution_id} was already judged "
                                   f"{'correct' if self.executions[execution_id]['verdict']['correct'] else 'wrong'}")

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
                self.awaiting, self.awaiting_since = demo_id, self.clock()
                self.awaiting_revision = None
                self.notice = f"demonstration {demo_id} sent: {message}"
                # a model for it may already be here (topics race the service answer)
                if self.model is not None and self.model["last_demonstration_id"] == demo_id:
                    self._model_arrived(self.model)
            self._changed()
            return self.notice

    def new_scene(self) -> str:
        with self._action:
            self.check_new_scene()
            return self._new_scene()

    def judge(self, execution_id, correct, comment: str = "") -> str:
        with self._action:
            self.check_judge(execution_id, correct)
            accepted, message = self.graph.judge(execution_id, correct, str(comment or ""))
            if not accepted:
                raise ConsoleError(f"the judgment was refused: {message}")
            with self._state:
                self._record_verdict(execution_id, correct, comment)
                n = len(self.demonstrated)
                self.notice = (f"execution {execution_id} judged correct: the robot has learned "
                               f"the task after {n} demonstration{'s' * (n != 1)}" if correct else
                               f"execution {execution_id} judged wrong: demonstrate again")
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
        """A scene message: the world (re)loaded ``scene`` at ``stamp`` (ns)."""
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
        """A picture stored under ``key`` (the stamp in ns, as text)."""
        with self._state:
            if self.current_image is None or int(key) >= int(self.current_image):
                self.current_image = key
                resized = self.image_size != (width, height)
                self.image_size = (width, height)
                if resized and self._poses and self._to_pixels is not None:
                    self._set_pixels(self._poses, self._to_pixels)
        self._changed()

    def on_model(self, model: dict) -> None:
        """A TaskModel as a dict (see :func:`pbd_sim.nodes.console_node.model_view`)."""
        with self._state:
            self.model = model
            if self.awaiting is not None and model["last_demonstration_id"] == self.awaiting:
                self._model_arrived(model)
        self._changed()

    def _model_arrived(self, model: dict) -> None:
        self.awaiting_revision = model["revision"]
        if not model["has_tree"]:
            self.notice = f"the model after {self.awaiting} has no decision tree: nothing to execute"
            self.awaiting = None
        elif any(e["model_revision"] == model["revision"] for e in self.executions.values()):
            self.awaiting = None
        elif model.get("open_question_id"):   # the robot asks before it acts
            qid = model["open_question_id"]
            self.notice = (f"the robot asks {qid} before it acts: answer with "
                           f"./pbd answer {qid} --yes (or --no)")

    def on_proposal(self, scene: Scene) -> None:
        with self._state:
            self.proposal = scene
        self._changed()

    def on_execution(self, report: dict) -> None:
        """An ExecutionReport as a dict (execution_id, scene_id, model_revision, success,
        message, placements: [{block_id, place_id, decision, confidence, moved, error}])."""
        with self._state:
            if report["execution_id"] in self.executions:
                return   # latched and re-delivered
            self.executions[report["execution_id"]] = dict(report, verdict=None,
                                                           received=self.clock())
            while len(self.executions) > self.history:
                self.executions.popitem(last=False)
            if self.awaiting is not None and report["model_revision"] == self.awaiting_revision:
                self.awaiting = None
        self._changed()

    def on_judgment(self, execution_id: str, correct: bool, comment: str) -> None:
        """A verdict given anywhere (this page, another tab, ``pbd judge``)."""
        with self._state:
            if execution_id in self.executions and self.executions[execution_id]["verdict"] is None:
                self._record_verdict(execution_id, correct, comment)
        self._changed()

    def _record_verdict(self, execution_id, correct, comment) -> None:
        self.executions[execution_id]["verdict"] = {"correct": bool(correct),
                                                    "comment": str(comment or "")}

    # ------------------------------------------------------------------ snapshot
    def snapshot(self, has_image: Callable[[str], bool] = lambda key: True) -> dict:
        """Everything a page shows, JSON-able."""
        with self._state:
            phase = self._phase()
            placed = dict(self.moves) if phase == "demonstrating" else {}
            scene = None
            if self.scene is not None:
                holds: dict[str, list[str]] = {q.id: [] for q in self.scene.places}
                for b, q in placed.items():
                    holds[q].append(b)
                scene = {
                    "scene_id": self.scene.scene_id, "seed": int(self.scene.seed),
                    "is_demonstration": phase == "demonstrating",
                    "attributes": list(ATTRIBUTES),
                    "blocks": [dict(_object_view(b, self.pixels.get(b.id)), on=placed.get(b.id))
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
                    before=str(before) if before is not None and has_image(str(before)) else None,
                    after=str(after) if after is not None and has_image(str(after)) else None,
                    scene=None if ex_scene is None else {
                        "blocks": [_object_view(b) for b in ex_scene.blocks],
                        "places": [_object_view(q) for q in ex_scene.places]}))
            unjudged = self._unjudged()
            return {
                "version": self.version, "phase": phase, "phase_text": PHASE_TEXT[phase],
                "notice": self.notice, "scene": scene,
                "image": self.current_image, "image_size": self.image_size,
                "moves": [{"block": b, "place": q} for b, q in self.moves] if phase == "demonstrating" else [],
                "demonstrations_sent": list(self.demonstrated), "awaiting": self.awaiting,
                "model": self.model,
                "proposal": None if self.proposal is None else {
                    "scene_id": self.proposal.scene_id,
                    "blocks": [_object_view(b) for b in self.proposal.blocks],
                    "places": [_object_view(q) for q in self.proposal.places],
                    "used": self.proposal.scene_id in self.used_proposals},
                "executions": executions,
                "pending_execution": unjudged[-1] if unjudged else None,
                "can": {"move": phase == "demonstrating",
                        "undo": phase == "demonstrating" and bool(self.moves),
                        "finish": phase == "demonstrating" and bool(self.moves),
                        "new_scene": phase != "waiting",
                        "judge": bool(unjudged)},
            }


def finite_or_none(x: float) -> float | None:
    """JSON has no NaN: NaN and infinities become None."""
    return float(x) if math.isfinite(x) else None
