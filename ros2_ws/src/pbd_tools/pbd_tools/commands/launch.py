"""
Run a YAML launch file (like ros2 launch), for the subset of the format we use.

    pbd launch PACKAGE FILE.launch.yaml [name:=value ...]
    pbd launch PATH/TO/FILE.launch.yaml [name:=value ...]

The file is looked up in the package's share folder (as ros2 launch does). Accepted:
`arg` (with `choice`), `node` (pkg, exec, name, namespace, output, param, remap, args,
on_exit: shutdown, respawn, respawn_delay), `group` (scoped), `push-ros-namespace`,
$(var NAME), $(find-pkg-share PKG) and
$(command 'CMD'); anything else is refused with an error naming it (see
pbd_tools/launch_file.py), and so is a value outside an argument's choices, before
anything starts. An argument's default is performed once, and only when the argument is
not given (as DeclareLaunchArgument). Under pbd --namespace NAME the argument
namespace:=NAME is passed unless the command line sets it (the graph in /NAME/pbd).
Each node's output lines are prefixed with [name].
Ctrl-C or SIGTERM stops all nodes (SIGINT, then SIGTERM and SIGKILL after
--sigterm-timeout/--sigkill-timeout). When a node with on_exit: shutdown exits,
everything is stopped and its exit code is returned. A node with respawn: true is started
again respawn_delay seconds after it exits, unless the launch is shutting down; one that
also has on_exit: shutdown only when a signal killed it (its own exit ends the launch).
"""
from __future__ import annotations

from pathlib import Path
import shlex
import sys

import yaml

from ..api import find_launch_file, UsageError
from ..launch_file import LaunchFileError, parse_launch_file, with_graph_namespace
from ..process_group import ProcessGroup
from ..stop_signal import StopSignal


def add_arguments(parser) -> None:
    parser.add_argument("target", metavar="PACKAGE_OR_PATH",
                        help="a package name (then FILE), or the path of a launch file")
    parser.add_argument("rest", nargs="*", metavar="FILE | name:=value",
                        help="the launch file's name in the package, then launch arguments")
    parser.add_argument("-s", "--show-args", action="store_true",
                        help="print the launch arguments the file declares and exit")
    parser.add_argument("--dry-run", action="store_true",
                        help="print the command of every process and exit")
    parser.add_argument("--sigterm-timeout", type=float, default=5.0, metavar="SECONDS",
                        help="grace after SIGINT before SIGTERM (default 5)")
    parser.add_argument("--sigkill-timeout", type=float, default=5.0, metavar="SECONDS",
                        help="grace after SIGTERM before SIGKILL (default 5)")


def split_command_line(target: str, rest: list[str]) -> tuple[str | None, str, dict[str, str]]:
    """``(package or None, file, launch arguments)`` from the positional arguments."""
    package = None
    if rest and ":=" not in rest[0]:
        package, file, rest = target, rest[0], rest[1:]
    else:
        file = target
    arguments = {}
    for item in rest:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise UsageError(f"launch arguments must look like name:=value, got {item!r}")
        arguments[name] = value
    return package, file, arguments


def main(args) -> int:
    try:
        package, file, arguments = split_command_line(args.target, args.rest)
        path = find_launch_file(package, file) if package else Path(file)
        if args.show_args:
            return _show_args(path)  # declared arguments need no values to be listed
        description = parse_launch_file(path, with_graph_namespace(arguments))
    except (UsageError, LaunchFileError) as err:
        print(f"pbd launch: {err}", file=sys.stderr)
        return 2
    if args.dry_run:
        for spec in description.processes:
            flag = "  (on_exit: shutdown)" if spec.shutdown_on_exit else ""
            print(f"[{spec.label}] {shlex.join(spec.cmd)}{flag}")
        return 0
    if not description.processes:
        print("pbd launch: the launch file starts no process", file=sys.stderr)
        return 0
    group = ProcessGroup(description.processes, sigterm_timeout=args.sigterm_timeout,
                         sigkill_timeout=args.sigkill_timeout)
    with StopSignal() as stop:
        return group.run(stop)


def _show_args(path: Path) -> int:
    """
    Print the declared ``arg`` entries without resolving anything else.

    As ``ros2 launch -s`` does, choices appended to the description.
    """
    try:
        tree = yaml.safe_load(path.read_text(encoding="utf-8"))
        entries = tree["launch"] if isinstance(tree, dict) else None
        if not isinstance(entries, list):
            raise LaunchFileError(f"{path}: no 'launch' list")
    except (OSError, yaml.YAMLError, LaunchFileError, KeyError) as err:
        print(f"pbd launch: {err}", file=sys.stderr)
        return 2
    print("Arguments (pass arguments as '<name>:=<value>'):")
    declared = [e["arg"] for e in entries
                if isinstance(e, dict) and isinstance(e.get("arg"), dict)]
    if not declared:
        print("\n  No arguments.")
    for arg in declared:
        description = arg.get("description") or "no description given"
        choices = [str(c.get("value")) for c in arg.get("choice") or [] if isinstance(c, dict)]
        if choices:
            description = description.rstrip(".") + f". Valid choices are: {choices}"
        print(f"\n    '{arg.get('name')}':\n        {description}")
        if "default" in arg:
            print(f"        (default: '{arg['default']}')")
    return 0
