"""
The executor's side of ``source:=camera``: plan from what the camera sees, check what it did.

Plain Python (no rclpy, no simulator, no world: ``tests/test_architecture.py`` holds it to
that). The executor node adapts the perception node's detections and the world's answers
to the calls below; the benchmark ``benchmarks/bench_picks.py`` calls them in-process.

Which detection is which block
------------------------------
The scene's non-visual sensors (:func:`pbd_sim.perception.seen_demonstration.sensor_readings`
of the world's scene message: the ids in layout order and f1..f10, never a pose or a look)
and the camera's frames are joined by the observer's own code,
:class:`~pbd_sim.perception.seen_demonstration.SceneIdentities`: in the first frame of a
refreshed scene, the detection at block ``i``'s start slot of the table layout
(:class:`pbd_sim.layout.Layout`) is block ``i``; later frames follow each object by its
position, its tracking id and its look. So the executor and the observer name the same
object the same way, and no true pose is read during an execution.

Planning (:func:`plan_from_view`)
---------------------------------
The scene as read (the five seen attributes from the camera, f1..f10 from the sensors)
goes through :func:`pbd_sim.execution.plan_execution`, the same rule as ``source:=truth``;
a block the camera did not see stays, and says so. Each move gets two points in the table
frame (:class:`Move`): the pick, the center of the block's top face as seen (its position:
x, y and the face's height), and the release, a drop slot of the place as seen: the
layout's ring of slots (:func:`pbd_sim.layout.slot_offsets`) around the place's seen
center, the ``k``-th block sent to a place in its slot ``k``, released with the pad
:data:`pbd_sim.layout.DROP_GAP` above the place's seen top plus the block's seen height.

What the robot believes it did (:func:`believed_placements`)
------------------------------------------------------------
After the last move, the next frame is joined the same way, and each block's place is
where its seen position lies (``SceneIdentities.demonstration``: the place's footprint as
read). That belief stands next to the world's truth (where the physics says each block
rests), and every block where the two differ, or which the camera lost, is flagged.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from .execution import Decision, plan_execution, Score
from .layout import DROP_GAP, Layout, slot_offsets
from .matching_task import Scene
from .perception.seen_demonstration import SceneIdentities, Sensors

SOURCES = ("truth", "camera")
Point = tuple[float, float, float]


@dataclass(frozen=True)
class Move:
    """The arm's two points (table frame, metres) for one block of a plan."""

    block_id: str
    place_id: str
    pick: Point          # the pad goes down to this point and grasps what it touches
    release: Point       # the pad lets go here


@dataclass(frozen=True)
class View:
    """What the camera showed of a scene: the scene as read, and where each object is."""

    scene: Scene                      # only the objects seen
    positions: dict[str, Point]       # object id -> position in the last frame joined
    status: tuple[str, ...]           # what was not as it should be (empty: all seen)


def view_of(identities: SceneIdentities, calibration) -> View:
    """Return the :class:`View` of the frames given to ``identities`` so far."""
    seen = identities.demonstration(calibration)
    last = identities.frames - 1
    positions = {o.id: tuple(float(v) for v in o.position)
                 for kind in identities.objects.values() for o in kind
                 if o.first is not None and o.seen_at == last}
    unseen = tuple(line for line in seen.status if "never seen" in line)
    return View(seen.scene, positions, unseen)


def look(frame: Sequence, sensors: Sensors, calibration, layout: Layout | None = None
         ) -> tuple[SceneIdentities, View]:
    """Join the first frame of a refreshed scene to its sensors: (identities, view)."""
    identities = SceneIdentities(sensors, layout)
    identities.update(frame)
    return identities, view_of(identities, calibration)


def plan_from_view(view: View, sensors: Sensors, score: Score, threshold: float = 0.5,
                   layout: Layout | None = None) -> tuple[list[Decision], dict[str, Move]]:
    """
    Return (a decision for every block of ``sensors``, the arm's points of each move).

    The decisions follow :func:`pbd_sim.execution.plan_execution` on the scene as read,
    in the sensors' block order; a block not seen stays (module docstring).
    """
    layout = layout or Layout()
    decided = {d.block_id: d for d in plan_execution(view.scene, score, threshold)}
    places = [q.id for q in view.scene.places]
    plan = []
    for block_id, _ in sensors.blocks:
        plan.append(decided.get(block_id) or Decision(
            block_id, None, None, (), tuple((q, 0.0) for q in places),
            f"{block_id} stays: the camera does not see it"))
    offsets = slot_offsets(layout.n_slots, layout.slot_ring)
    taken: dict[str, int] = {}
    moves = {}
    for d in plan:
        if d.place_id is None:
            continue
        k = taken.get(d.place_id, 0)
        taken[d.place_id] = k + 1
        bx, by, bz = view.positions[d.block_id]
        qx, qy, qz = view.positions[d.place_id]
        sx, sy = np.asarray([qx, qy]) + offsets[k % len(offsets)]
        moves[d.block_id] = Move(d.block_id, d.place_id, (bx, by, bz),
                                 (float(sx), float(sy), qz + bz + DROP_GAP))
    return plan, moves


@dataclass(frozen=True)
class Belief:
    """Where the robot believes one block went, next to the world's truth."""

    block_id: str
    believed_place: str | None        # the place the camera sees it on (None: on none)
    believed_position: Point | None   # where the camera sees it (None: not seen)
    true_place: str | None            # where the world says it rests
    disagreement: str                 # "" when the camera and the world agree


def believed_placements(identities: SceneIdentities, frame: Sequence, calibration,
                        truth: Mapping[str, str | None]) -> list[Belief]:
    """
    Join the frame after an execution and set each block's belief next to ``truth``.

    ``truth``: block id -> the place the world says it rests on (None: on none), for
    every block of the scene. A block is flagged when the camera sees it on another
    place than the world (or on none, or on two), or does not see it.
    """
    identities.update(frame)
    seen = identities.demonstration(calibration)
    positions = view_of(identities, calibration).positions
    out = []
    for block_id, true_place in truth.items():
        believed = seen.assignment.get(block_id)
        position = positions.get(block_id)
        why = ""
        if position is None:
            why = f"the camera does not see {block_id}; the world has it on {_on(true_place)}"
        elif believed != true_place:
            notes = [s for s in seen.status if s.startswith(f"{block_id} ")]
            why = (f"the camera sees {block_id} on {_on(believed)}, the world on "
                   f"{_on(true_place)}"
                   + (f" ({notes[0]})" if notes else ""))
        out.append(Belief(block_id, believed, position, true_place, why))
    return out


def _on(place: str | None) -> str:
    return place or "no place"
