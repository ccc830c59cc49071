"""
Get, set or list a node's parameters (like ros2 param get/set/list).

    pbd param list /pbd/learner
    pbd param get /pbd/learner strategy
    pbd param set /pbd/learner strategy exact

A value is read as YAML, as ``ros2 param set`` does: true/false, integers, floats,
otherwise text. A refused value prints the node's reason.
Exit status: 0 done, 1 refused or unknown parameter, 2 no such node answering.
"""
from __future__ import annotations

import sys

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.parameter import parameter_value_to_python
import yaml

from ..api import add_wait_arguments, call_once


def add_arguments(parser) -> None:
    parser.add_argument("verb", choices=("list", "get", "set"))
    parser.add_argument("node", help="fully qualified node name, e.g. /pbd/learner")
    parser.add_argument("name", nargs="?", help="parameter name (get, set)")
    parser.add_argument("value", nargs="?", help="new value (set), read as YAML")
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


def value_text(value) -> str:
    """Return the Python value held by a ParameterValue, as text ("" for not set)."""
    try:
        return repr(parameter_value_to_python(value))
    except RuntimeError:
        return "(not set)"


def main(args) -> int:
    if args.verb in ("get", "set") and not args.name:
        print(f"pbd param {args.verb}: a parameter name is needed", file=sys.stderr)
        return 2
    if args.verb == "set" and args.value is None:
        print("pbd param set: a value is needed", file=sys.stderr)
        return 2
    node_name = args.node if args.node.startswith("/") else "/" + args.node
    srv_type, request = {
        "list": (ListParameters, ListParameters.Request()),
        "get": (GetParameters, GetParameters.Request(names=[args.name or ""])),
        "set": (SetParameters, SetParameters.Request(parameters=[
            Parameter(name=args.name or "", value=parameter_value(args.value or ""))])),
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
        print(value_text(answer.values[0]))
        return 0
    result = answer.results[0]
    if result.successful:
        print("set parameter successful")
        return 0
    print(f"setting parameter failed: {result.reason}")
    return 1
