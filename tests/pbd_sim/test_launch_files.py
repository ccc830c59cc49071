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
