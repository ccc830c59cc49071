"""
The mistakes experiment (``./pbd compare --suite mistakes``).

Error models, runs, cleanlab's placements, corrections and the command.
"""
import dataclasses
import json
from pathlib import Path
import subprocess

import numpy as np
import pytest

from pbd_learner.refinement import IncrementalLearner
from pbd_sim import matching_task as mt
from pbd_sim.experiments import mistakes as mx

# The installed pbd (./pbd runs it after checking the set-up, which it does on every call:
# seconds each, and the 120 s timeouts ran out on a loaded machine).
PBD = Path(__file__).resolve().parents[2] / "ros2_ws/install/pbd_tools/lib/pbd_tools/pbd"


def without_clock(run) -> dict:
    d = mx.run_dict(run)
    d.pop("clock")
    return d


def test_runs_do_not_depend_on_repetition_or_worker_processes():
    conditions = [mx.Condition("m", mistakes=2, demos=4,
                               learners=("robust", "robust+ask", "exact", "cleanlab",
                                         "robust+corrections"), executions=4)]
    one = mx.run_all(conditions, 2, tasks=("task1", "task3"), processes=1)
    two = mx.run_all(conditions, 2, tasks=("task1", "task3"), processes=2)
    assert [without_clock(r) for r in one] == [without_clock(r) for r in two]
    assert len(one) == 5 * 2 * 2
    # different seeds give different data: the comparison above is not vacuous
    robust = [r for r in one if r.learner == "robust"]
    assert len({json.dumps(r.mistakes) for r in robust}) > 1


def test_planned_mistakes_land_in_the_first_12_demonstrations():
    for seed in range(4):
        teacher = mx.ErringInstructor(mx.Condition("m", mistakes=3), "task2", seed)
        records = [teacher.next_record() for _ in range(20)]
        assert len(teacher.mistakes) == 3
        assert all(1 <= n <= 12 for n, _, _ in teacher.mistakes)
        rule = mt.TASKS["task2"]
        for n, demo_id, block in teacher.mistakes:
            record = records[n - 1]
            assert record["demonstration_id"] == demo_id
            assert teacher.was_mistake(demo_id, block)
            # the block's positive instance is on a place that does not match it
            i = next(i for i, (b, y) in enumerate(zip(record["blocks"], record["labels"]))
                     if b == block and y == 1)
            assert not matches(rule, record["instances"][i])
        # the other placements are right
        wrong = {(d, b) for _, d, b in teacher.mistakes}
        for record in records:
            for b, y, row in zip(record["blocks"], record["labels"], record["instances"]):
                if y == 1 and (record["demonstration_id"], b) not in wrong:
                    assert matches(rule, row)


def matches(rule, row) -> bool:
    """Whether an instance's values satisfy ``rule`` (the positive of a right placement)."""
    value = dict(zip(mt.FEATURE_NAMES, row))
    return all(mt.corresponds(a, value[f"object.{a}"], b, value[f"place.{b}"])
               for a, b in rule.pairs)


def test_rate_zero_makes_no_mistake_and_rate_one_every_placement_wrong():
    clean = mx.ErringInstructor(mx.Condition("c", mistake_rate=0.0), "task1", 0)
    for _ in range(24):
        clean.next_record()
    assert clean.mistakes == []
    always = mx.ErringInstructor(mx.Condition("a", mistake_rate=1.0), "task1", 0)
    always.next_record()
    assert len(always.mistakes) == 5


def test_misreadings_change_what_the_learner_sees_not_what_the_instructor_does():
    truth = mx.ErringInstructor(mx.Condition("c"), "task4", 3).next_record()
    seen = mx.ErringInstructor(mx.Condition("x", misread_rate=1.0), "task4", 3).next_record()
    assert seen["labels"] == truth["labels"] and seen["places"] == truth["places"]
    assert all(a != b for r, s in zip(truth["instances"], seen["instances"])
               for a, b in zip(r, s))


def test_misreadings_confined_to_one_attribute_change_only_its_columns():
    # bounding_color is a rule attribute of task4: at rate 1 every one of its values flips
    truth = mx.ErringInstructor(mx.Condition("c"), "task4", 3).next_record()
    seen = mx.ErringInstructor(mx.Condition("x", misread_rate=1.0,
                                            misread_attributes=("bounding_color",)),
                               "task4", 3).next_record()
    flipped = {truth["features"][j] for r, s in zip(truth["instances"], seen["instances"])
               for j, (a, b) in enumerate(zip(r, s)) if a != b}
    assert flipped == {"object.bounding_color", "place.bounding_color"}
    assert seen["labels"] == truth["labels"]


