"""
A world's memory stays flat over many scene loads, and a reused body behaves like a new one.

pybullet keeps the memory of every shape and most of every removed body; the world reuses
both (pbd_sim.bodies.BodyPool). Before, one load cost about 1.5 MB. A parked body sleeps,
so it costs the physics nothing (a placement cost 3x more with 75 bodies than with 12).
"""
import numpy as np

from pbd_sim import matching_task as mt
from pbd_sim.world import TabletopWorld

RULE = mt.TASKS["task1"]


def rss_mb() -> float:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise AssertionError("no VmRSS in /proc/self/status")


def test_a_thousand_scene_loads_grow_the_world_by_less_than_20_mb():
    with TabletopWorld() as world:
        for seed in range(20):                  # warm-up: the first bodies of each look
            world.load_scene(mt.scene_from_seed(RULE, seed))
        before = rss_mb()
        for seed in range(20, 1020):
            world.load_scene(mt.scene_from_seed(RULE, seed))
        growth = rss_mb() - before
        # Each scene is really there: its blocks at home, on no place.
        assert world.scene.seed == 1019
        assert set(world.final_places().values()) == {None}
    assert growth < 20.0, f"1,000 scene loads grew the process by {growth:.1f} MB"


def placed_poses(world, scene):
    world.load_scene(scene)
    out = {}
    for block, place in mt.demonstrate(scene, RULE).items():
        result = world.place_block(block, place, use_arm=(block == scene.blocks[0].id))
        assert result.success, result.message
        out[block] = result.final_pose
    return out


def test_a_scene_in_reused_bodies_places_like_in_a_fresh_world():
    scene = mt.scene_from_seed(RULE, 7)
    with TabletopWorld() as fresh:
        expected = placed_poses(fresh, scene)
    with TabletopWorld() as used:
        for seed in range(30):                  # bodies moved, placed and parked before
            placed_poses(used, mt.scene_from_seed(RULE, seed))
        got = placed_poses(used, scene)
        assert set(used.final_places().values()) <= {q.id for q in scene.places}
    for block in expected:
        np.testing.assert_allclose(got[block][0], expected[block][0], atol=1e-4)
        np.testing.assert_allclose(got[block][1], expected[block][1], atol=1e-3)


def test_parked_bodies_are_left_out_of_the_physics():
    with TabletopWorld() as world:
        for seed in range(3):
            world.load_scene(mt.scene_from_seed(RULE, seed))
        on_table = set(world._blocks.values()) | set(world._places.values())
        parked = [body for body in world._pool._spot if body not in on_table]
        blocks = [body for body in parked if world.bc.getDynamicsInfo(body, -1)[0] > 0]
        assert blocks, "no parked block to watch"
        for _ in range(10):     # by now a body only put to sleep is awake again (bodies.py)
            world.bc.stepSimulation()
        before = {body: world.bc.getBasePositionAndOrientation(body) for body in parked}
        world.place_block(world.scene.blocks[0].id, world.scene.places[0].id)
        # Awake on the shelf, a block's contact with it moves it a little on every step.
        moved = [body for body in parked
                 if world.bc.getBasePositionAndOrientation(body) != before[body]]
        assert moved == [], f"{len(moved)} of {len(blocks)} parked blocks were stepped"
