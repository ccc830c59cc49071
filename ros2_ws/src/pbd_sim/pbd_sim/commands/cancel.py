"""
Stop the robot's execution (cancels the /pbd/execute_model goal that runs).

The execution stops after the block the arm is carrying (a block is never left
floating); the blocks done so far stay, and the report says "canceled after i/n blocks".
It cancels whatever execution runs, one the executor started for a new model or one
``pbd execute`` asked for. Exit status: 0 when an execution is stopping, 1 when none was
running (nothing changes), 2 when no executor answered within --wait seconds.
"""
from __future__ import annotations

import sys

from pbd_tools import graph
from pbd_tools.api import add_wait_arguments, cancel_all_goals, cli_node, ServiceUnavailable

EXIT_CANCELING, EXIT_NOTHING, EXIT_NO_EXECUTOR = 0, 1, 2


def add_arguments(parser) -> None:
    add_wait_arguments(parser)


def main(args) -> int:
    with cli_node("cancel") as node:
        try:
            goals = cancel_all_goals(node, graph.EXECUTE_MODEL.cancel_service, wait=args.wait,
                                     timeout=args.timeout, hint="is the executor node running?")
        except ServiceUnavailable as err:
            print(f"pbd cancel: {err}", file=sys.stderr)
            return EXIT_NO_EXECUTOR
    if not goals:
        print("pbd cancel: nothing to cancel: no execution is running (nothing changed)",
              file=sys.stderr)
        return EXIT_NOTHING
    print(f"canceling {len(goals)} execution{'s' if len(goals) > 1 else ''}: "
          "the robot stops after the current block")
    return EXIT_CANCELING
