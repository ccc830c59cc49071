"""Tests of the matching-task domain against hand-written references (no pybullet)."""
import itertools
import json

import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.instructors import DeliberateInstructor

from sim_reference import ref_matches, ref_type

# Table I, written out by hand.
TABLE_I = ["background_color", "bounding_color", "outside_shape", "inside_shape", "size"] + \
    [f"f{i}" for i in range(1, 11)]


def test_feature_names_are_table_one():
    expected = [f"object.{a}" for a in TABLE_I] + [f"place.{a}" for a in TABLE_I]
    assert list(mt.FEATURE_NAMES) == expected
    assert len(mt.FEATURE_NAMES) == 30
    assert set(mt.BLOCK_VALUES["outside_shape"]) == {"cube", "cylinder"}
    assert set(mt.PLACE_VALUES["inside_shape"]) == {"rectangle", "ellipse"}
    assert set(mt.BLOCK_VALUES["size"]) == set(mt.PLACE_VALUES["size"]) == {"1", "2"}
    assert set(mt.PLACE_VALUES["f7"]) == {"0", "1"}


def test_tasks_have_four_true_features_and_task1_is_table_two():
    assert len(mt.TASKS) == 5
    for rule in mt.TASKS.values():
        assert len(rule.relevant_features) == 4
    assert set(mt.PAPER_TASK.relevant_features) == {
        "object.background_color", "object.outside_shape",
        "place.background_color", "place.outside_shape"}
    # the five rules are different
    assert len({r.pairs for r in mt.TASKS.values()}) == 5


def test_sample_scene_over_many_seeds_and_varies_block_types():
    seen = set()
    for seed in range(300):
        scene = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(seed))
        types = {ref_type([q.attributes["background_color"], q.attributes["outside_shape"]])
                 for q in scene.places}
        assert types == set(itertools.product((0, 1), repeat=2))  # places cover all 4
        for b in scene.blocks:
            assert sum(ref_matches(mt.PAPER_TASK, b, q) for q in scene.places) == 1
            seen.add(tuple(b.attributes[a] for a in TABLE_I[:5]))
    assert len(seen) == 32  # every combination of the five visible block attributes occurs


def test_one_positive_three_negatives_per_block_in_feature_order():
    rule = mt.TASKS["task2"]
    scene = mt.sample_scene(rule, np.random.default_rng(3))
    assignment = mt.demonstrate(scene, rule)
    rows = mt.instances(scene, assignment)
    assert len(rows) == 20
    for b in scene.blocks:
        mine = [r for r in rows if r[0] == b.id]
        assert sorted(r[3] for r in mine) == [0, 0, 0, 1]
        assert [r[1] for r in mine] == [q.id for q in scene.places]
        for _, pid, values, label in mine:
            q = scene.place(pid)
            for name, v in zip(mt.FEATURE_NAMES, values):
                side, attr = name.split(".")
                assert v == (b if side == "object" else q).attributes[attr]
            assert label == int(ref_matches(rule, b, q))


def test_record_feeds_the_learners_dataset():
    from pbd_learner.dataset import Dataset
    rec = mt.demonstration_record(mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(0)),
                                  mt.PAPER_TASK)
    rec = json.loads(json.dumps(rec))  # it is one JSONL line
    data = Dataset.empty(rec["features"])
    data.append(rec["features"], rec["instances"], rec["labels"])
    assert data.n_instances == 20 and int(data.y.sum()) == 5


def test_same_seed_same_scene_and_roundtrip():
    a = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(11))
    b = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(11))
    c = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(12))
    assert a == b and a.to_dict() == b.to_dict()
    assert a.to_dict() != c.to_dict()
    assert mt.scene_from_seed(mt.PAPER_TASK, a.seed, scene_id=a.scene_id) == a
    assert mt.Scene.from_dict(json.loads(json.dumps(a.to_dict()))) == a
    d1 = [DeliberateInstructor(mt.PAPER_TASK, np.random.default_rng(5)).next_scene()
          for _ in range(2)]
    assert d1[0] == d1[1]
    i1 = DeliberateInstructor(mt.PAPER_TASK, np.random.default_rng(5))
    i2 = DeliberateInstructor(mt.PAPER_TASK, np.random.default_rng(5))
    assert [i1.next_scene().to_dict() for _ in range(4)] == \
           [i2.next_scene().to_dict() for _ in range(4)]


def test_judge_block_by_block():
    rule = mt.PAPER_TASK
    scene = mt.sample_scene(rule, np.random.default_rng(4))
    truth = mt.demonstrate(scene, rule)
    assert all(ok for _, ok, _ in mt.judge(scene, rule, truth))
    wrong = dict(truth)
    b0 = scene.blocks[0].id
    wrong[b0] = next(q.id for q in scene.places if q.id != truth[b0])
    wrong[scene.blocks[1].id] = None
    verdict = {b: (ok, why) for b, ok, why in mt.judge(scene, rule, wrong)}
    assert [b for b, _, _ in mt.judge(scene, rule, wrong)] == [b.id for b in scene.blocks]
    assert verdict[b0][0] is False and "does not match" in verdict[b0][1]
    assert verdict[scene.blocks[1].id] == (False, f"{scene.blocks[1].id} was not placed "
                                                  "on any place")
    assert all(verdict[b.id][0] for b in scene.blocks[2:])
    with pytest.raises(ValueError, match="no blocks"):
        mt.judge(scene, rule, {"zz": "p0"})
    with pytest.raises(ValueError, match="unknown place"):
        mt.judge(scene, rule, {b0: "p9"})


def test_bad_input_is_rejected_clearly():
    with pytest.raises(ValueError, match="not one of"):
        mt.SceneObject("b0", "block", {**{a: "0" for a in TABLE_I}, "outside_shape": "ellipse"})
    with pytest.raises(ValueError, match="cannot pair"):
        mt.MatchingRule("bad", (("background_color", "outside_shape"),))
    with pytest.raises(ValueError, match="used twice"):
        mt.MatchingRule("bad", (("size", "size"), ("size", "size")))
    with pytest.raises(ValueError, match="n_places"):
        mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(0), n_places=5)
    scene = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(0))
    one_pair = mt.MatchingRule("colour", (("background_color", "background_color"),))
    with pytest.raises(ValueError, match="expected exactly one"):
        mt.demonstrate(scene, one_pair)  # two places share each color
    with pytest.raises(ValueError, match="assigned to"):
        mt.instances(scene, {})
