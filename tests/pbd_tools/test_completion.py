"""
Tab completion of ``pbd`` (argcomplete), driven as the shell drives it.

bash's completion function runs the program with argcomplete's environment
(``_ARGCOMPLETE=1``, the line typed so far in ``COMP_LINE`` and the cursor in
``COMP_POINT``) and reads the candidates back; here they go to a file
(``_ARGCOMPLETE_STDOUT_FILENAME``) instead of the shell's file descriptor 8.
"""
from __future__ import annotations

import os
import subprocess

import pytest


def _complete(pbd: str, line: str, tmp_path) -> list[str]:
    out = tmp_path / "completions"
    env = dict(os.environ, _ARGCOMPLETE="1", _ARGCOMPLETE_IFS="\n", COMP_LINE=line,
               COMP_POINT=str(len(line)), _ARGCOMPLETE_STDOUT_FILENAME=str(out))
    done = subprocess.run([pbd], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "", done.stdout   # nothing of a normal run
    return [w.strip() for w in out.read_text().split("\n") if w.strip()]


@pytest.mark.parametrize("line, expected", [
    ("pbd ec", {"echo"}),
    ("./pbd ec", {"echo"}),
    ("pbd exp", {"experiment"}),
])
def test_a_command_name_completes(pbd_exe, tmp_path, line, expected):
    assert set(_complete(pbd_exe, line, tmp_path)) == expected


def test_every_command_is_offered_and_a_commands_options_complete(pbd_exe, tmp_path):
    offered = set(_complete(pbd_exe, "pbd ", tmp_path))
    assert {"echo", "topics", "nodes", "param", "experiment", "compare", "learn"} <= offered
    assert "--count" in _complete(pbd_exe, "pbd echo --co", tmp_path)
    assert "--seeds" in _complete(pbd_exe, "pbd experiment fig4 --see", tmp_path)


def test_without_the_completion_environment_pbd_runs_as_always(pbd_exe):
    done = subprocess.run([pbd_exe, "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "Commands:" in done.stdout
