"""
The erring instructor: the random instructor with a condition's wrong placements and misreadings.

Its scenes are the random instructor's of the same (seed, task) in every suite; the placement
errors and the camera's misreadings have streams of their own (:data:`.runner.TASK_STREAMS`).
"""
from __future__ import annotations

from .conditions import Condition, WITHIN
from ..runner import task_rng
from ... import matching_task as mt
from ...errors import misread, PlacementErrors
from ...instructors import RandomInstructor


class ErringInstructor:
    """
    The random instructor (the scenes of :mod:`..beyond`) with a condition's errors.

    :meth:`next_record` demonstrates the next scene (with this instructor's wrong
    placements) as the observer reads it (``observer``: a callable (scene, rule,
    placements) -> record, such as the camera's of :mod:`..camera_rig`; None: the world's
    truth, misread at the condition's ``misread_rate``); :attr:`mistakes` lists every
    wrong placement so far as (demonstration number, demonstration id, block id).
    """

    def __init__(self, condition: Condition, task: str, seed: int, observer=None):
        if observer is not None and condition.misread_rate:
            raise ValueError("a camera observer misreads by itself: no misread_rate with it")
        self.observer = observer    # (scene, rule, placed) -> record; None: the world's truth
        self.rule = mt.TASKS[task]
        self.scenes = RandomInstructor(self.rule, task_rng(seed, task))
        self.errors = PlacementErrors(task_rng(seed, task, "placement errors"),
                                      mistakes=condition.mistakes,
                                      rate=condition.mistake_rate, within=WITHIN)
        self.camera = task_rng(seed, task, "misreadings")
        self.condition = condition
        self.mistakes: list[tuple[int, str, str]] = []
        self._scene_of: dict[str, str] = {}          # demonstration id -> scene id
        self.count = 0

    def observe(self, scene: mt.Scene) -> mt.Scene:
        """``scene`` as the observer (the robot's camera) reads it."""
        c = self.condition
        return misread(scene, self.camera, c.misread_rate, c.misread_attributes)

    def next_record(self) -> dict:
        """Return the next demonstration, as the learner receives it."""
        scene = self.scenes.next_scene()
        placed = self.errors.apply(scene, mt.demonstrate(scene, self.rule), self.count)
        self.count += 1
        record = (mt.demonstration_record(self.observe(scene), self.rule, placed)
                  if self.observer is None else self.observer(scene, self.rule, placed))
        self._scene_of[record["demonstration_id"]] = scene.scene_id
        self.mistakes += [(self.count, record["demonstration_id"], b.id) for b in scene.blocks
                          if self.errors.was_mistake(scene.scene_id, b.id)]
        return record

    def was_mistake(self, demonstration_id: str, block_id: str) -> bool:
        """Return the truthful answer to "was that placement a mistake?"."""
        scene_id = self._scene_of.get(demonstration_id)
        return scene_id is not None and self.errors.was_mistake(scene_id, block_id)
