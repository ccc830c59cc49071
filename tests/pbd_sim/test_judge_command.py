"""pbd judge against a real Judge server (a peer process serving /pbd/judge)."""
from pathlib import Path
import subprocess

import yaml

PEERS = Path(__file__).resolve().parents[1] / "peers"


def run(cmd, timeout=60):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def test_judge_accepted_then_refused(spawn, pbd_exe):
    server = spawn.python(PEERS / "judge_server.py", "exec-1")
    server.wait_for_output("ready")
    first = run([pbd_exe, "judge", "exec-1", "--wrong", "--comment", "blue on red",
                 "--wait", "30"])
    assert first.returncode == 0, first.stderr
    assert yaml.safe_load(first.stdout) == {"accepted": True,
                                            "message": "execution exec-1 judged wrong"}
    server.wait_for_output("judged exec-1 wrong blue on red")
    again = run([pbd_exe, "judge", "exec-1", "--correct", "--wait", "30"])
    assert again.returncode == 1, again.stderr
    assert yaml.safe_load(again.stdout)["accepted"] is False
    unknown = run([pbd_exe, "judge", "exec-9", "--correct", "--wait", "30"])
    assert unknown.returncode == 1
    assert "unknown or already judged" in yaml.safe_load(unknown.stdout)["message"]


def test_judge_without_service_exits_2(pbd_exe):
    out = run([pbd_exe, "judge", "exec-1", "--correct", "--wait", "1"])
    assert out.returncode == 2 and out.stdout == ""
    assert "no /pbd/judge service" in out.stderr


def test_judge_needs_a_verdict(pbd_exe):
    out = run([pbd_exe, "judge", "exec-1"])
    assert out.returncode == 2 and "--correct" in out.stderr  # argparse usage error
