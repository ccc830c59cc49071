"""keep_newest: the bound on what a node keeps per model or execution."""
import json

from pbd_tools.bounded import keep_newest


def test_keeps_the_newest_by_insertion_and_returns_the_dropped_in_order():
    kept = {f"e{i}": i for i in range(10)}
    assert keep_newest(kept, 3) == [f"e{i}" for i in range(7)]
    assert list(kept) == ["e7", "e8", "e9"]
    assert keep_newest(kept, 3) == [] and len(kept) == 3


def test_a_reinserted_key_counts_as_the_newest():
    kept = {"a": 1, "b": 2, "c": 3}
    kept.pop("a")
    kept["a"] = 4          # updated: now the newest
    kept["d"] = 5
    assert keep_newest(kept, 3) == ["b"]
    assert list(kept) == ["c", "a", "d"]


def test_the_order_survives_a_json_round_trip():
    # executor.json keeps executions in a JSON object: the order is the file's
    kept = json.loads(json.dumps({f"exec-{i}": None for i in (5, 1, 9, 2)}))
    keep_newest(kept, 2)
    assert list(kept) == ["exec-9", "exec-2"]


def test_a_limit_above_the_size_drops_nothing():
    kept = {1: 1}
    assert keep_newest(kept, 64) == [] and kept == {1: 1}
