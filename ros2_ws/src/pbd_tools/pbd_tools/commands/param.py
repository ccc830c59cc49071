"""
Get, set, list, describe or dump a node's parameters (like ros2 param).

    pbd param list /pbd/learner
    pbd param get /pbd/learner strategy          String value is: paper
    pbd param set /pbd/learner strategy exact
    pbd param describe /pbd/learner strategy     name, type, description, constraints
    pbd param dump /pbd/learner                  every parameter as a parameter file

The output has ros2param's shapes: ``get`` prints ``<Type> value is: <value>``
(``--hide-type`` the value only), ``describe`` the descriptor as ``ros2 param describe``
does, ``dump`` the YAML that ``--params-file`` reads back
(``/node:`` / ``ros__parameters:`` / ``name: value``).

A value is read as YAML, as ``ros2 param set`` does: true/false, integers, floats,
otherwise text. A refused value prints the node's reason.
Exit status: 0 done, 1 refused or unknown parameter, 2 no such node answering.
"""
from __future__ import annotations

import sys

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import (DescribeParameters, GetParameters, ListParameters,
                                SetParameters)
from rclpy.parameter import parameter_value_to_python
import yaml

from .. import graph
from ..api import add_wait_arguments, call_once, call_service, cli_node, ServiceUnavailable

# ros2param's words for each ParameterType (api.get_parameter_type_string, verb/get.py).
TYPE_NAMES = {
    ParameterType.PARAMETER_NOT_SET: "not set",
    ParameterType.PARAMETER_BOOL: "boolean",
    ParameterType.PARAMETER_INTEGER: "integer",
    ParameterType.PARAMETER_DOUBLE: "double",
    ParameterType.PARAMETER_STRING: "string",
    ParameterType.PARAMETER_BYTE_ARRAY: "byte array",
    ParameterType.PARAMETER_BOOL_ARRAY: "boolean array",
    ParameterType.PARAMETER_INTEGER_ARRAY: "integer array",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "double array",
    ParameterType.PARAMETER_STRING_ARRAY: "string array",
}
GET_LABELS = {
    ParameterType.PARAMETER_BOOL: "Boolean value is:",
    ParameterType.PARAMETER_INTEGER: "Integer value is:",
    ParameterType.PARAMETER_DOUBLE: "Double value is:",
    ParameterType.PARAMETER_STRING: "String value is:",
    ParameterType.PARAMETER_BYTE_ARRAY: "Byte values are:",
    ParameterType.PARAMETER_BOOL_ARRAY: "Boolean values are:",
    ParameterType.PARAMETER_INTEGER_ARRAY: "Integer values are:",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "Double values are:",
    ParameterType.PARAMETER_STRING_ARRAY: "String values are:",
}
VERBS = ("list", "get", "set", "describe", "dump")


def add_arguments(parser) -> None:
    parser.add_argument("verb", choices=VERBS)
    parser.add_argument("node", help="node name, e.g. /pbd/learner, or learner (in the graph's "
                                     "namespace)")
    parser.add_argument("name", nargs="?", help="parameter name (get, set, describe)")
    parser.add_argument("value", nargs="?", help="new value (set), read as YAML")
    parser.add_argument("--hide-type", action="store_true",
                        help="get: print the value only, without its type")
    add_wait_arguments(parser)


