"""One service call from a command-line tool, with bounded waits and clear errors."""
from __future__ import annotations


class ServiceUnavailable(RuntimeError):
    """The service did not appear, or did not answer, in time."""


def call_service(node, srv_type, name: str, request, *, wait: float = 5.0,
                 timeout: float = 10.0, hint: str = ""):
    """Call ``name`` and return the response; ServiceUnavailable says what went wrong.

    ``wait`` bounds the wait for the service to be discovered, ``timeout`` the wait for
    its response; ``hint`` is added to the "not available" message (which node serves it).
    """
    import rclpy

    client = node.create_client(srv_type, name)
    try:
        if not client.wait_for_service(timeout_sec=wait):
            raise ServiceUnavailable(f"no {name} service within {wait} s" + (f" ({hint})" if hint else ""))
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
        if not future.done():
            raise ServiceUnavailable(f"{name} gave no response within {timeout} s")
        return future.result()
    finally:
        node.destroy_client(client)


def add_wait_arguments(parser, wait: float = 5.0, timeout: float = 10.0) -> None:
    """The --wait/--timeout options of every command that calls a service."""
    parser.add_argument("--wait", type=float, default=wait, metavar="SECONDS",
                        help=f"how long to wait for the service to appear (default {wait:g})")
    parser.add_argument("--timeout", type=float, default=timeout, metavar="SECONDS",
                        help=f"how long to wait for the response (default {timeout:g})")


def call_once(prog: str, srv_type, name: str, request, args, hint: str = ""):
    """One call from a short-lived hidden node, for a ``pbd PROG`` command.

    Uses ``args.wait``/``args.timeout`` (see :func:`add_wait_arguments`). Returns the
    response, or None after printing ``pbd PROG: <why>`` to stderr when the service is
    missing or silent (commands then exit 2).
    """
    import sys

    from pbd_learner.graph_tools.cli_node import cli_node

    with cli_node(prog) as node:
        try:
            return call_service(node, srv_type, name, request, wait=args.wait,
                                timeout=args.timeout, hint=hint)
        except ServiceUnavailable as err:
            print(f"pbd {prog}: {err}", file=sys.stderr)
            return None
