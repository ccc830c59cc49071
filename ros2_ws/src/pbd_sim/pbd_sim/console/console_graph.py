"""
What the teaching console needs of the graph (:class:`ConsoleGraph`), and its error.

The console node (:mod:`pbd_sim.nodes.console_node`) passes its service and action
clients; the tests of :class:`~pbd_sim.console.teaching_session.TeachingSession` pass a
fake with the same methods.
"""
from __future__ import annotations

from typing import Protocol

from ..matching_task import Scene


class GraphError(RuntimeError):
    """The graph did not answer or failed (a service missing, a reset refused)."""


class ConsoleGraph(Protocol):
    """The graph as the console uses it; every method raises GraphError when it cannot answer."""

    def reset(self, seed: int | None = None, scene: Scene | None = None) -> Scene:
        """Sample scene ``seed``, or load ``scene``, and return the scene the world shows."""

    def place(self, block_id: str, place_id: str) -> tuple[bool, str]:
        """Make the instructor's move (by hand): (ok, message)."""

    def finish(self) -> tuple[bool, str, str]:
        """Press Finish: (ok, message, demonstration_id)."""

    def judge(self, execution_id: str, correct: bool, comment: str,
              corrections: list[tuple[str, str]]) -> tuple[bool, str]:
        """Judge an execution: (accepted, message); ``corrections`` only with a wrong one."""

    def answer(self, question_id: str, answer: str) -> tuple[bool, str]:
        """Answer the robot's open question: (accepted, message)."""

    def retract(self, demonstration_id: str, block_id: str, restore: bool) -> tuple[bool, str]:
        """Retract a demonstration (block_id "": all of it), or restore it: (accepted, message)."""

    def cancel(self) -> int:
        """Cancel the robot's running execution: return how many goals stop."""
