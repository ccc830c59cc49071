"""Command-line options shared by the commands that read the ROS 2 graph."""
from __future__ import annotations

from pbd_learner.graph_tools.discovery import DEFAULT_QUIET, DEFAULT_SPIN_TIME


def add_discovery_arguments(parser) -> None:
    parser.add_argument(
        "--spin-time", type=float, default=DEFAULT_SPIN_TIME, metavar="SECONDS",
        help="listen for discovery at least this long (default "
             f"{DEFAULT_SPIN_TIME}: Fast DDS re-announces every 3 s), then until the graph "
             f"has been unchanged for {DEFAULT_QUIET} s (at most {4 * DEFAULT_QUIET} s more)")
