"""The YAML launch-file parser (pure) and pbd launch running real processes."""
import os
from pathlib import Path
import signal
import subprocess
import sys
import textwrap

import pytest

from pbd_tools.launch_file import (
    find_executable, LaunchFileError, parse_launch_file, parse_launch_tree)

HERE = Path(__file__).parent
PEERS = HERE.parent / "peers"


def fake_share(package):
    return f"/share/{package}"


def fake_exec(package, executable):
    return f"/lib/{package}/{executable}"


def parse(text, arguments=None):
    return parse_launch_tree(__import__("yaml").safe_load(textwrap.dedent(text)), arguments,
                             find_share=fake_share, find_exec=fake_exec)


GOOD = """
    launch:
    - arg: {name: strategy, default: paper, description: which selection}
    - arg: {name: seed, default: "7"}
    - arg: {name: config, default: "$(find-pkg-share pbd_learner)/config/learner.yaml"}
    - node:
        pkg: pbd_learner
        exec: learner_node
        name: learner
        namespace: pbd
        output: screen
        on_exit: shutdown
        args: "--verbose --tag 'two words'"
        param:
        - {name: strategy, value: $(var strategy)}
        - {name: seed, value: $(var seed)}
        - {name: threshold, value: 0.5}
        - {name: enabled, value: true}
        - {name: names, value: [a, b]}
        - {name: sizes, value: [1, 2, 3]}
        - {from: $(var config)}
        remap:
        - {from: model, to: /pbd/model}
    - node: {pkg: pbd_sim, exec: world_node, namespace: /pbd/world}
    - node: {pkg: pbd_sim, exec: world_node}
"""


def test_a_good_file_becomes_the_commands_launch_ros_runs():
    description = parse(GOOD, {"seed": "42"})
    assert [a.name for a in description.arguments] == ["strategy", "seed", "config"]
    assert description.arguments[0].description == "which selection"
    assert description.configuration["seed"] == "42"  # the command line wins
    learner, world, world2 = description.processes
    assert learner.label == "learner" and learner.shutdown_on_exit
    assert learner.cmd == (
        "/lib/pbd_learner/learner_node", "--verbose", "--tag", "two words",
        "--ros-args", "-r", "__node:=learner", "-r", "__ns:=/pbd",
        "-p", "strategy:=paper", "-p", "seed:=42", "-p", "threshold:=0.5",
        "-p", "enabled:=true", "-p", "names:=[a, b]", "-p", "sizes:=[1, 2, 3]",
        "--params-file", "/share/pbd_learner/config/learner.yaml",
        "-r", "model:=/pbd/model")
    # No name: the executable labels the output; an absolute namespace is kept as is.
    assert world.cmd == ("/lib/pbd_sim/world_node", "--ros-args", "-r", "__ns:=/pbd/world")
    assert not world.shutdown_on_exit
    assert (world.label, world2.label) == ("world_node", "world_node-2")
    assert world2.cmd == ("/lib/pbd_sim/world_node",)


def test_an_argument_without_default_must_be_given():
    text = "launch:\n- arg: {name: seed}\n- node: {pkg: p, exec: e, args: $(var seed)}\n"
    assert parse(text, {"seed": "3"}).processes[0].cmd == ("/lib/p/e", "3")
    with pytest.raises(LaunchFileError, match="'seed' has no default; pass seed:=VALUE"):
        parse(text)


