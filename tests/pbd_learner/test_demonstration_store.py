"""The learner's SQLite store: de-duplication, order, durability, answers, retractions."""
import dataclasses
import sqlite3

from pbd_learner.demonstration_store import DemonstrationStore, StoredAnswer

NAMES = ["a", "b"]


def test_ids_are_stored_once_in_arrival_order_and_survive_reopening(tmp_path):
    path = tmp_path / "store.sqlite3"
    store = DemonstrationStore(path)
    assert store.add("d2", NAMES, [["1", "0"]], [1])
    assert store.add("d1", NAMES, [["0", "0"], ["1", "1"]], [0, 1], blocks=["b0", "b0"],
                     places=["p0", "p1"], instructor="human", scene_id="s1")
    assert not store.add("d2", NAMES, [["9", "9"]], [0])        # a duplicate changes nothing
    store.add_answer("question-001", "feature", "yes", feature="a")
    store.add_answer("question-002", "placement", "mistake", demonstration_id="d1",
                     block_id="b0")
    store.add_retraction("d2", "", True)
    store.close()

    again = DemonstrationStore(path)
    stored = list(again)
    assert [d.demonstration_id for d in stored] == ["d2", "d1"]
    assert stored[0].rows == (("1", "0"),) and stored[0].labels == (1,)
    assert stored[0].blocks is None and stored[1].blocks == ("b0", "b0")
    assert stored[1].places == ("p0", "p1") and stored[1].instructor == "human"
    assert stored[1].feature_names == ("a", "b") and stored[1].labels == (0, 1)
    assert "d1" in again and "d3" not in again and len(again) == 2
    assert again.answers() == [StoredAnswer(2, "question-001", "feature", "yes", "a"),
                               StoredAnswer(2, "question-002", "placement", "mistake", "",
                                            "d1", "b0")]
    assert again.retracted() == {("d2", "")}
    again.add_retraction("d2", "", False)
    assert again.retracted() == set() and len(again.retractions()) == 2   # nothing deleted
    again.clear()
    assert len(again) == 0 and again.answers() == [] and again.retractions() == []


def test_a_version_1_file_is_migrated_with_its_answers(tmp_path):
    path = tmp_path / "old.sqlite3"
    db = sqlite3.connect(path)
    db.executescript("""
        CREATE TABLE demonstrations (seq INTEGER PRIMARY KEY AUTOINCREMENT,
            demonstration_id TEXT NOT NULL UNIQUE, feature_names TEXT NOT NULL,
            rows TEXT NOT NULL, labels TEXT NOT NULL);
        CREATE TABLE answers (seq INTEGER PRIMARY KEY AUTOINCREMENT,
            after_demonstrations INTEGER NOT NULL, feature TEXT NOT NULL,
            matters INTEGER NOT NULL);
        INSERT INTO demonstrations (demonstration_id, feature_names, rows, labels)
            VALUES ('old', '["a", "b"]', '[["0", "1"]]', '[1]');
        INSERT INTO answers (after_demonstrations, feature, matters) VALUES (1, 'b', 0);
    """)
    db.commit()
    db.close()
    store = DemonstrationStore(path)
    assert [d.demonstration_id for d in store] == ["old"] and list(store)[0].blocks is None
    assert store.answers() == [StoredAnswer(1, "", "feature", "no", "b")]
    store.add_answer("question-002", "placement", "intended", demonstration_id="old",
                     block_id="#0")
    assert store.answers()[-1].answer == "intended"


def test_memory_store_keeps_nothing_across_objects():
    first = DemonstrationStore(":memory:")
    first.add("d", NAMES, [["0", "1"]], [1])
    assert len(first) == 1
    assert len(DemonstrationStore(":memory:")) == 0


def test_the_model_revision_survives_reopening_and_a_fresh_start(tmp_path):
    path = tmp_path / "demos.sqlite3"
    store = DemonstrationStore(path)
    assert store.model_revision() == (0, None)
    store.set_model_revision(1, "first")
    store.set_model_revision(2, "second")
    store.close()
    again = DemonstrationStore(path)
    assert again.model_revision() == (2, "second")
    again.clear()     # a new session's models go on counting: revisions never repeat
    assert again.model_revision() == (2, "second")
    again.close()


def test_first_get_and_ids_agree_with_reading_the_whole_store(tmp_path):
    """The cheap queries (no whole-store read) give what iterating the store gives."""
    store = DemonstrationStore(tmp_path / "store.sqlite3")
    assert store.first() is None and store.get("d1") is None and store.ids() == []
    store.add("d3", NAMES, [["1", "0"]], [1])
    store.add("d1", NAMES, [["0", "0"], ["1", "1"]], [0, 1], blocks=["b0", "b0"],
              places=["p0", "p1"], instructor="human", scene_id="s1")
    store.add("d2", NAMES, [["1", "1"], ["0", "1"]], [1, 0], blocks=["b1", "b1"],
              places=["p1", "p0"], scene_id="s2")
    store.add_retraction("d3", "", True)     # a retracted one is stored all the same
    every = list(store)
    assert store.ids() == [d.demonstration_id for d in every] == ["d3", "d1", "d2"]
    assert store.first() == every[0]
    assert [store.get(d.demonstration_id) for d in every] == every
    assert store.get("d4") is None and store.get("") is None
    # Outlines: everything but the feature names and rows, which are empty.
    assert list(store.outlines()) == [dataclasses.replace(d, feature_names=(), rows=())
                                      for d in every]
    assert [d.blocks for d in store.outlines()] == [None, ("b0", "b0"), ("b1", "b1")]
