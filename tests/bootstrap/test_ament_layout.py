"""
The workspace installs the way a full ROS 2 install expects.

``ros2 run PKG EXE`` runs ``<prefix>/lib/PKG/EXE`` of the package's ament prefix;
``ros2 pkg list`` and launch's find-pkg-share read share/ament_index/resource_index/
packages; rosbag2 reads message definitions from share/PKG/msg.
"""
from importlib.metadata import distribution
import os
from pathlib import Path
import subprocess

from ament_index_python.packages import get_package_prefix, get_package_share_directory
import pytest

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "ros2_ws" / "src"
INSTALL = REPO / "ros2_ws" / "install"
PACKAGES = ["pbd_msgs", "pbd_tools", "pbd_learner", "pbd_sim"]
PYTHON_PACKAGES = ["pbd_tools", "pbd_learner", "pbd_sim"]


@pytest.mark.parametrize("package", PACKAGES)
def test_package_is_in_the_ament_index(package):
    marker = INSTALL / package / "share/ament_index/resource_index/packages" / package
    assert marker.is_file()
    assert Path(get_package_prefix(package)) == INSTALL / package
    assert (Path(get_package_share_directory(package)) / "package.xml").is_file()


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_console_scripts_land_where_ros2_run_looks(package):
    scripts = [ep.name for ep in distribution(package).entry_points
               if ep.group == "console_scripts"]
    for name in scripts:
        exe = Path(get_package_prefix(package)) / "lib" / package / name
        assert exe.is_file() and os.access(exe, os.X_OK), exe


def test_pbd_is_a_console_script_that_runs():
    exe = INSTALL / "pbd_tools/lib/pbd_tools/pbd"
    out = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    for command in ("echo", "topics", "nodes", "record", "bag-info", "launch", "judge", "subset"):
        assert command in out.stdout


@pytest.mark.parametrize("kind", ["msg", "srv", "action"])
def test_interface_definitions_are_installed_in_share(kind):
    sources = sorted((SRC / "pbd_msgs" / kind).glob(f"*.{kind}"))
    assert sources
    share = Path(get_package_share_directory("pbd_msgs")) / kind
    for source in sources:
        installed = share / source.name
        assert installed.read_text() == source.read_text(), installed


def test_the_overview_imports_no_command():
    """
    ``pbd --help`` lists every command with its summary without importing any of them.

    So each command imports what it needs at the top; nor does it import rclpy.
    """
    import sys
    code = ("import sys; from pbd_tools import cli; cmds = cli.registered_commands(); "
            "assert len(cmds) > 15 and all(cli.summary(ep) for ep in cmds.values()); "
            "loaded = sorted(ep.value for ep in cmds.values() if ep.value in sys.modules); "
            "assert not loaded and 'rclpy' not in sys.modules and 'rosbags' not in sys.modules, "
            "(loaded, sorted(m for m in sys.modules if m.startswith(('rclpy', 'rosbags'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
