"""
The scripted instructors: every scene they show has one matching place per block.

The deliberate one covers the goal state and balances its noise.
"""
import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.instructors import DeliberateInstructor, RandomInstructor

from sim_reference import ref_matches, ref_type

# Table I, written out by hand.
TABLE_I = ["background_color", "bounding_color", "outside_shape", "inside_shape", "size"] + \
    [f"f{i}" for i in range(1, 11)]


@pytest.mark.parametrize("name", sorted(mt.TASKS))
@pytest.mark.parametrize("instructor", [RandomInstructor, DeliberateInstructor])
def test_every_block_has_exactly_one_matching_place(name, instructor):
    rule = mt.TASKS[name]
    inst = instructor(rule, np.random.default_rng(7))
    for _ in range(40 if instructor is RandomInstructor else 8):
        scene = inst.next_scene()
        assert len(scene.blocks) == 5 and len(scene.places) == 4
        for b in scene.blocks:
            hits = [q.id for q in scene.places if ref_matches(rule, b, q)]
            assert len(hits) == 1, (scene.scene_id, b.id, hits)
            assert all(rule.matches(b, q) == ref_matches(rule, b, q) for q in scene.places)
        assert mt.demonstrate(scene, rule) == {
            b.id: next(q.id for q in scene.places if ref_matches(rule, b, q))
            for b in scene.blocks}


@pytest.mark.parametrize("name", sorted(mt.TASKS))
def test_deliberate_scenes_cover_the_16_goal_state_instances(name):
    rule = mt.TASKS[name]
    inst = DeliberateInstructor(rule, np.random.default_rng(2))
    block_type_counts = {}
    for _ in range(4):
        scene = inst.next_scene()
        covered = set()
        for b in scene.blocks:
            bt = ref_type([b.attributes[a] for a in rule.object_attributes])
            block_type_counts[bt] = block_type_counts.get(bt, 0) + 1
            for q in scene.places:
                covered.add((bt, ref_type([q.attributes[a] for a in rule.place_attributes])))
        assert len(covered) == 16
    # the fifth block rotates, so after 4 scenes each block type occurs 5 times
    assert sorted(block_type_counts.values()) == [5, 5, 5, 5]


def test_deliberate_noise_is_balanced_within_each_scene():
    rule = mt.PAPER_TASK
    inst = DeliberateInstructor(rule, np.random.default_rng(9))
    for _ in range(3):
        scene = inst.next_scene()
        for a in TABLE_I:
            if a not in rule.object_attributes:
                counts = sorted(sum(b.attributes[a] == v for b in scene.blocks)
                                for v in mt.BLOCK_VALUES[a])
                assert counts == [2, 3], a
            if a not in rule.place_attributes:
                counts = [sum(q.attributes[a] == v for q in scene.places)
                          for v in mt.PLACE_VALUES[a]]
                assert counts == [2, 2], a
