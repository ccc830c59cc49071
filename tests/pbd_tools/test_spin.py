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


def test_ctrl_c_in_a_constructor_or_a_finalizer_prints_nothing():
    """
    A future that KeyboardInterrupt left half-built, or a finalizer it hit, prints nothing.

    ``Future.__new__`` without ``__init__`` is that future: none of its fields exist, as
    when Ctrl-C lands on the constructor's first line. A finalizer raising
    KeyboardInterrupt is Ctrl-C landing in it. Any other failing ``__del__`` is still
    reported.
    """
    import subprocess
    import sys

    script = "\n".join([
        "from rclpy.task import Future, Task",
        "from pbd_tools.spin import quiet_interrupted_finalizers",
        "import sys",
        "quiet = sys.argv[1] == 'quiet'",
        "if quiet:",
        "    quiet_interrupted_finalizers()",
        "    quiet_interrupted_finalizers()          # twice: one hook",
        "for kind in (Future, Task):",
        "    half = kind.__new__(kind)",
        "    del half",
        "class Interrupted:",
        "    def __del__(self):",
        "        raise KeyboardInterrupt",
        "class Other:",
        "    def __del__(self):",
        "        raise AttributeError('another object fails')",
        "for kind in (Interrupted, Other):",
        "    obj = kind()",
        "    del obj",
        "print('done', flush=True)",
    ])
    runs = {how: subprocess.run([sys.executable, "-c", script, how], capture_output=True,
                                text=True, timeout=120) for how in ("plain", "quiet")}
    plain, quiet = runs["plain"], runs["quiet"]
    assert plain.returncode == 0 and quiet.returncode == 0, (plain.stderr, quiet.stderr)
    # without the hook: both half-built ones and the interrupt are reported (this can fail)
    assert plain.stderr.count("has no attribute '_exception'") == 2, plain.stderr
    assert plain.stderr.count("Exception ignored") == 4, plain.stderr
    assert "has no attribute '_exception'" not in quiet.stderr, quiet.stderr
    assert "Exception ignored" in quiet.stderr and "another object fails" in quiet.stderr
    assert quiet.stderr.count("Exception ignored") == 1, quiet.stderr
    assert quiet.stdout == "done\n"
