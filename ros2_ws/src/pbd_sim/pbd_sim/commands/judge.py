"""
Judge a robot execution as correct or wrong (calls the /pbd/judge service).

``--correct`` alone says the robot did the task right. With ``--wrong``, each
``--correct BLOCK=PLACE`` says where a block the robot misplaced belongs; the learner
learns from it as a partial demonstration (that place positive, the robot's choice
negative), so one wrong execution can teach without a whole new demonstration::

    pbd judge exec-k3x9q2-3 --correct
    pbd judge exec-k3x9q2-3 --wrong --correct b2=p1 --correct b0=p3

Prints the service's response as YAML. Exit status: 0 when the judgment was accepted,
1 when the service refused it (unknown or already judged execution, a correction that
names a block or place not in that execution), 2 when no judge service answered within
--wait seconds (or the call got no response in --timeout), and also, as argparse does,
for arguments that make no judgment (``--correct B=P`` without ``--wrong``).
"""
from __future__ import annotations

import sys

from pbd_msgs.msg import Correction
from pbd_msgs.srv import Judge
from pbd_tools import graph
from pbd_tools.api import add_wait_arguments, call_once, UsageError
from pbd_tools.message_data import message_to_yaml

EXIT_ACCEPTED, EXIT_REFUSED, EXIT_NO_SERVICE = 0, 1, 2

_VERDICT = "="   # the value --correct takes when given with no BLOCK=PLACE


def add_arguments(parser) -> None:
    parser.add_argument("execution_id",
                        help="ExecutionReport.execution_id "
                             f"(see pbd echo {graph.EXECUTIONS.path})")
    parser.add_argument("--correct", dest="correct", action="append", nargs="?",
                        const=_VERDICT, metavar="BLOCK=PLACE",
                        help="alone: the robot did the task right; with --wrong and "
                             "BLOCK=PLACE (repeatable): where a misplaced block belongs")
    parser.add_argument("--wrong", action="store_true", help="the robot did the task wrong")
    parser.add_argument("--comment", default="", help="free text kept with the judgment")
    parser.add_argument("--service", default=graph.JUDGE.path, help=f"default {graph.JUDGE.path}")
    add_wait_arguments(parser)


def judgment(args) -> tuple[bool, list[tuple[str, str]]]:
    """(correct, [(block, place), ...]) from the arguments, or UsageError."""
    given = args.correct or []
    verdicts = [g for g in given if g == _VERDICT]
    pairs = [g for g in given if g != _VERDICT]
    if args.wrong:
        if verdicts:
            raise UsageError("--wrong and a bare --correct contradict each other")
        corrections = []
        for pair in pairs:
            block, sep, place = pair.partition("=")
            if not sep or not block.strip() or not place.strip():
                raise UsageError(f"--correct {pair!r}: expected BLOCK=PLACE, e.g. b2=p1")
            corrections.append((block.strip(), place.strip()))
        return False, corrections
    if pairs:
        raise UsageError(f"--correct {pairs[0]} says where a misplaced block belongs: "
                         "give it with --wrong")
    if len(verdicts) != 1:
        raise UsageError("give one verdict: --correct or --wrong")
    return True, []


def main(args) -> int:
    correct, corrections = judgment(args)
    request = Judge.Request(
        execution_id=args.execution_id, correct=correct, comment=args.comment,
        corrections=[Correction(block_id=b, place_id=p) for b, p in corrections])
    response = call_once("judge", Judge, args.service, request, args,
                         hint="is the executor node running?")
    if response is None:
        return EXIT_NO_SERVICE
    sys.stdout.write(message_to_yaml(response))
    return EXIT_ACCEPTED if response.accepted else EXIT_REFUSED
