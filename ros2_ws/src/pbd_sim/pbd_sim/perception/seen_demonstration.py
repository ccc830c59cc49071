"""
A demonstration as the camera saw it: the scene's objects, their readings, who went where.

Plain Python (no rclpy, no simulator): the observer node (``observer:=camera``) and the
experiments build their demonstrations here, from

- the camera's frames, each a list of ``(tracking id, SeenObject)`` (the perception
  node's :class:`pbd_sim.perception.SeenObject` and its tracking ids), oldest first;
- the scene's non-visual sensors (:class:`Sensors`): the ids of the scene's blocks and
  places in their layout order and their redundant features f1..f10, which have no look.
  :func:`sensor_readings` takes exactly that from a scene and nothing else (never a pose,
  never a visual attribute);
- the camera's calibration (pixels to table) and the table's known layout
  (:class:`pbd_sim.layout.Layout`).

Identity: which detection is which object of the scene
------------------------------------------------------
Perception uses pixels and calibration only, so the simulator's pose of an object is
never read. Instead, every object starts where the layout says the scene puts it: block
``i`` of the scene waits at ``layout.block_homes[i]``, place ``j`` lies at
``layout.place_centers[j]`` (that is how the world loads every scene). A detection within
``near`` (metres) of a slot, in the first frame that shows the scene, is that object.
From then on an object keeps its identity from frame to frame (:class:`SceneIdentities`),
matched per kind with ``scipy.optimize.linear_sum_assignment`` on a cost that prefers, in
this order: a position within ``near`` of where the object was last seen, the same
tracking id as before (the perception node's tracker: not duplicated here), and the same
look (the mean difference of the five attributes' scores). An object neither near nor of
the same look (within :data:`LOOK_MATCH`) is not it. A block the instructor
moved jumps further than the perception node's tracker follows, so it comes back under a
new tracking id far from where it was: it is found again by its look, among the objects
that were not found where they were. A perception node that restarts numbers its tracks
anew; its objects are found again where they were last seen.

Limits (each reported in the status, never silently): two blocks that look alike (the
same reading of all five attributes) and both moved between two frames the observer got
cannot be told apart, and their f1..f10 may be swapped; a scene whose first frame the
camera missed is joined by slot only for the objects still in their slots; a detection
that matches no object is listed as unknown.

Readings: from the first frame that shows the object
----------------------------------------------------
The attributes of an object (and their scores) are read in the first frame in which it
is seen, normally the frame of the freshly loaded scene: every block at home, no place
covered by a block, the arm parked. Blocks put on a place later hide parts of it (its
decal, its outline): a later frame can only read a place worse. Taking the best-scored
reading across frames instead would pick the frame whose noise happened to agree most
and bias the scores upwards (a calibrated score is the score of one reading, not the best
of many), and the frames of one pose are not independent enough to multiply.

Placements: from the latest frame
---------------------------------
Which block ended on which place comes from the positions seen in the last frame given
(:meth:`SceneIdentities.demonstration`): a block is on a place when its table position
lies inside the place's footprint, the outline (rectangle or ellipse, as read) and
extents (its pixel box at its height, through the calibration) from the place's first
frame. A block on no place, on two, or not in the last frame (lost by the camera), and
a place not seen, are reported in :attr:`SeenDemonstration.status`; only the blocks on
exactly one place make instances, so :attr:`SeenDemonstration.complete` says whether
it is a whole demonstration.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .calibration import Calibration
from .detect import SeenObject
from .scores import SEEN_ATTRIBUTES, VALUES
from ..layout import Layout
from ..matching_task import (ATTRIBUTES, FEATURE_NAMES, instances, Scene, SceneObject)

#: The attributes that come from the scene's non-visual sensors (no look).
SENSED_ATTRIBUTES = tuple(a for a in ATTRIBUTES if a not in SEEN_ATTRIBUTES)
#: The features read from the camera, in FEATURE_NAMES order (the others are sensed).
PERCEIVED_FEATURES = tuple(f for f in FEATURE_NAMES if f.split(".", 1)[1] in SEEN_ATTRIBUTES)
NEAR = 0.04          # m: an object this close to where it was (or to its slot) is it
LOOK_MATCH = 0.35    # mean score difference under which a moved object is found by its look
ALIKE = 0.1          # ... under which two objects look alike
KINDS = ("block", "place")


@dataclass(frozen=True)
class Sensors:
    """
    What the scene's non-visual sensors say: object ids in layout order and f1..f10.

    ``blocks`` and ``places``: (object id, {attribute: value} of :data:`SENSED_ATTRIBUTES`)
    in the scene's order, which is the layout's: block ``i`` waits at
    ``layout.block_homes[i]``, place ``j`` lies at ``layout.place_centers[j]``.
    """

    scene_id: str
    seed: int
    blocks: tuple[tuple[str, Mapping[str, str]], ...]
    places: tuple[tuple[str, Mapping[str, str]], ...]

    def of(self, kind: str) -> tuple[tuple[str, Mapping[str, str]], ...]:
        """Return the (id, readings) of the blocks or the places."""
        return self.blocks if kind == "block" else self.places


def sensor_readings(scene: Scene) -> Sensors:
    """Return the non-visual part of ``scene``: ids, order, seed and f1..f10 (nothing else)."""
    def part(objects):
        return tuple((o.id, {a: o.attributes[a] for a in SENSED_ATTRIBUTES}) for o in objects)
    return Sensors(scene.scene_id, int(scene.seed), part(scene.blocks), part(scene.places))


def _look(seen: SeenObject) -> np.ndarray:
    """Return the probability of the second value of each seen attribute (a look)."""
    values = VALUES[seen.kind]
    return np.array([seen.hypotheses[a][values[a][1]] for a in SEEN_ATTRIBUTES])


@dataclass
class _Identity:
    """One object of the scene as followed: where it was seen last, how it looked first."""

    id: str  # noqa: A003 (the scene object's id)
    kind: str
    position: np.ndarray                 # last seen (or its layout slot, before that)
    first: SeenObject | None = None      # the detection its readings come from
    look: np.ndarray | None = None
    track: str | None = None             # its tracking id in the last frame it was seen
    seen_at: int | None = None           # index of the last frame it was seen in


@dataclass(frozen=True)
class SeenDemonstration:
    """
    What the camera saw of one demonstration (module docstring).

    ``scene``: the scene as read (visual attributes from the camera, f1..f10 from the
    sensors), every object that was seen; ``assignment``: block id -> place id of the
    blocks seen on exactly one place; ``scores``: object id -> {attribute: score of the
    value read} for the perceived attributes; ``status``: one line per thing that is not
    as it should be (empty: a clean demonstration); ``complete``: every block on exactly
    one place and every place seen.
    """

    scene: Scene
    assignment: dict[str, str]
    scores: dict[str, dict[str, float]]
    status: tuple[str, ...]
    complete: bool
    frames: int = 0
    placed: Scene = field(default=None, repr=False)   # the scene of the placed blocks only

    def record(self) -> dict:
        """
        Return the demonstration as one JSONL line of ``./pbd learn``.

        The shape of :func:`pbd_sim.matching_task.demonstration_record` (instances of the
        blocks on exactly one place) plus ``"scores"`` (object id -> attribute -> score,
        the perceived attributes only), ``"perceived"`` (:data:`PERCEIVED_FEATURES`) and
        ``"status"`` (list of lines; empty for a clean demonstration).
        """
        rows = instances(self.placed, self.assignment)
        return {"demonstration_id": f"demo-{self.scene.scene_id}",
                "scene_id": self.scene.scene_id, "features": list(FEATURE_NAMES),
                "instances": [r[2] for r in rows], "labels": [r[3] for r in rows],
                "blocks": [r[0] for r in rows], "places": [r[1] for r in rows],
                "scores": {o: dict(s) for o, s in self.scores.items()},
                "perceived": list(PERCEIVED_FEATURES), "status": list(self.status)}


class SceneIdentities:
    """
    Follows the objects of one scene through the camera's frames (module docstring).

    :meth:`update` takes each frame, oldest first; :meth:`demonstration` builds the
    demonstration from the last one. ``layout`` is the table's (where the scene starts);
    ``near`` metres an object may be from where it was and still be it without its look.
    """

    def __init__(self, sensors: Sensors, layout: Layout | None = None, near: float = NEAR):
        layout = layout or Layout()
        self.sensors = sensors
        self.near = float(near)
        slots = {"block": layout.block_homes, "place": layout.place_centers}
        for kind in KINDS:
            if len(sensors.of(kind)) > len(slots[kind]):
                raise ValueError(f"the layout has {len(slots[kind])} {kind} slots, the scene "
                                 f"{sensors.scene_id!r} has {len(sensors.of(kind))} {kind}s")
        self.objects = {kind: [_Identity(oid, kind, np.array([*slots[kind][i], 0.0]))
                               for i, (oid, _) in enumerate(sensors.of(kind))]
                        for kind in KINDS}
        self.frames = 0
        self.last: list[tuple[_Identity | None, SeenObject]] = []   # the last frame, joined
        self.notes: list[str] = []       # what went wrong while following (kept, bounded)

    def _note(self, line: str) -> None:
        if line not in self.notes and len(self.notes) < 64:
            self.notes.append(line)

    def update(self, frame: Sequence[tuple[str, SeenObject]]) -> None:
        """Join one frame's (tracking id, SeenObject) pairs to the scene's objects."""
        joined: list[tuple[_Identity | None, SeenObject]] = []
        for kind in KINDS:
            mine = [(str(t), s) for t, s in frame if s.kind == kind]
            joined += self._join(self.objects[kind], mine)
        self.last = joined
        self.frames += 1

    def _join(self, objects: list[_Identity], seen: list[tuple[str, SeenObject]]):
        out: list[tuple[_Identity | None, SeenObject]] = [(None, s) for _, s in seen]
        if not seen or not objects:
            return out
        big = 1e6
        cost = np.full((len(seen), len(objects)), big)
        for r, (track, s) in enumerate(seen):
            here = np.asarray(s.position[:2], dtype=float)
            look = _look(s)
            for c, o in enumerate(objects):
                distance = float(np.linalg.norm(here - o.position[:2]))
                near = distance <= self.near
                differ = float(np.mean(np.abs(look - o.look))) if o.look is not None else 0.0
                if not (near or (o.look is not None and differ <= LOOK_MATCH)):
                    continue
                cost[r, c] = ((0.0 if o.track == track else 2.0) + (0.0 if near else 4.0)
                              + differ + distance)
        # scipy on first use, not on import: the nodes that import this module (the observer,
        # the executor) start 0.4-0.5 s of CPU faster, and with source:=truth never use it
        from scipy.optimize import linear_sum_assignment
        rows, cols = linear_sum_assignment(cost)
        by_look = []
        for r, c in zip(rows, cols):
            if cost[r, c] >= big:
                continue
            o, (track, s) = objects[c], seen[r]
            if cost[r, c] >= 4.0:     # not near where it was: found by its look
                by_look.append(o)
            if o.first is None:
                o.first, o.look = s, _look(s)
            o.position = np.asarray(s.position, dtype=float)
            o.track, o.seen_at = track, self.frames
            out[r] = (o, s)
        self._alike(objects, by_look)
        return out

    def _alike(self, objects, by_look) -> None:
        """Note the objects found by their look that another object, also away, resembles."""
        away = [o for o in objects if o.seen_at != self.frames or o in by_look]
        for o in by_look:
            twins = [t.id for t in away if t is not o and t.look is not None
                     and float(np.mean(np.abs(t.look - o.look))) <= ALIKE]
            if twins:
                self._note(f"{o.id} was found again by its look, which {', '.join(twins)} "
                           f"share: which is which (and so their f1..f10) may be swapped")

    # ---------------------------------------------------------------- the result
    def demonstration(self, calibration: Calibration) -> SeenDemonstration:
        """Return the demonstration as seen, placements from the last frame (module docstring)."""
        status = list(self.notes)
        sensed = {oid: dict(values) for kind in KINDS for oid, values in self.sensors.of(kind)}
        read: dict[str, dict] = {}
        scores: dict[str, dict[str, float]] = {}
        for kind in KINDS:
            for o in self.objects[kind]:
                if o.first is None:
                    status.append(f"{o.id} was never seen by the camera")
                    continue
                best = {a: o.first.best(a) for a in SEEN_ATTRIBUTES}
                read[o.id] = {**{a: v for a, (v, _) in best.items()}, **sensed[o.id]}
                scores[o.id] = {a: float(p) for a, (_, p) in best.items()}
        scene = Scene(self.sensors.scene_id, self.sensors.seed,
                      tuple(SceneObject(o.id, "block", read[o.id])
                            for o in self.objects["block"] if o.id in read),
                      tuple(SceneObject(o.id, "place", read[o.id])
                            for o in self.objects["place"] if o.id in read))
        places = [(o, _footprint(o.first, calibration))
                  for o in self.objects["place"] if o.first is not None]
        now = {o.id: s for o, s in self.last if o is not None}
        for o, s in self.last:
            if o is None:
                x, y, _ = s.position
                status.append(f"a {s.kind} seen at ({x:.3f}, {y:.3f}) m in the last frame is "
                              f"none of the scene's {s.kind}s")
        assignment = {}
        for o in self.objects["block"]:
            if o.first is None:
                continue
            if o.id not in now:
                status.append(f"{o.id} is not in the last frame: the camera lost it")
                continue
            x, y = now[o.id].position[:2]
            on = [q.id for q, inside in places if inside(x, y)]
            if len(on) == 1:
                assignment[o.id] = on[0]
            elif not on:
                status.append(f"{o.id} is on no place (seen at ({x:.3f}, {y:.3f}) m)")
            else:
                status.append(f"{o.id} is on {len(on)} places at once: {', '.join(on)}")
        placed = Scene(scene.scene_id, scene.seed,
                       tuple(b for b in scene.blocks if b.id in assignment), scene.places)
        complete = (len(assignment) == len(self.objects["block"])
                    and len(scene.places) == len(self.objects["place"]))
        return SeenDemonstration(scene, assignment, scores, tuple(status), complete,
                                 self.frames, placed)


def _footprint(place: SeenObject, calibration: Calibration):
    """Return inside(x, y) for the place's footprint on the table (module docstring)."""
    cx, cy, sx, sy = place.bbox
    z = float(place.position[2])
    corners = calibration.on_plane(np.array([cx - sx / 2, cx + sx / 2, cx - sx / 2, cx + sx / 2]),
                                   np.array([cy - sy / 2, cy - sy / 2, cy + sy / 2, cy + sy / 2]),
                                   z)
    x0, y0 = corners[:, 0].min(), corners[:, 1].min()
    x1, y1 = corners[:, 0].max(), corners[:, 1].max()
    mx, my, a, b = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
    round_place = place.best("outside_shape")[0] == "ellipse"

    def inside(x: float, y: float) -> bool:
        dx, dy = (x - mx) / a, (y - my) / b
        return dx * dx + dy * dy <= 1.0 if round_place else abs(dx) <= 1 and abs(dy) <= 1
    return inside


