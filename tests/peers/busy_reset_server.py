"""
Test helper process: a ResetScene service that is busy for its first requests.

    python busy_reset_server.py SERVICE BUSY_ANSWERS [--die]

Answers the first BUSY_ANSWERS requests with ``success`` false and ``busy`` true (as the
world does during an execution), then succeeds. Prints one line per request,
"request ID REQUESTER busy|done|dies", and "ready" when the service is up. With
``--die`` it exits at its first request without answering (a server killed mid-call).
"""
import os
import sys

import rclpy

from pbd_msgs.srv import ResetScene
from peer_process import serve


def main() -> int:
    name, busy = sys.argv[1], int(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("busy_reset_server")
    answered = []

    def reset(request, response):
        if "--die" in sys.argv:
            print(f"request {request.request_id} {request.requester} dies", flush=True)
            os._exit(0)
        answered.append(request.request_id)
        response.busy = len(answered) <= busy
        response.success = not response.busy
        response.message = "an execution runs" if response.busy else "scene loaded"
        print(f"request {request.request_id} {request.requester} "
              f"{'busy' if response.busy else 'done'}", flush=True)
        return response

    node.create_service(ResetScene, name, reset)
    return serve(node)


if __name__ == "__main__":
    sys.exit(main())
