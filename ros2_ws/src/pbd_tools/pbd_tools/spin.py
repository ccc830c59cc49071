"""The one ``main`` every node of the graph shares: init, build, spin, shut down cleanly."""
from __future__ import annotations

import faulthandler
import signal
import sys
import threading
from typing import Callable

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import (ExternalShutdownException, MultiThreadedExecutor,
                             SingleThreadedExecutor)
from rclpy.impl.implementation_singleton import rclpy_implementation


def shutdown_context() -> None:
    """
    Shut the default context down if it is still up.

    rclpy's own SIGINT handler shuts the context down too; when the signal lands between
    try_shutdown's "still up?" check and its shutdown, rcl reports "already called",
    which only means the work is done. rclpy's signal handlers are then removed all the
    same, as try_shutdown does when it wins: left in place, they take a later SIGTERM as
    one more request to shut down, and a process stuck on its way out (a launch's
    escalation) would ignore it until SIGKILL.
    """
    try:
        rclpy.try_shutdown()
    except rclpy_implementation.RCLError as err:
        if "already called" not in str(err):
            raise
        rclpy.uninstall_signal_handlers()


# How long (s) an action server of the graph keeps a finished goal and its result for a
# late result request (``ActionServer(..., result_timeout=RESULT_KEPT)``). rclpy's default,
# 900 s, kept hundreds of a long session's goals in memory (about 12 kB each); a client
# asks for the result as soon as its goal is accepted, so a minute is ample.
RESULT_KEPT = 60.0


def quiet_at_shutdown(action_type, execute: Callable):
    """
    Wrap an action server's execute callback: a goal cut short by shutdown ends quietly.

    Once the context is shut down (Ctrl-C, the launch stopping) every rcl call of a goal
    still running fails ("feedback publisher is invalid", InvalidHandle), and rclpy's
    server prints the exception as a traceback. Then the goal is marked aborted, as far
    as rcl still can (the state changes before publishing it fails, so rclpy leaves it
    be), and an empty result returned. While the context is up, errors pass as they are.
    """
    def run(goal_handle):
        try:
            return execute(goal_handle)
        except Exception:
            if rclpy.ok():
                raise
            try:
                goal_handle.abort()
            except Exception:  # noqa: BLE001  the state is set; publishing it cannot be
                pass
            return action_type.Result()
    return run


def _spin(executor) -> None:
    """Spin ``executor`` until shutdown; rcl errors of a context shut down meanwhile are quiet."""
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        raise
    except Exception:
        # a wait set made as the context goes down: "the given context is not valid"
        if rclpy.ok():
            raise


def _spin_in_thread(executor) -> None:
    try:
        _spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


def _settle(executor, grace: float = 3.0) -> None:
    """
    After shutdown: let callbacks still running end (at most ``grace`` s), quietly.

    rclpy's MultiThreadedExecutor does not wait for its worker threads on shutdown, so a
    goal still running would use a node being destroyed (InvalidHandle). And a callback
    that failed as the context went down (rcl's "feedback publisher is invalid" while
    taking an action's data) leaves its task's exception unread, which rclpy prints as
    "The following exception was never retrieved" when the task is collected: those are
    read here, after the shutdown, where they mean only that the process is ending.
    """
    pool = getattr(executor, "_executor", None)      # rclpy's thread pool, if any
    if pool is not None:
        waiter = threading.Thread(target=pool.shutdown, kwargs={"wait": True}, daemon=True)
        waiter.start()
        waiter.join(grace)
    pending = list(getattr(executor, "_futures", ()))
    pending += [task for task, *_ in getattr(executor, "_tasks", ())]
    for task in pending:
        if task.done():
            task.exception()


TEARDOWN_LIMIT = 20.0   # s: past launch's SIGTERM (5 s) and SIGKILL (5 s more)


