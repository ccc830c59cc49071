"""
The subset of the ROS 2 YAML launch frontend that this project uses, parsed to specs.

A file that ``ros2 launch`` (launch_yaml + launch_ros) runs on a full install::

    launch:
    - arg:
        name: strategy
        default: paper
        description: "learning strategy"
        choice: [{value: paper}, {value: jmi}, {value: exact}]
    - node:
        pkg: pbd_learner
        exec: learner
        name: learner
        namespace: pbd
        output: screen
        on_exit: shutdown
        args: "--ros-args --log-level info"
        param:
        - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
        - {name: strategy, value: $(var strategy)}
        remap:
        - {from: model, to: /pbd/model}

Accepted, with launch_ros's attribute names and meaning: ``arg`` (name, default,
description, choice); ``node`` (pkg, exec, name, namespace, output, args, param entries
``{name, value}`` and ``{from}``, remap entries ``{from, to}``, ``on_exit: shutdown``,
``respawn`` and ``respawn_delay``, and the conditions ``if`` and ``unless``: true or false,
1 or 0 in any case, as launch's ``IfCondition`` reads them); ``group`` (a list of actions,
or ``children`` with ``scoped``, default true: what is set inside stays inside) and
``push-ros-namespace`` (``namespace``: every later node's relative namespace goes under
it, as launch_ros's ``PushROSNamespace`` and ``Node`` combine them, so ``namespace: pbd``
after a push of ``robot1`` is ``/robot1/pbd`` and after a push of "" is ``/pbd``);
substitutions ``$(var NAME)``, ``$(find-pkg-share PKG)`` and ``$(command 'CMD'
[ON_STDERR])`` (CMD's standard output, as it is, trailing newline
included; ON_STDERR ``fail``, the default, ``ignore``, ``warn`` or ``capture``, as in
launch), and launch's ``$(equals A B)`` and ``$(or A B)`` ("true" or "false"; the
operands of ``or`` must be true, false, 1 or 0), nested in each other as launch nests
them (``if: $(or $(var perception) $(equals $(var observer) camera))``). Anything else (another
action, attribute or substitution, nested parameters) is a :class:`LaunchFileError`
that names it, so a file never means something different here and under ``ros2 launch``.
A value outside an argument's ``choice`` list is refused before anything starts, with
launch's own sentence ("Argument "strategy" provided value "exat" is not valid. Valid
options are: [...]").

An argument's default is substituted only when the command line does not set the
argument, and once: every ``$(var NAME)`` sees the same value. That is launch's
``DeclareLaunchArgument``, and what gives each launch one fresh session id for all its
nodes (``default: $(command 'python3 -m pbd_tools.session_folders new')``).

:func:`parse_launch_file` is pure apart from the two look-ups it is given (package
share folder, executable path), which default to the ament index, and the commands of
``$(command)`` substitutions, which it runs. Each node becomes a
:class:`ProcessSpec` whose command is what launch_ros runs::

    <prefix>/lib/<pkg>/<exec> ARGS... --ros-args -r __node:=NAME -r __ns:=/NS
        -p NAME:=VALUE --params-file FILE -r FROM:=TO

``respawn: "true"`` restarts the node's process whenever it exits, ``respawn_delay``
seconds later (default 0), unless the launch is shutting down (launch's ExecuteLocal).
A node with both ``respawn`` and ``on_exit: shutdown`` is where the two differ: pbd launch
respawns it when a signal killed it (SIGKILL, a crash) and ends the launch when it exits
by itself, with its exit code; ros2 launch ends the launch on every exit of it (its
shutdown event cancels the pending respawn during ``respawn_delay``). See
:mod:`.process_group`.

``output`` is accepted (screen, log, both) but every node's output is printed, with
its ``[name]`` prefix: pbd launch keeps no log files.

Parameters keep launch_ros's precedence. launch_ros writes each ``{name, value}`` entry
to a temporary ``/**`` parameter file and passes every entry as ``--params-file`` in list
order; rcl stores a ``-p`` rule under ``/**`` too and applies ``--params-file`` and
``-p`` in command-line order, the later one winning. So emitting ``-p`` and
``--params-file`` in the file's order gives every parameter the value ros2 launch gives it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import re
import shlex
import subprocess
import sys
from typing import Any, Callable, Mapping

import yaml

from .graph import NAMESPACE_ENVIRONMENT, namespace_refusal


class LaunchFileError(ValueError):
    """A launch file outside the supported subset, or one that cannot be resolved."""


@dataclass(frozen=True)
class ArgSpec:
    """A declared launch argument."""

    name: str
    default: str | None    # as written (substitutions not performed)
    description: str
    choices: tuple[str, ...] | None = None   # the ``choice`` values; None: any value


@dataclass(frozen=True)
class ProcessSpec:
    """One process to start: its output label, full command and exit behaviour."""

    label: str                       # prefix of its output lines: "[label] ..."
    cmd: tuple[str, ...]
    shutdown_on_exit: bool = False   # on_exit: shutdown
    respawn: bool = False            # restart the process when it exits
    respawn_delay: float = 0.0       # seconds between the exit and the restart
    output: str = "screen"
    package: str = ""
    executable: str = ""


@dataclass(frozen=True)
class LaunchDescription:
    """What a launch file declares and starts, in file order."""

    arguments: tuple[ArgSpec, ...]
    processes: tuple[ProcessSpec, ...]
    configuration: Mapping[str, str] = field(default_factory=dict)  # final $(var) values


ARG_ATTRIBUTES = {"name", "default", "description", "choice"}
NODE_ATTRIBUTES = {"pkg", "exec", "name", "namespace", "output", "param", "remap", "args",
                   "on_exit", "respawn", "respawn_delay", "if", "unless"}
OUTPUT_VALUES = {"screen", "log", "both"}
_SUBSTITUTION = re.compile(r"\$\(")
# The launch configuration push-ros-namespace sets, as launch_ros names it.
ROS_NAMESPACE = "ros_namespace"
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


# -- default look-ups: the ament index, as launch_ros's substitutions use it ------------

def ament_prefixes() -> list[Path]:
    return [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]


def _package_prefix(package: str) -> Path:
    for prefix in ament_prefixes():
        if (prefix / "share" / "ament_index" / "resource_index" / "packages" / package).is_file():
            return prefix
    raise LaunchFileError(f"package {package!r} not found in the ament index "
                          f"(AMENT_PREFIX_PATH); is the workspace sourced?")


def find_package_share(package: str) -> str:
    """``<prefix>/share/<pkg>``, what ``$(find-pkg-share PKG)`` expands to."""
    return str(_package_prefix(package) / "share" / package)


def find_executable(package: str, executable: str) -> str:
    """``<prefix>/lib/<pkg>/<exec>``, where launch_ros (and ros2 run) look for it."""
    path = _package_prefix(package) / "lib" / package / executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise LaunchFileError(f"package {package!r} has no executable {executable!r} "
                              f"(looked for {path})")
    return str(path)


# -- substitutions ----------------------------------------------------------------------

def run_command(command: str, on_stderr: str, where: str) -> str:
    """
    Return the standard output of ``command``, what ``$(command ...)`` expands to.

    As launch's ``Command`` substitution: the command is split shell-like and run without
    a shell; a non-zero exit is an error, and so is any output on stderr when
    ``on_stderr`` is ``fail`` (``ignore``: dropped, ``warn``: printed, ``capture``: part
    of the result).
    """
    if on_stderr not in ("fail", "ignore", "warn", "capture"):
        raise LaunchFileError(f"{where}: expected 'on_stderr' to be one of: 'fail', "
                              f"'ignore', 'warn' or 'capture', got {on_stderr!r}")
    try:
        result = subprocess.run(
            shlex.split(command), stdout=subprocess.PIPE, text=True,
            stderr=subprocess.STDOUT if on_stderr == "capture" else subprocess.PIPE)
    except (OSError, ValueError) as err:
        raise LaunchFileError(f"{where}: $(command {command!r}) cannot run: {err}") from None
    if result.returncode != 0:
        raise LaunchFileError(f"{where}: executed command failed (exit {result.returncode}). "
                              f"Command: {command}\nCaptured stderr output: {result.stderr}")
    if result.stderr and on_stderr == "fail":
        raise LaunchFileError(f"{where}: executed command showed stderr output. Command: "
                              f"{command}\nCaptured stderr output:\n{result.stderr}")
    if result.stderr and on_stderr == "warn":
        print(f"pbd launch: {where}: command {command!r} showed stderr output:\n"
              f"{result.stderr}", file=sys.stderr)
    return result.stdout


def _closing_parenthesis(text: str, start: int) -> int:
    """
    Return the index of the ``)`` that ends a substitution, -1 if none.

    Quotes are skipped, and so are the substitutions nested in it (``$(or $(var a) b)``).
    """
    quote, depth = None, 0
    for k in range(start, len(text)):
        if quote:
            quote = None if text[k] == quote else quote
        elif text[k] in "'\"":
            quote = text[k]
        elif text[k] == "(" and text[k - 1] == "$":
            depth += 1
        elif text[k] == ")":
            if depth == 0:
                return k
            depth -= 1
    return -1


_TRUE, _FALSE = ("true", "1"), ("false", "0")


def _condition(value: str, kind: str, where: str) -> bool:
    """Read one operand of ``$(or ...)`` as launch's boolean substitutions do."""
    if value.lower() in _TRUE + _FALSE:
        return value.lower() in _TRUE
    raise LaunchFileError(f'{where}: $({kind} ...): "{value}" is not a boolean (true, false, '
                          "1 or 0)")