@pytest.mark.parametrize("text, message", [
    ("nodes: []", "exactly one top-level key, 'launch'"),
    ("launch: {node: {}}", "'launch' must be a list"),
    ("launch:\n- include: {file: x.launch.yaml}", "action 'include' is not supported"),
    ("launch:\n- set_env: {name: A, value: b}", "action 'set_env' is not supported"),
    ("launch:\n- executable: {cmd: ls}", "action 'executable' is not supported"),
    ("launch:\n- let: {name: a, value: b}", "action 'let' is not supported"),
    ("launch:\n- {arg: {name: a}, node: {}}", "one key"),
    ("launch:\n- arg: {name: a, default: c, choice: [{value: b}]}",
     'Provided default_value "c" is not in provided choices'),
    ("launch:\n- arg: {name: a, default: b, choice: [{val: b}]}", "unsupported attribute(s) val"),
    ("launch:\n- node: {pkg: p, exec: e, ros_args: '--log-level debug'}",
     "unsupported attribute(s) ros_args"),
    ("launch:\n- node: {pkg: p, exec: e, respawn_max_retries: '3'}",
     "unsupported attribute(s) respawn_max_retries"),
    ("launch:\n- node: {pkg: p, exec: e, exec_name: x}", "unsupported attribute(s) exec_name"),
    ("launch:\n- node: {exec: e}", "attribute 'pkg' is required"),
    ("launch:\n- node: {pkg: p}", "attribute 'exec' is required"),
    ("launch:\n- node: {pkg: p, exec: e, on_exit: restart}", "on_exit must be 'shutdown'"),
    ("launch:\n- node: {pkg: p, exec: e, output: loud}", "output must be one of"),
    ("launch:\n- node: {pkg: p, exec: e, name: a/b}", "invalid node name"),
    ("launch:\n- node: {pkg: p, exec: e, param: [{name: g, param: [{name: x, value: 1}]}]}",
     "nested parameters are not supported"),
    ("launch:\n- node: {pkg: p, exec: e, param: [{name: x, value: '1', type: str}]}",
     "unsupported attribute(s) type"),
    ("launch:\n- node: {pkg: p, exec: e, param: [{name: x}]}", "has no value"),
    ("launch:\n- node: {pkg: p, exec: e, param: [{name: x, value: {a: 1}}]}",
     "unsupported parameter value"),
    ("launch:\n- node: {pkg: p, exec: e, param: {name: x, value: 1}}", "'param' must be a list"),
    ("launch:\n- node: {pkg: p, exec: e, remap: [{from: a}]}", "attribute 'to' is required"),
    ("launch:\n- node: {pkg: p, exec: e, args: $(env HOME)}",
     "unsupported substitution $(env HOME)"),
    ("launch:\n- node: {pkg: p, exec: e, args: $(find-pkg-prefix p)}", "unsupported substitution"),
    ("launch:\n- node: {pkg: p, exec: e, args: '$(or yes no)'}", '"yes" is not a boolean'),
    ("launch:\n- node: {pkg: p, exec: e, args: '$(equals a)'}", "unsupported substitution"),
    ("launch:\n- node: {pkg: p, exec: e, args: '$(var a'}", "unterminated"),
    ("launch:\n- node: {pkg: p, exec: e, args: $(var undeclared)}", "'undeclared' is not set"),
])
def test_constructs_outside_the_subset_are_refused(text, message):
    with pytest.raises(LaunchFileError) as err:
        parse(text)
    assert message in str(err.value)


@pytest.mark.parametrize("perception,observer,started", [
    ("false", "truth", False), ("true", "truth", True), ("false", "camera", True),
    ("true", "camera", True)])
def test_a_condition_may_nest_equals_and_or(perception, observer, started):
    """As the teach launch starts perception: asked for, or for the camera observer."""
    text = ("launch:\n"
            "- arg: {name: perception, default: 'false'}\n"
            "- arg: {name: observer, default: truth}\n"
            "- node: {pkg: p, exec: e, "
            "if: '$(or $(var perception) $(equals $(var observer) camera))'}")
    spec = parse(text, {"perception": perception, "observer": observer})
    assert (len(spec.processes) == 1) == started


def test_a_value_outside_the_choices_is_refused_before_anything_starts():
    text = ("launch:\n"
            "- arg: {name: strategy, default: paper, choice: [{value: paper}, {value: exact}]}\n"
            "- node: {pkg: p, exec: e, param: [{name: strategy, value: $(var strategy)}]}")
    assert parse(text, {"strategy": "exact"}).configuration["strategy"] == "exact"
    assert parse(text).arguments[0].choices == ("paper", "exact")
    with pytest.raises(LaunchFileError) as err:
        parse(text, {"strategy": "exat"})
    assert ('Argument "strategy" provided value "exat" is not valid. '
            "Valid options are: ['paper', 'exact']") in str(err.value)


def test_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.launch.yaml"
    bad.write_text("launch: [\n")
    with pytest.raises(LaunchFileError, match="not valid YAML"):
        parse_launch_file(bad)
    with pytest.raises(LaunchFileError, match="cannot read"):
        parse_launch_file(tmp_path / "missing.launch.yaml")


