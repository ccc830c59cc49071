"""
The proposer's mirror of the learner's data: what the history leaves out is left out.

Each case is compared with a Dataset built by hand from the demonstrations that should
count, rows of left-out placements removed by hand, in the learner's order.
"""
from __future__ import annotations

import numpy as np
import pytest

from pbd_learner.dataset import Dataset, DatasetError
from pbd_learner.schema import DemonstrationInput
from pbd_sim.instructors import RandomInstructor
from pbd_sim.matching_task import demonstrate, demonstration_record, PAPER_TASK
from pbd_sim.nodes.learned_demonstrations import LearnedDemonstrations


def _demos(n: int, seed: int = 3) -> list[DemonstrationInput]:
    instructor = RandomInstructor(PAPER_TASK, np.random.default_rng(seed))
    demos = []
    for i in range(n):
        scene = instructor.next_scene()
        r = demonstration_record(scene, PAPER_TASK, demonstrate(scene, PAPER_TASK))
        demos.append(DemonstrationInput(f"d{i + 1}", tuple(r["features"]),
                                        tuple(tuple(row) for row in r["instances"]),
                                        tuple(r["labels"]), tuple(r["blocks"]),
                                        tuple(r["places"])))
    return demos


def _by_hand(demos, without_blocks=()) -> Dataset:
    """Make the Dataset of ``demos`` in order, without the rows of (id, block) pairs given."""
    data = Dataset.empty(demos[0].feature_names)
    for d in demos:
        keep = [i for i, b in enumerate(d.blocks) if (d.demonstration_id, b) not in without_blocks]
        data.append(d.feature_names, [d.rows[i] for i in keep], [d.labels[i] for i in keep],
                    demonstration_id=d.demonstration_id, blocks=[d.blocks[i] for i in keep],
                    places=[d.places[i] for i in keep])
    return data


def _same(data: Dataset, expected: Dataset) -> bool:
    return (data.demonstration_ids == expected.demonstration_ids
            and np.array_equal(data.X, expected.X) and np.array_equal(data.y, expected.y)
            and data.place == expected.place)


@pytest.fixture
def demos():
    return _demos(4)


def _mirror(demos, **kwargs) -> LearnedDemonstrations:
    mirror = LearnedDemonstrations(**kwargs)
    for d in demos:
        mirror.add(d)
    return mirror


def test_every_demonstration_counts_until_the_history_leaves_one_out(demos):
    mirror = _mirror(demos)
    assert _same(mirror.data, _by_hand(demos))
    order = [d.demonstration_id for d in demos]
    assert mirror.follow(order, set()) == [] and _same(mirror.data, _by_hand(demos))

    mirror.follow(order, {("d2", "")})
    assert _same(mirror.data, _by_hand([demos[0], demos[2], demos[3]]))
    assert not _same(mirror.data, _by_hand(demos))     # the check can tell them apart

    mirror.follow(order, {("d2", ""), ("d3", "b0")})   # and one placement of d3
    assert _same(mirror.data, _by_hand([demos[0], demos[2], demos[3]],
                                       without_blocks={("d3", "b0")}))


def test_a_restored_demonstration_goes_back_to_its_place_in_the_learners_order(demos):
    mirror = _mirror(demos)
    order = [d.demonstration_id for d in demos]
    mirror.follow(order, {("d2", "")})
    assert mirror.follow(order, set()) == []
    assert _same(mirror.data, _by_hand(demos))        # d2 second again, not last


def test_only_the_newest_retracted_are_kept_and_a_forgotten_one_is_reported_once(demos):
    mirror = _mirror(demos, retracted_kept=1)
    order = [d.demonstration_id for d in demos]
    mirror.follow(order, {("d1", ""), ("d2", "")})
    assert list(mirror.retracted) == ["d2"] and "d1" not in mirror
    assert mirror.follow(order, set()) == ["d1"]       # restored, but no longer held
    assert _same(mirror.data, _by_hand(demos[1:]))
    mirror.follow(order, {("d4", "")})
    assert mirror.follow(order, set()) == []           # d1 was reported already


def test_everything_retracted_leaves_no_data_and_holds_the_bound_only():
    demos = _demos(6)
    mirror = _mirror(demos, retracted_kept=2)
    mirror.follow([d.demonstration_id for d in demos], {(d.demonstration_id, "") for d in demos})
    assert mirror.data is None and mirror.held == {} and len(mirror.retracted) == 2


def test_a_demonstration_heard_after_the_history_that_retracts_it_waits_retracted(demos):
    # a restarted proposer: the latched history may come before the latched demonstration
    mirror = LearnedDemonstrations()
    order = [d.demonstration_id for d in demos]
    mirror.follow(order, {("d1", "")})
    for d in demos:
        mirror.add(d)
    assert _same(mirror.data, _by_hand(demos[1:]))
    mirror.follow(order, set())
    assert _same(mirror.data, _by_hand(demos))


def test_a_demonstration_that_does_not_fit_is_refused_and_changes_nothing(demos):
    mirror = _mirror(demos[:2])
    bad = DemonstrationInput("bad", demos[2].feature_names, demos[2].rows,
                             (2,) * len(demos[2].rows), demos[2].blocks, demos[2].places)
    with pytest.raises(DatasetError, match="labels must be 0 or 1"):
        mirror.add(bad)
    other = DemonstrationInput("other", ("f",), (("1",),), (1,))
    with pytest.raises(DatasetError, match="feature names differ"):
        mirror.add(other)
    assert "bad" not in mirror and "other" not in mirror
    assert _same(mirror.data, _by_hand(demos[:2]))


def test_left_out_of_reads_retractions_and_mistake_answers_from_the_history():
    from pbd_msgs.msg import DemonstrationHistory, DemonstrationRecord, PlacementRecord
    from pbd_sim.nodes.proposer_node import left_out_of

    history = DemonstrationHistory(demonstrations=[
        DemonstrationRecord(demonstration_id="d1", retracted=True, placements=[
            PlacementRecord(block_id="b0")]),
        DemonstrationRecord(demonstration_id="d2", placements=[
            PlacementRecord(block_id="b0", retracted=True),
            PlacementRecord(block_id="b1", answer="mistake"),
            PlacementRecord(block_id="b2", answer="intended"),
            PlacementRecord(block_id="b3", suspected=True)])])
    assert left_out_of(history) == {("d1", ""), ("d2", "b0"), ("d2", "b1")}


def test_a_second_demonstration_of_a_scene_is_refused_as_the_learner_refuses_it(demos):
    import dataclasses

    scened = [dataclasses.replace(d, scene_id=f"scene-{k}") for k, d in enumerate(demos)]
    mirror = _mirror(scened[:2])
    copy = dataclasses.replace(scened[0], demonstration_id="copy-of-d1")
    with pytest.raises(DatasetError, match="scene scene-0 is demonstrated already, by d1"):
        mirror.add(copy)
    assert _same(mirror.data, _by_hand(scened[:2]))
    mirror.follow(["d1", "d2"], {("d1", "")})     # retracted whole: the scene stays taken
    with pytest.raises(DatasetError, match="by d1"):
        mirror.add(copy)
    mirror.add(scened[2])
    assert "d3" in mirror