def seen_demonstration(frames: Sequence[Sequence[tuple[str, SeenObject]]], sensors: Sensors,
                       calibration: Calibration, layout: Layout | None = None
                       ) -> SeenDemonstration:
    """
    Return the demonstration the camera saw in ``frames`` (oldest first; module docstring).

    Each frame is a list of (tracking id, SeenObject); ``sensors`` the scene's non-visual
    readings (:func:`sensor_readings`), ``calibration`` the camera's, ``layout`` the
    table's (default :class:`pbd_sim.layout.Layout`). ``.record()`` of the answer is the
    JSONL line of ``./pbd learn``.
    """
    follow = SceneIdentities(sensors, layout)
    for frame in frames:
        follow.update(frame)
    return follow.demonstration(calibration)


def track(frames: Sequence[Sequence[SeenObject]], **tracker) -> list[list[tuple[str, SeenObject]]]:
    """
    Give each frame's SeenObjects the perception node's tracking ids, as it would.

    For callers that run :func:`pbd_sim.perception.perceive` themselves (the experiments,
    the tests): :class:`pbd_sim.perception.tracking.Tracker` over the frames in order.
    """
    from .tracking import Tracker
    tracking = Tracker(**tracker)
    out = []
    for seen in frames:
        ids = tracking.update([(s.kind, s.position) for s in seen])
        out.append(list(zip(ids, seen)))
    return out