# -- running real processes ------------------------------------------------------------

TALKER = """\
import pathlib, signal, sys, time
print("talker argv", sys.argv[1:], flush=True)
if "--ignore-sigint" in sys.argv:
    signal.signal(signal.SIGINT, lambda *a: print("talker ignores SIGINT", flush=True))
else:
    signal.signal(signal.SIGINT, lambda *a: (print("talker got SIGINT", flush=True), sys.exit(0)))
print("talker ready", flush=True)
if "--ready-file" in sys.argv:  # tell a quitter that the SIGINT handler is in place
    pathlib.Path(sys.argv[sys.argv.index("--ready-file") + 1]).touch()
while True:
    time.sleep(0.05)
"""
QUITTER = """\
import os, sys, time
if len(sys.argv) > 2 and not sys.argv[2].startswith("--"):  # wait for the talker (bounded)
    end = time.monotonic() + 60
    while not os.path.exists(sys.argv[2]) and time.monotonic() < end:
        time.sleep(0.02)
print("quitter exits with", sys.argv[1], flush=True)
print("second line", flush=True)
sys.exit(int(sys.argv[1]))
"""
PARAM_NODE = """\
import sys
import rclpy
rclpy.init(args=sys.argv)
node = rclpy.create_node("param_node")
print("x =", node.declare_parameter("x", 0).value, flush=True)
"""
STUCK_NODE = """\
import os, sys, time
from rclpy.node import Node
from pbd_tools.spin import spin_node, TEARDOWN_LIMIT

class Stuck(Node):
    def __init__(self):
        super().__init__("stuck")
        print("stuck ready", flush=True)

    def close(self):   # a node stuck on its way out: it never returns
        while True:
            try:
                time.sleep(0.05)
            except KeyboardInterrupt:
                pass

# STUCK_TEARDOWN_LIMIT: a teardown limit of its own (s), else spin_node's default
limit = float(os.environ.get("STUCK_TEARDOWN_LIMIT", TEARDOWN_LIMIT))
sys.exit(spin_node(Stuck, teardown_limit=limit))
"""
ROS_PUBLISHER = f"""\
import os, sys
os.execv(sys.executable, [sys.executable, {str(PEERS / 'latched_publisher.py')!r}, "chatter",
         "pbd_msgs/msg/NodeStatus", "{{node: launched, message: hello}}", *sys.argv[1:]])
"""


@pytest.fixture
def fake_package(tmp_path):
    """Make an ament prefix with package 'fakepkg': executables in lib/, launch file in share/."""
    prefix = tmp_path / "prefix"
    (prefix / "share/ament_index/resource_index/packages").mkdir(parents=True)
    (prefix / "share/ament_index/resource_index/packages/fakepkg").write_text("")
    lib = prefix / "lib/fakepkg"
    lib.mkdir(parents=True)
    for name, body in (("talker", TALKER), ("quitter", QUITTER), ("ros_pub", ROS_PUBLISHER),
                       ("param_node", PARAM_NODE), ("stuck", STUCK_NODE)):
        exe = lib / name
        exe.write_text(f"#!{sys.executable}\n{body}")
        exe.chmod(0o755)
    broken = lib / "broken"  # executable, but its interpreter does not exist
    broken.write_text("#!/nonexistent/python\n")
    broken.chmod(0o755)
    (prefix / "share/fakepkg/launch").mkdir(parents=True)
    env = dict(os.environ,
               AMENT_PREFIX_PATH=f"{prefix}{os.pathsep}{os.environ['AMENT_PREFIX_PATH']}")
    return prefix, env


def write_launch(prefix, text, name="demo.launch.yaml"):
    path = prefix / "share/fakepkg/launch" / name
    path.write_text(textwrap.dedent(text))
    return path


def test_the_default_lookup_finds_executables_through_the_ament_index(fake_package,
                                                                      monkeypatch):
    prefix, env = fake_package
    monkeypatch.setenv("AMENT_PREFIX_PATH", env["AMENT_PREFIX_PATH"])
    assert find_executable("fakepkg", "talker") == str(prefix / "lib/fakepkg/talker")
    with pytest.raises(LaunchFileError, match="no executable 'nope'"):
        find_executable("fakepkg", "nope")
    with pytest.raises(LaunchFileError, match="package 'nopkg' not found"):
        find_executable("nopkg", "talker")


