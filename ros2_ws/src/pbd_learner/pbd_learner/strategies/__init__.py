"""Built-in strategies; importing this package registers each of them."""
from . import paper  # noqa: F401
from . import exact, jmi  # noqa: F401  (beyond the paper, issue #6)
