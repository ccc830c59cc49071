"""The bootstrap: idempotent, one clear line when the environment is wrong, progress on a tty."""
import os
from pathlib import Path
import pty
import stat
import subprocess
import sys
import threading

ROOT = Path(__file__).resolve().parents[2]
BOOTSTRAP = ROOT / "scripts" / "bootstrap.sh"


def run_bootstrap(tmp_path, extra_env, *args):
    env = {k: v for k, v in os.environ.items() if not k.startswith("PIP_")}
    env.update(PBD_VENV=str(tmp_path / "venv"), **extra_env)
    return subprocess.run([str(BOOTSTRAP), *args], env=env, capture_output=True, text=True,
                          stdin=subprocess.DEVNULL)


def test_second_run_only_checks(tmp_path):
    # make test has bootstrapped already: every stage's stamp matches, nothing is redone.
    env = {k: v for k, v in os.environ.items() if k != "PBD_VENV"}
    out = subprocess.run([str(BOOTSTRAP)], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines() == ["bootstrap: ready"]


def test_old_python_is_refused_in_one_line(tmp_path):
    # A stand-in interpreter that reports itself as Python 3.9.
    fake = tmp_path / "python3.9"
    fake.write_text(
        "#!/bin/sh\n"
        '[ "$1" = "-c" ] || exit 3\n'
        f'exec {sys.executable} -c "import sys; '
        "sys.version_info = (3, 9, 18, 'final', 0)\n$2\"\n")
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    out = run_bootstrap(tmp_path, {"PYTHON": str(fake)})
    assert out.returncode != 0
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "Python 3.9 is too old" in lines[0] and lines[0].startswith("bootstrap: ")
    assert not (tmp_path / "venv").exists()


def test_missing_python_is_refused_in_one_line(tmp_path):
    out = run_bootstrap(tmp_path, {"PYTHON": str(tmp_path / "no-such-python")})
    assert out.returncode != 0
    assert len(out.stderr.strip().splitlines()) == 1
    assert "no-such-python" in out.stderr


def test_unreachable_registry_is_reported_in_one_line(tmp_path):
    # Nothing listens on port 9 of loopback; PIP_CONFIG_FILE=/dev/null drops the
    # machine's own index settings so only the unreachable index is asked.
    out = run_bootstrap(tmp_path, {"PIP_CONFIG_FILE": os.devnull,
                                   "PIP_INDEX_URL": "http://127.0.0.1:9/simple",
                                   "PYTHON": _base_python()}, "--quiet")
    assert out.returncode != 0
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("bootstrap: the Python package registry is unreachable")
    assert out.stdout == ""


def _base_python():
    # The interpreter the venv was made from (a venv's python cannot make a clean venv
    # reliably on every distribution).
    return getattr(sys, "_base_executable", None) or sys.executable


def _drain(fd: int, chunks: list[bytes]) -> None:
    """Read a pty's master side until the other side is closed (EIO)."""
    while True:
        try:
            data = os.read(fd, 4096)
        except OSError:
            return
        if not data:
            return
        chunks.append(data)


def test_numpy126_venv_is_made_once_with_a_status_line_on_a_terminal(tmp_path):
    # Only stage 5 has work: the main venv and the build are stamped (make test made them).
    # stderr is a terminal (a pty), stdout a pipe: the counts go to the terminal only.
    venv = tmp_path / "venv-numpy126"
    env = {k: v for k, v in os.environ.items() if k != "PBD_VENV"}
    env["PBD_VENV_NUMPY126"] = str(venv)
    master, slave = pty.openpty()
    chunks: list[bytes] = []
    reader = threading.Thread(target=_drain, args=(master, chunks), daemon=True)
    reader.start()
    try:
        out = subprocess.run([str(BOOTSTRAP)], env=env, stdin=subprocess.DEVNULL,
                             stdout=subprocess.PIPE, stderr=slave, text=True, timeout=900)
    finally:
        os.close(slave)
        reader.join(timeout=10)
        os.close(master)
    terminal = b"".join(chunks).decode("utf-8", "replace")
    assert out.returncode == 0, terminal
    assert "bootstrap: creating the NumPy 1.26 test venv in" in out.stdout, out.stdout
    assert "\r\x1b[Kbootstrap: pip, packages collected: 1  " in terminal, terminal
    assert "packages collected" not in out.stdout
    version = subprocess.run([str(venv / "bin" / "python"), "-c",
                              "import numpy; print(numpy.__version__)"],
                             capture_output=True, text=True, timeout=60)
    assert version.stdout.strip() == "1.26.4", version.stderr
    # once: the second run finds the stamp and says nothing but "ready", not even on stderr
    again = subprocess.run([str(BOOTSTRAP)], env=env, capture_output=True, text=True,
                           stdin=subprocess.DEVNULL, timeout=300)
    assert again.returncode == 0 and again.stderr == "", again.stderr
    assert again.stdout.strip().splitlines() == ["bootstrap: ready"]
