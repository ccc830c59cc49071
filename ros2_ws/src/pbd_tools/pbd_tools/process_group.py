"""
Run a group of processes as ``ros2 launch`` does: prefixed output, ordered shutdown.

- Every line a child writes (stdout and stderr) is printed as ``[label] line``.
- Shutdown sends SIGINT to every child still running, then SIGTERM after
  ``sigterm_timeout`` seconds, then SIGKILL after ``sigkill_timeout`` more (launch's
  defaults are 5 s each). A second stop request skips the rest of the current wait.
  Before the SIGKILL a child is sent SIGUSR1, and given a moment to print where it is
  stuck: a node run by :func:`pbd_tools.spin.spin_node` prints every thread's Python
  stack (a child that does not handle SIGUSR1 ends by it, as it would by the SIGKILL).
- Shutdown starts when a stop is requested (SIGINT/SIGTERM to the launcher), or when a
  process marked ``shutdown_on_exit`` exits; the group's result is then that process's
  exit code. When every process ends on its own the result is 0 if all succeeded, else
  1; a stop request gives 128 + the signal number (130 for Ctrl-C).

Children run in their own process group, so a terminal's Ctrl-C reaches only the
launcher, which then stops them in order; on Linux they also get SIGTERM if the
launcher dies without stopping them (PR_SET_PDEATHSIG).

Respawn (a spec's ``respawn``, as launch's ExecuteLocal): a process that exits is started
again with the same command ``respawn_delay`` seconds later, whatever its exit code,
unless shutdown has begun; a shutdown during the delay cancels the restart. The launcher
says ``[pbd launch] NAME: respawning in 1.0 s`` and then ``NAME: respawned with pid N``.
A process with both ``respawn`` and ``shutdown_on_exit`` is respawned only when a signal
ended it (SIGKILL, a crash: a negative return code); when it exits by itself the group
shuts down with its exit code. So a teaching instructor killed mid-run comes back, and its
normal end (0: learned, 1: not learned, 3: stuck) still ends the launch. (ros2 launch
cannot express this: there, on_exit: shutdown wins on every exit.) The group waits while
a restart is pending, so it does not end between a death and its respawn.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass
import os
import signal
import subprocess
import sys
import threading
import time
from typing import Sequence, TextIO

from .launch_file import ProcessSpec

_PR_SET_PDEATHSIG = 1


def _load_prctl():
    try:
        return ctypes.CDLL("libc.so.6", use_errno=True).prctl
    except (OSError, AttributeError):
        return None


# Looked up once, here: a respawn forks while the relay threads run, and the child then
# should only make the one call, not load a library (dlopen takes locks another thread
# may have held at the fork).
_PRCTL = _load_prctl() if sys.platform.startswith("linux") else None


def _die_with_parent() -> None:  # runs in the child between fork and exec
    if _PRCTL is not None:
        _PRCTL(_PR_SET_PDEATHSIG, signal.SIGTERM)


@dataclass
class _Child:
    spec: ProcessSpec
    popen: subprocess.Popen
    reader: threading.Thread
    reported: bool = False
    restart_at: float | None = None   # monotonic time of a pending respawn
    respawns: int = 0


class ProcessGroup:
    """Starts ``specs``, relays their output to ``out`` and runs them to the end."""

    def __init__(self, specs: Sequence[ProcessSpec], out: TextIO = sys.stdout,
                 env: dict | None = None, sigterm_timeout: float = 5.0,
                 sigkill_timeout: float = 5.0):
        self.specs = list(specs)
        self.out = out
        self.env = dict(os.environ if env is None else env)
        # Python children would otherwise hold their output in a pipe-sized buffer.
        self.env.setdefault("PYTHONUNBUFFERED", "1")
        self.sigterm_timeout = sigterm_timeout
        self.sigkill_timeout = sigkill_timeout
        self.children: list[_Child] = []
        self.stopping = False             # shutdown has begun: nothing is respawned
        self._lock = threading.Lock()

    def say(self, text: str) -> None:
        """Print a line of the launcher's own, as ``[pbd launch] text``."""
        self._write(f"[pbd launch] {text}\n")

    def _write(self, text: str) -> None:
        with self._lock:
            self.out.write(text)
            self.out.flush()

    def _relay(self, label: str, stream) -> None:
        for raw in iter(stream.readline, b""):
            line = raw.decode("utf-8", "replace").rstrip("\r\n")
            self._write(f"[{label}] {line}\n")
        stream.close()

    def _popen(self, spec: ProcessSpec) -> subprocess.Popen:
        return subprocess.Popen(
            list(spec.cmd), stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, env=self.env, start_new_session=True,
            preexec_fn=_die_with_parent if _PRCTL is not None else None)

    def start(self) -> None:
        """
        Start every process, then the threads relaying their output.

        The first forks happen before any relay thread exists, the safe order for a
        child-side hook (preexec_fn); a respawn's fork has to happen later (see _PRCTL).
        """
        try:
            for spec in self.specs:
                try:
                    popen = self._popen(spec)
                except OSError as err:
                    self.say(f"cannot start {spec.label} ({spec.cmd[0]}): {err}")
                    raise
                reader = threading.Thread(target=self._relay, args=(spec.label, popen.stdout),
                                          daemon=True)
                self.children.append(_Child(spec, popen, reader))
                self.say(f"{spec.label}: started with pid {popen.pid}")
        finally:
            for child in self.children:
                child.reader.start()

    def _respawn_due(self) -> None:
        """Start again every process whose respawn delay has passed."""
        now = time.monotonic()
        for child in self.children:
            if child.restart_at is None or child.restart_at > now or self.stopping:
                continue
            child.restart_at = None
            try:
                popen = self._popen(child.spec)
            except OSError as err:  # e.g. the executable was removed: it stays down
                self.say(f"cannot respawn {child.spec.label}: {err}")
                continue
            child.popen, child.reported = popen, False
            child.respawns += 1
            child.reader = threading.Thread(target=self._relay,
                                            args=(child.spec.label, popen.stdout), daemon=True)
            child.reader.start()
            self.say(f"{child.spec.label}: respawned with pid {popen.pid}")

    def _report_exits(self) -> _Child | None:
        """Report newly exited children; return the first with shutdown_on_exit."""
        trigger = None
        for child in self.children:
            code = child.popen.poll()
            if code is None or child.reported:
                continue
            child.reported = True
            child.reader.join(timeout=2.0)  # let its last lines out first
            if code == 0:
                self.say(f"{child.spec.label}: process has finished cleanly "
                         f"[pid {child.popen.pid}]")
            else:
                self.say(f"{child.spec.label}: process has died [pid {child.popen.pid}, "
                         f"exit code {code}]")
            spec = child.spec
            killed = code < 0
            if self.stopping:
                continue
            if spec.respawn and (killed or not spec.shutdown_on_exit):
                child.restart_at = time.monotonic() + spec.respawn_delay
                self.say(f"{spec.label}: respawning in {spec.respawn_delay:g} s")
            elif spec.shutdown_on_exit and trigger is None:
                trigger = child
        return trigger

    def running(self) -> list[_Child]:
        return [c for c in self.children if c.popen.poll() is None]

    def pending(self) -> list[_Child]:
        """Children waiting for their respawn."""
        return [c for c in self.children if c.restart_at is not None]

    def run(self, stop=None, poll: float = 0.05) -> int:
        """
        Start everything and wait for the end (see the module docstring); the result.

        ``stop`` is a :class:`~pbd_tools.stop_signal.StopSignal` (or any
        object with ``is_set()``, ``count`` and ``received``); None means never.
        """
        stop = stop if stop is not None else _NeverStop()
        try:
            self.start()
        except OSError:
            self.shutdown(stop)  # the ones already started
            return 1
        while True:
            trigger = self._report_exits()
            if trigger is not None:
                self.say(f"{trigger.spec.label} exited (on_exit: shutdown): shutting down")
                self.shutdown(stop)
                return trigger.popen.returncode
            if stop.is_set():
                self.say(f"{signal.Signals(stop.received).name} received: shutting down")
                self.shutdown(stop)
                return 128 + int(stop.received)
            self._respawn_due()
            if not self.running() and not self.pending():
                self._report_exits()
                if not self.pending():
                    return 0 if all(c.popen.returncode == 0 for c in self.children) else 1
            time.sleep(poll)

    def shutdown(self, stop=None) -> None:
        """SIGINT, then SIGTERM, then SIGKILL to every child still running."""
        stop = stop if stop is not None else _NeverStop()
        self.stopping = True
        for child in self.children:
            child.restart_at = None   # a pending respawn is cancelled
        stages = [(signal.SIGINT, self.sigterm_timeout),
                  (signal.SIGTERM, self.sigkill_timeout),
                  (signal.SIGKILL, 5.0)]
        for signum, grace in stages:
            alive = self.running()
            if not alive:
                break
            if signum != signal.SIGINT:
                self.say(f"escalating to {signal.Signals(signum).name} for "
                         f"{', '.join(c.spec.label for c in alive)}")
            if signum == signal.SIGKILL:
                self._ask_for_stacks(alive)
            for child in alive:
                try:
                    child.popen.send_signal(signum)
                except ProcessLookupError:
                    pass
            count = stop.count
            end = time.monotonic() + grace
            # Another stop request (a second Ctrl-C) ends this stage's wait early.
            while self.running() and time.monotonic() < end and stop.count == count:
                self._report_exits()
                time.sleep(0.05)
        self._report_exits()
        for child in self.children:
            child.reader.join(timeout=2.0)

    def _ask_for_stacks(self, children: list, wait: float = 2.0) -> None:
        """SIGUSR1 to ``children`` (see the module), then wait for them to print it."""
        for child in children:
            try:
                child.popen.send_signal(signal.SIGUSR1)
            except ProcessLookupError:
                pass
        time.sleep(wait)   # the stacks come through the readers meanwhile


class _NeverStop:
    count = 0
    received = None

    @staticmethod
    def is_set() -> bool:
        return False