def substitute(text: str, configuration: Mapping[str, str],
               find_share: Callable[[str], str], where: str) -> str:
    """Expand ``$(var NAME)``, ``$(find-pkg-share PKG)`` and ``$(command ...)`` in ``text``."""
    out, pos = [], 0
    for match in _SUBSTITUTION.finditer(text):
        if match.start() < pos:
            continue
        end = _closing_parenthesis(text, match.end())
        if end < 0:
            raise LaunchFileError(f"{where}: unterminated substitution in {text!r}")
        inner = substitute(text[match.end():end], configuration, find_share, where)
        try:
            parts = shlex.split(inner)
        except ValueError as err:
            raise LaunchFileError(f"{where}: cannot read substitution $({inner}): {err}"
                                  ) from None
        if parts and parts[0] in ("equals", "or") and len(parts) == 3:
            if parts[0] == "equals":
                value = str(parts[1] == parts[2]).lower()
            else:
                value = str(any(_condition(v, "or", where) for v in parts[1:])).lower()
            out += [text[pos:match.start()], value]
            pos = end + 1
            continue
        if parts and parts[0] == "command" and len(parts) in (2, 3):
            value = run_command(parts[1], parts[2] if len(parts) == 3 else "fail", where)
            out += [text[pos:match.start()], value]
            pos = end + 1
            continue
        if len(parts) != 2 or parts[0] not in ("var", "find-pkg-share"):
            raise LaunchFileError(
                f"{where}: unsupported substitution $({inner}); only $(var NAME), "
                f"$(find-pkg-share PKG), $(command 'CMD' [ON_STDERR]), $(equals A B) and "
                f"$(or A B) are supported")
        kind, argument = parts
        if kind == "var":
            if argument not in configuration:
                raise LaunchFileError(
                    f"{where}: launch argument {argument!r} is not set; declare it with a "
                    f"default or pass {argument}:=VALUE")
            value = configuration[argument]
        else:
            value = find_share(argument)
        out += [text[pos:match.start()], value]
        pos = end + 1
    out.append(text[pos:])
    return "".join(out)


