"""
Test helper process: a learner in miniature, publishing models as soon as it can.

    python model_on_demonstration.py COUNT

Subscribes /pbd/demonstrations as the learner does (latched) and, at the first
demonstration, publishes COUNT TaskModel revisions (1..COUNT) on /pbd/model at once,
latched with the graph's depth (1): the burst a learner that starts late sends for a
backlog of demonstrations; and, as the learner does, on /pbd/model_history (latched
deep: every revision). Prints "ready" once subscribed and "published" after the burst.
"""
import sys

import rclpy

from pbd_msgs.msg import Demonstration, TaskModel
from pbd_tools import graph
from pbd_tools.qos import profile

from peer_process import serve


def main() -> int:
    count = int(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node("learner", namespace="/pbd")
    pubs = [node.create_publisher(TaskModel, topic.path, profile(topic))
            for topic in (graph.MODEL, graph.MODELS)]
    done = []

    def on_demonstration(msg) -> None:
        if done:
            return
        done.append(msg)
        for revision in range(1, count + 1):
            for pub in pubs:
                pub.publish(TaskModel(revision=revision, strategy="paper"))
        print("published", flush=True)

    node.create_subscription(Demonstration, graph.DEMONSTRATIONS.path, on_demonstration,
                             profile(graph.DEMONSTRATIONS))
    return serve(node)


if __name__ == "__main__":
    sys.exit(main())
