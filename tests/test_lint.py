"""
The code style of tests/ and benchmarks/: the packages' lint rules over the rest of the code.

flake8 runs with the ``[flake8]`` section of a package's setup.cfg (the one home of the
rules; tests/test_lint_setup.py keeps the packages' sections identical and ament's), and
ament_pep257 with its own (ament) convention, as each package's test/test_flake8_*.py and
test/test_pep257_*.py run them over the package.
"""
from __future__ import annotations

import configparser
from pathlib import Path

from ament_flake8.main import main_with_errors
from ament_pep257.main import main as pep257_main
import pytest

REPO = Path(__file__).resolve().parents[1]
RULES = REPO / "ros2_ws" / "src" / "pbd_sim" / "setup.cfg"
ROOTS = (REPO / "tests", REPO / "benchmarks")


def own_module_names() -> list[str]:
    """
    List the names by which tests and benchmarks import each other's modules.

    pytest puts each test's folder on sys.path, tests/conftest.py adds tests/peers, and the
    benchmarks add their own folder: so ``sample_messages``, ``exact_reference``,
    ``malformed``, ``conftest``, ``bench_cmim``... are imported by their bare file names.
    """
    return sorted({path.stem for root in ROOTS for path in root.rglob("*.py")})


def flake8_config(path: Path) -> Path:
    """
    Write the packages' ``[flake8]`` section to ``path``, with our own modules as ours.

    To flake8-import-order a module it does not know is a third-party one, so a test's
    ``from sample_messages import ...`` would have to sort among numpy and pytest. These
    modules are this repository's code, as the workspace packages are: they join the
    application group (``application-import-names``), the last one of google style, and
    sort there by name with ``pbd_*``. The names are read from the tree, so a new helper
    module counts without an edit here. Every other setting is the packages' own.
    """
    rules = configparser.ConfigParser(interpolation=None)
    rules.read(RULES)
    section = dict(rules["flake8"])
    section["application-import-names"] = ",".join(
        [section["application-import-names"], *own_module_names()])
    config = configparser.ConfigParser(interpolation=None)
    config["flake8"] = section
    with open(path, "w", encoding="utf-8") as handle:
        config.write(handle)
    return path


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(tmp_path, monkeypatch):
    config = flake8_config(tmp_path / "flake8.cfg")
    errors = []
    for root in ROOTS:
        # ament_flake8 also scans the working directory for AMENT_IGNORE: make that root.
        monkeypatch.chdir(root)
        _, found = main_with_errors(argv=["--config", str(config), str(root)])
        errors += found
    assert not errors, f"Found {len(errors)} code style errors / warnings:\n" + "\n".join(errors)


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = pep257_main(argv=[str(root) for root in ROOTS])
    assert rc == 0, "Found code style errors / warnings (listed above)"
