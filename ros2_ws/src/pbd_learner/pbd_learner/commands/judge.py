"""Judge a robot execution as correct or wrong (calls the /pbd/judge service).

Prints the service's response as YAML. Exit status: 0 when the judgment was accepted,
1 when the service refused it (unknown or already judged execution), 2 when no judge
service answered within --wait seconds (or the call got no response in --timeout).
"""
from __future__ import annotations

import sys

JUDGE_SERVICE = "/pbd/judge"
EXIT_ACCEPTED, EXIT_REFUSED, EXIT_NO_SERVICE = 0, 1, 2


def add_arguments(parser) -> None:
    parser.add_argument("execution_id", help="ExecutionReport.execution_id (see pbd echo /pbd/executions)")
    verdict = parser.add_mutually_exclusive_group(required=True)
    verdict.add_argument("--correct", dest="correct", action="store_true",
                         help="the robot did the task right")
    verdict.add_argument("--wrong", dest="correct", action="store_false",
                         help="the robot did the task wrong")
    parser.add_argument("--comment", default="", help="free text kept with the judgment")
    parser.add_argument("--service", default=JUDGE_SERVICE, help=f"default {JUDGE_SERVICE}")
    parser.add_argument("--wait", type=float, default=5.0, metavar="SECONDS",
                        help="how long to wait for the service to appear (default 5)")
    parser.add_argument("--timeout", type=float, default=10.0, metavar="SECONDS",
                        help="how long to wait for the response (default 10)")


def main(args) -> int:
    import rclpy

    from pbd_msgs.srv import Judge

    from pbd_learner.graph_tools.cli_node import cli_node
    from pbd_learner.graph_tools.message_data import message_to_yaml

    with cli_node("judge") as node:
        client = node.create_client(Judge, args.service)
        if not client.wait_for_service(timeout_sec=args.wait):
            print(f"pbd judge: no {args.service} service within {args.wait} s "
                  f"(is the executor node running?)", file=sys.stderr)
            return EXIT_NO_SERVICE
        request = Judge.Request(execution_id=args.execution_id, correct=args.correct,
                                comment=args.comment)
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=args.timeout)
        if not future.done():
            print(f"pbd judge: {args.service} gave no response within {args.timeout} s",
                  file=sys.stderr)
            return EXIT_NO_SERVICE
        response = future.result()
    sys.stdout.write(message_to_yaml(response))
    return EXIT_ACCEPTED if response.accepted else EXIT_REFUSED
