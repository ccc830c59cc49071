"""
docker/entrypoint.sh picks the scripted teaching run, whose status docker run returns.

There is no Docker engine or apt ROS here, so the script runs with stand-ins: its two
setup files become empty files and ``ros2`` a script that prints its arguments and exits
with a given status. What is checked is the script's own choice and that the status of
what it runs is its own (it ``exec``s).
"""
from __future__ import annotations

import os
from pathlib import Path
import subprocess

import pytest

ENTRYPOINT = Path(__file__).resolve().parents[2] / "docker" / "entrypoint.sh"


@pytest.fixture
def entrypoint(tmp_path):
    (tmp_path / "setup.bash").write_text("")
    (tmp_path / "bin").mkdir()
    ros2 = tmp_path / "bin" / "ros2"
    ros2.write_text('#!/bin/sh\necho "ros2 $*"\nexit "${ROS2_STATUS:-0}"\n')
    ros2.chmod(0o755)
    script = tmp_path / "entrypoint.sh"
    text = ENTRYPOINT.read_text()
    for setup in ("/opt/ros/jazzy/setup.bash", "/ws/install/setup.bash"):
        assert f"source {setup}" in text
        text = text.replace(setup, str(tmp_path / "setup.bash"))
    script.write_text(text)
    script.chmod(0o755)

    def run(*args, status=0):
        env = dict(os.environ, PATH=f"{tmp_path / 'bin'}:{os.environ['PATH']}",
                   ROS2_STATUS=str(status))
        return subprocess.run([str(script), *args], env=env, capture_output=True, text=True,
                              timeout=30)
    return run


def test_no_command_is_a_scripted_teaching_run(entrypoint):
    out = entrypoint()
    assert (out.returncode, out.stdout) == (0, "ros2 run pbd_sim teach\n")


def test_launch_arguments_go_to_the_teaching_run_and_its_status_comes_back(entrypoint):
    out = entrypoint("strategy:=robust", "mistakes:=1", status=1)
    assert out.stdout == "ros2 run pbd_sim teach strategy:=robust mistakes:=1\n"
    assert out.returncode == 1


def test_another_command_runs_as_given(entrypoint):
    out = entrypoint("ros2", "launch", "pbd_sim", "teach.launch.yaml", status=3)
    assert (out.returncode, out.stdout) == (3, "ros2 launch pbd_sim teach.launch.yaml\n")
