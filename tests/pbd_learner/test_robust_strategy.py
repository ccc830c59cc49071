"""
The robust strategy: exact's answer on clean data, and the true set on a mistake.

On a mistake: the true set, the mistaken placement as its top suspect, and the
instructor's answers used.
"""
import numpy as np
import pytest

from pbd_learner.refinement import IncrementalLearner
from pbd_sim import matching_task as mt
from pbd_sim.errors import PlacementErrors
from pbd_sim.instructors import RandomInstructor


def teach(strategy, task, seed, n, mistakes=0, within=4):
    """Feed a learner ``n`` random demonstrations, ``mistakes`` of the placements wrong."""
    rule = mt.TASKS[task]
    instructor = RandomInstructor(rule, np.random.default_rng(seed))
    errors = PlacementErrors(np.random.default_rng([seed, 1]), mistakes=mistakes, within=within)
    learner, scenes, updates = IncrementalLearner(strategy), [], []
    for i in range(n):
        scene = instructor.next_scene()
        scenes.append(scene)
        record = mt.demonstration_record(scene, rule,
                                         errors.apply(scene, mt.demonstrate(scene, rule), i))
        updates.append(learner.add_record(record))
    return learner, updates, scenes, errors


@pytest.mark.parametrize("task", ["task1", "task3", "task5"])
def test_on_clean_data_it_gives_exacts_answer_and_suspects_nothing(task):
    for seed in range(4):
        _, exact, _, _ = teach("exact", task, seed, 6)
        _, robust, _, _ = teach("robust", task, seed, 6)
        for e, r in zip(exact, robust):
            assert r.subset == e.subset and r.alternatives == e.alternatives
            assert r.suspects == () and r.train_accuracy == 1.0


@pytest.mark.parametrize("task", ["task1", "task5"])
def test_one_mistake_is_the_top_suspect_with_the_rules_place_suggested(task):
    rule = mt.TASKS[task]
    for seed in range(4):
        learner, updates, scenes, errors = teach("robust", task, seed, 10, mistakes=1)
        (scene_id, block), = errors.wrong
        scene = next(s for s in scenes if s.scene_id == scene_id)
        top = updates[-1].suspects[0]
        assert (top.demonstration_id, top.block_id) == (f"demo-{scene_id}", block)
        assert top.suggested_place_id == mt.demonstrate(scene, rule)[block]
        assert top.place_id != top.suggested_place_id and top.confidence > 0.9
        assert set(updates[-1].subset) == set(rule.relevant_features)
        # exact, with the same data, cannot find the true set
        _, exact, _, _ = teach("exact", task, seed, 10, mistakes=1)
        assert set(exact[-1].subset) != set(rule.relevant_features)


def test_answers_leave_a_mistake_out_or_keep_an_intended_placement():
    learner, updates, _, errors = teach("robust", "task1", 2, 8, mistakes=1)
    top = updates[-1].suspects[0]
    told = learner.tell_placement(top.demonstration_id, top.block_id, mistake=True)
    assert told.suspects == () and told.demonstration == updates[-1].demonstration
    assert set(told.subset) == set(updates[-1].subset)
    twin, twin_updates, _, _ = teach("robust", "task1", 2, 8, mistakes=1)
    intended = twin.tell_placement(top.demonstration_id, top.block_id, mistake=False)
    assert all((s.demonstration_id, s.block_id) != (top.demonstration_id, top.block_id)
               for s in intended.suspects)
    assert (intended.subset != twin_updates[-1].subset
            or intended.suspects != twin_updates[-1].suspects)
    with pytest.raises(ValueError, match="no block 'b9'"):
        learner.tell_placement(top.demonstration_id, "b9", True)
    with pytest.raises(ValueError, match="does not take answers about placements"):
        teach("exact", "task1", 2, 2)[0].tell_placement(top.demonstration_id, "b0", True)


