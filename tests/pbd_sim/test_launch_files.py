"""The launch files' choice lists name exactly what the nodes accept."""
from pathlib import Path

import pytest

from pbd_learner.strategies import available_strategies
from pbd_sim.matching_task import TASKS
from pbd_sim.nodes.instructor_node import INSTRUCTORS
from pbd_tools.launch_file import parse_launch_file

LAUNCH = Path(__file__).resolve().parents[2] / "ros2_ws" / "src" / "pbd_sim" / "launch"


@pytest.mark.parametrize("file", ["teach.launch.yaml", "console.launch.yaml"])
def test_choices_are_the_strategies_tasks_and_instructors_the_nodes_know(file):
    arguments = {a.name: a for a in parse_launch_file(LAUNCH / file).arguments}
    assert sorted(arguments["strategy"].choices) == available_strategies()
    assert list(arguments["task"].choices) == list(TASKS)
    if "instructor" in arguments:
        assert sorted(arguments["instructor"].choices) == sorted(INSTRUCTORS)
    for name, arg in arguments.items():
        if arg.default in ("true", "false"):
            assert arg.choices == ("true", "false"), name


@pytest.mark.parametrize("file, given, started", [
    ("teach.launch.yaml", {}, False),
    ("teach.launch.yaml", {"perception": "true"}, True),
    ("console.launch.yaml", {}, True),
    ("console.launch.yaml", {"perception": "false"}, False),
])
def test_the_perception_node_starts_as_its_argument_says(file, given, started):
    spec = parse_launch_file(LAUNCH / file, {"session": "s", **given},
                             find_share=lambda pkg: str(LAUNCH.parent),
                             find_exec=lambda pkg, exe: f"/lib/{pkg}/{exe}")
    labels = [p.label for p in spec.processes]
    assert ("perception" in labels) is started
    assert "world" in labels and len(labels) == len(set(labels))


@pytest.mark.parametrize("condition, value, started", [
    ("if", "true", True), ("if", "0", False), ("unless", "True", False), ("unless", "0", True)])
def test_a_node_condition_is_read_as_launch_reads_it(tmp_path, condition, value, started):
    from pbd_tools.launch_file import LaunchFileError

    path = tmp_path / "one.launch.yaml"
    path.write_text(f"launch:\n- node: {{pkg: p, exec: e, name: n, {condition}: '{value}'}}\n")
    spec = parse_launch_file(path, find_exec=lambda pkg, exe: exe)
    assert bool(spec.processes) is started
    path.write_text("launch:\n- node: {pkg: p, exec: e, if: maybe}\n")
    with pytest.raises(LaunchFileError, match='Unknown value for condition "if": "maybe"'):
        parse_launch_file(path, find_exec=lambda pkg, exe: exe)


@pytest.mark.parametrize("observer", ["truth", "camera"])
def test_the_observer_argument_sets_the_executors_source(observer):
    from pbd_sim.seen_execution import SOURCES

    arguments = {a.name: a for a in parse_launch_file(LAUNCH / "teach.launch.yaml").arguments}
    assert sorted(arguments["observer"].choices) == sorted(SOURCES)
    spec = parse_launch_file(LAUNCH / "teach.launch.yaml", {"session": "s", "observer": observer},
                             find_share=lambda pkg: str(LAUNCH.parent),
                             find_exec=lambda pkg, exe: f"/lib/{pkg}/{exe}")
    executor, = [p for p in spec.processes if p.label == "executor"]
    assert f"source:={observer}" in executor.cmd, executor.cmd
