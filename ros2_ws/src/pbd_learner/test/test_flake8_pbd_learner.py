"""The package's code style: flake8 as ament_flake8 runs it, configured by setup.cfg."""
from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

PACKAGE = Path(__file__).resolve().parents[1]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    # ament_flake8 also scans the working directory for AMENT_IGNORE: make that this package.
    monkeypatch.chdir(PACKAGE)
    rc, errors = main_with_errors(argv=["--config", str(PACKAGE / "setup.cfg"), str(PACKAGE)])
    assert rc == 0, f"Found {len(errors)} code style errors / warnings:\n" + "\n".join(errors)