def test_a_tie_is_reported_as_a_tie():
    # one feature explains everything but two instances that disagree about a=1, seen
    # nowhere else: which of the two is wrong cannot be told (each instance is a placement)
    learner = IncrementalLearner("robust")
    learner.add_demonstration(["a"], [["0"], ["0"], ["2"], ["2"], ["1"]], [0, 0, 1, 1, 1],
                              demonstration_id="one")
    u = learner.add_demonstration(["a"], [["1"], ["0"]], [0, 0], demonstration_id="two")
    assert u.subset == ("a",)
    assert {(s.demonstration_id, s.block_id) for s in u.suspects} == {("one", "#4"), ("two", "#0")}
    assert all(s.confidence == pytest.approx(0.5) for s in u.suspects)
    assert any("2 explanations tie" in s.reason for s in u.steps)


def misplaced_second_demonstration(task, seed, n=3):
    """``n`` random demonstrations of ``task``; in the second, b0 is put on another place."""
    rule = mt.TASKS[task]
    instructor = RandomInstructor(rule, np.random.default_rng(seed))
    learner, updates = IncrementalLearner("robust"), []
    for i in range(n):
        scene = instructor.next_scene()
        placements = dict(mt.demonstrate(scene, rule))
        if i == 1:
            placements["b0"] = next(p.id for p in scene.places if p.id != placements["b0"])
        updates.append(learner.add_record(mt.demonstration_record(scene, rule, placements)))
    return learner, updates


def test_a_suspect_never_suggests_the_place_it_is_on():
    # A suspect of a tied explanation used to take its suggestion from the model of the
    # best explanation, which keeps that placement: "you put b1 on p3; everything else
    # says p3". Before the fix, task1 seeds 0 and 2 gave such suspects at the second
    # demonstration; the sweep counts every suspect of every update.
    suspects = 0
    for task in ("task1", "task3"):
        for seed in range(6):
            _, updates = misplaced_second_demonstration(task, seed)
            for u in updates:
                for s in u.suspects:
                    suspects += 1
                    assert s.suggested_place_id != s.place_id, (task, seed, s)
    assert suspects > 10


def test_tied_suspects_name_each_other_and_the_question_says_one_of_them_is_wrong():
    from pbd_learner.questions import placement_question_text, QuestionPolicy

    learner, updates = misplaced_second_demonstration("task1", 0, n=2)
    u = updates[-1]
    tied = [s for s in u.suspects if s.rivals]
    assert tied, u.suspects
    s = tied[0]
    assert s.confidence == pytest.approx(0.5)
    keys = {(r.demonstration_id, r.block_id) for r in u.suspects}
    assert set(s.rivals) <= keys and (s.demonstration_id, s.block_id) not in s.rivals
    rival = next(r for r in u.suspects if (r.demonstration_id, r.block_id) == s.rivals[0])
    text = placement_question_text(s, u.suspects)
    assert text.startswith("One of these placements is wrong: in demonstration "
                           f"{s.demonstration_id} you put {s.block_id} on {s.place_id} (")
    assert (f"or in demonstration {rival.demonstration_id} you put {rival.block_id} on "
            f"{rival.place_id} (") in text
    assert text.endswith(f"Was it {s.block_id} on {s.place_id} in {s.demonstration_id}?")
    question = QuestionPolicy().question(learner, [], 2)
    assert question.text == placement_question_text(u.suspects[0], u.suspects)
    assert "equally cheap explanations" in question.reason
    assert question.suggested_place_id != question.place_id


def test_a_sure_suspect_is_asked_about_alone():
    from pbd_learner.questions import placement_question_text
    from pbd_learner.strategies import Suspect

    sure = Suspect("demo-a", "b0", "p2", "p1", 0.97)
    assert placement_question_text(sure, [sure]) == (
        "In demonstration demo-a you put b0 on p2; everything else says p1. "
        "Was that a mistake?")
    lost = Suspect("demo-a", "b0", "p2", "", 0.97)
    assert placement_question_text(lost, [lost]).endswith(
        "nothing else names a place for it. Was that a mistake?")
    many = Suspect("d", "b0", "p2", "p1", 0.5, tuple(("d", f"b{i}") for i in range(1, 6)))
    rivals = [Suspect("d", f"b{i}", "p0", "p3", 0.5, (("d", "b0"),)) for i in range(1, 6)]
    text = placement_question_text(many, [many, *rivals])
    assert text.count("you put") == 4 and ", or 2 other placements." in text
