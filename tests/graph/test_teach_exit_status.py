"""
``ros2 run pbd_sim teach``: a scripted teaching run that fails by its exit status.

The executable is run where ``ros2 run pbd_sim teach`` finds it (``<prefix>/lib/pbd_sim``
of the ament index); it starts the whole graph of teach.launch.yaml as real processes and
must return the instructor's status, which ``ros2 launch`` does not pass on.
"""
from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="module")
def teach_exe() -> str:
    from ament_index_python.packages import get_package_prefix
    exe = Path(get_package_prefix("pbd_sim")) / "lib" / "pbd_sim" / "teach"
    assert exe.is_file(), f"{exe} missing: run scripts/bootstrap.sh"
    return str(exe)


def test_exits_0_when_the_robot_learned(spawn, teach_exe, tmp_path):
    # the example: robust, one wrong placement, the instructor answers questions
    run = spawn([teach_exe, "strategy:=robust", "mistakes:=1", "answer_questions:=true",
                 "seed:=1", f"database:={tmp_path / 'demos.sqlite3'}", "log_level:=warn"])
    code = run.wait(600)
    out = run.output()
    assert code == 0, out
    assert "[instructor] summary: learned task1" in out, out
    assert "[pbd launch] instructor: process has finished cleanly" in out, out


def test_exits_non_zero_when_the_robot_cannot_learn(spawn, teach_exe, tmp_path):
    # one demonstration cannot teach task1 (four features): the instructor gives up
    run = spawn([teach_exe, "max_demonstrations:=1", "seed:=1",
                 f"database:={tmp_path / 'demos.sqlite3'}", "log_level:=warn"])
    code = run.wait(600)
    out = run.output()
    assert code == 1, out
    assert "[instructor] summary: task1 not learned within 1 demonstrations" in out, out
    assert "instructor: process has died [pid" in out and "exit code 1]" in out, out


def test_a_bad_argument_is_refused_before_anything_starts(spawn, teach_exe):
    run = spawn([teach_exe, "strategy:=exat"])
    code = run.wait(60)
    out = run.output()
    assert code == 2, out
    assert 'Argument "strategy" provided value "exat" is not valid' in out, out
    assert "started with pid" not in out, out


def test_a_right_execution_with_another_subset_is_not_learned(spawn, teach_exe, tmp_path):
    # Issue 27: the instructor exited 0 with "learned task1 after 6 demonstrations" while
    # its own summary said the subset was not the true feature set (here: jmi, one wrong
    # placement, seed 1, whose execution after demonstration 6 is right with object.size
    # and object.f3 besides the true features). Learned means the true feature set, so
    # the instructor teaches on, and the summary and the exit status agree.
    run = spawn([teach_exe, "strategy:=jmi", "mistakes:=1", "use_arm:=false", "seed:=1",
                 "max_demonstrations:=8", f"database:={tmp_path / 'demos.sqlite3'}",
                 "log_level:=warn"])
    code = run.wait(600)
    out = run.output()
    assert "[instructor] teaching on: the execution after demonstration " in out, out
    summary = [line for line in out.splitlines() if line.startswith("[instructor] summary:")]
    assert len(summary) == 1, out
    learned = summary[0].startswith("[instructor] summary: learned task1")
    assert learned == (code == 0) == ("is the true feature set" in summary[0]), out
    assert "is not the true feature set" not in summary[0] or code == 1, out
