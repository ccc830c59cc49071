"""
Every ``make demo`` example of the README, run as the README gives it.

The examples are read from README.md (each ``ARGS="..."``), so an example added there is
tested without a change here. Each runs the whole graph of teach.launch.yaml, every node
its own process, and must end with the instructor's "summary: learned" and exit 0.
``gui:=true`` is the one left out: it opens the pybullet window, and this machine has no
display. The examples with their own, closer tests (tests/graph/test_mistakes_demo.py:
the mistake and the corrections; test_camera_bag.py: the perception node, recorded with
its camera; test_camera_observer_demo.py: the camera observer) are run there and not twice.
"""
from __future__ import annotations

import re

import pytest

from conftest import REPO

README = (REPO / "README.md").read_text(encoding="utf-8")
EXAMPLES = re.findall(r'ARGS="([^"]+)"', README)
NEEDS_A_DISPLAY = {"gui:=true"}
TESTED_ELSEWHERE = {"strategy:=robust mistakes:=1 answer_questions:=true",
                    "strategy:=exact corrections:=true",
                    "strategy:=exact perception:=true", "observer:=camera"}


def test_the_readme_shows_the_examples_this_test_knows_of():
    assert len(EXAMPLES) >= 8, EXAMPLES
    assert NEEDS_A_DISPLAY | TESTED_ELSEWHERE <= set(EXAMPLES)
    elsewhere = (REPO / "tests" / "graph" / "test_mistakes_demo.py").read_text()
    assert "ARGS=strategy:=robust mistakes:=1 answer_questions:=true" in elsewhere
    assert '"strategy:=exact", "corrections:=true"' in elsewhere
    camera = (REPO / "tests" / "graph" / "test_camera_bag.py").read_text()
    assert 'EXAMPLE = "strategy:=exact perception:=true"' in camera
    observer = (REPO / "tests" / "graph" / "test_camera_observer_demo.py").read_text()
    assert 'EXAMPLE = "observer:=camera"' in observer


RUN_HERE = [a for a in EXAMPLES if a not in NEEDS_A_DISPLAY | TESTED_ELSEWHERE]


@pytest.mark.parametrize("args", [""] + RUN_HERE)
def test_a_readme_example_learns_the_task(args, spawn, tmp_path):
    run = spawn(["make", "--no-print-directory", "demo",
                 f"ARGS={args} database:={tmp_path / 'demos.sqlite3'}".strip()], cwd=REPO)
    code = run.wait(900)
    out = run.output()
    assert code == 0, out
    assert re.search(r"\[instructor\] summary: learned task\d after \d+ demonstrations", out), out
    assert "Traceback" not in out, out