# -- parsing ----------------------------------------------------------------------------

def with_graph_namespace(arguments: Mapping[str, str]) -> dict[str, str]:
    """
    Return ``arguments`` with ``namespace`` from ``$PBD_NAMESPACE`` when they do not set it.

    What ``pbd --namespace NAME launch ...`` and ``pbd --namespace NAME teach`` start: the
    graph under ``/NAME/pbd`` (the launch files' ``namespace`` argument). A
    ``namespace:=...`` on the command line wins.
    """
    outer = os.environ.get(NAMESPACE_ENVIRONMENT, "")
    return {**({"namespace": outer} if outer else {}), **arguments}


def parse_launch_file(path: str | Path, arguments: Mapping[str, str] | None = None, *,
                      find_share: Callable[[str], str] = find_package_share,
                      find_exec: Callable[[str, str], str] = find_executable,
                      ) -> LaunchDescription:
    """
    Parse a YAML launch file into the processes it starts (see the module docstring).

    ``arguments`` are the ``name:=value`` pairs of the command line; they override the
    defaults of the declared ``arg`` entries, as in ``ros2 launch``.
    """
    path = Path(path)
    try:
        tree = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise LaunchFileError(f"cannot read launch file {path}: {err}") from None
    except yaml.YAMLError as err:
        raise LaunchFileError(f"{path}: not valid YAML: {err}") from None
    return parse_launch_tree(tree, arguments, source=str(path), find_share=find_share,
                             find_exec=find_exec)


