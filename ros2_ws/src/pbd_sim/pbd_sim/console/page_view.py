"""
The teaching console's page document: a teaching session's state as the JSON the page shows.

The page's script (``static/console.js``) draws this document and nothing else: the
server sends it on ``GET /api/state`` and on its event stream after every change. Its
keys and their order are the page's interface; tests/console/test_page_view.py holds it
to the documents of recorded scenarios.

:func:`page_view` only reads a :class:`~pbd_sim.console.teaching_session.TeachingSession`
(under the session's state lock: ``TeachingSession.snapshot`` takes it). The document is
turned into JSON after the lock is released, so what the session changes in place (an
execution's corrections, the progress line) is copied; the rest it replaces whole.
"""
from __future__ import annotations

import math
from typing import Callable

from ..matching_task import ATTRIBUTES, Scene, SceneObject

PHASE_TEXT = {
    "no_scene": "Press New scene to start a demonstration.",
    "demonstrating": "Demonstrate: choose a block, then the place it belongs on; "
                     "Finish when every block is placed.",
    "waiting": "The robot is learning from your demonstration and executing it...",
    "judging": "Judge the robot's execution: Correct, or Wrong (move misplaced blocks to "
               "where they belong first, to tell the robot).",
}
#: A reading whose best value scores below this is marked on the page ("low"), so that a
#: person looks at it: at 0.9 the perception benchmark's wrong readings mostly fall below.
#: The default of the console node's ``low_confidence`` parameter.
LOW_CONFIDENCE = 0.9
#: The camera's newest frames the console keeps (the detections name theirs by stamp).
CAMERA_FRAMES_KEPT = 8
#: The uncertain readings the page's warning names one by one (the rest are counted).
UNCERTAIN_NAMED = 6
# the question stands under the page's heading "The robot asks" (static/index.html)
ASKING_TEXT = ("The robot asks you a question before it acts: "
               "answer it under The robot asks.")


def page_view(session, has_image: Callable[[str], bool] = lambda key: True) -> dict:
    """
    Return everything a page shows, JSON-able.

    ``has_image(key)`` says whether the picture store still has the picture stamped
    ``key``; an execution's before or after picture it lacks is shown as None.
    """
    phase = session.phase()
    unjudged = session.unjudged()
    world = session.world
    # The world shows the execution to judge: its blocks can be corrected.
    correcting = (unjudged[-1] if phase != "demonstrating" and unjudged
                  and world.scene is not None and world.scene.scene_id
                  == session.executions[unjudged[-1]]["scene_id"] else None)
    progress = session.progress
    return {
        "version": session.version, "phase": phase,
        "phase_text": (ASKING_TEXT if phase == "waiting" and session.question
                       else PHASE_TEXT[phase]),
        "notice": session.notice, "scene": _world_view(session, phase, correcting),
        "image": world.image, "image_size": world.image_size,
        "moves": ([{"block": b, "place": q} for b, q in session.moves]
                  if phase == "demonstrating" else []),
        "demonstrations_sent": list(session.demonstrated), "awaiting": session.awaiting,
        "model": session.model,
        "proposal": None if session.proposal is None else {
            "scene_id": session.proposal.scene_id, **_scene_objects_view(session.proposal),
            "used": session.proposal.scene_id in session.used_proposals,
            "demonstrated": (session.proposal.scene_id
                             in {d.removeprefix("demo-") for d in session.demonstrated})},
        "executions": [_execution_view(session, e, has_image)
                       for e in reversed(session.executions.values())],
        "pending_execution": unjudged[-1] if unjudged else None,
        "question": session.question,
        "progress": None if progress is None else dict(progress),
        "demonstration_history": session.demonstration_history,
        "can": {"move": phase == "demonstrating",
                "undo": phase == "demonstrating" and bool(session.moves),
                "finish": phase == "demonstrating" and bool(session.moves),
                "new_scene": phase != "waiting",
                "judge": bool(unjudged),
                "correct": correcting is not None,
                "answer": session.question is not None,
                "stop": progress is not None and not progress["stopping"]},
        "seen": seen_view(session.camera_frames, session.detections,
                          session.low_confidence, phase),
    }


