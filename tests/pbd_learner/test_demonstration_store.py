"""The learner's SQLite store: de-duplication, order, durability, answers."""
from pbd_learner.demonstration_store import DemonstrationStore

NAMES = ["a", "b"]


def test_ids_are_stored_once_in_arrival_order_and_survive_reopening(tmp_path):
    path = tmp_path / "store.sqlite3"
    store = DemonstrationStore(path)
    assert store.add("d2", NAMES, [["1", "0"]], [1])
    assert store.add("d1", NAMES, [["0", "0"], ["1", "1"]], [0, 1])
    assert not store.add("d2", NAMES, [["9", "9"]], [0])        # a duplicate changes nothing
    store.add_answer("a", True)
    store.close()

    again = DemonstrationStore(path)
    stored = list(again)
    assert [d.demonstration_id for d in stored] == ["d2", "d1"]
    assert stored[0].rows == (("1", "0"),) and stored[0].labels == (1,)
    assert stored[1].feature_names == ("a", "b") and stored[1].labels == (0, 1)
    assert "d1" in again and "d3" not in again and len(again) == 2
    assert again.answers() == [(2, "a", True)]                   # asked after 2 demonstrations
    again.clear()
    assert len(again) == 0 and again.answers() == []


def test_memory_store_keeps_nothing_across_objects():
    first = DemonstrationStore(":memory:")
    first.add("d", NAMES, [["0", "1"]], [1])
    assert len(first) == 1
    assert len(DemonstrationStore(":memory:")) == 0