def parse_launch_tree(tree: Any, arguments: Mapping[str, str] | None = None, *,
                      source: str = "<launch>",
                      find_share: Callable[[str], str] = find_package_share,
                      find_exec: Callable[[str, str], str] = find_executable,
                      ) -> LaunchDescription:
    """:func:`parse_launch_file` on already loaded YAML data."""
    if not isinstance(tree, dict) or list(tree) != ["launch"]:
        raise LaunchFileError(f"{source}: the file must have exactly one top-level key, 'launch'")
    entries = tree["launch"]
    if not isinstance(entries, list):
        raise LaunchFileError(f"{source}: 'launch' must be a list of actions")
    configuration: dict[str, str] = dict(arguments or {})
    declared: list[ArgSpec] = []
    processes: list[ProcessSpec] = []
    _parse_actions(entries, f"{source}: launch", configuration, declared, processes,
                   find_share, find_exec)
    configuration.pop(ROS_NAMESPACE, None)
    return LaunchDescription(tuple(declared), tuple(_unique_labels(processes)), configuration)


def _parse_actions(entries: list, where: str, configuration: dict, declared: list,
                   processes: list, find_share, find_exec) -> None:
    """Parse a list of actions in order: ``arg``, ``node``, ``group``, ``push-ros-namespace``."""
    for index, entry in enumerate(entries):
        here = f"{where}[{index}]"
        if not isinstance(entry, dict) or len(entry) != 1:
            raise LaunchFileError(f"{here}: each action must be a mapping with one key "
                                  f"(arg, node, group, push-ros-namespace), got {entry!r}")
        (kind, body), = entry.items()
        if kind == "arg":
            _declare_arg(body, here, configuration, declared, find_share)
        elif kind == "node":
            if _launched(body, f"{here} (node)", configuration, find_share):
                processes.append(_parse_node(body, f"{here} (node)", configuration,
                                             find_share, find_exec))
        elif kind == "group":
            children, scoped = _group(body, here)
            # A scoped group (launch's default) keeps what it sets (arguments, the pushed
            # namespace) to its actions: PushLaunchConfigurations ... PopLaunchConfigurations.
            inner = dict(configuration) if scoped else configuration
            _parse_actions(children, f"{here} (group)", inner, declared, processes,
                           find_share, find_exec)
        elif kind in ("push-ros-namespace", "push_ros_namespace"):
            body = _check_attributes(body, {"namespace"}, f"{here} ({kind})")
            pushed = _text(body, "namespace", here, configuration, find_share, required=True)
            namespace = _absolute(_prefix_namespace(configuration.get(ROS_NAMESPACE), pushed))
            refusal = namespace_refusal(namespace)
            if refusal:
                # launch_ros's PushROSNamespace: a SubstitutionFailure with these words.
                raise LaunchFileError(
                    f"{here}: The resulting namespace is invalid: [previous_namespace="
                    f"'{configuration.get(ROS_NAMESPACE)}', pushed_namespace='{pushed}'] "
                    f"({refusal})")
            configuration[ROS_NAMESPACE] = namespace
        else:
            raise LaunchFileError(
                f"{here}: action {kind!r} is not supported by pbd launch "
                f"(supported: arg, node, group, push-ros-namespace)")


