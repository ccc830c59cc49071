"""
The lint tests of the packages check what a full Jazzy install would check.

Each Python package runs ament_flake8 and ament_pep257 in its own ``test/`` folder (so
``colcon test`` runs them) with the ``[flake8]`` section of its setup.cfg. These checks
keep that set-up honest: the three sections are one configuration, it keeps ament's
settings, and the flake8 plugins a full install brings with ament_flake8 are loaded here
(without them the lint tests would pass while checking less).
"""
from __future__ import annotations

import configparser
from pathlib import Path
import xml.etree.ElementTree as ET

from ament_flake8.main import main_with_errors
import pytest

SRC = Path(__file__).resolve().parents[1] / "ros2_ws" / "src"
PACKAGES = ("pbd_learner", "pbd_sim", "pbd_tools")
# settings of ament_flake8.ini that only shape its report
OUTPUT_ONLY = {"show-source", "statistics"}


def flake8_section(path: Path) -> dict[str, str]:
    parser = configparser.ConfigParser()
    parser.read(path)
    return dict(parser["flake8"])


@pytest.mark.parametrize("package", PACKAGES)
def test_package_has_the_lint_tests(package):
    root = SRC / package
    assert (root / "test" / f"test_flake8_{package}.py").is_file()
    assert (root / "test" / f"test_pep257_{package}.py").is_file()
    test_depends = {e.text for e in ET.parse(root / "package.xml").getroot()
                    .iter("test_depend")}
    assert {"ament_flake8", "ament_pep257", "python3-pytest"} <= test_depends


def test_one_flake8_configuration_that_keeps_ament_settings():
    sections = {p: flake8_section(SRC / p / "setup.cfg") for p in PACKAGES}
    first = sections[PACKAGES[0]]
    for package, section in sections.items():
        assert section == first, f"{package}/setup.cfg [flake8] differs from {PACKAGES[0]}'s"
    import ament_flake8
    ament = flake8_section(Path(ament_flake8.__file__).parent / "configuration"
                           / "ament_flake8.ini")
    for key, value in ament.items():
        if key not in OUTPUT_ONLY:
            assert first.get(key) == value, f"[flake8] {key} is not ament's ({value!r})"
    assert first["inline-quotes"] == "double"


def test_the_plugins_of_a_full_install_report(tmp_path):
    """Each plugin ament_flake8 depends on finds its own kind of mistake."""
    sample = tmp_path / "sample.py"
    sample.write_text('"""A module."""\n'
                      "import sys\n"
                      "import os\n\n"                      # I100 (flake8-import-order)
                      "x = 'single'\n"                     # Q000 (flake8-quotes)
                      "y = dict()\n"                       # C408 (flake8-comprehensions)
                      "list = [os.sep, sys.argv]\n\n\n"    # A001 (flake8-builtins)
                      "def f():\n"
                      '    """No period"""\n')             # D400 (flake8-docstrings)
    rc, errors = main_with_errors(argv=["--config", str(SRC / PACKAGES[0] / "setup.cfg"),
                                        str(sample)])
    codes = {e.split(": ")[1].split()[0] for e in errors}
    assert rc == 1
    assert {"I100", "Q000", "C408", "A001", "D400"} <= codes, errors
