"""Shutting rclpy's context down when its SIGINT handler may have done it already."""
import pytest


def test_shutdown_is_idempotent_and_tolerates_the_signal_handler_race(monkeypatch):
    import rclpy
    from rclpy.impl.implementation_singleton import rclpy_implementation

    from pbd_tools.spin import shutdown_context

    rclpy.init()
    assert rclpy.ok()
    shutdown_context()
    assert not rclpy.ok()
    shutdown_context()                       # already down: nothing to do

    # The race: the context was still up when checked, then the handler shut it down.
    # rclpy's signal handlers go all the same (left, they would swallow a later SIGTERM).
    from rclpy.signals import (get_current_signal_handlers_options, install_signal_handlers,
                               SignalHandlerOptions)
    install_signal_handlers(SignalHandlerOptions.ALL)
    assert get_current_signal_handlers_options() == SignalHandlerOptions.ALL

    def raced():
        raise rclpy_implementation.RCLError(
            "failed to shutdown: rcl_shutdown already called on the given context")
    monkeypatch.setattr(rclpy, "try_shutdown", raced)
    shutdown_context()                       # "already called" only means it is done
    assert get_current_signal_handlers_options() == SignalHandlerOptions.NO

    def broken():
        raise rclpy_implementation.RCLError("failed to shutdown: something else")
    monkeypatch.setattr(rclpy, "try_shutdown", broken)
    with pytest.raises(rclpy_implementation.RCLError):
        shutdown_context()                   # any other failure is not hidden


def test_sigint_ends_a_spin_between_callbacks_not_inside_one():
    """
    A node that only spins is never interrupted mid-bytecode by SIGINT.

    The callback signals its own process part-way through a loop of rclpy Futures, where
    a KeyboardInterrupt would land inside one (a half-built task printed an
    AttributeError as a demo stopped). The loop must finish, the spin end by itself,
    and Python's SIGINT handler be the old one again.
    """
    import os
    import signal
    import threading

    import rclpy
    from rclpy.node import Node
    from rclpy.task import Future

    from pbd_tools.spin import spin_node

    before = signal.getsignal(signal.SIGINT)
    ticks = {"started": 0, "finished": 0}
    forced = threading.Event()

    class Busy(Node):
        def __init__(self):
            super().__init__("spin_sigint_test")
            self.create_timer(0.0, self.tick)

        def tick(self):
            ticks["started"] += 1
            for i in range(2000):
                if ticks["started"] == 3 and i == 100:
                    os.kill(os.getpid(), signal.SIGINT)
                Future()
            ticks["finished"] += 1

    def force():
        forced.set()
        rclpy.try_shutdown()

    # Should SIGINT not end the spin, end it anyway, and fail.
    safety = threading.Timer(60.0, force)
    safety.start()
    try:
        assert spin_node(Busy) == 0
    finally:
        safety.cancel()
    assert not forced.is_set(), "SIGINT did not end the spin"
    assert ticks["started"] >= 3 and ticks["finished"] == ticks["started"], ticks
    assert not rclpy.ok()
    assert signal.getsignal(signal.SIGINT) is before
