"""
``respawn`` and ``respawn_delay`` in pbd launch: parsed as launch does, run with real processes.

The processes are the small executables of test_launch_command's fake package (a talker
that runs until SIGINT, a quitter that exits with a given code); they are SIGKILLed with
os.kill, as a crash or ``kill -9`` would end them.
"""
import os
import re
import signal
import time

import pytest

from pbd_tools.launch_file import LaunchFileError
import test_launch_command
from test_launch_command import parse, write_launch

# test_launch_command's fixture, found here by name. Bound by assignment, not imported:
# pyflakes would take each test's fake_package argument for a redefinition of an unused
# import (F811), though pytest passes the fixture in by that name.
fake_package = test_launch_command.fake_package


def pids(out: str, label: str) -> list[int]:
    """Pids the launcher reported for ``label``: started, then each respawn, in order."""
    return [int(p) for p in re.findall(
        rf"\[pbd launch\] {re.escape(label)}: (?:started|respawned) with pid (\d+)", out)]


def wait_until(predicate, what: str, child, timeout: float = 60.0):
    """Poll ``predicate()`` until it holds; fail with the launch output after ``timeout``."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.05)
    pytest.fail(f"timed out waiting for {what}:\n{child.output()}")


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_respawn_attributes_are_parsed_as_launch_reads_them():
    description = parse("""
        launch:
        - arg: {name: respawn, default: "true"}
        - node: {pkg: p, exec: a, respawn: $(var respawn), respawn_delay: "1.5"}
        - node: {pkg: p, exec: b, respawn: true}
        - node: {pkg: p, exec: c}
        - node: {pkg: p, exec: d, respawn: "False", respawn_delay: 2}
    """)
    a, b, c, d = description.processes
    assert (a.respawn, a.respawn_delay) == (True, 1.5)
    assert (b.respawn, b.respawn_delay) == (True, 0.0)
    assert (c.respawn, c.respawn_delay) == (False, 0.0)
    assert (d.respawn, d.respawn_delay) == (False, 2.0)


@pytest.mark.parametrize("attributes, message", [
    ("respawn: sometimes", "respawn must be true or false, got 'sometimes'"),
    ("respawn_delay: soon", "respawn_delay must be a number of seconds >= 0, got 'soon'"),
    ("respawn_delay: '-1'", "respawn_delay must be a number of seconds >= 0, got '-1'"),
    ("respawn_delay: .nan", "respawn_delay must be a number of seconds >= 0, got 'nan'"),
])
def test_bad_respawn_values_are_refused(attributes, message):
    with pytest.raises(LaunchFileError, match=re.escape(message)):
        parse(f"launch:\n- node: {{pkg: p, exec: a, {attributes}}}\n")


def test_a_killed_node_is_respawned_and_one_without_respawn_stays_dead(fake_package, spawn,
                                                                       pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - node: {pkg: fakepkg, exec: talker, name: phoenix, respawn: "true",
                 respawn_delay: "0.5"}
        - node: {pkg: fakepkg, exec: talker, name: mortal}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml"], env=env)
    launch.wait_for_output("[phoenix] talker ready")
    launch.wait_for_output("[mortal] talker ready")
    (first,) = pids(launch.output(), "phoenix")
    (mortal,) = pids(launch.output(), "mortal")
    os.kill(first, signal.SIGKILL)
    wait_until(lambda: len(pids(launch.output(), "phoenix")) == 2, "the respawn", launch)
    second = pids(launch.output(), "phoenix")[1]
    assert second != first and alive(second)
    wait_until(lambda: launch.output().count("[phoenix] talker ready") == 2,
               "the respawned talker", launch)
    out = launch.output()
    assert f"phoenix: process has died [pid {first}, exit code -9]" in out
    assert "phoenix: respawning in 0.5 s" in out

    os.kill(mortal, signal.SIGKILL)
    wait_until(lambda: f"mortal: process has died [pid {mortal}" in launch.output(),
               "the launcher to see mortal die", launch)
    launch.send_signal(signal.SIGINT)       # phoenix still runs: the launch goes on
    assert launch.wait() == 130, launch.output()
    out = launch.output()
    assert len(pids(out, "phoenix")) == 2 and len(pids(out, "mortal")) == 1, out
    assert "[phoenix] talker got SIGINT" in out           # the respawned one, stopped in order
    assert "phoenix: respawning" not in out.split("SIGINT received: shutting down")[1]


def test_a_clean_exit_is_respawned_too_until_shutdown(fake_package, spawn, pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - node: {pkg: fakepkg, exec: quitter, name: again, args: "0", respawn: "true",
                 respawn_delay: "0.1"}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml"], env=env)
    wait_until(lambda: launch.output().count("[again] quitter exits with 0") >= 3,
               "three runs of the quitter", launch)
    launch.send_signal(signal.SIGINT)
    assert launch.wait() == 130, launch.output()
    after = launch.output().split("SIGINT received: shutting down")[1]
    assert "respawned with pid" not in after, launch.output()


def test_a_shutdown_during_the_respawn_delay_cancels_the_respawn(fake_package, spawn, pbd_exe):
    prefix, env = fake_package
    write_launch(prefix, """
        launch:
        - node: {pkg: fakepkg, exec: talker, name: slow, respawn: "true",
                 respawn_delay: "600"}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml"], env=env)
    launch.wait_for_output("[slow] talker ready")
    (pid,) = pids(launch.output(), "slow")
    os.kill(pid, signal.SIGKILL)
    launch.wait_for_output("slow: respawning in 600 s")
    launch.send_signal(signal.SIGTERM)
    assert launch.wait() == 128 + signal.SIGTERM, launch.output()   # not 600 s later
    assert "respawned" not in launch.output()


def test_a_respawning_shutdown_node_comes_back_after_a_kill_and_ends_the_launch_by_exiting(
        fake_package, spawn, pbd_exe):
    """The instructor's case: respawn when killed by a signal, its own exit is the result."""
    prefix, env = fake_package
    gate = prefix / "gate"
    write_launch(prefix, f"""
        launch:
        - node: {{pkg: fakepkg, exec: talker, name: bystander}}
        - node: {{pkg: fakepkg, exec: quitter, name: judge, args: "3 {gate}",
                 on_exit: shutdown, respawn: "true", respawn_delay: "0.2"}}
    """)
    launch = spawn([pbd_exe, "launch", "fakepkg", "demo.launch.yaml"], env=env)
    launch.wait_for_output("[bystander] talker ready")
    (first,) = pids(launch.output(), "judge")          # waits for the gate file
    os.kill(first, signal.SIGKILL)
    wait_until(lambda: len(pids(launch.output(), "judge")) == 2, "the respawn", launch)
    assert alive(pids(launch.output(), "bystander")[0])   # the launch did not end
    gate.touch()                                      # now the judge exits by itself, with 3
    assert launch.wait() == 3, launch.output()
    out = launch.output()
    assert out.count("[judge] quitter exits with 3") == 1
    assert "judge exited (on_exit: shutdown): shutting down" in out
    assert "[bystander] talker got SIGINT" in out
    assert len(pids(out, "judge")) == 2, out
