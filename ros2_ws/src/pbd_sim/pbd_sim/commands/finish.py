"""
Finish the demonstration (the paper's finish button; calls /pbd/observer/finish).

The observer publishes the demonstration, the learner refines the subset and the robot
executes it; judge the execution with ``pbd judge``.
Exit status: 0 sent, 1 refused (e.g. blocks not placed yet), 2 no observer node.
"""
from __future__ import annotations

from pbd_msgs.srv import FinishDemonstration
from pbd_tools import graph
from pbd_tools.api import add_wait_arguments, call_once


def add_arguments(parser) -> None:
    parser.add_argument("--instructor", default="human", help="who demonstrated (default human)")
    add_wait_arguments(parser)


def main(args) -> int:
    response = call_once("finish", FinishDemonstration, graph.OBSERVER_FINISH.path,
                         FinishDemonstration.Request(instructor=args.instructor), args,
                         "is the observer node running?")
    if response is None:
        return 2
    print(("sent: " if response.success else "refused: ") + response.message)
    return 0 if response.success else 1
