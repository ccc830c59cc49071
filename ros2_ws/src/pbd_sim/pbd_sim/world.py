"""
The tabletop world: a pybullet scene of blocks, places and a Panda arm.

``TabletopWorld`` builds a :class:`~pbd_sim.matching_task.Scene` on the table (see
:mod:`pbd_sim.layout` for where things go and :mod:`pbd_sim.bodies` for how every
attribute of Table I looks) and moves blocks onto places, either by hand (the instructor's
mouse in the paper: the block is lifted out of the world and dropped into a free slot) or
with the arm (pick, carry, drop into the slot; see :mod:`pbd_sim.arm`). The arm waits
parked, out of the pictures: a load puts it there, and the last move of a series
(``park=True``) brings it back before the move is reported.

Where a block is, is read from the physics, never from bookkeeping: a block is *on* a
place when its center lies inside the place's outline (rectangle or ellipse), it rests on
the plate (bottom within [-5, +10] mm of the plate's top) and it stands upright (tilted
less than 20 degrees). Every placement attempt is checked that way afterwards; a move that
fails (unreachable, missed or dropped block, block outside the place, place full) comes
back as ``PlacementResult(success=False, message=<reason>)`` and is passed to listeners
like a successful one, so an observer sees every placement as it happens.

Phases and stopping: ``place_block(..., progress=f)`` calls ``f(phase)`` as each phase of
the move begins (:data:`PHASES`: approach, grasp, carry, release; by hand they pass at
once). Only the call for ``"grasp"`` may stop the move (``f`` returns False): that is the
one safe point before the block is touched, so the block stays where it stands, the arm
backs off, and the result is ``canceled`` (not passed to listeners: nothing was placed).
Once the block is held the move always runs to the release, so a block is never left
floating.

Physics: fixed time step 1/240 s, gravity -9.81 m/s^2; all loops are bounded by step
counts (no wall-clock timeouts). A released block settles until every block of the scene
has been at rest for a few steps (about 12 steps after a drop by hand), at most
``SETTLE_STEPS``: the same state settles the same way on every run. Headless
``p.DIRECT`` by default, ``gui=True`` for a window.
The physics runs as fast as the computer can, or with ``speed=s`` at ``s`` times real
time (1.0: a move takes as long as the real arm's would, to watch it or to stop it).

The camera: ``world.camera`` is the calibrated overhead RGB-D camera
(:data:`pbd_sim.camera.NOMINAL_CAMERA`) and :meth:`TabletopWorld.camera_frame` renders what it
sees, with ``renderer`` ``"tiny"`` (the default), ``"egl"`` or ``"auto"``
(:func:`pbd_sim.camera.renderer_name`; ``world.renderer`` says which). Each scene loads
under a ``camera_noise`` preset (:data:`pbd_sim.camera.CAMERA_NOISE`;
the world's default is ``none``): its :class:`~pbd_sim.camera.Appearance` is drawn from the
scene's seed (:func:`appearance_rng`), colors the pieces and sets their geometry (``hard``
builds them with nearer sizes and smaller decals).
"""
from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Callable

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from . import bodies
from .arm import PandaArm
from .camera import (apply_appearance, CAMERA_NOISE, CameraModel, Frame, NOMINAL_APPEARANCE,
                     NOMINAL_CAMERA, render_frame, renderer_name, sample_appearance)
from .layout import DROP_GAP, inside_footprint, Layout, PLACE_THICKNESS
from .matching_task import Scene

TIME_STEP = 1.0 / 240.0
HOVER_Z = 0.15           # m, tool height for carrying (block bottoms clear every top by 7 cm)
SETTLE_STEPS = 60        # at most this many physics steps after a block is let go, ...
REST_STEPS = 2           # ... fewer once every block has been at rest this many in a row:
REST_SPEED = 1e-2        # slower than this (m/s) and turning slower than this (rad/s);
REST_SPIN = 1e-1         # a block then rests within 0.5 mm of where 60 steps leave it
MAX_TILT_DEG = 20.0
PLACERS = ("instructor", "robot")
PHASES = ("approach", "grasp", "carry", "release")

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]
APPEARANCE_STREAM = 24   # the appearance of a scene: default_rng([scene seed, this])


