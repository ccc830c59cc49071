"""
Tracking ids of the perception node (pbd_sim.perception.tracking), plain Python.

Hand-made frames: objects that move a little keep their ids, whatever order they are
found in; one that jumps further than ``max_distance`` is a new object; a track survives
``keep_frames`` frames unseen and no more.
"""
from __future__ import annotations

import pytest

from pbd_sim.perception.tracking import Tracker

BLOCKS = [("block", (0.40, 0.10, 0.02)), ("block", (0.40, -0.10, 0.02)),
          ("place", (0.60, 0.10, 0.0)), ("place", (0.60, -0.10, 0.0))]


def moved(objects, dx):
    return [(kind, (x + dx, y, z)) for kind, (x, y, z) in objects]


def test_ids_are_numbered_per_kind_in_the_order_of_position():
    assert Tracker().update(BLOCKS) == ["block-2", "block-1", "place-2", "place-1"]


def test_small_moves_keep_the_ids_in_any_order_of_finding():
    tracker = Tracker(max_distance=0.05)
    first = dict(zip(map(str, BLOCKS), tracker.update(BLOCKS)))
    shifted = moved(BLOCKS, 0.01)
    again = tracker.update(list(reversed(shifted)))
    assert list(reversed(again)) == [first[str(o)] for o in BLOCKS]


def test_a_jump_past_max_distance_is_a_new_object_and_the_old_track_is_kept_a_while():
    tracker = Tracker(max_distance=0.05, keep_frames=1)
    tracker.update(BLOCKS[:1])                       # block-1 at x 0.40
    assert tracker.update(moved(BLOCKS[:1], 0.2)) == ["block-2"]
    # block-1 was unseen for one frame: kept, so it is found again where it was
    assert tracker.update(BLOCKS[:1]) == ["block-1"]
    tracker.update([])
    tracker.update([])                               # unseen for two frames: forgotten
    assert tracker.update(BLOCKS[:1]) == ["block-3"]


def test_kinds_never_share_a_track():
    tracker = Tracker(max_distance=0.05)
    tracker.update([("block", (0.5, 0.0, 0.0))])
    assert tracker.update([("place", (0.5, 0.0, 0.0))]) == ["place-1"]


def test_the_same_frames_give_the_same_ids():
    frames = [BLOCKS, moved(BLOCKS, 0.02), moved(BLOCKS, 0.3), moved(BLOCKS, 0.31)]

    def run():
        tracker = Tracker()
        return [tracker.update(f) for f in frames]
    first = run()
    assert first == run()
    assert first[0] == first[1] and first[2] == first[3] != first[0]   # the jump: new ids


@pytest.mark.parametrize("kwargs", [{"max_distance": 0.0}, {"keep_frames": -1}])
def test_nonsense_settings_are_refused(kwargs):
    with pytest.raises(ValueError):
        Tracker(**kwargs)
