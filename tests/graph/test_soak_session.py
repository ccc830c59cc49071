"""
benchmarks/soak.py's episodes belong to its graph's session.

Since the nodes refuse another session's messages, an instructor started without the
graph's session hears no model and gives up after 120 s on every episode: the soak then
measures nothing. Its instructor command must name the session its graph was started with.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path
import sys

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "benchmarks"))   # soak.py imports its sibling chaos.py
_spec = importlib.util.spec_from_file_location("soak", REPO / "benchmarks" / "soak.py")
soak = importlib.util.module_from_spec(_spec)
sys.modules["soak"] = soak
_spec.loader.exec_module(soak)


def test_the_soak_instructor_is_of_the_graphs_session():
    command = soak.instructor_command(1003, "exact")
    assert f"session:={soak.SESSION}" in command
    assert "seed:=1003" in command