def appearance_rng(scene: Scene) -> np.random.Generator:
    """Return the generator a scene's appearance is drawn from (same scene, same look)."""
    return np.random.default_rng([scene.seed, APPEARANCE_STREAM])


_CANCELED = "canceled"   # the reason _carry gives for a move stopped before the grasp


@dataclass(frozen=True)
class PlacementResult:
    """
    Outcome of one attempt to put ``block_id`` on ``place_id``.

    ``final_pose`` is the block's (position, quaternion) after the attempt; ``slot`` the drop
    slot used (None if none was reached); ``steps`` the physics steps the attempt took;
    ``canceled`` is True when the move was stopped before the grasp (the block untouched).
    """

    success: bool
    message: str
    final_pose: Pose
    block_id: str = ""
    place_id: str = ""
    placed_by: str = "instructor"
    slot: int | None = None
    steps: int = 0
    canceled: bool = False


class PacedClient(BulletClient):
    """
    A BulletClient whose ``stepSimulation`` keeps to ``speed`` times real time (0: free).

    A step that comes late does not make the next ones hurry: the pace restarts from now.
    """

    def __init__(self, connection_mode, speed: float = 0.0):
        super().__init__(connection_mode=connection_mode)
        self._period = TIME_STEP / speed if speed > 0 else 0.0
        self._due = time.monotonic()

    def stepSimulation(self, *args, **kwargs):  # noqa: N802 - pybullet's name
        result = super().__getattr__("stepSimulation")(*args, **kwargs)
        if self._period:
            self._due = max(self._due + self._period, time.monotonic())
            delay = self._due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        return result


