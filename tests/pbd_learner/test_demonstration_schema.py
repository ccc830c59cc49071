"""The declared schema and its checks (pbd_learner.schema), on small hand-made cases."""
from __future__ import annotations

import pytest

from pbd_learner.demonstration_store import StoredDemonstration
from pbd_learner.schema import (check_demonstration, content_difference, content_key,
                                DemonstrationInput, FeatureSchema, Intake, SchemaError)

NAMES = ("object.color", "place.color", "weight")
SCHEMA = FeatureSchema.make(NAMES, [("red", "green"), ("red", "green"), ()])


def demo(demo_id="d1", *, names=NAMES, rows=None, labels=None, blocks=None, places=None,
         scene_id="s1", instructor="test"):
    """Two blocks on two places: b0 (red) on p0 (red), b1 (green) on p1 (green)."""
    rows = rows if rows is not None else (("red", "red", "1.5"), ("red", "green", "1.5"),
                                          ("green", "red", "2"), ("green", "green", "2"))
    return DemonstrationInput(
        demo_id, tuple(names), tuple(map(tuple, rows)),
        tuple(labels if labels is not None else (1, 0, 0, 1)),
        tuple(blocks if blocks is not None else ("b0", "b0", "b1", "b1")),
        tuple(places if places is not None else ("p0", "p1", "p0", "p1")),
        instructor, scene_id)


def refusal(d, max_instances=100, schema=SCHEMA) -> str:
    with pytest.raises(SchemaError) as err:
        check_demonstration(schema, d, max_instances)
    return str(err.value)


HUGE = "x" * 10_000_000


@pytest.mark.parametrize("field, words", [
    ("demo_id", "demonstration id 'xxx"), ("scene_id", "scene id 'xxx"),
    ("instructor", "instructor 'xxx"), ("blocks", "instance 1: block id 'xxx"),
    ("places", "instance 2: place id 'xxx")])
def test_an_id_or_name_over_the_bound_is_refused_quoting_a_prefix(field, words):
    # Stored, each is sent again in every history message: a 10 MB one must not get in.
    if field == "blocks":
        d = demo(blocks=("b0", HUGE, "b1", "b1"))
    elif field == "places":
        d = demo(places=("p0", "p1", HUGE, "p1"))
    else:
        d = demo(**{field: HUGE})
    why = refusal(d)
    assert why.startswith(words) and "longer than 128 characters" in why, why
    assert len(why) < 200
    check_demonstration(SCHEMA, demo(**{"scene_id": "s" * 128}), 100)   # the bound is kept


def test_a_huge_free_number_is_refused_by_its_length():
    why = refusal(demo(rows=(("red", "red", "0." + "0" * 200 + "1"), ("red", "green", "1.5"),
                             ("green", "red", "2"), ("green", "green", "2"))))
    assert "instance 0: weight value '0.000" in why and "longer than 128" in why


def test_a_demonstration_held_before_the_schema_is_bounded_too():
    intake = Intake(max_instances=100)
    [(held, why)] = intake.offer(demo(HUGE))
    assert why.startswith("demonstration id 'xxx") and intake.held == []


def test_a_demonstration_that_follows_the_schema_passes():
    check_demonstration(SCHEMA, demo(), 100)


def test_a_correction_one_positive_and_the_robots_place_passes():
    # What the executor sends for a misplaced block: its right place (1), the robot's (0).
    check_demonstration(SCHEMA, demo("correction-exec-1", rows=[("green", "green", "2"),
                                                                ("green", "red", "2")],
                                     labels=(1, 0), blocks=("b1", "b1"),
                                     places=("p1", "p0")), 100)


def test_the_schema_id_is_a_hash_of_the_content():
    same = FeatureSchema.make(list(NAMES), [["red", "green"], ["red", "green"], []])
    other = FeatureSchema.make(NAMES, [("red", "green"), ("red", "blue"), ()])
    assert same.schema_id == SCHEMA.schema_id != other.schema_id
    assert SCHEMA.schema_id.startswith("schema-")
    assert FeatureSchema.make(NAMES, SCHEMA.domains, False).schema_id != SCHEMA.schema_id


@pytest.mark.parametrize("names, domains, reason", [
    ((), (), "at least one feature"),
    (("a", ""), ((), ()), "feature name 1 is empty"),
    (("a", "a"), ((), ()), "'a' is given twice (columns 0 and 1)"),
    (("a", "b"), ((),), "2 feature names but 1 domains"),
    (("a",), (("x", "x"),), "the domain of a lists a value twice"),
    (("a",), (("nan",),), "the domain of a allows 'nan'"),
])
def test_a_schema_that_contradicts_itself_is_refused(names, domains, reason):
    with pytest.raises(SchemaError, match=None) as err:
        FeatureSchema.make(names, domains)
    assert reason in str(err.value)


def test_other_feature_names_are_refused_naming_the_first_difference():
    stray = demo(names=NAMES + ("extra",), rows=[r + ("0",) for r in demo().rows])
    message = refusal(stray)
    assert f"feature names differ from the schema {SCHEMA.schema_id}" in message
    assert "4 given, 3 declared; column 3 is 'extra', declared (none)" in message
    renamed = refusal(demo(names=("object.color", "place.colour", "weight")))
    assert "column 1 is 'place.colour', declared 'place.color'" in renamed


