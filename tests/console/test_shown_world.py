"""What the world's messages tell the console, in the order they may arrive (no DDS)."""
from __future__ import annotations

from pbd_sim.console.shown_world import ShownWorld
from pbd_sim.matching_task import PAPER_TASK, scene_from_seed


def camera(points, width, height):
    return [(x * width, y * height) for x, y, _ in points]


def scene(k):
    return scene_from_seed(PAPER_TASK, k, scene_id=f"scene-{k}")


def test_a_load_older_than_the_last_is_ignored():
    world = ShownWorld(history=5)
    assert world.load(scene(1), 20)
    assert not world.load(scene(2), 20) and not world.load(scene(2), 15)
    assert world.scene.scene_id == "scene-1" and list(world.scenes) == ["scene-1"]
    assert world.scene_stamps == {"scene-1": 20} and world.stamp == 20
    # a scene the console loaded itself shows before its message (no stamp yet)
    assert world.show(scene(3), None)
    assert world.scene.scene_id == "scene-3" and "scene-3" not in world.scene_stamps


def test_recent_scenes_are_kept_twice_the_history_most_recent_last():
    world = ShownWorld(history=2)
    for k in range(1, 7):
        world.load(scene(k), 10 * k)
    world.load(scene(4), 100)   # shown again: the most recent
    assert list(world.scenes) == ["scene-3", "scene-5", "scene-6", "scene-4"]


def test_pixels_follow_the_objects_the_scene_and_the_picture_size():
    world = ShownWorld(history=5)
    first = scene(1)
    world.load(first, 10, {"b0": (0.5, 0.25, 0.0)}, camera)
    assert world.pixels == {}                       # no picture yet: no size to map onto
    world.picture("11", 100, 40)
    assert world.pixels == {"b0": (50.0, 10.0)}
    world.placed("scene-1", "b0", "human", 12, (0.1, 0.5, 0.0), camera)
    world.placed("scene-9", "b1", "robot", 13, (0.9, 0.9, 0.0), camera)   # not shown now
    assert world.pixels == {"b0": (10.0, 20.0)} and world.robot_stamps == {"scene-9": 13}
    world.picture("9", 300, 300)                    # older than the newest: ignored
    assert (world.image, world.image_size) == ("11", (100, 40))
    world.picture("14", 200, 80)                    # bigger: computed again
    assert world.pixels == {"b0": (20.0, 40.0)}
    world.load(scene(2), 20)                        # another scene: its objects, not these
    assert world.pixels == {}