def test_a_confined_misreading_draws_as_the_unconfined_one():
    # one draw per value either way: confined to every attribute, it is the unconfined model
    from pbd_sim.errors import misread
    scene = mt.sample_scene(mt.TASKS["task2"], np.random.default_rng(1))
    one, two = np.random.default_rng(7), np.random.default_rng(7)
    assert misread(scene, one, 0.3) == misread(scene, two, 0.3, mt.ATTRIBUTES)
    assert one.random() == two.random()
    confined = misread(scene, np.random.default_rng(7), 0.3, ("size",))
    assert {a for o, c in zip(scene.blocks + scene.places, confined.blocks + confined.places)
            for a in o.attributes if o.attributes[a] != c.attributes[a]} == {"size"}


def test_misread_attribute_names_are_checked_and_quoted_in_part():
    from pbd_sim.commands.compare import misread_attributes
    assert misread_attributes(None) == ()
    assert misread_attributes("size, bounding_color,size") == ("size", "bounding_color")
    for bad in ("colour", "", "size," + "x" * 500):
        with pytest.raises(ValueError, match="the attributes are background_color") as err:
            misread_attributes(bad)
        assert len(str(err.value)) < 300


def test_rank_placements_orders_placements_by_their_best_instance():
    placement_of = ["a", "a", "b", "b", "c", "d"]
    assert mx.rank_placements(placement_of, [3, 0, 1, 4]) == ["b", "a", "c"]
    assert mx.rank_placements(placement_of, []) == []


def test_cleanlab_flags_map_to_the_instances_placements(monkeypatch):
    import cleanlab.filter
    scene_rng = np.random.default_rng(7)
    rule = mt.TASKS["task1"]
    records = [mt.demonstration_record(mt.sample_scene(rule, scene_rng, scene_id=f"s{i}"), rule)
               for i in range(2)]
    # instance 21 is block 0's second place in demonstration 2 (5 blocks x 4 places each),
    # 7 block 1's last place in demonstration 1, 4 block 1's first
    monkeypatch.setattr(cleanlab.filter, "find_label_issues",
                        lambda labels, probabilities, **kw: np.array([21, 7, 4]))
    assert mx.cleanlab_placements(records, folds=2) == [("demo-s1", "b0"), ("demo-s0", "b1")]


def test_detection_counts_flags_against_the_mistakes_seen():
    run = mx.Run("m", "robust", "task1", 0,
                 mistakes=[[2, "d2", "b0"], [13, "d13", "b4"]],   # the second one not seen yet
                 flagged=[["d5", "b1"], ["d2", "b0"], ["d7", "b3"]])
    d = mx.detection_summary([run], seen=12)
    assert (d["true_positives"], d["false_positives"], d["missed"]) == (1, 2, 0)
    assert d["precision"] == pytest.approx(1 / 3) and d["recall"] == 1.0
    assert d["top_hit"] == 0.0
    run.flagged = [["d2", "b0"]]
    assert mx.detection_summary([run])["top_hit"] == 1.0


def test_a_correction_is_the_right_place_positive_and_the_robots_negative():
    scene = mt.sample_scene(mt.TASKS["task1"], np.random.default_rng(1), scene_id="e")
    right = mt.demonstrate(scene, mt.TASKS["task1"])["b2"]
    robot = next(q.id for q in scene.places if q.id != right)
    record = mt.correction_record(scene, {"b2": (right, robot)}, "correction-1")
    block = [scene.block("b2").attributes[a] for a in mt.ATTRIBUTES]
    assert record["demonstration_id"] == "correction-1"
    assert record["blocks"] == ["b2", "b2"] and record["places"] == [right, robot]
    assert record["labels"] == [1, 0]
    assert record["instances"] == [block + [scene.place(q).attributes[a] for a in mt.ATTRIBUTES]
                                   for q in (right, robot)]


def test_the_corrections_loop_teaches_only_the_wrong_blocks(monkeypatch):
    taught = []
    add = IncrementalLearner.add_record
    monkeypatch.setattr(IncrementalLearner, "add_record",
                        lambda self, record: taught.append(record) or add(self, record))
    rule = mt.TASKS["task3"]
    runs = [mx.run_loop(mx.Condition("c", executions=6), "exact+corrections", "task3", s)
            for s in range(3)]
    corrections = [r for r in taught if r["demonstration_id"].startswith("correction-")]
    assert len(taught) - len(corrections) == 3          # one demonstration per run
    assert corrections
    for record in corrections:
        assert len(set(record["blocks"])) == 1
        assert record["labels"] in ([1, 0], [1])        # [1]: the robot left it
        assert matches(rule, record["instances"][0])
        assert all(not matches(rule, row) for row in record["instances"][1:])
    for r in runs:
        for event in (r.first_correct, r.first_true):
            if event is not None:
                assert event["placements"] == 5 * event["demonstrations"] + event["corrections"]
    assert sum(r.first_true["corrections"] for r in runs if r.first_true) <= len(corrections)