def test_on_exit_shutdown_stops_everything_and_returns_that_exit_code(fake_package, spawn,
                                                                      pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - arg: {name: code, default: "0"}
        - arg: {name: ready}
        - node: {pkg: fakepkg, exec: talker, name: talker, namespace: pbd,
                 args: --ready-file $(var ready),
                 param: [{name: rate, value: 2.5}], remap: [{from: a, to: /b}]}
        - node: {pkg: fakepkg, exec: quitter, name: quitter, args: $(var code) $(var ready),
                 on_exit: shutdown}
    """)
    ready = prefix / "talker.ready"
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml", "code:=3",
                    f"ready:={ready}"], env=env)
    assert launch.wait() == 3, launch.output()
    lines = launch.output().splitlines()
    assert "[quitter] quitter exits with 3" in lines and "[quitter] second line" in lines
    assert (f"[talker] talker argv ['--ready-file', '{ready}', '--ros-args', "
            "'-r', '__node:=talker', '-r', '__ns:=/pbd', "
            "'-p', 'rate:=2.5', '-r', 'a:=/b']") in lines
    assert "[talker] talker got SIGINT" in lines  # stopped by the launcher, in order
    assert "[pbd launch] talker: process has finished cleanly" in "\n".join(lines)


def test_a_clean_exit_of_the_shutdown_node_returns_0(fake_package, spawn, pbd_exe):
    prefix, env = fake_package
    ready = prefix / "talker.ready"
    path = write_launch(prefix, f"""
        launch:
        - node: {{pkg: fakepkg, exec: talker, args: --ready-file {ready}}}
        - node: {{pkg: fakepkg, exec: quitter, args: "0 {ready}", on_exit: shutdown}}
    """)
    launch = spawn([pbd_exe, "launch", path], env=env)  # the PATH form
    assert launch.wait() == 0, launch.output()
    assert "[talker] talker got SIGINT" in launch.output()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_every_node(fake_package, spawn, pbd_exe, signum):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - node: {pkg: fakepkg, exec: talker, name: one}
        - node: {pkg: fakepkg, exec: talker, name: two}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml"], env=env)
    launch.wait_for_output("[one] talker ready")
    launch.wait_for_output("[two] talker ready")
    launch.send_signal(signum)
    assert launch.wait() == 128 + signum, launch.output()
    out = launch.output()
    assert "[one] talker got SIGINT" in out and "[two] talker got SIGINT" in out


def test_a_node_ignoring_sigint_gets_sigterm_after_the_grace_period(fake_package, spawn,
                                                                    pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - node: {pkg: fakepkg, exec: talker, name: stubborn, args: --ignore-sigint}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml",
                    "--sigterm-timeout", "1"], env=env)
    launch.wait_for_output("[stubborn] talker ready")
    launch.send_signal(signal.SIGINT)
    assert launch.wait() == 130, launch.output()
    out = launch.output()
    assert "[stubborn] talker ignores SIGINT" in out
    assert "escalating to SIGTERM for stubborn" in out
    assert "stubborn: process has died" in out  # killed by SIGTERM


def test_a_node_stuck_on_its_way_out_prints_its_stacks_before_the_sigkill(fake_package, spawn,
                                                                          pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - node: {pkg: fakepkg, exec: stuck, name: stuck}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml",
                    "--sigterm-timeout", "1", "--sigkill-timeout", "1"], env=env)
    launch.wait_for_output("[stuck] stuck ready")
    launch.send_signal(signal.SIGINT)
    assert launch.wait() == 130, launch.output()
    out = launch.output()
    # spin_node's rclpy handlers take SIGTERM as one more shutdown request: it stays stuck
    assert "escalating to SIGTERM for stuck" in out and "escalating to SIGKILL for stuck" in out
    # ... and SIGUSR1 (spin_node's faulthandler) says where, before the SIGKILL
    assert any(line.startswith("[stuck] ") and "in close" in line
               for line in out.splitlines()), out
    assert "stuck: process has died" in out


def test_a_node_stuck_on_its_way_out_ends_by_itself_without_a_launcher(spawn, tmp_path):
    script = tmp_path / "stuck.py"
    script.write_text(STUCK_NODE)
    # a limit of 2 s, not the default TEARDOWN_LIMIT (20 s): the same watchdog, sooner
    node = spawn([sys.executable, str(script)], env={**os.environ, "STUCK_TEARDOWN_LIMIT": "2"})
    node.wait_for_output("stuck ready")
    node.send_signal(signal.SIGINT)
    # no one escalates here (its launcher killed, say): spin_node's watchdog ends it
    assert node.wait(60) == 1, node.output()
    assert "in close" in node.output()     # every thread's stack first, where it hangs


def test_a_launched_ros_node_gets_its_name_namespace_and_remaps(fake_package, spawn, pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - node: {pkg: fakepkg, exec: ros_pub, name: my_pub, namespace: pbd,
                 remap: [{from: chatter, to: /pbd/remapped}]}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml"], env=env)
    launch.wait_for_output("[my_pub] ready /pbd/my_pub")  # its fully qualified name
    echo = subprocess.run([pbd_exe, "echo", "/pbd/remapped", "--once", "--timeout", "30"],
                          capture_output=True, text=True, timeout=60)
    assert echo.returncode == 0, echo.stderr
    assert "node: launched\n" in echo.stdout and "message: hello\n" in echo.stdout


def test_a_process_that_cannot_start_stops_the_others(fake_package, spawn, pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - node: {pkg: fakepkg, exec: talker}
        - node: {pkg: fakepkg, exec: broken}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml"], env=env)
    assert launch.wait() == 1, launch.output()
    out = launch.output()
    assert "[pbd launch] cannot start broken" in out
    assert "[talker] talker got SIGINT" in out or "talker: process has" in out


@pytest.mark.parametrize("entries, expected", [
    ("[{from: $(var file)}, {name: x, value: 1}]", 1),   # the later entry wins, as in
    ("[{name: x, value: 1}, {from: $(var file)}]", 2),   # launch_ros's params files
])
def test_parameters_keep_launch_ros_precedence(fake_package, spawn, pbd_exe, tmp_path,
                                               entries, expected):
    prefix, env = fake_package
    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    x: 2\n")
    write_launch(prefix, f"""
        launch:
        - arg: {{name: file}}
        - node: {{pkg: fakepkg, exec: param_node, name: p, on_exit: shutdown, param: {entries}}}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml", f"file:={params}"],
                   env=env)
    assert launch.wait() == 0, launch.output()
    assert f"[p] x = {expected}" in launch.output().splitlines()


