"""
What the world shows the teaching console: its scene, its pictures, each object's pixel.

The world's messages arrive in any order (a placement can overtake its scene message,
and pictures come on their own topic). :class:`ShownWorld` keeps what they say:

- the scene loaded now, and the recent scenes by id, so that an execution of an
  earlier scene can still be shown and corrected;
- for each scene the stamp of its last load and of the robot's last placement in it:
  the keys (stamps in ns, as text) of an execution's before and after pictures;
- the newest picture's key and size, and where each object of the scene loaded now is
  on it: the pixel ``to_pixels(positions, width, height)`` gives for its table
  position, computed again when the picture's size changes.

It only records; :class:`~pbd_sim.console.teaching_session.TeachingSession` holds it
under its state lock and tells the pages about each change.
"""
from __future__ import annotations

from collections import OrderedDict
from typing import Callable

from ..matching_task import Scene


class ShownWorld:
    """The world as its messages last showed it; see the module docstring."""

    def __init__(self, history: int):
        self.history = history                # scenes kept: the last 2 * history
        self.scene: Scene | None = None       # what the world shows now
        self.stamp = -1                       # the newest load's stamp (ns)
        self.scenes: OrderedDict[str, Scene] = OrderedDict()   # recent scenes by id
        self.scene_stamps: dict[str, int] = {}       # scene id -> stamp of its last load
        self.robot_stamps: dict[str, int] = {}  # scene id -> stamp of the robot's last placement
        self.image: str | None = None         # the newest picture's key
        self.image_size: tuple[int, int] | None = None
        self.pixels: dict[str, tuple[float, float]] = {}       # object id -> pixel (current scene)
        self._poses: dict = {}                  # object id -> world position (current scene)
        self._to_pixels: Callable | None = None

    def load(self, scene: Scene, stamp: int, poses: dict | None = None,
             to_pixels: Callable | None = None) -> bool:
        """Record a scene message (objects at ``poses``); False for a load older than the last."""
        if not self.show(scene, stamp):
            return False
        self._poses, self._to_pixels = dict(poses or {}), to_pixels
        if self._poses and to_pixels is not None and self.image_size is not None:
            self._set_pixels(self._poses, to_pixels)
        return True

    def show(self, scene: Scene, stamp: int | None) -> bool:
        """Record that the world shows ``scene`` (loaded at ``stamp``; None: not known yet)."""
        if stamp is not None:
            if stamp <= self.stamp:
                return False   # an older load overtaken by a newer one
            self.stamp = stamp
            self.scene_stamps[scene.scene_id] = stamp
        if self.scene is None or self.scene.scene_id != scene.scene_id:
            self.pixels = {}
        self.scene = scene
        self.scenes[scene.scene_id] = scene
        self.scenes.move_to_end(scene.scene_id)
        while len(self.scenes) > 2 * self.history:
            self.scenes.popitem(last=False)
        return True

    def placed(self, scene_id: str, block_id: str, placed_by: str, stamp: int,
               position=None, to_pixels: Callable | None = None) -> None:
        """Record a placement: the robot's stamps its scene's after picture; a block moved."""
        if placed_by == "robot":
            self.robot_stamps[scene_id] = max(stamp, self.robot_stamps.get(scene_id, -1))
        if position is not None and self.scene is not None and scene_id == self.scene.scene_id:
            self._poses[block_id] = position
            if to_pixels is not None and self.image_size is not None:
                self._set_pixels({block_id: position}, to_pixels)

    def picture(self, key: str, width: int, height: int) -> None:
        """Record a picture stored under ``key`` (the stamp in ns, as text) unless older."""
        if self.image is None or int(key) >= int(self.image):
            self.image = key
            resized = self.image_size != (width, height)
            self.image_size = (width, height)
            if resized and self._poses and self._to_pixels is not None:
                self._set_pixels(self._poses, self._to_pixels)

    def _set_pixels(self, poses: dict, to_pixels: Callable) -> None:
        ids = list(poses)
        if not ids:
            return
        w, h = self.image_size
        uv = to_pixels([poses[i] for i in ids], w, h)
        self.pixels.update({i: (float(u), float(v)) for i, (u, v) in zip(ids, uv)})
