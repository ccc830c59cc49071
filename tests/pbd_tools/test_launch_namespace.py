"""
Namespaces: ``push-ros-namespace`` and ``group`` in pbd launch, ``pbd --namespace``.

The expected names are launch_ros's (``PushROSNamespace`` then ``Node``: a relative node
namespace goes under the pushed one, an absolute one stays; a scoped group pops what it
pushed), and graph.py's names follow ``PBD_NAMESPACE``.
"""
import os
import subprocess
import textwrap

import pytest
import yaml

from pbd_tools import graph
from pbd_tools.launch_file import LaunchFileError, parse_launch_tree


def namespaces(text, arguments=None) -> dict[str, str]:
    """Return ``{label: the __ns:= of its command}`` of a launch file's nodes."""
    description = parse_launch_tree(yaml.safe_load(textwrap.dedent(text)), arguments,
                                    find_share=lambda p: f"/share/{p}",
                                    find_exec=lambda p, e: f"/lib/{p}/{e}")
    out = {}
    for spec in description.processes:
        found = [a.split(":=", 1)[1] for a in spec.cmd if a.startswith("__ns:=")]
        out[spec.label] = found[0] if found else None
    return out


PUSHED = """
    launch:
    - arg: {name: namespace, default: ""}
    - push-ros-namespace: {namespace: $(var namespace)}
    - node: {pkg: p, exec: e, name: learner, namespace: pbd}
    - node: {pkg: p, exec: e, name: absolute, namespace: /fixed}
    - node: {pkg: p, exec: e, name: bare}
"""


@pytest.mark.parametrize("given, learner, bare", [
    ({}, "/pbd", "/"),
    ({"namespace": "robot1"}, "/robot1/pbd", "/robot1"),
    ({"namespace": "/fleet/robot1"}, "/fleet/robot1/pbd", "/fleet/robot1"),
])
def test_a_pushed_namespace_goes_before_each_relative_node_namespace(given, learner, bare):
    assert namespaces(PUSHED, given) == {"learner": learner, "absolute": "/fixed",
                                         "bare": bare}


def test_a_scoped_group_pops_its_namespace_and_an_unscoped_one_keeps_it():
    text = """
        launch:
        - group:
          - push-ros-namespace: {namespace: a}
          - node: {pkg: p, exec: e, name: inside, namespace: pbd}
          - group: {scoped: false, children: [push-ros-namespace: {namespace: b}]}
          - node: {pkg: p, exec: e, name: deeper, namespace: pbd}
        - node: {pkg: p, exec: e, name: after, namespace: pbd}
    """
    assert namespaces(text) == {"inside": "/a/pbd", "deeper": "/a/b/pbd", "after": "/pbd"}


@pytest.mark.parametrize("text, message", [
    ("launch:\n- push-ros-namespace: {namespace: 1robot}\n", "The resulting namespace is invalid"),
    ("launch:\n- push-ros-namespace: {namespace: 'a//b'}\n", "The resulting namespace is invalid"),
    ("launch:\n- push-ros-namespace: {ns: a}\n", "unsupported attribute(s) ns"),
    ("launch:\n- group: {forwarding: false, children: []}\n",
     "unsupported attribute(s) forwarding"),
    ("launch:\n- group: {scoped: true}\n", "a group needs its actions"),
    ("launch:\n- node: {pkg: p, exec: e, namespace: 'bad name'}\n", "invalid namespace"),
])
def test_bad_namespaces_and_groups_are_refused(text, message):
    with pytest.raises(LaunchFileError) as err:
        namespaces(text)
    assert message in str(err.value)


def test_graph_names_follow_pbd_namespace(monkeypatch):
    monkeypatch.delenv(graph.NAMESPACE_ENVIRONMENT, raising=False)
    assert (graph.MODEL.path, graph.JUDGE.path) == ("/pbd/model", "/pbd/judge")
    monkeypatch.setenv(graph.NAMESPACE_ENVIRONMENT, "alpha")
    assert graph.MODEL.path == "/alpha/pbd/model"
    assert graph.WORLD_RESET.path == "/alpha/pbd/world/reset_scene"
    assert graph.EXECUTE_MODEL.cancel_service == "/alpha/pbd/execute_model/_action/cancel_goal"
    assert graph.DIAGNOSTICS.path == "/diagnostics"          # ROS's, shared on purpose
    assert graph.EXECUTE_MODEL.hidden("feedback") == "execute_model/_action/feedback"
    monkeypatch.setenv(graph.NAMESPACE_ENVIRONMENT, "2bad")
    with pytest.raises(ValueError, match="invalid namespace '2bad'"):
        graph.root()


def dry_run(pbd_exe, *words, env=None):
    return subprocess.run([pbd_exe, *words, "--dry-run"], capture_output=True, text=True,
                          timeout=60, env=env)


def test_pbd_namespace_launches_the_whole_graph_under_it(pbd_exe):
    plain = dry_run(pbd_exe, "launch", "pbd_sim", "teach.launch.yaml")
    moved = dry_run(pbd_exe, "--namespace", "alpha", "launch", "pbd_sim", "teach.launch.yaml")
    given = dry_run(pbd_exe, "launch", "pbd_sim", "console.launch.yaml", "namespace:=beta")
    for run, expected, count in ((plain, "/pbd", 6), (moved, "/alpha/pbd", 6),
                                 (given, "/beta/pbd", 6)):
        assert run.returncode == 0, run.stderr
        lines = run.stdout.splitlines()
        assert len(lines) >= count and all(f"-r __ns:={expected} " in line for line in lines), (
            run.stdout)


def test_a_bad_namespace_is_refused_before_anything_runs(pbd_exe):
    flag = subprocess.run([pbd_exe, "--namespace", "1robot", "nodes"], capture_output=True,
                          text=True, timeout=60)
    assert flag.returncode == 2 and "--namespace: invalid namespace '1robot'" in flag.stderr
    env = {**os.environ, graph.NAMESPACE_ENVIRONMENT: "a b"}
    environment = subprocess.run([pbd_exe, "nodes"], capture_output=True, text=True,
                                 timeout=60, env=env)
    assert environment.returncode == 2, environment
    assert "PBD_NAMESPACE: invalid namespace 'a b'" in environment.stderr