def _declare_arg(body, where, configuration, declared, find_share) -> None:
    """Declare an argument: its default performed once when not given, its choices checked."""
    arg = _parse_arg(body, where, configuration, find_share)
    declared.append(arg)
    if arg.name not in configuration:
        if arg.default is None:
            raise LaunchFileError(f"{where}: launch argument {arg.name!r} has no "
                                  f"default; pass {arg.name}:=VALUE")
        # Performed here, once, as DeclareLaunchArgument.execute does.
        configuration[arg.name] = substitute(arg.default, configuration, find_share,
                                             f"{where} default")
    value = configuration[arg.name]
    if arg.choices is not None and value not in arg.choices:
        raise LaunchFileError(
            f'{where}: Argument "{arg.name}" provided value "{value}" is not valid. '
            f"Valid options are: {list(arg.choices)}")


def _group(body, where) -> tuple[list, bool]:
    """
    Return a ``group``'s actions and whether it is scoped, as launch_yaml reads it.

    A list of actions, or a mapping with ``children`` (and ``scoped``, default true).
    """
    if isinstance(body, list):
        return body, True
    body = _check_attributes(body, {"children", "scoped"}, f"{where} (group)")
    children = body.get("children")
    if not isinstance(children, list):
        raise LaunchFileError(f"{where}: a group needs its actions as a list, or as "
                              f"'children' of a mapping")
    scoped = body.get("scoped", True)
    if not isinstance(scoped, bool):
        raise LaunchFileError(f"{where}: scoped must be true or false, got {scoped!r}")
    return children, scoped


def _prefix_namespace(base: str | None, namespace: str | None) -> str | None:
    """launch_ros's ``prefix_namespace``: ``namespace`` under ``base`` unless it is absolute."""
    if base is None and namespace is None:
        return None
    if namespace is None:
        combined = base
    elif not base or namespace.startswith("/"):
        combined = namespace
    else:
        combined = ("" if base == "/" else base) + "/" + namespace
    return combined if combined == "/" else combined.rstrip("/")


def _absolute(namespace: str | None) -> str | None:
    """launch_ros's ``make_namespace_absolute``."""
    if namespace is None or namespace.startswith("/"):
        return namespace
    return "/" + namespace


def _check_attributes(body: Any, allowed: set[str], where: str) -> dict:
    if not isinstance(body, dict):
        raise LaunchFileError(f"{where}: expected a mapping of attributes, got {body!r}")
    unknown = sorted(set(body) - allowed)
    if unknown:
        raise LaunchFileError(f"{where}: unsupported attribute(s) {', '.join(unknown)} "
                              f"(supported: {', '.join(sorted(allowed))})")
    return body


def _text(body: dict, key: str, where: str, configuration, find_share,
          required: bool = False) -> str | None:
    if key not in body or body[key] is None:
        if required:
            raise LaunchFileError(f"{where}: attribute {key!r} is required")
        return None
    value = body[key]
    if isinstance(value, (dict, list)):
        raise LaunchFileError(f"{where}: attribute {key!r} must be text, got {value!r}")
    return substitute(_scalar_text(value), configuration, find_share, f"{where} {key}")


