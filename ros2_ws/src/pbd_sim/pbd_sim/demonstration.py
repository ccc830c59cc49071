"""
The instructor's demonstration, carried out in the world.

For each block in scene order the instructor puts it on its one matching place under the
hidden rule (:func:`pbd_sim.matching_task.demonstrate`), by hand (``use_arm=False``, the
paper's mouse: the block is dropped into the place's next free slot) or with the arm. The
world reports every placement to its listeners as it happens, with ``placed_by="instructor"``.
"""
from __future__ import annotations

from .matching_task import demonstrate, MatchingRule


def perform_demonstration(world, rule: MatchingRule, use_arm: bool = False) -> list:
    """Place every block of the loaded scene on its matching place; returns the results."""
    scene = world.scene
    if scene is None:
        raise RuntimeError("the world has no scene loaded")
    moves = list(demonstrate(scene, rule).items())
    return [world.place_block(b, q, placed_by="instructor", use_arm=use_arm,
                              park=k == len(moves))
            for k, (b, q) in enumerate(moves, 1)]
