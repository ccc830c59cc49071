"""What the test peer scripts of this folder share: serve until the test stops them."""
from __future__ import annotations


def serve(node, ready: str = "ready") -> int:
    """Print ``ready`` (the line tests wait for), spin until SIGINT, shut down; exit 0."""
    import rclpy

    print(ready, flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    rclpy.try_shutdown()
    return 0
