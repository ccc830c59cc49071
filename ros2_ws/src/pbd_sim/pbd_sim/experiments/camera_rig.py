"""
The camera observer of the experiments: a demonstration rendered, perceived and observed.

A suite run with ``observer="camera"`` gets each demonstration's record from
:meth:`CameraRig.record` instead of from the world's truth: the scene is loaded into a
pybullet world (DIRECT) under a ``camera_noise`` preset (:mod:`pbd_sim.camera`: its look is
drawn from the scene's seed), the camera renders it at the start, the instructor puts the
blocks on their places by hand (in scene order, as :mod:`pbd_sim.demonstration` does),
the camera renders it at Finish, perception (:func:`pbd_sim.perception.perceive`) reads both
frames from their pixels and the published calibration, and the observer node's own core
(:func:`pbd_sim.perception.seen_demonstration.seen_demonstration`, the perception node's
tracking ids given by its ``track``) turns the two frames and the scene's non-visual
sensors into the demonstration. Same scene, preset, placements and renderer: same frames,
same record. TinyRenderer repeats its frames exactly; the EGL renderer (Mesa's llvmpipe
here) did too in the runs measured (the same frame in two processes, pixel for pixel), at
less than half TinyRenderer's CPU time a frame, so the comparison's default is ``auto``
(EGL where it loads).

Each worker process keeps one world per renderer (:func:`rig`), reused scene after scene
(only one world of a process renders with EGL: :func:`pbd_sim.camera.renderer_name`);
:class:`SharedRecords` lets the learners of one job share the demonstrations rendered once.
Beside each record, :class:`Seen` says what perception got wrong against the world's truth
(for the report, never for the learners) and how long rendering and perception took.
"""
from __future__ import annotations

import atexit
from contextlib import contextmanager
from dataclasses import dataclass, field
import os
import sys
import time

import numpy as np

from .. import matching_task as mt
from ..perception import Calibration, perceive, SEEN_ATTRIBUTES
from ..perception.seen_demonstration import seen_demonstration, sensor_readings, track

RENDERERS = ("auto", "egl", "tiny")


@dataclass
class Seen:
    """
    What the camera observer got wrong in one demonstration, and what it cost.

    ``readings`` attribute readings made (objects found at the start x read attributes),
    ``wrong`` those that differ from the world's truth; ``misplaced`` blocks whose place the
    observer read differently from where the instructor put them (or left out: ``status``);
    ``render_ms`` and ``perceive_ms`` per frame, both frames.
    """

    readings: int = 0
    wrong: int = 0
    misplaced: int = 0
    left_out: int = 0
    render_ms: list = field(default_factory=list)
    perceive_ms: list = field(default_factory=list)
    renderer: str = ""


@contextmanager
def _quiet_stdout():
    """Send what C code prints to stdout (the EGL plugin's banner) to /dev/null meanwhile."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class CameraRig:
    """One pybullet world and its camera, which renders demonstrations one after another."""

    def __init__(self, renderer: str = "auto"):
        from ..world import TabletopWorld     # pybullet only where a camera runs
        with _quiet_stdout():
            self.world = TabletopWorld(renderer=renderer)
        info = self.world.camera.camera_info_fields()
        self.calibration = Calibration.from_camera_info(info["k"], info["width"],
                                                        info["height"],
                                                        self.world.camera.pose())

    def close(self) -> None:
        with _quiet_stdout():
            self.world.close()

    def _look(self, seen: Seen):
        t = time.perf_counter()
        frame = self.world.camera_frame()
        seen.render_ms.append(1e3 * (time.perf_counter() - t))
        t = time.perf_counter()
        found = perceive(frame.rgb, frame.depth, self.calibration)
        seen.perceive_ms.append(1e3 * (time.perf_counter() - t))
        seen.renderer = frame.renderer
        return found

    def record(self, scene: mt.Scene, placed: dict[str, str], preset: str
               ) -> tuple[dict, Seen]:
        """Return the camera observer's record of ``scene`` demonstrated as ``placed``."""
        world, seen = self.world, Seen()
        world.load_scene(scene, camera_noise=preset)
        start = self._look(seen)
        for block in scene.blocks:
            world.place_block(block.id, placed[block.id], placed_by="instructor")
        finish = self._look(seen)
        record = seen_demonstration(track([start, finish]), sensor_readings(scene),
                                    self.calibration, world.layout).record()
        truth = {o.id: o for o in scene.blocks + scene.places}
        for obj in scene.blocks + scene.places:
            row = _row_of(record, obj)
            if row is not None:
                seen.readings += len(SEEN_ATTRIBUTES)
                seen.wrong += sum(row[a] != truth[obj.id].attributes[a]
                                  for a in SEEN_ATTRIBUTES)
        assignment = {b: q for b, q, y in zip(record["blocks"], record["places"],
                                              record["labels"]) if y}
        seen.left_out = sum(b not in assignment for b in placed)
        seen.misplaced = sum(assignment.get(b) != q for b, q in placed.items())
        return record, seen


def _row_of(record: dict, obj: mt.SceneObject) -> dict | None:
    """Return the attribute values the record gives ``obj`` (None: it leaves ``obj`` out)."""
    prefix = "object." if obj.kind == "block" else "place."
    ids = record["blocks"] if obj.kind == "block" else record["places"]
    if obj.id not in ids:
        return None
    row = record["instances"][ids.index(obj.id)]
    return {name[len(prefix):]: v for name, v in zip(record["features"], row)
            if name.startswith(prefix)}


_RIGS: dict[str, CameraRig] = {}


def rig(renderer: str = "auto") -> CameraRig:
    """Return this process's rig for ``renderer`` (made at the first call, then reused)."""
    if renderer not in RENDERERS:
        raise ValueError(f"renderer must be one of {list(RENDERERS)}, not "
                         f"{str(renderer)[:20]!r}")
    if renderer not in _RIGS:
        if not _RIGS:
            atexit.register(close_rigs)
        _RIGS[renderer] = CameraRig(renderer)
    return _RIGS[renderer]


def close_rigs() -> None:
    """Close this process's rigs (the next :func:`rig` makes a new one), freeing EGL."""
    for r in _RIGS.values():
        r.close()
    _RIGS.clear()


class SharedRecords:
    """
    The camera observer's records of one job, each rendered once and shared by its learners.

    ``observe(scene, rule, placed)`` (the signature of a suite's observer) returns the
    record of ``scene`` demonstrated as ``placed``, rendering it only the first time;
    :attr:`seen` holds what perception got wrong in each demonstration rendered.
    """

    def __init__(self, preset: str, renderer: str = "auto"):
        self.preset, self.renderer = preset, renderer
        self._records: dict[tuple, dict] = {}
        self.seen: dict[tuple, Seen] = {}

    def observe(self, scene: mt.Scene, rule: mt.MatchingRule, placed: dict[str, str]) -> dict:
        key = (scene.scene_id, scene.seed, tuple(sorted(placed.items())))
        if key not in self._records:
            self._records[key], self.seen[key] = rig(self.renderer).record(
                scene, placed, self.preset)
        return {k: (list(v) if isinstance(v, list) else v)
                for k, v in self._records[key].items()}


def percentiles(values, qs=(50, 95)) -> list[float | None]:
    """Return the ``qs`` percentiles of ``values`` (None for none)."""
    v = np.asarray(values, dtype=float)
    return [float(np.percentile(v, q)) if v.size else None for q in qs]
