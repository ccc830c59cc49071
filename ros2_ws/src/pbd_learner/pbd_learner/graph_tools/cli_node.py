"""A short-lived, hidden rclpy node for one command-line invocation."""
from __future__ import annotations

import contextlib
import os


@contextlib.contextmanager
def cli_node(purpose: str, *, own_signals: bool = False):
    """Yield a node named ``_pbd_<purpose>_<pid>`` in rclpy's default context.

    The leading underscore makes it a hidden node, which ``pbd nodes`` (like
    ``ros2 node list``) leaves out. With ``own_signals`` rclpy installs no signal
    handlers, for commands that handle SIGINT/SIGTERM themselves (see stop_signal).
    One command is one process with one node, so the default context (and with it
    ``rclpy.spin_once``'s global executor) is the right one; it is shut down on exit,
    whatever happened.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from ..nodes.spin import shutdown_context

    options = SignalHandlerOptions.NO if own_signals else SignalHandlerOptions.ALL
    rclpy.init(signal_handler_options=options)
    node = None
    try:
        node = rclpy.create_node(f"_pbd_{purpose}_{os.getpid()}",
                                 start_parameter_services=False, enable_rosout=False)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        shutdown_context()
