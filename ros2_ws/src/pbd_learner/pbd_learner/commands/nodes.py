"""List the nodes of the ROS 2 graph (like ros2 node list).

Waits for discovery in a bounded way (see --spin-time), then prints one fully
qualified node name per line. Hidden nodes (a name part starting with '_', such as the
pbd tool's own) are left out unless --all is given.
"""
from __future__ import annotations

from pbd_learner.commands._graph_args import add_discovery_arguments


def add_arguments(parser) -> None:
    parser.add_argument("-a", "--all", action="store_true", help="include hidden nodes")
    parser.add_argument("-c", "--count-nodes", action="store_true",
                        help="print only the number of nodes")
    add_discovery_arguments(parser)


def is_hidden(name: str) -> bool:
    """ROS hides names with a part starting with an underscore."""
    return any(part.startswith("_") for part in name.split("/") if part)


def main(args) -> int:
    from pbd_learner.graph_tools.cli_node import cli_node
    from pbd_learner.graph_tools.discovery import settled_graph

    with cli_node("nodes") as node:
        graph = settled_graph(node, spin_time=args.spin_time)
    names = [n for n in graph.nodes if args.all or not is_hidden(n)]
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0
