"""`pbd learn`: output lines, and malformed input stopping with the line number and exit 2."""
import io
import itertools
import json
import os
from pathlib import Path
import subprocess
import sys

import pytest

from pbd_learner.commands import learn
from pbd_tools import bounded

NAMES = ["a", "b", "n"]
ROWS = [list(r) for r in itertools.product("01", repeat=3)]
GOOD = {"features": NAMES, "instances": ROWS, "labels": [int(r[0] == r[1]) for r in ROWS]}


def run(lines, strategy="paper"):
    out, err = io.StringIO(), io.StringIO()
    code = learn.run(io.StringIO("".join(lines)), "demos.jsonl", strategy, out, err)
    return code, [json.loads(x) for x in out.getvalue().splitlines()], err.getvalue()


def line(obj):
    return (obj if isinstance(obj, str) else json.dumps(obj)) + "\n"


def test_one_json_line_per_demonstration():
    code, out, err = run([line(GOOD), "\n", line(dict(GOOD, scene_id="s2"))])
    assert code == 0 and err == ""
    assert [o["demonstration"] for o in out] == [1, 2]
    assert list(out[0]) == ["demonstration", "subset", "train_accuracy", "test_accuracy",
                            "converged", "steps", "alternatives", "suspects"]
    assert out[0]["alternatives"] == []      # the paper's strategy reports none
    assert out[0]["test_accuracy"] is None and out[1]["test_accuracy"] == 1.0
    assert set(out[1]["subset"]) == {"a", "b"} and out[1]["converged"] is True


def test_exact_strategy_reports_its_ambiguity_as_alternatives():
    # Either feature alone separates the two instances: both are smallest consistent subsets.
    demo = {"features": ["a", "b"], "instances": [["0", "0"], ["1", "1"]], "labels": [0, 1]}
    code, out, err = run([line(demo)], "exact")
    assert code == 0, err
    assert out[0]["subset"] == ["a"] and out[0]["alternatives"] == [["b"]]


@pytest.mark.parametrize("bad, reason", [
    ('{"features": ["a", "b", "n"], "instances": [', "bad JSON"),
    ([1, 2], "expected a JSON object"),
    ({"features": NAMES, "instances": ROWS}, "missing key 'labels'"),
    (dict(GOOD, instances=ROWS[:-1] + [["0", "1"]]), "instance 7 has 2 values, expected 3"),
    (dict(GOOD, labels=[2] + GOOD["labels"][1:]), "labels must be 0 or 1"),
    (dict(GOOD, labels=[True] + GOOD["labels"][1:]), "labels must be 0 or 1"),
    (dict(GOOD, labels=GOOD["labels"][:-1]), "8 instances but 7 labels"),
    (dict(GOOD, features=["a", "b", "m"]), "feature names differ"),
    (dict(GOOD, instances=[["0", ["x"], "1"]] + ROWS[1:]), "list or object"),
])
def test_malformed_line_stops_with_its_number(bad, reason):
    code, out, err = run([line(GOOD), line(GOOD), line(bad), line(GOOD)])
    assert code == 2
    assert len(out) == 2                       # the lines before were learnt and printed
    assert err.startswith("demos.jsonl:3: ") and reason in err


def test_unknown_strategy_and_empty_input_exit_2():
    code, out, err = run([line(GOOD)], strategy="nope")
    assert code == 2 and "unknown strategy 'nope'" in err and out == []
    code, out, err = run(["\n"])
    assert code == 2 and "no demonstrations" in err


def test_command_line_exit_code_and_stderr(tmp_path):
    src = Path(learn.__file__).resolve().parents[2]
    # The learning core needs pbd_tools.bounded (the bounds on input) besides itself.
    tools = Path(bounded.__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=f"{src}{os.pathsep}{tools}")
    good = tmp_path / "good.jsonl"
    good.write_text(line(GOOD) * 3)
    res = subprocess.run([sys.executable, "-m", "pbd_learner.commands.learn", "--strategy",
                          "paper", str(good)], capture_output=True, text=True, env=env)
    assert res.returncode == 0 and len(res.stdout.splitlines()) == 3
    bad = tmp_path / "bad.jsonl"
    bad.write_text(line(GOOD) + "not json\n")
    res = subprocess.run([sys.executable, "-m", "pbd_learner.commands.learn", str(bad)],
                         capture_output=True, text=True, env=env)
    assert res.returncode == 2 and f"{bad}:2: bad JSON" in res.stderr
    assert len(res.stdout.splitlines()) == 1
    res = subprocess.run([sys.executable, "-m", "pbd_learner.commands.learn",
                          str(tmp_path / "missing.jsonl")], capture_output=True, text=True,
                         env=env)
    assert res.returncode == 2 and "cannot read" in res.stderr


SCORED = dict(GOOD, blocks=[f"b{i}" for i in range(8)], places=["p"] * 8,
              scores={"b0": {"a": 0.99, "b": 0.7}, "p": {"a": 0.95}})


def test_reading_scores_are_read_and_said_and_learn_nothing():
    """A record with "scores" learns what it learns without; the line says the least sure."""
    code, out, err = run([line(SCORED)])
    plain_code, plain, _ = run([line({k: v for k, v in SCORED.items() if k != "scores"})])
    assert code == plain_code == 0 and err == ""
    assert out[0].pop("reading_scores") == {"objects": 2, "least": 0.7, "least_sure": "b0.b"}
    assert out == plain


@pytest.mark.parametrize("scores,reason", [
    ([0.5], "'scores' must map object ids"),
    ({"b0": {"a": 1.5}}, "a score is a number in [0, 1]"),
    ({"b0": {"a": True}}, "a score is a number in [0, 1]"),
    ({"b0": {"a": "0.5"}}, "a score is a number in [0, 1]"),
    ({"nobody": {"a": 0.5}}, "'scores' names 'nobody', which no instance has"),
    ({"b0": {f"x{i}": 0.5 for i in range(17)}}, "at most 16 attributes"),
    ({f"b{i}": {} for i in range(65)}, "at most 64"),
])
def test_bad_reading_scores_stop_with_the_line_number(scores, reason):
    code, out, err = run([line(GOOD), line(dict(SCORED, scores=scores))])
    assert code == 2 and len(out) == 1
    assert err.startswith("demos.jsonl:2: ") and reason in err, err
