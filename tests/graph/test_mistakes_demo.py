"""
The README's demo with a mistake, and the scripted instructor that corrects.

``make demo ARGS="strategy:=robust mistakes:=1 answer_questions:=true"``: the whole graph
(world, observer, learner, proposer, executor, instructor), every node its own process.
The instructor puts one block on a wrong place in one of its first two demonstrations;
the robot suspects it, asks before it acts, the instructor answers truthfully, and the
robot learns the task. The command is run exactly as the README gives it (plus a
database in the test's folder).

With ``corrections:=true`` the instructor says where the robot's misplaced blocks belong
instead of demonstrating a new scene, and the robot learns from the corrections.
"""
from __future__ import annotations

import re

from conftest import placement_questions, REPO


def test_make_demo_with_a_mistake_asks_about_it_and_learns(spawn, tmp_path):
    run = spawn(["make", "--no-print-directory", "demo",
                 "ARGS=strategy:=robust mistakes:=1 answer_questions:=true "
                 f"database:={tmp_path / 'demos.sqlite3'}"], cwd=REPO)
    code = run.wait(900)
    out = run.output()
    assert code == 0, out
    mistakes = re.findall(r"\[instructor\] demonstration (\d+): (b\d) put on (p\d) by mistake "
                          r"\(it belongs on (p\d)\)", out)
    assert len(mistakes) == 1, out
    n, block, put, right = mistakes[0]
    # a question about one suspect, or about a tie that names the one it asks about first
    asked = placement_questions(out)
    # The mistake is asked about, with the right place as the evidence's, and answered
    # "mistake"; any other placement asked about was not a mistake ("intended").
    hits = [a for a in asked if (a[1].endswith(f"-{int(n):03d}"), a[2]) == (True, block)]
    assert len(hits) == 1, asked
    _, _, _, on, suggested, answer = hits[0]
    assert (on, suggested, answer) == (put, right, "mistake")
    assert all(a[5] == "intended" for a in asked if a is not hits[0])
    assert "[answer refused" not in out
    assert re.search(r"summary: learned task1 after \d+ demonstrations and \d+ answers? with "
                     r"strategy robust; subset \[.*\] is the true feature set", out), out
    assert "1 placement demonstrated wrong on purpose" in out


def test_an_instructor_that_corrects_teaches_with_corrections(spawn, tmp_path):
    run = spawn([str(REPO / "pbd"), "launch", "pbd_sim", "teach.launch.yaml",
                 "strategy:=exact", "corrections:=true", "log_level:=warn",
                 f"database:={tmp_path / 'demos.sqlite3'}"])
    code = run.wait(900)
    out = run.output()
    assert code == 0, out
    corrected = re.findall(r"verdict wrong \((\d)/5 blocks right\), (\d) corrected", out)
    assert corrected, out
    assert all(int(right) + int(k) == 5 for right, k in corrected)   # every wrong one fixed
    assert re.search(r"\[instructor\] correction 1: subset", out), out
    assert re.search(r"summary: learned task1 after \d+ demonstrations and \d+ corrections? ", out)


def test_corrections_stop_at_their_bound_and_the_next_demonstration_waits_for_no_one(
        spawn, tmp_path):
    # The paper's strategy does not learn task1 from corrections. The instructor used to
    # send one correction past its bound and then demonstrate a new scene while the
    # executor carried out that correction's model: "place b0 on p1 refused: meant for
    # scene ..., the world shows ...", exit 3, tracebacks at shutdown.
    run = spawn([str(REPO / "pbd"), "launch", "pbd_sim", "teach.launch.yaml",
                 "corrections:=true", "max_corrections:=2", "max_demonstrations:=2",
                 "log_level:=warn", f"database:={tmp_path / 'demos.sqlite3'}"])
    code = run.wait(900)
    out = run.output()
    assert code == 1, out
    labels = re.findall(r"\[instructor\] (demonstration \d|correction \d):", out)
    assert labels[:1] == ["demonstration 1"] and "demonstration 2" in labels, out
    assert len(labels) <= 6, out   # two demonstrations, at most two corrections each
    corrected = re.findall(r"\[instructor\] (demonstration \d|correction \d): .*, \d corrected",
                           out)
    assert len(corrected) == sum(label.startswith("correction") for label in labels), out
    assert "summary: task1 not learned within 2 demonstrations" in out, out
    assert "refused: meant for scene" not in out and "Traceback" not in out, out
