"""
Whether a request of the teaching console may run now: the checks a refused request fails.

Each ``check_*`` of :class:`RequestChecks` raises :class:`ConsoleError`, with the
sentence the page shows, when its request is bad input (an unknown block, place,
execution, question or demonstration; a value of the wrong type) or comes at the wrong
moment (a move while the robot works, a second verdict, a retraction during a
demonstration); it reads the session's state under its state lock and changes nothing.
``TeachingSession`` runs the check of each action before it touches anything, so a
refused request changes nothing anywhere, and the server may check without acting.

Corrections contradict Correct: a judgment of Correct with corrections pending is
refused, since silently dropping what the person marked would lose it. A correction
must name another place than the robot's own choice (as the page shows it,
:func:`pbd_sim.console.page_view.robot_places`).
"""
from __future__ import annotations

from pbd_learner.wording import known

from .page_view import robot_places
from ..matching_task import Scene


class ConsoleError(ValueError):
    """A request refused because of bad input or the wrong moment; nothing was changed."""


class RequestChecks:
    """
    The checks of :class:`~pbd_sim.console.teaching_session.TeachingSession`'s requests.

    A part of the session class: it reads the session's state (``_state``, ``phase()``,
    ``demo_scene``, ``moves``, ``awaiting``, ``executions``, ``question``,
    ``demonstration_history``, ``world.scene``, ``world.scenes``), which the session defines.
    """

    def _require_demonstrating(self, what: str) -> Scene:
        phase = self.phase()
        if phase == "demonstrating":
            return self.demo_scene
        if phase == "waiting":
            raise ConsoleError(f"cannot {what}: the robot is still working on demonstration "
                               f"{self.awaiting}")
        if self.demo_scene is not None and self.world.scene is not None \
                and self.world.scene.scene_id != self.demo_scene.scene_id:
            raise ConsoleError(f"cannot {what}: the world shows scene "
                               f"{self.world.scene.scene_id}, not your demonstration scene; "
                               "press New scene")
        raise ConsoleError(f"cannot {what}: no demonstration in progress; press New scene")

    def check_move(self, block_id, place_id) -> None:
        """Raise ConsoleError unless moving ``block_id`` onto ``place_id`` is allowed now."""
        with self._state:
            scene = self._require_demonstrating("move a block")
            check_block_and_place(scene, block_id, place_id, "a move")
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
            if self.phase() == "waiting":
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
            scene = self.world.scenes.get(execution["scene_id"])
            if scene is None:
                raise ConsoleError(f"the console no longer has the scene of {execution_id}: "
                                   f"correct it with pbd judge {execution_id} "
                                   "--wrong --correct B=P")
            check_block_and_place(scene, block_id, place_id, "a correction")
            robot = robot_places(execution).get(block_id)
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
            if self.phase() == "waiting":
                raise ConsoleError(f"cannot change the demonstrations now: the robot is still "
                                   f"working on {self.awaiting}; wait for its execution (or "
                                   f"answer its question) first")
            if self.phase() == "demonstrating" and self.moves:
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


def check_block_and_place(scene: Scene, block_id, place_id, what: str) -> None:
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
