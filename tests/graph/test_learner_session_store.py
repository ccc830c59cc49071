"""
Which store the learner keeps its demonstrations in: the session's, or an explicit file.

Real learner processes, each with ROS_HOME in the test's folder. ``database`` "" means
the session's ``learner.sqlite3`` (a fresh session when none is named); an explicit
``database`` wins; each start is recorded in the session's ``session.json``.
"""
from __future__ import annotations

import json
import os

import pytest

from conftest import node_command

from pbd_tools.session_folders import check_session_id


@pytest.fixture
def home(tmp_path):
    return tmp_path / "ros_home"


def start(spawn, home, **params):
    """Run a learner with ``params`` until it has opened its store; return its output."""
    learner = spawn(node_command("pbd_learner", "learner", **params),
                    env={**os.environ, "ROS_HOME": str(home)})
    out = learner.wait_for_output("stored demonstrations (", timeout=120)
    learner.stop()
    return learner.output() or out


def folders(home):
    root = home / "pbd" / "sessions"
    return sorted(p.name for p in root.iterdir()) if root.is_dir() else []


def test_without_a_session_or_database_the_learner_starts_a_fresh_session(spawn, home):
    out = start(spawn, home, task="task3")
    (session,) = folders(home)
    assert check_session_id(session) == session and f"session '{session}'" in out
    folder = home / "pbd" / "sessions" / session
    assert (folder / "learner.sqlite3").is_file() and str(folder / "learner.sqlite3") in out
    metadata = json.loads((folder / "session.json").read_text())
    assert (metadata["session"], metadata["task"], metadata["strategy"]) == \
        (session, "task3", "paper")
    start(spawn, home)
    assert len(folders(home)) == 2       # another start, another fresh session


def test_a_named_session_is_used_and_an_explicit_database_wins(spawn, home, tmp_path):
    out = start(spawn, home, session="named-1", strategy="exact")
    assert folders(home) == ["named-1"]
    assert str(home / "pbd" / "sessions" / "named-1" / "learner.sqlite3") in out
    database = tmp_path / "elsewhere.sqlite3"
    out = start(spawn, home, session="named-2", database=database)
    assert database.is_file() and str(database) in out
    # the session is recorded, but its folder holds no store of its own
    assert sorted(p.name for p in (home / "pbd" / "sessions" / "named-2").iterdir()) == \
        ["session.json"]


def test_resuming_a_session_with_another_task_is_a_warning(spawn, home):
    start(spawn, home, session="s", task="task1")
    out = start(spawn, home, session="s", task="task2")
    assert "session s was teaching task1, now task2" in out
    metadata = json.loads((home / "pbd" / "sessions" / "s" / "session.json").read_text())
    assert metadata["task"] == "task2"


@pytest.mark.parametrize("bad", ["../x", "2024"])
def test_a_bad_session_id_is_refused_and_nothing_is_written(spawn, home, bad):
    learner = spawn(node_command("pbd_learner", "learner", session=bad),
                    env={**os.environ, "ROS_HOME": str(home)})
    assert learner.wait(120) == 2, learner.output()
    assert "session" in learner.output() and folders(home) == []
