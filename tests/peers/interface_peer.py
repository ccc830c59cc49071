"""
Test helper process: the far side of test_messages_over_dds.

    python interface_peer.py PACKAGE

Publishes, latched, a sample_message of every message type of PACKAGE on
/test_msgs/<Name>, and serves every service type of PACKAGE on /test_srvs/<Name>:
a request equal to the sample request gets the sample response, any other request a
default response (so a request changed in transit shows up as a wrong response).
Prints "ready" when all are up; runs until SIGINT/SIGTERM.
"""
import os
import sys

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pbd_tools.interfaces import get_interface_class, list_package_interfaces  # noqa: E402
from pbd_tools.message_data import message_to_ordereddict  # noqa: E402
from peer_process import serve  # noqa: E402
from sample_messages import sample_message  # noqa: E402

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def main() -> int:
    package = sys.argv[1]
    rclpy.init()
    node = rclpy.create_node("interface_peer")
    keep = []
    for type_string in list_package_interfaces(package, "msg"):
        cls = get_interface_class(type_string)
        pub = node.create_publisher(cls, f"/test_msgs/{cls.__name__}", LATCHED)
        pub.publish(sample_message(cls, seed=7))
        keep.append(pub)
    for type_string in list_package_interfaces(package, "srv"):
        srv = get_interface_class(type_string)
        expected = message_to_ordereddict(sample_message(srv.Request, seed=11))

        def answer(request, response, srv=srv, expected=expected):
            if message_to_ordereddict(request) == expected:
                return sample_message(srv.Response, seed=13)
            print(f"unexpected {srv.__name__} request: {message_to_ordereddict(request)}",
                  flush=True)
            return response

        keep.append(node.create_service(srv, f"/test_srvs/{srv.__name__}", answer))
    return serve(node)


if __name__ == "__main__":
    sys.exit(main())
