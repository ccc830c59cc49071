"""
What people and cameras get wrong: misplaced blocks, misread attributes.

Two error models for the experiments and the scripted instructor, both seeded:

- :class:`PlacementErrors`: the instructor puts a block on a wrong place (chosen uniformly
  among the others), either ``mistakes`` times at placements drawn at random among the
  first ``within`` demonstrations, or each placement independently with probability
  ``rate``. It knows which placements it got wrong, so it can answer "was that a
  mistake?" truthfully.
- :func:`misread`: a camera-based observer reads each attribute value of each object
  wrongly (the other value) with probability ``rate``, or only the values of some
  attributes (``attributes``); every instance of that object then carries the wrong value.
"""
from __future__ import annotations

import dataclasses
from typing import Collection, Mapping

import numpy as np

from .matching_task import BLOCK_VALUES, PLACE_VALUES, Scene, SceneObject


class PlacementErrors:
    """A scripted instructor's wrong placements (see the module docstring)."""

    def __init__(self, rng: np.random.Generator, *, mistakes: int = 0, rate: float = 0.0,
                 within: int = 12, blocks_per_scene: int = 5):
        if mistakes < 0 or not 0.0 <= rate <= 1.0:
            raise ValueError("mistakes must be >= 0 and rate in [0, 1]")
        if mistakes > within * blocks_per_scene:
            raise ValueError(f"{mistakes} mistakes do not fit in {within} demonstrations")
        self.rng, self.rate = rng, float(rate)
        slots = rng.choice(within * blocks_per_scene, size=mistakes, replace=False)
        self._planned = {(int(s) // blocks_per_scene, int(s) % blocks_per_scene) for s in slots}
        self.wrong: set[tuple[str, str]] = set()    # (scene id, block id) put on a wrong place

    def apply(self, scene: Scene, assignment: Mapping[str, str], demonstration: int
              ) -> dict[str, str]:
        """
        Return ``assignment`` with this instructor's mistakes in one demonstration.

        That is the ``demonstration``-th (0-based) demonstration, which shows ``scene``.
        """
        out = dict(assignment)
        for i, block in enumerate(scene.blocks):
            planned = (demonstration, i) in self._planned
            if planned or (self.rate and self.rng.random() < self.rate):
                others = [q.id for q in scene.places if q.id != out[block.id]]
                out[block.id] = others[int(self.rng.integers(len(others)))]
                self.wrong.add((scene.scene_id, block.id))
        return out

    def was_mistake(self, scene_id: str, block_id: str) -> bool:
        return (scene_id, block_id) in self.wrong


def misread(scene: Scene, rng: np.random.Generator, rate: float,
            attributes: Collection[str] = ()) -> Scene:
    """
    Return ``scene`` as seen by an observer that misreads attribute values.

    Each attribute value is misread with probability ``rate`` (the same scene when ``rate`` is
    0); with ``attributes``, only the values of those attributes are (a camera that confuses
    two shades of one colour, say), and the others are read right. The generator draws once
    for every value either way, so the draws of the other scenes do not depend on
    ``attributes``.
    """
    if not rate:
        return scene
    confined = frozenset(attributes)

    def read(obj: SceneObject) -> SceneObject:
        values = BLOCK_VALUES if obj.kind == "block" else PLACE_VALUES
        attrs = {a: (values[a][1 - values[a].index(v)]
                     if rng.random() < rate and (not confined or a in confined) else v)
                 for a, v in obj.attributes.items()}
        return SceneObject(obj.id, obj.kind, attrs)

    return dataclasses.replace(scene, blocks=tuple(read(b) for b in scene.blocks),
                               places=tuple(read(q) for q in scene.places))