def seen_view(frames, detections: dict | None, low_confidence: float = LOW_CONFIDENCE,
              phase: str = "demonstrating") -> dict | None:
    """
    Return what the robot sees: a camera frame, and the objects read in it, or None.

    ``frames``: the kept camera frames, ``(key, (width, height))``, newest last;
    ``detections``: the newest ``{"stamp": key, "objects": [...]}``. The frame shown is
    the one the detections were read in when it is kept (boxes drawn over it), else the
    newest frame (with ``objects`` empty: not read yet). Every reading of an object is
    its best value with its score, marked ``low`` below ``low_confidence``; an object
    with a low reading is marked ``low`` too. ``uncertain`` lists the low readings
    (object, attribute, value, score, the runner-up), least sure first, and ``warning``
    says them in a sentence ("" when there are none): while the person demonstrates it
    asks them to look before they press Finish.
    """
    frames = list(frames)
    if not frames:
        return None
    sizes = dict(frames)
    stamp = detections["stamp"] if detections else None
    key = stamp if stamp in sizes else frames[-1][0]
    objects = []
    for obj in (detections["objects"] if key == stamp else []):
        readings = [dict(r, low=not r["score"] >= low_confidence) for r in obj["readings"]]
        objects.append(dict(obj, readings=readings, low=any(r["low"] for r in readings)))
    uncertain = sorted(({"id": o["id"], "attribute": r["attribute"], "value": r["value"],
                         "score": r["score"], "runner_up": r["runner_up"]}
                        for o in objects for r in o["readings"] if r["low"]),
                       key=lambda u: (u["score"], u["id"], u["attribute"]))
    return {"frame": key, "size": list(sizes[key]), "read": key == stamp, "objects": objects,
            "uncertain": uncertain, "warning": uncertain_warning(uncertain, phase)}


def uncertain_warning(uncertain: list[dict], phase: str) -> str:
    """Say which objects' readings are uncertain (:func:`seen_view`), or "" for none."""
    if not uncertain:
        return ""
    named = [f"{u['id']}'s {u['attribute']} ({u['value']}, {100 * u['score']:.0f}%"
             + (f"; maybe {u['runner_up']})" if u["runner_up"] else ")")
             for u in uncertain[:UNCERTAIN_NAMED]]
    if len(uncertain) > UNCERTAIN_NAMED:
        named.append(f"{len(uncertain) - UNCERTAIN_NAMED} more")
    listed = named[0] if len(named) == 1 else ", ".join(named[:-1]) + " and " + named[-1]
    lead = ("Before you finish, look: the robot is not sure of " if phase == "demonstrating"
            else "The robot is not sure of ")
    return lead + listed + " (marked ? under What the robot sees)."


def _world_view(session, phase: str, correcting: str | None) -> dict | None:
    """
    Return the scene the world shows, each object with its pixel on the newest picture.

    Each block is ``on`` the place of the demonstration's move, or, while the world shows
    the execution being judged (``correcting``), the place the robot put it on, and
    ``corrected`` to where the person marked it belongs; each place ``holds`` those blocks.
    """
    scene, pixels = session.world.scene, session.world.pixels
    if scene is None:
        return None
    corrected = session.executions[correcting]["corrections"] if correcting else {}
    placed = (dict(session.moves) if phase == "demonstrating" else
              robot_places(session.executions[correcting]) if correcting else {})
    holds: dict[str, list[str]] = {q.id: [] for q in scene.places}
    for b, q in placed.items():
        if q is not None:
            holds[q].append(b)
    return {
        "scene_id": scene.scene_id, "seed": int(scene.seed),
        "is_demonstration": phase == "demonstrating",
        "correcting": correcting,
        "attributes": list(ATTRIBUTES),
        "blocks": [dict(object_view(b, pixels.get(b.id)), on=placed.get(b.id),
                        corrected=corrected.get(b.id))
                   for b in scene.blocks],
        "places": [dict(object_view(q, pixels.get(q.id)), holds=holds[q.id])
                   for q in scene.places],
    }


def _execution_view(session, execution: dict, has_image: Callable[[str], bool]) -> dict:
    """
    Return an execution report as shown, with its scene and its two pictures.

    Before: the picture of the scene's last load; after: the one of the robot's last
    placement in it (their keys are the stamps, as text).
    """
    world, scene_id = session.world, execution["scene_id"]
    before, after = world.scene_stamps.get(scene_id), world.robot_stamps.get(scene_id)
    scene = world.scenes.get(scene_id)
    return dict(
        {k: v for k, v in execution.items() if k != "received"},
        corrections=dict(execution["corrections"]),   # a copy: JSON is made unlocked
        before=str(before) if before is not None and has_image(str(before)) else None,
        after=str(after) if after is not None and has_image(str(after)) else None,
        scene=None if scene is None else _scene_objects_view(scene))


def _scene_objects_view(scene: Scene) -> dict:
    return {"blocks": [object_view(b) for b in scene.blocks],
            "places": [object_view(q) for q in scene.places]}


def object_view(obj: SceneObject, pixel=None) -> dict:
    """Return a block or place as shown: id, attributes, pixel (rounded to 0.1, or None)."""
    return {"id": obj.id, "attributes": dict(obj.attributes),
            "pixel": (None if pixel is None
                      else [round(float(pixel[0]), 1), round(float(pixel[1]), 1)])}


def robot_places(execution: dict) -> dict[str, str | None]:
    """
    Map each block id to the place the robot put it on, as the executor counts it.

    The count is the one of a correction; None: the block stays where it was.
    """
    return {p["block_id"]: p["place_id"] if p["moved"] else None
            for p in execution["placements"]}


def finite_or_none(x: float) -> float | None:
    """JSON has no NaN: NaN and infinities become None."""
    return float(x) if math.isfinite(x) else None
