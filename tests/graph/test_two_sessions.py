"""
Two teaching graphs at once on one machine, each its own session: they never mix.

Two ``pbd launch pbd_sim teach.launch.yaml`` runs, at the same time, on two ROS domains
(this session's and a second one locked the same way), with one ROS_HOME, the same seed
and strategy ``exact``: one teaches task1, the other task2. Before sessions, both
launch files stored into one fixed file in /tmp, and the graphs interleaved their
demonstrations. Now each launch gets a fresh session and its own store; the test checks
that both learn (exit 0) and that each store holds its own demonstrations only.
Then a restarted learner, given one session by name, restores that session's model.
"""
from __future__ import annotations

import json
import os
import re
import sqlite3
import subprocess

from conftest import node_command, REPO


def stored_ids(store) -> list[str]:
    db = sqlite3.connect(f"{store.as_uri()}?mode=ro", uri=True)
    try:
        return [row[0] for row in db.execute(
            "SELECT demonstration_id FROM demonstrations ORDER BY seq")]
    finally:
        db.close()


def test_two_graphs_learn_their_own_tasks_into_their_own_sessions(
        spawn, tmp_path, free_ros_domain, graph_client):
    home = tmp_path / "ros_home"
    env = {**os.environ, "ROS_HOME": str(home)}
    runs = {}
    for task, domain in (("task1", os.environ["ROS_DOMAIN_ID"]), ("task2", free_ros_domain)):
        runs[task] = spawn([str(REPO / "pbd"), "launch", "pbd_sim", "teach.launch.yaml",
                            f"task:={task}", "strategy:=exact", "seed:=1", "log_level:=warn"],
                           env={**env, "ROS_DOMAIN_ID": str(domain)})
    for task, run in runs.items():
        assert run.wait(900) == 0, run.output()
        assert f"[instructor] summary: learned {task}" in run.output(), run.output()

    listing = subprocess.run([str(REPO / "pbd"), "sessions", "--json"], env=env,
                             capture_output=True, text=True, timeout=120)
    assert listing.returncode == 0, listing.stderr
    found = {s["task"]: s for s in json.loads(listing.stdout)}
    assert sorted(found) == ["task1", "task2"], listing.stdout
    assert found["task1"]["session"] != found["task2"]["session"]
    ids = {task: stored_ids(home / "pbd" / "sessions" / s["session"] / "learner.sqlite3")
           for task, s in found.items()}
    for task, own in ids.items():
        assert own and found[task]["demonstrations"] == len(own) == len(set(own))
        # the instructor names its scenes after its task: each store has its own only
        assert all(i.startswith(f"demo-{task}-") for i in own), ids
        demonstrated = re.search(rf"summary: learned {task} after (\d+) demonstrations",
                                 runs[task].output())
        assert int(demonstrated.group(1)) == len(own), runs[task].output()
    assert not set(ids["task1"]) & set(ids["task2"])

    # Resuming: a learner given the task1 session by name (fresh_start false, as the
    # launch files' default) restores its demonstrations and republishes the model.
    session = found["task1"]["session"]
    spawn(node_command("pbd_learner", "learner", session=session, strategy="exact",
                       task="task1"), env=env)
    model = graph_client.wait_model(lambda m: m.demonstrations == len(ids["task1"]),
                                    timeout=120, what="restored model")
    assert model.last_demonstration_id == ids["task1"][-1]
    assert stored_ids(home / "pbd" / "sessions" / session / "learner.sqlite3") == ids["task1"]