def _scalar_text(value: Any) -> str:
    """Return a YAML scalar as the text the launch frontend sees (true -> 'true')."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _parse_arg(body, where, configuration, find_share) -> ArgSpec:
    body = _check_attributes(body, ARG_ATTRIBUTES, f"{where} (arg)")
    name = _text(body, "name", where, {}, find_share, required=True)
    if not _NAME.match(name):
        raise LaunchFileError(f"{where}: invalid launch argument name {name!r}")
    default = body.get("default")
    if isinstance(default, (dict, list)):
        raise LaunchFileError(f"{where}: attribute 'default' must be text, got {default!r}")
    default = None if default is None else _scalar_text(default)
    description = body.get("description")
    choices = None
    if "choice" in body:
        entries = body["choice"]
        if not isinstance(entries, list) or not entries:
            raise LaunchFileError(f"{where}: 'choice' must be a non-empty list of {{value: ...}}")
        choices = []
        for k, entry in enumerate(entries):
            entry = _check_attributes(entry, {"value"}, f"{where} choice[{k}]")
            if "value" not in entry or isinstance(entry["value"], (dict, list)):
                raise LaunchFileError(f"{where} choice[{k}]: needs a text 'value'")
            choices.append(_scalar_text(entry["value"]))
        # launch checks a default against the choices when the argument is declared.
        if default is not None and substitute(default, configuration, find_share,
                                              where) not in choices:
            raise LaunchFileError(f'{where}: Provided default_value "{default}" is not in '
                                  f'provided choices "{choices}".')
        choices = tuple(choices)
    return ArgSpec(name, default, "" if description is None else str(description), choices)


def _launched(body, where, configuration, find_share) -> bool:
    """Whether a node's ``if``/``unless`` conditions let it start (launch's evaluation)."""
    body = _check_attributes(body, NODE_ATTRIBUTES, where)
    start = True
    for key, wanted in (("if", True), ("unless", False)):
        value = _text(body, key, where, configuration, find_share)
        if value is None:
            continue
        if value.lower() not in ("true", "false", "1", "0"):
            raise LaunchFileError(f'{where}: Unknown value for condition "{key}": '
                                  f'"{value}"; expected true, false, 1 or 0')
        start = start and (value.lower() in ("true", "1")) == wanted
    return start


def _parse_node(body, where, configuration, find_share, find_exec) -> ProcessSpec:
    body = _check_attributes(body, NODE_ATTRIBUTES, where)

    def text(key, required=False):
        return _text(body, key, where, configuration, find_share, required)

    package = text("pkg", required=True)
    executable = text("exec", required=True)
    name = text("name")
    namespace = text("namespace")
    output = text("output") or "screen"
    if output not in OUTPUT_VALUES:
        raise LaunchFileError(f"{where}: output must be one of {sorted(OUTPUT_VALUES)}, "
                              f"got {output!r}")
    on_exit = text("on_exit")
    if on_exit not in (None, "shutdown"):
        raise LaunchFileError(f"{where}: on_exit must be 'shutdown' (the only value "
                              f"launch supports), got {on_exit!r}")
    respawn = _boolean(text("respawn"), "respawn", where)
    respawn_delay = _seconds(text("respawn_delay"), "respawn_delay", where)
    cmd = [find_exec(package, executable)]
    args = text("args")
    if args:
        cmd += shlex.split(args)
    ros_args: list[str] = []
    if name is not None:
        if not name or "/" in name:
            raise LaunchFileError(f"{where}: invalid node name {name!r}")
        ros_args += ["-r", f"__node:={name}"]
    # launch_ros's Node: a relative namespace goes under the pushed one (push-ros-namespace).
    namespace = _absolute(_prefix_namespace(configuration.get(ROS_NAMESPACE), namespace))
    if namespace is not None:
        refusal = namespace_refusal(namespace)
        if refusal:
            raise LaunchFileError(f"{where}: Error while expanding or validating node name or "
                                  f"namespace: {refusal}")
        ros_args += ["-r", f"__ns:={namespace}"]
    for k, param in enumerate(_entry_list(body, "param", where)):
        ros_args += _parse_param(param, f"{where} param[{k}]", configuration, find_share)
    for k, remap in enumerate(_entry_list(body, "remap", where)):
        here = f"{where} remap[{k}]"
        remap = _check_attributes(remap, {"from", "to"}, here)
        source = _text(remap, "from", here, configuration, find_share, required=True)
        target = _text(remap, "to", here, configuration, find_share, required=True)
        ros_args += ["-r", f"{source}:={target}"]
    if ros_args:
        cmd += ["--ros-args", *ros_args]
    return ProcessSpec(label=name or executable, cmd=tuple(cmd),
                       shutdown_on_exit=on_exit == "shutdown", output=output,
                       package=package, executable=executable, respawn=respawn,
                       respawn_delay=respawn_delay)


def _boolean(value: str | None, key: str, where: str) -> bool:
    """Read a boolean attribute as launch does (true/false, any case; absent: false)."""
    if value is None:
        return False
    if value.lower() not in ("true", "false"):
        raise LaunchFileError(f"{where}: {key} must be true or false, got {value!r}")
    return value.lower() == "true"


def _seconds(value: str | None, key: str, where: str) -> float:
    """Read a non-negative duration in seconds (absent: 0)."""
    if value is None:
        return 0.0
    try:
        seconds = float(value)
    except ValueError:
        seconds = -1.0
    if not seconds >= 0.0 or seconds == float("inf"):
        raise LaunchFileError(f"{where}: {key} must be a number of seconds >= 0, got {value!r}")
    return seconds


def _entry_list(body: dict, key: str, where: str) -> list:
    entries = body.get(key)
    if entries is None:
        return []
    if not isinstance(entries, list):
        raise LaunchFileError(f"{where}: {key!r} must be a list of entries")
    return entries


def _parse_param(param, where, configuration, find_share) -> list[str]:
    if not isinstance(param, dict):
        raise LaunchFileError(f"{where}: expected {{name, value}} or {{from}}, got {param!r}")
    if "from" in param:
        param = _check_attributes(param, {"from"}, where)
        return ["--params-file", _text(param, "from", where, configuration, find_share,
                                       required=True)]
    if "param" in param:
        raise LaunchFileError(f"{where}: nested parameters are not supported; "
                              f"use a dotted name such as group.name")
    param = _check_attributes(param, {"name", "value"}, where)
    name = _text(param, "name", where, configuration, find_share, required=True)
    if "value" not in param:
        raise LaunchFileError(f"{where}: parameter {name!r} has no value")
    return ["-p", f"{name}:={_param_value(param['value'], where, configuration, find_share)}"]


def _param_value(value: Any, where: str, configuration, find_share) -> str:
    """
    Return a parameter value as the YAML text rcl parses after ``-p name:=``.

    Text is passed as is after substitution, so rcl types it as launch_ros does (a
    YAML parse: "2" is an integer, "ads" a string); lists become YAML flow sequences.
    """
    if isinstance(value, str):
        # launch_ros passes an empty text as the empty string (ros2/launch_ros#300); so
        # does rcl's YAML for ''.
        return substitute(value, configuration, find_share, where) or "''"
    if isinstance(value, (bool, int, float)):
        return _scalar_text(value) if isinstance(value, bool) else repr(value)
    if isinstance(value, list) and all(isinstance(v, (bool, int, float, str)) for v in value):
        items = [substitute(v, configuration, find_share, where) if isinstance(v, str) else v
                 for v in value]
        return yaml.safe_dump(items, default_flow_style=True, width=10**9).strip()
    raise LaunchFileError(f"{where}: unsupported parameter value {value!r}")


def _unique_labels(processes: list[ProcessSpec]) -> list[ProcessSpec]:
    """Give processes with the same label a numeric suffix (talker, talker-2, ...)."""
    seen: dict[str, int] = {}
    out = []
    for spec in processes:
        seen[spec.label] = seen.get(spec.label, 0) + 1
        if seen[spec.label] > 1:
            spec = ProcessSpec(**{**spec.__dict__, "label": f"{spec.label}-{seen[spec.label]}"})
        out.append(spec)
    return out
