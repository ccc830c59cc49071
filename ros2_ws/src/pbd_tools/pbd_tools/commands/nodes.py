"""
List the nodes of the ROS 2 graph (like ros2 node list).

Waits for discovery in a bounded way (see --spin-time), then prints one fully
qualified node name per line. Hidden nodes (a name part starting with '_', such as the
pbd tool's own) are left out unless --all is given.
"""
from __future__ import annotations

from ..api import add_discovery_arguments, cli_node, is_hidden
from ..discovery import settled_graph


def add_arguments(parser) -> None:
    parser.add_argument("-a", "--all", action="store_true", help="include hidden nodes")
    parser.add_argument("-c", "--count-nodes", action="store_true",
                        help="print only the number of nodes")
    add_discovery_arguments(parser)


def main(args) -> int:
    with cli_node("nodes") as node:
        graph = settled_graph(node, spin_time=args.spin_time)
    names = [n for n in graph.nodes if args.all or not is_hidden(n)]
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0