def quiet_interrupted_finalizers() -> None:
    """
    Keep Ctrl-C's two artefacts in finalizers from printing tracebacks.

    Ctrl-C raises KeyboardInterrupt in the main thread at whatever bytecode it runs. Two
    places print "Exception ignored in" with a traceback instead of ending anything:

    - inside ``Future.__init__`` (the executor makes a Task per callback), before its
      fields exist: the half-built future's ``__del__`` then fails, "AttributeError:
      'Task' object has no attribute '_exception'" (a demo's observer printed it as it
      was stopped; two in twenty interrupts of a loop making futures did);
    - inside a ``__del__`` (rclpy's futures have one): Python cannot raise from a
      finalizer, so it reports the KeyboardInterrupt and drops it. In a node that is
      harmless: rclpy's own SIGINT handler has shut the context down, which ends the spin.

    Nothing is lost: the half-built object never held a result. This drops exactly those
    reports, an AttributeError from rclpy.task's ``Future.__del__`` and a
    KeyboardInterrupt from any finalizer, and passes every other to the hook it found.
    Idempotent; process-wide, for it must outlive ``main`` (such objects may be
    collected as the interpreter ends).
    """
    previous = sys.unraisablehook
    if getattr(previous, "_quiets_interrupted_finalizers", False):
        return

    def hook(unraisable) -> None:
        where, err = unraisable.object, unraisable.exc_value
        half_built = (isinstance(err, AttributeError)
                      and getattr(where, "__module__", None) == "rclpy.task"
                      and getattr(where, "__qualname__", None) == "Future.__del__")
        if not (half_built or isinstance(err, KeyboardInterrupt)):
            previous(unraisable)
    hook._quiets_interrupted_finalizers = True
    sys.unraisablehook = hook


def spin_node(make_node: Callable[[], "rclpy.node.Node"], args=None, *, threads: int = 1,
              refused: tuple[type[Exception], ...] = (),
              work: Callable[["rclpy.node.Node"], int] | None = None,
              teardown_limit: float = TEARDOWN_LIMIT) -> int:
    """
    Run a node until Ctrl-C or shutdown (or until ``work`` returns); the exit code.

    ``make_node`` refusing its configuration ends with the reason and exit code 2: a
    parameter value its checks refuse (see :mod:`pbd_tools.parameters`), or one of
    ``refused`` (such as OSError for a port in use).
    ``threads > 1`` spins a multi-threaded executor, for nodes that block in a callback
    group of their own. With ``work``, the executor spins in a thread of its own while
    ``work(node)`` runs in this one, and its result is the exit code (a node that follows
    a protocol and then ends, such as the scripted instructor). A node's ``close()``
    method, if it has one, is called on the way out (files, servers, the physics client).

    SIGUSR1 prints every thread's Python stack on stderr (:mod:`faulthandler`, which
    works even while the main thread is blocked in C): ``kill -USR1 <pid>`` shows where a
    node is stuck, and ``pbd launch`` asks so before it SIGKILLs one. A teardown (from
    Ctrl-C or shutdown to the process's end) that takes longer than
    ``teardown_limit`` seconds (default :data:`TEARDOWN_LIMIT`) prints the same and ends the
    process with exit code 1, with or without a launcher to SIGKILL it. Ctrl-C's artefacts in
    finalizers are not printed (:func:`quiet_interrupted_finalizers`).
    """
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    quiet_interrupted_finalizers()
    rclpy.init(args=args)
    try:
        node = make_node()
    except (ParameterException, *refused) as err:
        print(f"{getattr(make_node, '__name__', 'node')}: {err}", file=sys.stderr)
        shutdown_context()
        return 2
    executor = SingleThreadedExecutor() if threads == 1 else MultiThreadedExecutor(threads)
    executor.add_node(node)
    spinner = None
    code = 0
    try:
        if work is None:
            _spin(executor)
        else:
            spinner = threading.Thread(target=_spin_in_thread, args=(executor,), daemon=True)
            spinner.start()
            code = work(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 130 if work is not None else 0
    finally:
        # From here the process only ends. Should its teardown hang, it ends anyway: Fast
        # DDS spun at 100% CPU for over 10 minutes in a participant's teardown
        # (rmw_destroy_node, DomainParticipant::set_listener) in a test run whose launcher
        # had been killed, deaf to its SIGTERM, for the main thread never came back to
        # Python. faulthandler's watchdog is a C thread (no GIL): it prints every thread's
        # stack and exits with 1 after teardown_limit seconds, a launcher's SIGKILL or not.
        faulthandler.dump_traceback_later(teardown_limit, exit=True)
        close = getattr(node, "close", None)
        if close is not None:
            close()
        # Shut the context down before destroying the node: that wakes a spinning thread,
        # which is joined first (destroying a node under a live spin aborts the process).
        shutdown_context()
        if spinner is not None:
            spinner.join()
        executor.shutdown()
        _settle(executor)
        node.destroy_node()
    return code
