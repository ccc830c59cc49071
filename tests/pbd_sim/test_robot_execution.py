"""The robot's execution: the decision rule (pure) and carrying out a model in the world."""
import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.execution import execute, plan_execution
from pbd_sim.instructors import DeliberateInstructor
from pbd_sim.world import TabletopWorld

from sim_reference import ref_assignment, ref_matches

SCENE = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(5))


def table_score(table):
    """Make a model given as {(block id, place id): score}; pairs not listed score 0."""
    return lambda b, q: table.get((b.id, q.id), 0.0)


def test_one_positive_place_is_taken():
    truth = ref_assignment(SCENE, mt.PAPER_TASK)
    plan = plan_execution(SCENE, lambda b, q: float(ref_matches(mt.PAPER_TASK, b, q)))
    assert {d.block_id: d.place_id for d in plan} == truth
    assert all("only positive" in d.reason for d in plan)


def test_several_positives_most_confident_then_place_order():
    plan = plan_execution(SCENE, table_score({
        ("b0", "p1"): 0.7, ("b0", "p3"): 0.9,            # most confident wins
        ("b1", "p2"): 0.8, ("b1", "p0"): 0.8,            # tie: p0 comes first in the scene
        ("b2", "p2"): 0.5,                               # not above the threshold
        ("b3", "p3"): 0.51}))
    d = {x.block_id: x for x in plan}
    assert d["b0"].place_id == "p3" and d["b0"].positives == ("p1", "p3")
    assert d["b1"].place_id == "p0" and "tie" in d["b1"].reason
    assert d["b2"].place_id is None and "stays" in d["b2"].reason
    assert d["b3"].place_id == "p3"
    assert d["b4"].place_id is None and d["b4"].score is None
    assert [x.block_id for x in plan] == [b.id for b in SCENE.blocks]


def test_bad_scores_are_rejected():
    with pytest.raises(ValueError, match="fraction"):
        plan_execution(SCENE, lambda b, q: 1.5)
    with pytest.raises(ValueError, match="fraction"):
        plan_execution(SCENE, lambda b, q: float("nan"))
    with pytest.raises(ValueError, match="threshold"):
        plan_execution(SCENE, lambda b, q: 0.0, threshold=1.0)


@pytest.fixture(scope="module")
def world():
    w = TabletopWorld()
    yield w
    w.close()


def test_correct_model_puts_all_blocks_right(world):
    rule = mt.PAPER_TASK
    for seed in (3, 4):
        scene = DeliberateInstructor(rule, np.random.default_rng(seed)).next_scene()
        world.load_scene(scene)
        events = []
        world.add_listener(events.append)
        report = execute(world, plan_execution(scene, lambda b, q: float(rule.matches(b, q))))
        world.remove_listener(events.append)
        assert report.failures == []
        assert report.final_places == ref_assignment(scene, rule)
        assert [e.placed_by for e in events] == ["robot"] * 5
        assert all(ok for _, ok, _ in mt.judge(scene, rule, report.final_places))


def test_wrong_model_puts_blocks_where_it_says_and_is_judged_wrong(world):
    rule = mt.PAPER_TASK
    scene = DeliberateInstructor(rule, np.random.default_rng(8)).next_scene()
    truth = ref_assignment(scene, rule)
    ids = [q.id for q in scene.places]
    wrong = {b: ids[(ids.index(p) + 1) % len(ids)] for b, p in truth.items()}  # next place
    world.load_scene(scene)
    report = execute(world, plan_execution(scene, table_score(
        {(b, p): 1.0 for b, p in wrong.items()})))
    assert report.failures == []
    assert report.final_places == wrong
    verdict = mt.judge(scene, rule, report.final_places)
    assert not any(ok for _, ok, _ in verdict)


def test_blocks_without_a_positive_place_stay_and_are_reported(world):
    world.load_scene(SCENE)
    plan = plan_execution(SCENE, table_score({("b0", "p0"): 0.9}))
    report = execute(world, plan)
    assert report.unplaced == ["b1", "b2", "b3", "b4"]
    assert report.final_places["b0"] == "p0"
    assert all(report.final_places[b] is None for b in report.unplaced)
    assert "b1 stays" in report.summary()
    with pytest.raises(ValueError, match="plan covers"):
        execute(world, plan[:2])
