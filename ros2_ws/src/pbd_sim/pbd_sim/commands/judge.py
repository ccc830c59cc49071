"""Judge a robot execution as correct or wrong (calls the /pbd/judge service).

Prints the service's response as YAML. Exit status: 0 when the judgment was accepted,
1 when the service refused it (unknown or already judged execution), 2 when no judge
service answered within --wait seconds (or the call got no response in --timeout).
"""
from __future__ import annotations

import sys

from pbd_msgs.srv import Judge
from pbd_tools import graph
from pbd_tools.api import add_wait_arguments, call_once
from pbd_tools.message_data import message_to_yaml

EXIT_ACCEPTED, EXIT_REFUSED, EXIT_NO_SERVICE = 0, 1, 2


def add_arguments(parser) -> None:
    parser.add_argument("execution_id",
                        help=f"ExecutionReport.execution_id (see pbd echo {graph.EXECUTIONS.path})")
    verdict = parser.add_mutually_exclusive_group(required=True)
    verdict.add_argument("--correct", dest="correct", action="store_true",
                         help="the robot did the task right")
    verdict.add_argument("--wrong", dest="correct", action="store_false",
                         help="the robot did the task wrong")
    parser.add_argument("--comment", default="", help="free text kept with the judgment")
    parser.add_argument("--service", default=graph.JUDGE.path, help=f"default {graph.JUDGE.path}")
    add_wait_arguments(parser)


def main(args) -> int:
    request = Judge.Request(execution_id=args.execution_id, correct=args.correct,
                            comment=args.comment)
    response = call_once("judge", Judge, args.service, request, args,
                         hint="is the executor node running?")
    if response is None:
        return EXIT_NO_SERVICE
    sys.stdout.write(message_to_yaml(response))
    return EXIT_ACCEPTED if response.accepted else EXIT_REFUSED
