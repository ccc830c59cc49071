"""
The bounds on outside input (id and text limits, quoting), and keep_newest.

keep_newest is the bound on what a node keeps per model or execution.
"""
import json

from pbd_tools.bounded import (cut, first_too_long, ID_CHARS, keep_newest, quote, QUOTE_CHARS,
                               REPORT_CHARS, too_long)

HUGE = "x" * 10_000_000


def test_quote_shows_a_short_value_whole_and_a_long_one_cut_with_its_length():
    assert quote("p9") == "'p9'"
    shown = quote(HUGE)
    assert len(shown) < QUOTE_CHARS + 30 and shown.endswith("... (10000000 characters)")
    assert quote(12345) == "12345" and quote(-1.5) == "-1.5"


def test_cut_bounds_a_report_and_says_how_long_it_was():
    assert cut("short") == "short"
    text = cut(HUGE)
    assert len(text) < REPORT_CHARS + 40 and text.endswith("(cut: 10000000 characters)")


def test_too_long_refuses_over_the_limit_quoting_a_prefix():
    assert too_long("scene id", "s" * ID_CHARS) == ""
    why = too_long("scene id", "s" * (ID_CHARS + 1))
    assert why.startswith("scene id 'sss") and f"longer than {ID_CHARS} characters" in why
    assert len(why) < 120
    assert first_too_long([("a", "ok"), ("b", HUGE), ("c", HUGE)]).startswith("b 'xxx")
    assert first_too_long([("a", "ok")]) == ""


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
