"""The bootstrap: idempotent, and one clear line when the environment is wrong."""
import os
import stat
import subprocess
import sys
from pathlib import Path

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
        f'exec {sys.executable} -c "import sys; sys.version_info = (3, 9, 18, \'final\', 0)\n$2"\n')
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