def parameter_value(text: str):
    """Return an rcl_interfaces ParameterValue of a command-line value, read as YAML."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    if isinstance(value, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    if isinstance(value, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    if isinstance(value, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=str(text))


def python_value(value):
    """Return the Python value of a ParameterValue (arrays as lists, as YAML writes them)."""
    plain = parameter_value_to_python(value)
    return list(plain) if hasattr(plain, "__len__") and not isinstance(plain, str) else plain


def get_text(value, hide_type: bool = False) -> str:
    """Return a ParameterValue as ``ros2 param get`` prints it (``String value is: paper``)."""
    text = str(python_value(value))
    return text if hide_type else f"{GET_LABELS[value.type]} {text}"


def describe_text(descriptor) -> str:
    """Return a ParameterDescriptor as ``ros2 param describe`` prints it."""
    lines = [f"Parameter name: {descriptor.name}",
             f"  Type: {TYPE_NAMES.get(descriptor.type, 'unknown')}"]
    if descriptor.description:
        lines.append(f"  Description: {descriptor.description}")
    ranges = [(r, "") for r in descriptor.integer_range] + \
             [(r, "") for r in descriptor.floating_point_range]
    if descriptor.read_only or descriptor.additional_constraints or ranges:
        lines.append("  Constraints:")
        if descriptor.read_only:
            lines.append("    Read only: true")
        if descriptor.dynamic_typing:
            lines.append("    Dynamic typing: true")
        for r, _ in ranges:
            lines += [f"    Min value: {r.from_value}", f"    Max value: {r.to_value}"]
            if r.step:
                lines.append(f"    Step: {r.step}")
        if descriptor.additional_constraints:
            lines.append(f"    Additional constraints: {descriptor.additional_constraints}")
    return "\n".join(lines)


def dump_text(node_name: str, names, values) -> str:
    """
    Return the parameters as ``ros2 param dump`` writes them: a parameter file.

    Dotted names nest (``a.b: 1`` is ``a: {b: 1}``), as ros2param and the parameter
    file format have them; names sorted.
    """
    parameters: dict = {}
    for name, value in sorted(zip(names, values)):
        if value.type == ParameterType.PARAMETER_NOT_SET:
            continue
        *groups, leaf = name.split(".")
        level = parameters
        for group in groups:
            level = level.setdefault(group, {})
        level[leaf] = python_value(value)
    return yaml.safe_dump({node_name: {"ros__parameters": parameters}},
                          default_flow_style=False, sort_keys=False)


def dump(node_name: str, args) -> int:
    """List then get every parameter of ``node_name`` and print them as a parameter file."""
    hint = f"is {node_name} running?"
    with cli_node("param") as node:
        try:
            listed = call_service(node, ListParameters, f"{node_name}/list_parameters",
                                  ListParameters.Request(), wait=args.wait,
                                  timeout=args.timeout, hint=hint)
            names = sorted(listed.result.names)
            got = call_service(node, GetParameters, f"{node_name}/get_parameters",
                               GetParameters.Request(names=names), wait=args.wait,
                               timeout=args.timeout, hint=hint)
        except ServiceUnavailable as err:
            print(f"pbd param: {err}", file=sys.stderr)
            return 2
    sys.stdout.write(dump_text(node_name, names, got.values))
    return 0


def main(args) -> int:
    if args.verb in ("get", "set", "describe") and not args.name:
        print(f"pbd param {args.verb}: a parameter name is needed", file=sys.stderr)
        return 2
    if args.verb == "set" and args.value is None:
        print("pbd param set: a value is needed", file=sys.stderr)
        return 2
    # a relative name is the graph's node (learner: /pbd/learner, or /NAME/pbd/learner)
    node_name = args.node if args.node.startswith("/") else f"{graph.root()}/{args.node}"
    if args.verb == "dump":
        return dump(node_name, args)
    srv_type, request = {
        "list": (ListParameters, ListParameters.Request()),
        "get": (GetParameters, GetParameters.Request(names=[args.name or ""])),
        "set": (SetParameters, SetParameters.Request(parameters=[
            Parameter(name=args.name or "", value=parameter_value(args.value or ""))])),
        "describe": (DescribeParameters, DescribeParameters.Request(names=[args.name or ""])),
    }[args.verb]
    answer = call_once("param", srv_type, f"{node_name}/{args.verb}_parameters", request, args,
                       hint=f"is {node_name} running?")
    if answer is None:
        return 2
    if args.verb == "list":
        for name in sorted(answer.result.names):
            print(name)
        return 0
    if args.verb == "get":
        if not answer.values or answer.values[0].type == 0:
            print(f"parameter {args.name} is not set on {node_name}")
            return 1
        print(get_text(answer.values[0], args.hide_type))
        return 0
    if args.verb == "describe":
        if not answer.descriptors or answer.descriptors[0].type == 0:
            print(f"parameter {args.name} is not set on {node_name}")
            return 1
        print(describe_text(answer.descriptors[0]))
        return 0
    result = answer.results[0]
    if result.successful:
        print("set parameter successful")
        return 0
    print(f"setting parameter failed: {result.reason}")
    return 1
