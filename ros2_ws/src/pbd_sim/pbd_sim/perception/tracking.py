"""
Tracking ids for what the camera sees, stable from frame to frame.

Plain Python (NumPy, SciPy; no rclpy, no simulator): the perception node gives every
frame's objects, kind and table position, to one :class:`Tracker`, which answers an id
for each. Within a kind, the objects of a frame are matched to the tracks of the frames
before by their positions (``scipy.optimize.linear_sum_assignment`` on the distances: the
matching of least total distance), and a match closer than ``max_distance`` keeps its
track's id. An object matched to no track starts a new one (``block-4``), numbered in
the order of its position (x, then y), so the ids do not depend on the order in which
the objects were found. A track not seen is kept for ``keep_frames`` frames (an arm
passing over a block hides it for a frame or two), then forgotten.

The same frames in the same order give the same ids: a perception node reading a bag
gives the ids it gave live.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Track:
    """One object followed from frame to frame: its id, kind, last position, frames unseen."""

    id: str  # noqa: A003 (a field name)
    kind: str
    position: np.ndarray
    missed: int = 0


class Tracker:
    """Assigns tracking ids to each frame's objects (see the module docstring)."""

    def __init__(self, max_distance: float = 0.06, keep_frames: int = 5):
        if not max_distance > 0:
            raise ValueError(f"max_distance must be above 0, not {max_distance!r}")
        if keep_frames < 0:
            raise ValueError(f"keep_frames must be 0 or more, not {keep_frames!r}")
        self.max_distance = float(max_distance)
        self.keep_frames = int(keep_frames)
        self.tracks: list[Track] = []
        self._started: dict[str, int] = {}   # kind -> tracks started so far

    def update(self, objects) -> list[str]:
        """
        Return an id for each of ``objects`` ((kind, (x, y, z)) pairs), in their order.

        Advances the tracker by one frame.
        """
        objects = [(str(kind), np.asarray(position, dtype=float)[:3])
                   for kind, position in objects]
        ids: list[str | None] = [None] * len(objects)
        seen: set[int] = set()
        for kind in sorted({k for k, _ in objects}):
            mine = [i for i, (k, _) in enumerate(objects) if k == kind]
            tracks = [j for j, t in enumerate(self.tracks) if t.kind == kind]
            if mine and tracks:
                # scipy on first use, not on import: the observer imports this module
                # through the perception node's and starts 0.4-0.5 s of CPU faster
                from scipy.optimize import linear_sum_assignment
                cost = np.array([[np.linalg.norm(objects[i][1] - self.tracks[j].position)
                                  for j in tracks] for i in mine])
                for r, c in zip(*linear_sum_assignment(cost)):
                    if cost[r, c] <= self.max_distance:
                        track = self.tracks[tracks[c]]
                        ids[mine[r]] = track.id
                        track.position, track.missed = objects[mine[r]][1], 0
                        seen.add(tracks[c])
            new = sorted((i for i in mine if ids[i] is None),
                         key=lambda i: tuple(objects[i][1][:2]))
            for i in new:
                self._started[kind] = self._started.get(kind, 0) + 1
                track = Track(f"{kind}-{self._started[kind]}", kind, objects[i][1])
                self.tracks.append(track)
                seen.add(len(self.tracks) - 1)
                ids[i] = track.id
        kept = []
        for j, track in enumerate(self.tracks):
            if j not in seen:
                track.missed += 1
            if track.missed <= self.keep_frames:
                kept.append(track)
        self.tracks = kept
        return [str(i) for i in ids]