def test_launch_errors_exit_2_before_starting_anything(fake_package, pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, "launch:\n- node: {pkg: fakepkg, exec: missing_exe}\n")
    out = subprocess.run([pbd_exe, "launch", "fakepkg", "demo.launch.yaml"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "no executable 'missing_exe'" in out.stderr
    out = subprocess.run([pbd_exe, "launch", "fakepkg", "nothing.launch.yaml"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "no file 'nothing.launch.yaml'" in out.stderr
    out = subprocess.run([pbd_exe, "launch", "fakepkg", "demo.launch.yaml", "seed=3"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "name:=value" in out.stderr


def test_dry_run_and_show_args(fake_package, pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - arg: {name: code, default: "5", description: exit code}
        - node: {pkg: fakepkg, exec: quitter, args: $(var code), on_exit: shutdown}
    """)
    dry = subprocess.run([pbd_exe, "launch", "fakepkg", "demo.launch.yaml", "code:=9",
                          "--dry-run"], env=env, capture_output=True, text=True, timeout=60)
    assert dry.returncode == 0, dry.stderr
    assert dry.stdout == f"[quitter] {prefix}/lib/fakepkg/quitter 9  (on_exit: shutdown)\n"
    show = subprocess.run([pbd_exe, "launch", "fakepkg", "demo.launch.yaml", "-s"], env=env,
                          capture_output=True, text=True, timeout=60)
    assert show.returncode == 0 and "'code':" in show.stdout and "(default: '5')" in show.stdout
