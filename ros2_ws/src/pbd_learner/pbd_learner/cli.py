"""pbd: the command-line tool of the programming-by-demonstration graph.

Subcommands are plug-ins, in the manner of ros2cli verbs: every package lists modules in
the ``pbd.commands`` entry-point group of its setup.py. A command module has a
docstring (its first line is the help text), ``add_arguments(parser)`` and
``main(args) -> int``. Command modules import heavy dependencies inside ``main`` so that
``pbd --help`` stays fast.
"""
from __future__ import annotations

import argparse
import sys
from importlib.metadata import entry_points
from types import ModuleType

ENTRY_POINT_GROUP = "pbd.commands"


def discover_commands() -> dict[str, ModuleType]:
    """Load every registered command module, keyed by command name.

    A package can be visible twice on sys.path (a build folder and its install); the
    first entry point of a name wins, as in Python's own import order.
    """
    commands: dict[str, ModuleType] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in commands:
            continue
        try:
            commands[ep.name] = ep.load()
        except Exception as err:  # a broken plug-in must not take the others down
            print(f"pbd: command {ep.name!r} could not be loaded: {err}", file=sys.stderr)
    return commands


def build_parser(commands: dict[str, ModuleType]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pbd",
        description="Teach a robot a pick-and-place task by demonstration, "
                    "and inspect the ROS 2 graph that learns it.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in sorted(commands):
        module = commands[name]
        doc = (module.__doc__ or "").strip()
        summary = doc.splitlines()[0] if doc else ""
        p = sub.add_parser(name, help=summary, description=doc,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(p)
        p.set_defaults(_command=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser(discover_commands())
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args._command.main(args) or 0)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # The reader went away (`pbd echo ... | head`): stop quietly, as cat does.
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
