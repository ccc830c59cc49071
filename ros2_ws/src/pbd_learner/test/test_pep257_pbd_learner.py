"""The package's docstrings: ament_pep257 with its own (ament) convention."""
from pathlib import Path

from ament_pep257.main import main
import pytest

PACKAGE = Path(__file__).resolve().parents[1]


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[str(PACKAGE)])
    assert rc == 0, "Found code style errors / warnings (listed above)"