@pytest.mark.parametrize("change, reason", [
    ({"names": ("object.color", "", "weight")}, "feature name 1 is empty"),
    ({"names": ("weight", "place.color", "weight")}, "'weight' is given twice"),
    ({"rows": [("red", "red", "1")] * 3 + [("red", "red")]},
     "instance 3 has 2 values, expected 3"),
    ({"rows": [("blue", "red", "1")] + [("red", "red", "1")] * 3},
     "instance 0: object.color='blue' is not one of ['green', 'red']"),
    ({"rows": [("red", "red", "1")] * 3 + [("red", "nan", "1")]},
     "instance 3: place.color='nan' is not finite"),
    ({"rows": [("red", "red", "1")] * 2 + [("red", "red", "inf")] * 2},
     "instance 2: weight='inf' is not finite"),
    ({"rows": [("red", "red", "heavy")] * 4}, "weight='heavy' is not a number"),
    ({"labels": (1, 0, 0, 7)}, "instance 3 has label 7; labels are 0 or 1"),
    ({"labels": (0, 0, 0, 0)}, "all 4 labels are 0: no positive instance"),
    ({"labels": (1, 0, 0, 0)}, "block 'b1' has no positive instance"),
    ({"labels": (1, 1, 0, 1)}, "block 'b0' has 2 positive instances (on 'p0', 'p1')"),
    ({"places": ("p0", "p0", "p0", "p1")}, "block 'b0' is paired with place 'p0' twice "
                                           "(instances 0 and 1)"),
    ({"blocks": ("b0", "", "b1", "b1")}, "instance 1 names no block"),
    ({"places": ("p0", "p1", "", "p1")}, "instance 2 names no place"),
    ({"rows": [], "labels": (), "blocks": (), "places": ()}, "at least one instance"),
    ({"demo_id": ""}, "a demonstration needs an id"),
])
def test_every_way_of_breaking_the_schema_is_refused_with_its_reason(change, reason):
    demo_id = change.pop("demo_id", "d1")
    assert reason in refusal(demo(demo_id, **change))


def test_a_demonstration_naming_no_blocks_breaks_one_positive_per_block():
    bare = DemonstrationInput("d1", NAMES, demo().rows, (1, 0, 0, 1))
    assert "names no block" in refusal(bare)
    loose = FeatureSchema.make(NAMES, SCHEMA.domains, one_positive_per_block=False)
    check_demonstration(loose, bare, 100)


def test_size_is_checked_first_and_cheaply():
    # A row too short is not even looked at: the count alone refuses it.
    huge = demo(rows=[("x",)] * 101, labels=(1,) * 101, blocks=("b",) * 101,
                places=("p",) * 101)
    assert refusal(huge) == "101 instances, more than max_instances (100)"


def test_huge_values_are_quoted_short():
    long_value = "x" * 100_000
    message = refusal(demo(rows=[(long_value, "red", "1")] + [("red", "red", "1")] * 3))
    assert len(message) < 200 and "(100000 characters)" in message


def test_content_of_the_same_id_same_and_different():
    first = demo()
    stored = StoredDemonstration(first.demonstration_id, first.feature_names, first.rows,
                                 first.labels, first.blocks, first.places, "observer", "s1")
    # Who sent it does not count: the same content again is a re-delivery.
    assert content_difference(stored, first) == ""
    assert content_key(stored) == content_key(first)
    other_rows = demo(rows=[("red", "red", "9")] + list(first.rows[1:]))
    assert content_difference(stored, other_rows) == "instance 0 has other values"
    shorter = demo(rows=first.rows[:2], labels=(1, 0), blocks=("b0", "b0"), places=("p0", "p1"))
    assert content_difference(stored, shorter) == "rows: 4 stored, 2 now"
    assert content_difference(stored, demo(scene_id="s9")) == "scene_id: 's1' stored, 's9' now"
    assert content_key(stored) != content_key(other_rows)


def test_the_intake_holds_until_a_schema_then_checks_what_it_held():
    intake = Intake(max_instances=100, hold_limit=2)
    good, stray = demo("good"), demo("stray", names=("a", "b", "c"))
    assert intake.offer(stray) == [] and intake.offer(good) == []
    # Full: the third waits no longer, and says why.
    ((third, why),) = intake.offer(demo("third"))
    assert third.demonstration_id == "third" and "2 demonstrations wait" in why
    # A huge one is not held at all.
    ((_, why),) = intake.offer(demo("huge", rows=[("red",)] * 101, labels=(1,) * 101))
    assert why == "101 instances, more than max_instances (100)"
    due = intake.set_schema(SCHEMA)
    assert [(d.demonstration_id, bool(r)) for d, r in due] == [("stray", True), ("good", False)]
    assert "feature names differ" in due[0][1]
    assert intake.held == []
    # With a schema, nothing waits: each offer comes back at once, checked.
    assert intake.offer(demo("next")) == [(demo("next"), "")]


def test_a_schema_the_accepted_demonstrations_contradict_is_refused():
    intake = Intake(max_instances=100)
    intake.set_schema(SCHEMA)
    other = FeatureSchema.make(("a", "b"), ((), ()))
    with pytest.raises(SchemaError) as err:
        intake.set_schema(other, accepted_names=NAMES)
    assert "the stored demonstrations have other feature names" in str(err.value)
    assert intake.schema == SCHEMA                  # the old one still holds
    assert intake.set_schema(other, accepted_names=None) == []   # nothing stored yet: taken
    assert intake.schema == other
