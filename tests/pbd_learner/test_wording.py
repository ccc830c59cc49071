"""How counts and lists of ids are worded in messages for people."""
from pbd_learner.wording import count, known


def test_count_is_singular_for_one_only():
    assert [count(n, "suspect") for n in (0, 1, 2)] == ["0 suspects", "1 suspect", "2 suspects"]


def test_known_lists_a_few_ids_whole():
    assert known([]) == "none yet"
    assert known(["exec-a-1"]) == "exec-a-1"
    assert known([f"d{i}" for i in range(8)]) == "d0, d1, d2, d3, d4, d5, d6, d7"


def test_known_names_the_first_and_last_of_many_and_how_many_are_between():
    ids = [f"exec-a-{i}" for i in range(1, 65)]
    text = known(ids)
    assert text == ("exec-a-1, exec-a-2, exec-a-3, exec-a-4, ... (56 more), "
                    "exec-a-61, exec-a-62, exec-a-63, exec-a-64")
    assert known(range(10), most=2) == "0, ... (8 more), 9"


def test_known_takes_any_iterable_of_keys():
    assert known({3: "model", 4: "model"}) == "3, 4"
