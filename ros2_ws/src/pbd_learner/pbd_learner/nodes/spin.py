"""The one ``main`` every node of the graph shares: init, build, spin, shut down cleanly."""
from __future__ import annotations

import sys
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor


def spin_node(make_node: Callable[[], "rclpy.node.Node"], args=None, *, threads: int = 1,
              refused: tuple[type[Exception], ...] = (ValueError,)) -> int:
    """Run a node until Ctrl-C or shutdown; the process exit code.

    ``make_node`` raising one of ``refused`` (a configuration the node cannot work with,
    such as an unknown task or a port in use) ends with its message and exit code 2.
    ``threads > 1`` spins a multi-threaded executor, for nodes that block in a callback
    group of their own. A node's ``close()`` method, if it has one, is called on the way
    out (files, servers, the physics client).
    """
    rclpy.init(args=args)
    try:
        node = make_node()
    except refused as err:
        print(f"{getattr(make_node, '__name__', 'node')}: {err}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor() if threads == 1 else MultiThreadedExecutor(threads)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        close = getattr(node, "close", None)
        if close is not None:
            close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
