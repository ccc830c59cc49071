"""
Test helper process: a minimal /pbd/judge service.

    python judge_server.py EXECUTION_ID...

Accepts one judgment for each execution id given, refuses unknown or already judged
ones (as the real executor does), and prints every accepted judgment as
"judged ID correct|wrong COMMENT". Prints "ready" when the service is up.
"""
import sys

import rclpy

from pbd_msgs.srv import Judge
from peer_process import serve


def main() -> int:
    pending = set(sys.argv[1:])
    rclpy.init()
    node = rclpy.create_node("judge_server", namespace="/pbd")

    def judge(request, response):
        if request.execution_id not in pending:
            response.accepted = False
            response.message = f"unknown or already judged execution {request.execution_id!r}"
            return response
        pending.discard(request.execution_id)
        verdict = "correct" if request.correct else "wrong"
        print(f"judged {request.execution_id} {verdict} {request.comment}", flush=True)
        response.accepted = True
        response.message = f"execution {request.execution_id} judged {verdict}"
        return response

    node.create_service(Judge, "/pbd/judge", judge)
    return serve(node)


if __name__ == "__main__":
    sys.exit(main())
