"""
List the topics of the ROS 2 graph (like ros2 topic list).

Waits for discovery in a bounded way (see --spin-time), then prints one topic per line;
with -t each is followed by its type(s) in brackets, as ``ros2 topic list -t`` does.
"""
from __future__ import annotations

from ..api import add_discovery_arguments, cli_node, is_hidden
from ..discovery import settled_graph


def add_arguments(parser) -> None:
    parser.add_argument("-t", "--show-types", action="store_true",
                        help="print the type of each topic")
    parser.add_argument("-c", "--count-topics", action="store_true",
                        help="print only the number of topics")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="include topics with a name part starting with '_'")
    add_discovery_arguments(parser)


def main(args) -> int:
    with cli_node("topics") as node:
        graph = settled_graph(node, spin_time=args.spin_time)
    topics = [(t, types) for t, types in graph.topics
              if args.include_hidden_topics or not is_hidden(t)]
    if args.count_topics:
        print(len(topics))
        return 0
    for name, types in topics:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0
