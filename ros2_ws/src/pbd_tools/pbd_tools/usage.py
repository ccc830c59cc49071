"""
The one error a ``pbd`` command raises for a command line it cannot act on.

Kept apart from :mod:`pbd_tools.api` (which loads rclpy) so that the ``pbd`` core can
catch it without loading ROS.
"""


class UsageError(ValueError):
    """A command line that cannot be acted on (the message says why)."""