class TabletopWorld:
    """A pybullet world holding one scene at a time. Use as a context manager or call close()."""

    def __init__(self, gui: bool = False, layout: Layout | None = None, speed: float = 0.0,
                 camera_noise: str = "none", camera: CameraModel = NOMINAL_CAMERA,
                 renderer: str = "tiny"):
        if speed < 0:
            raise ValueError(f"speed must be 0 (as fast as possible) or positive, not {speed}")
        self.camera_noise = self._check_noise(camera_noise)
        self.camera = camera
        self.appearance = NOMINAL_APPEARANCE
        self._frames = 0     # camera frames rendered since the scene loaded
        self.layout = layout or Layout()
        self.bc = PacedClient(p.GUI if gui else p.DIRECT, speed)
        self.bc.setTimeStep(TIME_STEP)
        self.bc.setGravity(0, 0, -9.81)
        # the camera's renderer ("auto": EGL where it loads), chosen before any body exists
        try:
            self.renderer = renderer_name(self.bc, renderer)
        except (ValueError, RuntimeError):
            self.close()
            raise
        if gui:
            self.bc.configureDebugVisualizer(self.bc.COV_ENABLE_GUI, 0)
            self.bc.resetDebugVisualizerCamera(1.0, -90, -60, [0.45, -0.04, 0.0])
        bodies.create_table(self.bc)
        self.arm = PandaArm(self.bc)
        self._pool = bodies.BodyPool(self.bc, self.arm.ignore_collisions_with)
        self.scene: Scene | None = None
        self._blocks: dict[str, int] = {}
        self._places: dict[str, int] = {}
        self._slot_of: dict[str, tuple[str, int]] = {}   # block id -> (place id, slot)
        self._listeners: list[Callable[[PlacementResult], None]] = []

    # ---------------------------------------------------------------- lifecycle
    def close(self) -> None:
        if self.bc is not None:
            self.bc.disconnect()
            self.bc = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @staticmethod
    def _check_noise(preset: str) -> str:
        if preset not in CAMERA_NOISE:
            raise ValueError(f"camera_noise must be one of {list(CAMERA_NOISE)}, not "
                             f"{str(preset)[:40]!r}")
        return preset

    def load_scene(self, scene: Scene, camera_noise: str | None = None) -> None:
        """
        Remove the previous scene, build ``scene`` (blocks at their homes), arm to HOME.

        ``camera_noise`` (a preset of :data:`pbd_sim.camera.CAMERA_NOISE`) becomes the
        world's preset from this scene on; None keeps the current one.
        """
        if camera_noise is not None:
            self.camera_noise = self._check_noise(camera_noise)
        if len(scene.blocks) > len(self.layout.block_homes):
            raise ValueError(f"the layout has {len(self.layout.block_homes)} block homes, the "
                             f"scene {scene.scene_id!r} has {len(scene.blocks)} blocks")
        if len(scene.places) > len(self.layout.place_centers):
            raise ValueError(f"the layout has {len(self.layout.place_centers)} places, the "
                             f"scene {scene.scene_id!r} has {len(scene.places)}")
        self.arm.reset()
        # The pieces of the last scene are parked, not removed (bodies.BodyPool: memory).
        self._pool.park_all()
        self._blocks, self._places, self._slot_of = {}, {}, {}
        self.appearance = sample_appearance(self.camera_noise, scene, appearance_rng(scene))
        geometry = self.appearance.geometry
        for q, xy in zip(scene.places, self.layout.place_centers):
            self._places[q.id] = self._pool.take(q, xy, geometry)
        for b, xy in zip(scene.blocks, self.layout.block_homes):
            self._blocks[b.id] = self._pool.take(b, xy, geometry)
        apply_appearance(self.bc, self.pieces(scene), self.appearance)
        self._frames = 0
        self.scene = scene

    @property
    def geometry(self):
        """Return the sizes of the pieces of the current scene (:class:`.layout.Geometry`)."""
        return self.appearance.geometry

    def pieces(self, scene: Scene | None = None) -> list[tuple]:
        """(SceneObject, body id) of every block and place of the scene, in scene order."""
        scene = scene or self._require_scene()
        return ([(b, self._blocks[b.id]) for b in scene.blocks]
                + [(q, self._places[q.id]) for q in scene.places])

    def camera_frame(self, segmentation: bool = False) -> Frame:
        """
        Render what the camera sees now, in this scene's look (:func:`.camera.render_frame`).

        Each call is the next frame (its own pixel noise, seeded by the scene).
        ``segmentation=True`` adds the body id of each pixel: the truth, for benchmarks only.
        """
        self._require_scene()
        frame = render_frame(self.bc, self.camera, self.appearance, self._frames, segmentation)
        self._frames += 1
        return frame

    def reset_scene(self) -> None:
        """Rebuild the current scene: every block back home (the paper's "refreshed" world)."""
        self.load_scene(self._require_scene())

    # ---------------------------------------------------------------- listeners
    def add_listener(self, callback: Callable[[PlacementResult], None]) -> None:
        """Call ``callback(result)`` after every placement attempt, successful or not."""
        self._listeners.append(callback)

    def remove_listener(self, callback) -> None:
        self._listeners.remove(callback)

    # ---------------------------------------------------------------- queries
    def _require_scene(self) -> Scene:
        if self.scene is None:
            raise RuntimeError("no scene loaded; call load_scene(scene) first")
        return self.scene

    def _block_body(self, block_id: str) -> int:
        self._require_scene()
        try:
            return self._blocks[block_id]
        except KeyError:
            raise KeyError(f"scene {self.scene.scene_id!r} has no block {block_id!r}; blocks: "
                           f"{sorted(self._blocks)}") from None

    def block_pose(self, block_id: str) -> Pose:
        pos, orn = self.bc.getBasePositionAndOrientation(self._block_body(block_id))
        return tuple(pos), tuple(orn)

    def final_poses(self) -> dict[str, Pose]:
        return {b: self.block_pose(b) for b in self._blocks}

    def place_center(self, place_id: str) -> tuple[float, float]:
        index = [q.id for q in self._require_scene().places].index(place_id)
        return self.layout.place_centers[index]

    def location_of(self, block_id: str) -> str | None:
        """Return the place the block rests on (module docstring), or None."""
        scene = self._require_scene()
        (x, y, z), orn = self.block_pose(block_id)
        block = scene.block(block_id)
        up = np.array(self.bc.getMatrixFromQuaternion(orn)).reshape(3, 3)[2, 2]
        if up < np.cos(np.radians(MAX_TILT_DEG)):
            return None
        bottom = z - self.geometry.edge(block.attributes["size"]) / 2
        if not -0.005 <= bottom - PLACE_THICKNESS <= 0.010:
            return None
        for q, (cx, cy) in zip(scene.places, self.layout.place_centers):
            half = self.geometry.half_extents(q.attributes["size"])
            if inside_footprint(x - cx, y - cy, q.attributes["outside_shape"], half):
                return q.id
        return None

    def placed_on(self, block_id: str) -> str | None:
        """Return the place a successful placement put ``block_id`` on, or None."""
        self._block_body(block_id)
        where = self._slot_of.get(block_id)
        return where[0] if where else None

    def placed(self) -> dict[str, tuple[str, int]]:
        """Block id -> (place id, slot) of every block successfully placed since the load."""
        return dict(self._slot_of)

    def put_block(self, block_id: str, place_id: str, slot: int, pose: Pose) -> None:
        """
        Set a block back where an earlier placement left it, directly (no arm, no listeners).

        A restarted world uses it to restore its placements (the physics is not stepped).
        """
        body = self._block_body(block_id)
        if place_id not in self._places or not 0 <= slot < self.layout.n_slots:
            raise KeyError(f"scene {self.scene.scene_id!r} has no place {place_id!r} "
                           f"slot {slot}")
        self.bc.resetBasePositionAndOrientation(body, pose[0], pose[1])
        self.bc.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
        self._slot_of[block_id] = (place_id, slot)

    def final_places(self) -> dict[str, str | None]:
        """Block id -> the place it rests on (or None), for every block, in scene order."""
        return {b.id: self.location_of(b.id) for b in self._require_scene().blocks}

    def render(self, view: str = "top", width: int = 800, height: int = 600) -> np.ndarray:
        from .render import render
        return render(self.bc, view, width, height)

    # ---------------------------------------------------------------- acting
    def _free_slot(self, place_id: str, block_id: str) -> int | None:
        taken = {s for b, (pid, s) in self._slot_of.items() if pid == place_id and b != block_id}
        for s in range(self.layout.n_slots):
            if s not in taken:
                return s
        return None

    def _settle(self, n: int = SETTLE_STEPS) -> int:
        """Step until the blocks are at rest (module docstring), at most ``n``: the steps."""
        bodies = list(self._blocks.values())
        still = 0
        for step in range(1, n + 1):
            self.bc.stepSimulation()
            still = still + 1 if all(map(self._at_rest, bodies)) else 0
            if still == REST_STEPS:
                return step
        return n

    def _at_rest(self, body: int) -> bool:
        velocity, spin = self.bc.getBaseVelocity(body)
        return (np.dot(velocity, velocity) < REST_SPEED ** 2
                and np.dot(spin, spin) < REST_SPIN ** 2)

    def place_block(self, block_id: str, place_id: str, placed_by: str = "instructor",
                    use_arm: bool = False,
                    progress: Callable[[str], bool] | None = None,
                    park: bool = False, poses: tuple | None = None) -> PlacementResult:
        """
        Put a block into the first free drop slot of a place and check where it ended.

        Unknown ids or ``placed_by`` raise; everything that can go wrong in the world is
        returned as a failed :class:`PlacementResult` with the reason. ``progress`` is
        told each phase as it begins; returning False at ``"grasp"`` stops the move there
        (module docstring). With ``park`` (the last move of a series) the arm goes back
        to its parked pose, out of the pictures, before the listeners hear of the move:
        the picture a listener takes of it shows the whole table.

        ``poses`` ((x, y, z) of the pick, (x, y, z) of the release), with the arm only:
        the pad goes down to the pick point (a top face's center, as the camera saw it)
        and grasps whatever block's top face it touches there (the physics decides:
        :meth:`~pbd_sim.arm.PandaArm.grasp_nearest`), then releases at the second point
        (the pad's position). ``block_id`` is the block the caller means: a pick that
        grasps no block, or another one, fails and says so; the result (and what the
        listeners hear) names the block that was moved.
        """
        body = self._block_body(block_id)
        scene = self.scene
        if place_id not in self._places:
            raise KeyError(f"scene {scene.scene_id!r} has no place {place_id!r}; places: "
                           f"{sorted(self._places)}")
        if placed_by not in PLACERS:
            raise ValueError(f"placed_by must be one of {PLACERS}, not {placed_by!r}")
        if poses is not None and not use_arm:
            raise ValueError("a pick pose and a place pose need the arm (use_arm)")
        index = [q.id for q in scene.places].index(place_id)
        if poses is None:
            slot = self._free_slot(place_id, block_id)
            if slot is None:
                return self._report(False, f"place {place_id} is full ({self.layout.n_slots}"
                                           f" slots)", block_id, place_id, placed_by, None, 0)
            sx, sy = self.layout.slots(index)[slot]
        else:
            sx, sy = poses[1][:2]
            slot = int(np.argmin(np.linalg.norm(self.layout.slots(index) - [sx, sy], axis=1)))
        h = self.geometry.edge(scene.block(block_id).attributes["size"])
        progress = progress or (lambda phase: True)
        meant = block_id
        if use_arm and poses is not None:
            ok, message, steps, body = self._carry_at(body, poses, progress)
            block_id = self._block_id(body)
        elif use_arm:
            ok, message, steps = self._carry(body, h, (sx, sy), progress)
        else:
            progress("approach")
            if progress("grasp") is False:
                ok, message, steps = False, _CANCELED, 0
            else:
                progress("carry")
                progress("release")
                self.bc.resetBasePositionAndOrientation(
                    body, [sx, sy, PLACE_THICKNESS + h / 2 + DROP_GAP], [0, 0, 0, 1])
                self.bc.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
                ok, message, steps = True, "", self._settle()
        if park and use_arm:
            steps += self.park_arm()
        if not ok and message == _CANCELED:
            return PlacementResult(False, f"canceled before the grasp: {block_id} was not "
                                          f"moved", self.block_pose(block_id), block_id,
                                   place_id, placed_by, None, steps, canceled=True)
        self._slot_of.pop(block_id, None)  # it leaves wherever it was
        if ok:
            where = self.location_of(block_id)
            if block_id != meant:     # a pick pose over another block: that one moved
                ok = False
                message = (f"the pick at the pose given for {meant} grasped {block_id}, which "
                           + (f"came to rest on {where}" if where else "came to rest on no "
                              "place") + f"; {meant} was not moved")
                if where == place_id:
                    self._slot_of[block_id] = (place_id, slot)
            elif where == place_id:
                self._slot_of[block_id] = (place_id, slot)
                message = f"{block_id} placed on {place_id} (slot {slot}) by {placed_by}"
            else:
                (x, y, z), _ = self.block_pose(block_id)
                ok = False
                message = (f"{block_id} came to rest at ({x:.3f}, {y:.3f}, {z:.3f}) m, "
                           + (f"on {where}" if where else "on no place")
                           + f", not on {place_id}")
        return self._report(ok, message, block_id, place_id, placed_by, slot if ok else None,
                            steps)

    def park_arm(self) -> int:
        """Send the arm to its parked pose, out of the pictures (:mod:`.arm`): the steps."""
        return self.arm.park().steps

    def _report(self, ok, message, block_id, place_id, placed_by, slot, steps):
        result = PlacementResult(ok, message, self.block_pose(block_id), block_id, place_id,
                                 placed_by, slot, steps)
        for callback in list(self._listeners):
            callback(result)
        return result

    def _block_id(self, body: int | None) -> str | None:
        return next((b for b, k in self._blocks.items() if k == body), None)

    def _top(self, body: int) -> float:
        """Height of a block's top face now (from the physics: its pose and its size)."""
        size = self.scene.block(self._block_id(body)).attributes["size"]
        return self.bc.getBasePositionAndOrientation(body)[0][2] + self.geometry.edge(size) / 2

    def _carry(self, body: int, h: float, slot_xy, progress) -> tuple[bool, str, int]:
        """
        Pick ``body`` (height h) with the arm, drop it at ``slot_xy``: (ok, reason, steps).

        ``progress(phase)`` is told each phase; False at "grasp" backs off untouched and
        returns the reason :data:`_CANCELED`.
        """
        (bx, by, bz), _ = self.bc.getBasePositionAndOrientation(body)
        drop = [slot_xy[0], slot_xy[1], PLACE_THICKNESS + h + DROP_GAP]
        return self._pick_and_drop([bx, by, bz + h / 2], drop, progress, [body])[:3]

    def _carry_at(self, body: int, poses, progress) -> tuple[bool, str, int, int | None]:
        """
        Pick at ``poses[0]``, release at ``poses[1]``: (ok, reason, steps, body grasped).

        Any block of the scene may be the one grasped (:meth:`place_block`); when none is,
        the body returned is ``body``, untouched.
        """
        ok, message, steps, held = self._pick_and_drop(
            [float(v) for v in poses[0][:3]], [float(v) for v in poses[1][:3]], progress,
            list(self._blocks.values()))
        return ok, message, steps, body if held is None else held

    def _pick_and_drop(self, pick, drop, progress, candidates
                       ) -> tuple[bool, str, int, int | None]:
        """
        Pad down to ``pick``, grasp there, carry, release at ``drop``: (ok, reason, steps, body).

        The block grasped is the one of ``candidates`` whose top face the pad touches
        (None when none does, or the move stopped before the grasp).
        """
        arm, steps = self.arm, 0
        bx, by = pick[:2]

        def go(goal, what):
            nonlocal steps
            r = arm.move_to(goal)
            steps += r.steps
            return None if r.success else f"{what}: {r.message}"

        progress("approach")
        for goal, what in (([bx, by, HOVER_Z], "approach"), (pick, "descend to block")):
            err = go(goal, what)
            if err:
                return False, err, steps, None
        if progress("grasp") is False:   # the safe point: nothing is held yet
            go([bx, by, HOVER_Z], "retreat")
            return False, _CANCELED, steps, None
        g, body = arm.grasp_nearest([(b, self._top(b)) for b in candidates])
        if not g.success:
            go([bx, by, HOVER_Z], "retreat")
            return False, f"grasp: {g.message}", steps, None
        h = self.geometry.edge(self.scene.block(self._block_id(body)).attributes["size"])
        progress("carry")
        err = go([bx, by, HOVER_Z], "lift")
        if err is None:
            err = go([drop[0], drop[1], HOVER_Z], "carry")
            if err is None:
                err = go(drop, "lower into slot")
        if err is None:
            held = np.array(self.bc.getBasePositionAndOrientation(body)[0])
            if np.linalg.norm(held + [0, 0, h / 2] - arm.tool_position()) > 0.01:
                err = "dropped: the block came off the suction pad while carrying"
        if err is not None:
            # Put the block back where it was picked rather than dropping it mid-air.
            back = go([bx, by, HOVER_Z], "return") or go(pick, "return")
            arm.release()
            steps += self._settle()
            go([bx, by, HOVER_Z], "retreat")
            return False, err + (f"; {back}" if back else "; block put back"), steps, body
        progress("release")
        arm.release()
        steps += self._settle()
        go([drop[0], drop[1], HOVER_Z], "retreat")
        return True, "", steps, body
