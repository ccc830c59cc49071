"""
Progress bars (:mod:`pbd_sim.progress`): on stderr when it is a terminal, else none.

``pbd experiment`` and ``pbd compare`` run as a user runs them, once with stderr on a
pseudo-terminal (the bar is drawn there, stdout stays the results) and once with stderr
a pipe (no bar at all). The benchmarks use the same helper.
"""
from __future__ import annotations

import fcntl
import os
import pty
import struct
import subprocess
import termios

import pytest

COMMANDS = {
    "experiment": (["experiment", "fig4", "--seeds", "3", "--jobs", "1"], "fig4", "3/3"),
    "compare": (["compare", "--seeds", "1", "--demos", "2", "--active-demos", "2",
                 "--learner", "exact", "--jobs", "1"], "beyond", "5/5"),
}


def _read_all(fd: int) -> str:
    chunks = []
    while True:
        try:
            chunk = os.read(fd, 65536)
        except OSError:      # EIO: the other end is closed and everything was read
            break
        if not chunk:
            break
        chunks.append(chunk)
    return b"".join(chunks).decode(errors="replace")


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_progress_is_drawn_on_a_terminal_only(name, pbd_exe, tmp_path):
    args, desc, count = COMMANDS[name]
    cmd = [pbd_exe, *args, "--out", str(tmp_path / "tty")]
    primary, secondary = pty.openpty()
    # a terminal of 24 x 100 (a new pseudo-terminal has 0 columns: a bar of no width)
    fcntl.ioctl(secondary, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    try:
        child = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                 stderr=secondary)
        os.close(secondary)
        secondary = -1
        stderr = _read_all(primary)        # until the child closes the terminal
        stdout = child.communicate(timeout=600)[0].decode()
    finally:
        if secondary >= 0:
            os.close(secondary)
        os.close(primary)
    assert child.returncode == 0, stderr
    assert desc in stderr and count in stderr, stderr      # the bar, finished
    assert count not in stdout and "\r" not in stdout       # the results are left alone

    piped = subprocess.run([pbd_exe, *args, "--out", str(tmp_path / "pipe")],
                           capture_output=True, text=True, timeout=600)
    assert piped.returncode == 0, piped.stderr
    assert count not in piped.stderr and "\r" not in piped.stderr, piped.stderr
