"""
``$(command ...)`` in the launch subset, and the one session id of a launch.

launch's DeclareLaunchArgument performs its default once, when the argument is not
given, and stores the text; every ``$(var NAME)`` reads that text. These tests hold our
subset (pbd_tools.launch_file) to the same, with real commands, and check that the
project's launch files give every node the same fresh session.
"""
from pathlib import Path
import sys
import textwrap

import pytest
import yaml

from pbd_tools.launch_file import LaunchFileError, parse_launch_file, parse_launch_tree
from pbd_tools.session_folders import check_session_id

LAUNCH = Path(__file__).resolve().parents[2] / "ros2_ws" / "src" / "pbd_sim" / "launch"
PY = sys.executable
# Nodes that keep no state of a session, so take no ``session`` parameter (checked below
# against what they declare): perception reads every frame afresh.
STATELESS = {"perception"}


def stateful(description):
    """Return the processes of a launch that keep their state in the session."""
    return [p for p in description.processes if p.label not in STATELESS]


def test_the_stateless_nodes_declare_no_session_parameter():
    from pbd_sim.nodes import perception_node
    assert "session" not in {p.name for p in perception_node.PARAMETERS}


def parse(text, arguments=None):
    return parse_launch_tree(yaml.safe_load(textwrap.dedent(text)), arguments,
                             find_share=lambda p: f"/share/{p}",
                             find_exec=lambda p, e: f"/lib/{p}/{e}")


def params(spec) -> dict[str, str]:
    """Return the ``-p name:=value`` rules of a process, by name."""
    cmd = list(spec.cmd)
    return dict(cmd[k + 1].split(":=", 1) for k, part in enumerate(cmd) if part == "-p")


TOKEN_COMMAND = (f"$(command '{PY} -c \\\"import secrets, sys; "
                 "sys.stdout.write(secrets.token_hex(8))\\\"')")
RANDOM_DEFAULT = f"""
    launch:
    - arg: {{name: token, default: "{TOKEN_COMMAND}"}}
    - node: {{pkg: a, exec: one, param: [{{name: token, value: $(var token)}}]}}
    - node: {{pkg: a, exec: two, param: [{{name: token, value: $(var token)}}]}}
"""


def test_a_command_default_is_run_once_per_launch_and_shared_by_every_node():
    first, second = parse(RANDOM_DEFAULT), parse(RANDOM_DEFAULT)
    one, two = (params(p)["token"] for p in first.processes)
    assert one == two == first.configuration["token"] and len(one) == 16
    assert second.configuration["token"] != one   # another launch, another value


def test_a_given_argument_replaces_the_default_which_is_then_not_run():
    text = """
        launch:
        - arg: {name: token, default: "$(command 'false')"}
        - node: {pkg: a, exec: one, param: [{name: token, value: $(var token)}]}
    """
    with pytest.raises(LaunchFileError, match="executed command failed"):
        parse(text)
    assert params(parse(text, {"token": "mine"}).processes[0]) == {"token": "mine"}


def test_command_output_is_kept_as_it_is_as_launch_does():
    text = f"""
        launch:
        - node: {{pkg: a, exec: one, args: "x$(command '{PY} -c \\"print(42)\\"')y"}}
    """
    assert parse(text).processes[0].cmd[1:] == ("x42", "y")   # the newline split args


@pytest.mark.parametrize("on_stderr, outcome", [
    ("fail", "showed stderr output"), ("ignore", "2"), ("warn", "2"), ("capture", "12")])
def test_stderr_of_a_command_follows_on_stderr(on_stderr, outcome):
    code = "import sys; sys.stderr.write(str(1)); sys.stderr.flush(); sys.stdout.write(str(2))"
    text = f"""
        launch:
        - arg: {{name: v, default: "$(command '{PY} -c \\"{code}\\"' {on_stderr})"}}
    """
    if outcome == "showed stderr output":
        with pytest.raises(LaunchFileError, match=outcome):
            parse(text)
    else:
        assert parse(text).configuration["v"] == outcome


@pytest.mark.parametrize("text, message", [
    ("launch:\n- arg: {name: v, default: \"$(command 'no-such-program-pbd')\"}", "cannot run"),
    ("launch:\n- arg: {name: v, default: \"$(command 'true' loud)\"}", "'on_stderr' to be one of"),
    ("launch:\n- arg: {name: v, default: \"$(command 'true)\"}", "unterminated"),
])
def test_bad_commands_are_errors_that_say_why(text, message):
    with pytest.raises(LaunchFileError, match=message):
        parse(text)


def test_an_empty_text_parameter_is_passed_as_the_empty_string():
    text = ("launch:\n- arg: {name: d, default: ''}\n"
            "- node: {pkg: a, exec: b, param: [{name: d, value: $(var d)}]}")
    assert params(parse(text).processes[0]) == {"d": "''"}


@pytest.mark.parametrize("file", ["teach.launch.yaml", "console.launch.yaml"])
def test_every_node_of_a_launch_gets_the_same_fresh_session(file):
    description = parse_launch_file(LAUNCH / file, find_share=lambda p: f"/share/{p}",
                                    find_exec=lambda p, e: f"/lib/{p}/{e}")
    session = description.configuration["session"]
    assert check_session_id(session) == session
    nodes = stateful(description)
    assert len(nodes) >= 6 and [params(p).get("session") for p in nodes] == \
        [session] * len(nodes)
    learner = next(params(p) for p in description.processes if p.label == "learner")
    # the learner's store: the session's, and a resumed session is not wiped
    assert (learner["database"], learner["fresh_start"]) == ("''", "false")
    again = parse_launch_file(LAUNCH / file, find_share=lambda p: f"/share/{p}",
                              find_exec=lambda p, e: f"/lib/{p}/{e}")
    assert again.configuration["session"] != session


@pytest.mark.parametrize("file", ["teach.launch.yaml", "console.launch.yaml"])
def test_a_named_session_is_passed_to_every_node(file):
    description = parse_launch_file(LAUNCH / file, {"session": "my-run"},
                                    find_share=lambda p: f"/share/{p}",
                                    find_exec=lambda p, e: f"/lib/{p}/{e}")
    assert {params(p)["session"] for p in stateful(description)} == {"my-run"}
