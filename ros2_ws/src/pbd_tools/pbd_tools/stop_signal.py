"""
SIGINT and SIGTERM as a stop request that long-running commands poll.

rclpy's own handlers (installed by ``rclpy.init``) shut the context down from inside
the signal, which leaves no chance to close a bag or stop children in order. Commands
that must finish cleanly call ``rclpy.init(signal_handler_options=SignalHandlerOptions.NO)``
and use :class:`StopSignal` instead: the handler only records the signal; the command's
loop sees ``stop.is_set()`` and winds down itself.
"""
from __future__ import annotations

import signal
import threading

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopSignal:
    """
    Context manager: while active, SIGINT/SIGTERM set an event instead of killing us.

    ``received`` holds the first signal number seen (None until then); ``count`` how many
    arrived, so a caller can escalate on a second Ctrl-C.
    """

    def __init__(self, signals=STOP_SIGNALS):
        self.signals = tuple(signals)
        self.event = threading.Event()
        self.received: int | None = None
        self.count = 0
        self._previous: dict[int, object] = {}

    def _handle(self, signum, _frame):
        if self.received is None:
            self.received = signum
        self.count += 1
        self.event.set()

    def is_set(self) -> bool:
        return self.event.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        return self.event.wait(timeout)

    def __enter__(self) -> "StopSignal":
        for signum in self.signals:
            self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc) -> bool:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
        return False