def test_headline_checks_the_targets():
    s = {"runs": 1, "horizon": 12, "rate_after": {4: 1.0, 12: 1.0},
         "certain_rate_after": {4: 0.98, 12: 1.0}, "false_suspect_share": 0.03,
         "update_seconds": {"mean": 0.1, "max": 1.0, "slowest": ["task1", 0, 3]}}
    heads = mx.headline({"clean": {"demos": 12, "learners": {"robust": s}, "detection": {},
                                   "loops": {}}})
    met = {h["what"]: h["met"] for h in heads}
    assert met["robust: true set after 12"] is None
    assert met["robust: exact within 4 (true set and certain after 4)"] is False
    assert met["robust: updates from the 3rd on with a false suspect"] is False


def test_compare_suite_mistakes_writes_every_output(tmp_path):
    # through the built tool, as a user runs it (the bootstrap is a no-op when current)
    out = tmp_path / "mistakes"
    learners = "robust,robust+ask,cleanlab,exact+corrections"
    done = subprocess.run([str(PBD), "compare", "--suite", "mistakes", "--seeds", "1",
                           "--demos", "3", "--executions", "3", "--learner", learners,
                           "--jobs", "2", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "runs/s" not in done.stderr and "it/s" not in done.stderr   # no bar off a tty
    data = json.loads((out / "mistakes.json").read_text())
    expected = sum(len([lr for lr in c.learners if lr in learners.split(",")])
                   for c in mx.SUITE) * len(mt.TASKS)
    assert len(data["runs"]) == expected
    assert [c["name"] for c in data["config"]["conditions"]] == [c.name for c in mx.SUITE]
    assert data["config"]["command"].startswith("./pbd compare --suite mistakes --seeds 1")
    assert data["summary"]["mistakes-1"]["detection"]["cleanlab"]["runs"] == len(mt.TASKS)
    assert data["summary"]["clean"]["loops"]["exact+corrections"]["runs"] == len(mt.TASKS)
    table = (out / "mistakes.md").read_text()
    assert "## Headline numbers" in table and "| mistakes-1 | robust+ask |" not in table
    assert "| mistakes-1 | robust: true set after 3 |" in table
    assert (out / "mistakes.png").stat().st_size > 0


def test_compare_with_one_error_model(tmp_path):
    out = tmp_path / "one"
    done = subprocess.run([str(PBD), "compare", "--mistake-rate", "0.1", "--misread-rate",
                           "0.01", "--misread-attribute", "bounding_color", "--seeds", "1",
                           "--demos", "2", "--learner", "paper,robust", "--jobs", "1",
                           "--search-steps", "500", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "mistakes.json").read_text())
    (condition,) = data["config"]["conditions"]
    assert condition["name"] == "rate-0.1+misread-0.01-bounding_color"
    assert (condition["mistake_rate"], condition["misread_rate"]) == (0.1, 0.01)
    assert condition["misread_attributes"] == ["bounding_color"]
    assert "each bounding_color value misread" in condition["describe"]
    assert condition["search_steps"] == 500
    assert "--misread-rate 0.01 --misread-attribute bounding_color --search-steps 500" in \
        data["config"]["command"]
    assert {r["learner"] for r in data["runs"]} == {"paper", "robust"}


def test_a_search_limit_reaches_robust_and_is_counted():
    limited = mx.Condition("limited", mistake_rate=0.1, demos=6, search_steps=1)
    assert limited.strategy_params("robust") == {"search_steps": 1}
    assert limited.strategy_params("exact") == {}
    assert mx.Condition("free").strategy_params("robust") == {}
    cut = mx.run_learner(limited, "robust", "task1", 3)
    free = mx.run_learner(dataclasses.replace(limited, search_steps=None), "robust", "task1", 3)
    assert cut.clock.cut_short > 0 and free.clock.cut_short == 0
    assert mx.update_seconds([cut, free])["cut_short"] == cut.clock.cut_short


@pytest.mark.parametrize("options, message", [
    (["--mistakes", "-1"], "--mistakes must be in 0..60"),
    (["--mistakes", "61"], "--mistakes must be in 0..60"),
    (["--mistake-rate", "1.5"], "--mistake-rate must be a probability"),
    (["--misread-rate", "-0.1"], "--misread-rate must be a probability"),
    (["--misread-attribute", "size"], "--misread-attribute chooses which values"),
    (["--misread-rate", "0.1", "--misread-attribute", "hue"], "no attribute 'hue'"),
    (["--suite", "beyond", "--mistakes", "1"], "--suite beyond runs its own conditions"),
    (["--suite", "mistakes", "--learner", "nonsense"], "unknown learner nonsense"),
    (["--mistakes", "1", "--search-steps", "0"], "--search-steps must be at least 1"),
    (["--search-steps", "100"], "--search-steps limits robust in the mistakes runs"),
    (["--observer", "camera", "--mistakes", "1", "--search-steps", "100"],
     "--search-steps limits robust in the mistakes runs"),
])
def test_compare_refuses_bad_error_options(tmp_path, options, message):
    bad = subprocess.run([str(PBD), "compare", *options, "--out", str(tmp_path / "x")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and message in bad.stderr, bad.stderr
    assert not (tmp_path / "x").exists()
