"""
Two teaching graphs at once on ONE ROS domain, each under its own namespace: they never mix.

Two ``pbd launch pbd_sim teach.launch.yaml`` runs, at the same time, on this session's
ROS domain, with one ROS_HOME, the same seed and strategy ``exact``: one teaches task1
under ``namespace:=alpha`` (/alpha/pbd/...), the other task2 under ``namespace:=beta``.
Without namespaces two such graphs mixed their data (issue 27: each store held one of
the other's demonstrations, each side ran both executors' executions, and the task2
instructor crashed on a task1 scene). The test counts what crossed: demonstrations in the
wrong store, verdicts refused (given to the other graph's executor) and executions the
instructor could not judge (the other graph's scenes); all must be 0, and both must
learn (exit 0). Then a restarted learner, given one session by name under /alpha/pbd,
restores that session's model, which ``pbd --namespace alpha`` reads and plain ``pbd``
(the graph in /pbd) does not.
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


def crossings(stored: dict[str, list[str]], outputs: dict[str, str]) -> dict[str, int]:
    """Count what crossed between the graphs of tasks ``stored`` (keys), each way."""
    crossed = {}
    for task, ids in stored.items():
        others = [t for t in stored if t != task]
        crossed[f"{task} store: other graph's demonstrations"] = sum(
            1 for i in ids if any(i.startswith(f"demo-{t}-") for t in others))
        out = outputs[task]
        crossed[f"{task} instructor: executions it could not judge"] = out.count(
            "cannot judge execution")
        crossed[f"{task} instructor: its verdicts refused (an execution not of its executor)"] = (
            out.count("[judgment refused"))
    return crossed


def test_two_graphs_on_one_domain_under_two_namespaces_never_mix(
        spawn, tmp_path, pbd_exe):
    home = tmp_path / "ros_home"
    env = {**os.environ, "ROS_HOME": str(home)}
    runs = {}
    namespaces = {"task1": "alpha", "task2": "beta"}
    for task, namespace in namespaces.items():
        runs[task] = spawn([str(REPO / "pbd"), "launch", "pbd_sim", "teach.launch.yaml",
                            f"task:={task}", "strategy:=exact", "seed:=1", "use_arm:=false",
                            "log_level:=warn",
                            f"namespace:={namespace}"], env=env)
    for task, run in runs.items():
        assert run.wait(900) == 0, run.output()
        assert f"[instructor] summary: learned {task}" in run.output(), run.output()
        assert "Traceback" not in run.output(), run.output()

    listing = subprocess.run([str(REPO / "pbd"), "sessions", "--json"], env=env,
                             capture_output=True, text=True, timeout=120)
    assert listing.returncode == 0, listing.stderr
    found = {s["task"]: s for s in json.loads(listing.stdout)}
    assert sorted(found) == ["task1", "task2"], listing.stdout
    assert found["task1"]["session"] != found["task2"]["session"]
    ids = {task: stored_ids(home / "pbd" / "sessions" / s["session"] / "learner.sqlite3")
           for task, s in found.items()}
    crossed = crossings(ids, {task: run.output() for task, run in runs.items()})
    print("data crossing between the two namespaces:", crossed)
    assert not any(crossed.values()), crossed
    for task, own in ids.items():
        assert own and found[task]["demonstrations"] == len(own) == len(set(own))
        # the instructor names its scenes after its task: each store has its own only
        assert all(i.startswith(f"demo-{task}-") for i in own), ids
        demonstrated = re.search(rf"summary: learned {task} after (\d+) demonstrations",
                                 runs[task].output())
        assert int(demonstrated.group(1)) == len(own), runs[task].output()
    assert not set(ids["task1"]) & set(ids["task2"])

    # Resuming: a learner given the task1 session by name (fresh_start false, as the
    # launch files' default) under /alpha/pbd restores its demonstrations and republishes
    # the model; the tools see it with --namespace alpha, and not without.
    session = found["task1"]["session"]
    command = node_command("pbd_learner", "learner", session=session, strategy="exact",
                           task="task1")
    command[command.index("__ns:=/pbd")] = "__ns:=/alpha/pbd"
    spawn(command, env=env)
    subset = subprocess.run([pbd_exe, "--namespace", "alpha", "subset", "--wait", "60"],
                            env=env, capture_output=True, text=True, timeout=120)
    assert subset.returncode == 0, subset.stderr
    assert re.search(rf"demonstrations: +{len(ids['task1'])}\n", subset.stdout), subset.stdout
    param = subprocess.run([pbd_exe, "--namespace", "alpha", "param", "get", "learner",
                            "session"], env=env, capture_output=True, text=True, timeout=120)
    assert param.stdout.strip() == f"String value is: {session}", param
    # nothing under /pbd: without --namespace the tool finds no model
    nowhere = subprocess.run([pbd_exe, "subset", "--wait", "3"], env=env,
                             capture_output=True, text=True, timeout=120)
    assert nowhere.returncode != 0 and "/pbd/model" in nowhere.stderr, nowhere
