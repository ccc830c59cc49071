"""
Every package.xml declares, by its rosdep key, every module its Python code imports.

``rosdep install --from-paths ros2_ws/src`` on a full ROS 2 install brings only what the
package.xml files name, so a module the code imports but no package.xml declares is
missing there. This test walks every ``.py`` file of each Python package with ``ast``,
collects the top-level names of its absolute imports (``import a.b`` and
``from a.b import c`` give ``a``; inside functions too), drops the standard library
(``sys.stdlib_module_names``) and the project's own packages, and checks the package.xml:

- a ROS package (one in the ament index: rclpy, std_msgs, rcl_interfaces, ...) is its own
  rosdep key;
- any other module needs a line in :data:`ROSDEP_KEYS`, the one table from a Python module
  to its key in rosdistro's rosdep/base.yaml or rosdep/python.yaml; a module with no key
  there maps to None and must be a pinned requirement in requirements.txt instead.

Code under ``<package>/test/`` (the ament linters) may take its modules from
``<test_depend>`` as well; ``setup.py`` is build tooling and not walked.
"""
from __future__ import annotations

import ast
from pathlib import Path
import sys

from ament_index_python.packages import get_packages_with_prefixes
from catkin_pkg.package import parse_package
import pytest

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "ros2_ws" / "src"
PYTHON_PACKAGES = ["pbd_learner", "pbd_sim", "pbd_tools"]
PROJECT = {"pbd_msgs", *PYTHON_PACKAGES}

# module -> rosdep key (rosdistro rosdep/*.yaml); None: no key exists, pip only.
ROSDEP_KEYS = {
    "PIL": "python3-pil",
    "argcomplete": "python3-argcomplete",
    "cleanlab": None,
    "cv2": "python3-opencv",
    # Debian and Ubuntu package these as python3-dask and python3-distributed, but rosdistro
    # (rosdep/*.yaml at 8468e88, 2026-08-22) has no key for either
    "dask": None,
    "distributed": None,
    "matplotlib": "python3-matplotlib",
    "numpy": "python3-numpy",
    "pybullet": "python3-pybullet-pip",
    "pybullet_data": "python3-pybullet-pip",
    "pybullet_utils": "python3-pybullet-pip",
    "pytest": "python3-pytest",
    "rosbags": "python3-rosbags-pip",
    "scipy": "python3-scipy",
    "sklearn": "python3-sklearn",
    "tqdm": "python3-tqdm",
    "yaml": "python3-yaml",
    # the ament linters' Python packages (keys as in ros2/examples' package.xml files)
    "ament_copyright": "ament_copyright",
    "ament_flake8": "ament_flake8",
    "ament_pep257": "ament_pep257",
}
# modules without a rosdep key -> the distribution requirements.txt pins
PIP_ONLY = {"cleanlab": "cleanlab", "dask": "dask", "distributed": "distributed"}
RUNTIME_LISTS = ("exec_depends",)        # catkin_pkg puts <depend> in each of its lists
TEST_LISTS = ("exec_depends", "test_depends")


def imported_modules(path: Path) -> set[str]:
    """Return the top-level names of the third-party absolute imports in ``path``."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return {n for n in names
            if n not in sys.stdlib_module_names and n not in PROJECT and n != "__future__"}


def package_imports(package: str) -> dict[str, dict[str, list[str]]]:
    """``{"runtime"|"test": {module: [files importing it]}}`` of one package's sources."""
    root = SRC / package
    found: dict[str, dict[str, list[str]]] = {"runtime": {}, "test": {}}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.as_posix() == "setup.py":
            continue
        kind = "test" if rel.parts[0] == "test" else "runtime"
        for module in imported_modules(path):
            found[kind].setdefault(module, []).append(rel.as_posix())
    return found


def declared(package: str, lists: tuple[str, ...]) -> set[str]:
    """
    Return the keys in the given dependency lists of ``package``'s package.xml.

    Parsed with catkin_pkg, as rosdep and colcon do: a file they cannot read (say, "--"
    inside an XML comment) fails here rather than quietly declaring nothing.
    """
    parsed = parse_package(str(SRC / package / "package.xml"))
    return {dep.name for name in lists for dep in getattr(parsed, name)}


def rosdep_key(module: str, ros_packages: set[str]) -> str | None:
    """Return the rosdep key of ``module`` (KeyError: the table has no line for it)."""
    if module in ros_packages:
        return module
    return ROSDEP_KEYS[module]


@pytest.fixture(scope="module")
def ros_packages() -> set[str]:
    return set(get_packages_with_prefixes())


def test_the_walk_finds_the_known_imports():
    # The walk itself must see what is plainly there (a broken walk would pass everything).
    sim = package_imports("pbd_sim")["runtime"]
    assert {"numpy", "pybullet", "PIL", "matplotlib", "rclpy"} <= set(sim), sorted(sim)
    assert "pbd_learner" not in sim and "os" not in sim


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_every_import_has_a_rosdep_key_in_the_table(package, ros_packages):
    found = package_imports(package)
    unknown = {m: files for kind in found.values() for m, files in kind.items()
               if m not in ros_packages and m not in ROSDEP_KEYS}
    assert not unknown, (f"{package}: add these modules to ROSDEP_KEYS in {__file__} with "
                         f"their rosdep key (rosdistro rosdep/python.yaml): {unknown}")


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_package_xml_declares_every_import(package, ros_packages):
    found = package_imports(package)
    missing = {}
    for kind, lists in (("runtime", RUNTIME_LISTS), ("test", TEST_LISTS)):
        keys = declared(package, lists)
        for module, files in found[kind].items():
            if module not in ros_packages and module not in ROSDEP_KEYS:
                continue  # reported by the test above
            key = rosdep_key(module, ros_packages)
            if key is not None and key not in keys:
                tag = "test_depend" if kind == "test" else "exec_depend"
                missing[module] = (f"<{tag}>{key}</{tag}>", files[:3])
    assert not missing, f"{package}/package.xml lacks: {missing}"


def test_modules_without_a_rosdep_key_are_pinned_requirements():
    requirements = {line.split("==")[0].split("[")[0].strip().lower()
                    for line in (REPO / "requirements.txt").read_text().splitlines()
                    if line.strip() and not line.startswith("#")}
    assert {m for m, key in ROSDEP_KEYS.items() if key is None} == set(PIP_ONLY)
    assert set(PIP_ONLY.values()) <= requirements, sorted(requirements)
