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
