"""
A demonstration built from what the camera saw: the scene's objects, read, and where blocks ended.

Plain Python (NumPy, SciPy; no rclpy, no simulator): what an observer that works from the
camera needs, given the scene message (its objects' ids, kinds, poses where they stood at
the start, and the attributes of the non-visual sensors) and the perceived objects of two
frames (:class:`pbd_sim.perception.SeenObject`): one taken at the start of the
demonstration, one at Finish.

1. *Who is who at the start.* Each object of the scene message is matched, within its kind,
   to the perceived object nearest its pose (``linear_sum_assignment`` on table distances,
   at most :data:`START_GATE`). An object with no detection there is *lost*.
2. *Where each block went.* The blocks seen at Finish are matched to the blocks seen at the
   start by how they look (the summed difference of their scores over the read attributes)
   and, as a tie-break, by whether they stayed where they were: a block that did not move is
   itself, and of two moved blocks that look alike either reading gives the same instances.
   A block seen at the start and not at Finish is *lost*.
3. *On which place.* A block is on a place when it lies within :data:`ON_PLACE` of the
   place's seen center and of no other; a block near none is *on no place*, near two *on two
   places*.
4. *The record.* The attributes that have a look (:data:`pbd_sim.perception.SEEN_ATTRIBUTES`)
   come from the start frame's reading, the rest (f1..f10) from the scene message; the
   instances are those of :func:`pbd_sim.matching_task.demonstration_record`. A block lost,
   on no place or on two is left out of the instances and named in ``status``: nothing is
   dropped silently.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from .matching_task import demonstration_record, Scene, SceneObject
from .perception import SEEN_ATTRIBUTES

START_GATE = 0.03     # m: a detection this near an object's pose at the start is that object
ON_PLACE = 0.075      # m: a block this near a place's center (and no other's) is on it
STAY = 0.01           # m: a block seen this near where it stood did not move
_BIG = 1e6


def _xy(position) -> np.ndarray:
    return np.asarray(position, dtype=float)[:2]


def _match(cost: np.ndarray, gate: float | None = None) -> dict[int, int]:
    """Return row -> column of the least-cost matching (pairs above ``gate`` left out)."""
    if not cost.size:
        return {}
    rows, cols = linear_sum_assignment(cost)
    return {int(r): int(c) for r, c in zip(rows, cols)
            if gate is None or cost[r, c] <= gate}


def identify(objects: Sequence[SceneObject], poses: dict, seen: Sequence) -> dict[str, int]:
    """Return object id -> index into ``seen`` of its detection at the start (step 1)."""
    out = {}
    for kind in ("block", "place"):
        mine = [o for o in objects if o.kind == kind and o.id in poses]
        found = [i for i, s in enumerate(seen) if s.kind == kind]
        cost = np.array([[np.linalg.norm(_xy(poses[o.id]) - _xy(seen[i].position))
                          for i in found] for o in mine]).reshape(len(mine), len(found))
        for r, c in _match(cost, START_GATE).items():
            out[mine[r].id] = found[c]
    return out


def _look(seen) -> np.ndarray:
    """Return the scores of the second value of each read attribute (how a block looks)."""
    return np.array([list(seen.hypotheses[a].values())[1] for a in SEEN_ATTRIBUTES])


def follow(start: Sequence, finish: Sequence) -> dict[int, int]:
    """Return start block index -> finish block index: the same block (step 2)."""
    before = [i for i, s in enumerate(start) if s.kind == "block"]
    after = [j for j, s in enumerate(finish) if s.kind == "block"]
    cost = np.array([[np.abs(_look(start[i]) - _look(finish[j])).sum()
                      + 0.5 * (np.linalg.norm(_xy(start[i].position)
                                              - _xy(finish[j].position)) > STAY)
                      for j in after] for i in before]).reshape(len(before), len(after))
    return {before[r]: after[c] for r, c in _match(cost).items()}


def place_of(block_xy, places: dict[str, np.ndarray]) -> tuple[str | None, str]:
    """Return (place id or None, "" or why not) for a block seen at ``block_xy`` (step 3)."""
    near = [pid for pid, xy in places.items() if np.linalg.norm(block_xy - xy) <= ON_PLACE]
    if len(near) == 1:
        return near[0], ""
    return None, "on no place" if not near else f"on two places ({', '.join(sorted(near))})"


def seen_record(scene: Scene, poses: dict, start: Sequence, finish: Sequence) -> dict:
    """
    Return the demonstration the camera saw, as a ``pbd learn`` record with a ``status``.

    ``scene``: the scene message's objects (ids, kinds, every attribute; only the non-visual
    ones are used); ``poses``: object id -> its position at the start; ``start``,
    ``finish``: the perceived objects of the two frames. ``status`` maps each block left out
    of the instances to why (lost at the start, lost at Finish, on no place, on two places);
    ``assignment`` is block id -> place id of the others.
    """
    at_start = identify(scene.blocks + scene.places, poses, start)
    moved = follow(start, finish)
    status: dict[str, str] = {}
    places = {q.id: _xy(start[at_start[q.id]].position)
              for q in scene.places if q.id in at_start}
    lost_places = [q.id for q in scene.places if q.id not in at_start]

    def read(obj: SceneObject) -> SceneObject:
        if obj.id not in at_start:
            return obj
        reading = start[at_start[obj.id]].reading()
        return SceneObject(obj.id, obj.kind, {a: reading.get(a, v) if a in SEEN_ATTRIBUTES
                                              else v for a, v in obj.attributes.items()})

    assignment = {}
    for b in scene.blocks:
        if b.id not in at_start:
            status[b.id] = "lost at the start"
        elif at_start[b.id] not in moved:
            status[b.id] = "lost at Finish"
        else:
            pid, why = place_of(_xy(finish[moved[at_start[b.id]]].position), places)
            if pid is None:
                status[b.id] = why
            else:
                assignment[b.id] = pid
    kept = tuple(read(b) for b in scene.blocks if b.id in assignment)
    seen_scene = replace(scene, blocks=kept,
                         places=tuple(read(q) for q in scene.places if q.id in places))
    record = demonstration_record(seen_scene, None, assignment) if kept else {
        "demonstration_id": f"demo-{scene.scene_id}", "scene_id": scene.scene_id,
        "features": [], "instances": [], "labels": [], "blocks": [], "places": []}
    record["status"] = status | {q: "place lost at the start" for q in lost_places}
    record["assignment"] = assignment
    return record
