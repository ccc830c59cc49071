r"""
The code runs on NumPy 1.26, the NumPy of a full ROS 2 Jazzy install (ros:jazzy).

This venv has NumPy 2, where names such as ``np.bitwise_count`` exist that 1.26 lacks. Every
``np.NAME`` (and ``np.random.NAME``, ``np.linalg.NAME``, ...) the packages use must be one
of NumPy 1.26.4's public names, listed in ``tests/numpy-1.26-names.txt``, which was made
in a venv with ``numpy==1.26.4``::

    python -c "import numpy as np; subs = ('random', 'linalg', 'fft', 'ma', 'testing', 'lib');
               print('\n'.join(sorted(n for n in dir(np) if not n.startswith('_'))
               + [f'{s}.{n}' for s in subs for n in sorted(dir(getattr(np, s)))
                  if not n.startswith('_')]))"
"""
from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SOURCES = [p for pkg in ("pbd_tools", "pbd_learner", "pbd_sim")
           for p in sorted((REPO / "ros2_ws" / "src" / pkg / pkg).rglob("*.py"))]
SOURCES += sorted((REPO / "benchmarks").glob("*.py"))
NAMES = {line.strip()
         for line in (REPO / "tests" / "numpy-1.26-names.txt").read_text().splitlines()
         if line.strip() and not line.startswith("#")} | {"__version__"}
SUBMODULES = {"random", "linalg", "fft", "ma", "testing", "lib"}


def numpy_names(path: Path) -> set[str]:
    """``NAME`` or ``sub.NAME`` for every ``np.NAME`` / ``np.sub.NAME`` in ``path``."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and node.value.id == "np":
            out.add(node.attr)
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute) \
                and isinstance(node.value.value, ast.Name) and node.value.value.id == "np" \
                and node.value.attr in SUBMODULES:
            out.add(f"{node.value.attr}.{node.attr}")
    return out


def test_the_list_is_numpy_1_26s():
    assert len(NAMES) > 1000 and "random.default_rng" in NAMES and "unpackbits" in NAMES
    assert "bitwise_count" not in NAMES    # new in NumPy 2.0


def test_every_numpy_name_the_code_uses_exists_in_numpy_1_26():
    used = {path.relative_to(REPO).as_posix(): numpy_names(path) for path in SOURCES}
    assert sum(map(len, used.values())) > 50
    missing = {f: sorted(n for n in names if n not in NAMES) for f, names in used.items()}
    assert not {f: n for f, n in missing.items() if n}, missing


def numpy_126_test_list() -> tuple[list[str], dict[str, str]]:
    """(modules run on NumPy 1.26, {module left out: reason}) of tests/numpy-1.26-tests.txt."""
    run, left_out = [], {}
    for line in (REPO / "tests" / "numpy-1.26-tests.txt").read_text().splitlines():
        line = line.strip()
        if line.startswith("!"):
            path, _, reason = line[1:].partition(":")
            left_out[path.strip()] = reason.strip()
        elif line and not line.startswith("#"):
            run.append(line)
    return run, left_out


def test_every_learning_core_test_runs_on_numpy_1_26_or_says_why_not():
    # make test-numpy126 runs the listed modules in .venv-numpy126 (no ROS there).
    run, left_out = numpy_126_test_list()
    assert all((REPO / path).is_file() for path in [*run, *left_out]), (run, left_out)
    assert all(left_out.values()), left_out
    core = {p.relative_to(REPO).as_posix()
            for p in (REPO / "tests" / "pbd_learner").glob("test_*.py")}
    assert not core - set(run) - set(left_out), sorted(core - set(run) - set(left_out))
    assert not set(run) & set(left_out)
