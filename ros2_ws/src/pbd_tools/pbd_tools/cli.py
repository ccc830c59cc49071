# PYTHON_ARGCOMPLETE_OK  (argcomplete's marker: this entry point completes itself)
"""
pbd: the command-line tool of the programming-by-demonstration graph (the core).

Commands are plug-ins, in the manner of ros2cli: every package lists command modules in
the ``pbd.commands`` entry-point group of its setup.py (this package the graph tools,
pbd_learner and pbd_sim their own). A command module has

- a docstring: its first line is the one-line help, the whole is ``pbd CMD --help``;
- ``add_arguments(parser)``: its options, on an ``argparse`` sub-parser;
- ``main(args) -> int``: the exit status.

A command is imported only when it is chosen, so command modules import what they need
at the top, and ``pbd --help`` stays fast: the one-line help of the others is read from
their source without running it.

``pbd --namespace NAME COMMAND ...`` talks to the graph launched with ``namespace:=NAME``
(in ``/NAME/pbd``): it sets ``PBD_NAMESPACE`` for the command, which every name of
:mod:`pbd_tools.graph` and the command's own node follow (``PBD_NAMESPACE=NAME`` in the
environment does the same).

Tab completion (argcomplete; docs/cli.md says how to turn it on): the shell runs ``pbd``
with argcomplete's environment (``_ARGCOMPLETE``, ``COMP_LINE``, ``COMP_POINT``), and
:func:`complete` answers from a parser with every command as a sub-parser, where only
the command already typed is imported, for its options.
"""
from __future__ import annotations

import argparse
import ast
from importlib.metadata import entry_points, EntryPoint
import importlib.util
import os
import sys

from .graph import NAMESPACE_ENVIRONMENT, namespace_refusal
from .usage import UsageError

ENTRY_POINT_GROUP = "pbd.commands"
DESCRIPTION = ("Teach a robot a pick-and-place task by demonstration, "
               "and inspect the ROS 2 graph that learns it.")


def registered_commands() -> dict[str, EntryPoint]:
    """
    Every registered command's entry point, by command name, none of them loaded.

    A package can be visible twice on sys.path (a build folder and its install); the
    first entry point of a name wins, as in Python's own import order.
    """
    commands: dict[str, EntryPoint] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        commands.setdefault(ep.name, ep)
    return commands


def summary(ep: EntryPoint) -> str:
    """Return the first line of a command module's docstring, read from its source, not run."""
    try:
        spec = importlib.util.find_spec(ep.value)
        with open(spec.origin, encoding="utf-8") as source:
            doc = ast.get_docstring(ast.parse(source.read())) or ""
    except (ImportError, AttributeError, TypeError, OSError, SyntaxError, ValueError) as err:
        return f"(cannot be read: {err})"
    return doc.strip().splitlines()[0] if doc.strip() else ""


def overview_parser(commands: dict[str, EntryPoint]) -> argparse.ArgumentParser:
    """``pbd --help``: every command with its one-line help."""
    parser = argparse.ArgumentParser(
        prog="pbd", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Commands:\n" + "\n".join(f"  {name:12s} {summary(commands[name])}"
                                         for name in sorted(commands))
               + "\n\n'pbd COMMAND --help' describes a command.")
    parser.add_argument("--namespace", metavar="NAME",
                        help="talk to the graph launched with namespace:=NAME (in /NAME/pbd); "
                             f"default ${NAMESPACE_ENVIRONMENT}, else /pbd")
    parser.add_argument("command", nargs="?", metavar="COMMAND", choices=sorted(commands),
                        help="one of the commands below")
    return parser


def take_namespace(argv: list[str]) -> list[str]:
    """
    Take a leading ``--namespace NAME`` (or ``--namespace=NAME``) off ``argv``.

    The name goes into ``PBD_NAMESPACE`` for the command (and the processes it starts);
    UsageError for a missing or invalid one.
    """
    name = None
    if argv and argv[0] == "--namespace":
        if len(argv) < 2:
            raise UsageError("--namespace needs a NAME")
        name, argv = argv[1], argv[2:]
    elif argv and argv[0].startswith("--namespace="):
        name, argv = argv[0].partition("=")[2], argv[1:]
    if name is not None:
        refusal = namespace_refusal(name)
        if refusal:
            raise UsageError(f"--namespace: {refusal}")
        os.environ[NAMESPACE_ENVIRONMENT] = name
    refusal = namespace_refusal(os.environ.get(NAMESPACE_ENVIRONMENT, ""))
    if refusal:
        raise UsageError(f"{NAMESPACE_ENVIRONMENT}: {refusal}")
    return argv


def command_parser(name: str, module) -> argparse.ArgumentParser:
    """Return the parser of ``pbd NAME``, from the command module."""
    doc = (module.__doc__ or "").strip()
    parser = argparse.ArgumentParser(prog=f"pbd {name}", description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    module.add_arguments(parser)
    return parser


def completion_parser(commands: dict[str, EntryPoint], line: str) -> argparse.ArgumentParser:
    """
    Build the parser tab completion reads for the command ``line`` typed so far.

    Every command is a sub-parser; the one already typed (a second word followed by
    more) gets its options, the only command imported. A command that cannot be
    loaded completes no options (``pbd NAME`` says why).
    """
    parser = argparse.ArgumentParser(prog="pbd", description=DESCRIPTION)
    choices = parser.add_subparsers(dest="command", metavar="COMMAND")
    words = line.split()
    typed = words[1] if len(words) > 2 or (len(words) == 2 and line[-1:].isspace()) else None
    for name in sorted(commands):
        command = choices.add_parser(name)
        if name == typed:
            try:
                commands[name].load().add_arguments(command)
            except Exception:  # noqa: BLE001  a broken plug-in must not break the shell
                pass
    return parser


def complete(commands: dict[str, EntryPoint]) -> None:
    """Answer the shell's tab completion and exit, when argcomplete is asking."""
    if "_ARGCOMPLETE" not in os.environ:
        return
    import argcomplete

    line = os.environ.get("COMP_LINE", "")
    point = os.environ.get("COMP_POINT", "")
    line = line[:int(point)] if point.isdigit() else line
    argcomplete.autocomplete(completion_parser(commands, line))   # exits


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    commands = registered_commands()
    complete(commands)
    try:
        argv = take_namespace(argv)
    except UsageError as err:
        overview_parser(commands).error(str(err))
    if not argv or argv[0].startswith("-") or argv[0] not in commands:
        # no command chosen (or an unknown one): the overview, or argparse's refusal
        parser = overview_parser(commands)
        parser.parse_args(argv[:1])   # -h prints the overview; an unknown name is refused
        parser.print_help()
        return 0
    name = argv[0]
    try:
        module = commands[name].load()
    except Exception as err:  # a broken plug-in must say so, not take the tool down
        print(f"pbd: command {name!r} could not be loaded: {err}", file=sys.stderr)
        return 2
    parser = command_parser(name, module)
    args = parser.parse_args(argv[1:])
    try:
        return int(module.main(args) or 0)
    except UsageError as err:
        # Arguments argparse accepted but that do not make sense together: refused the
        # way argparse refuses (usage line, message, exit status 2).
        parser.error(str(err))
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # The reader went away (`pbd echo ... | head`): stop quietly, as cat does.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
