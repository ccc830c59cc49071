"""
Teaching sessions: where each node of one graph keeps its durable state.

A session is one teaching of one task, possibly over several launches (a named session
is resumed). Its state lives in one folder, ``$ROS_HOME/pbd/sessions/<id>/`` (``ROS_HOME``
defaults to ``~/.ros``, as for every ROS 2 tool), one file per node: the learner's store
``learner.sqlite3`` and small JSON files (``world.json``, ``executor.json``, ...). Two
graphs with two session ids never share a file.

A node with the ``session`` parameter set keeps its state in :func:`state_file` of that
session, written with :class:`StateFile` (atomically: a reader or a SIGKILL never sees
half a file); with ``session`` empty it keeps its state in memory only.
"""
from __future__ import annotations

import datetime
import json
import os
from pathlib import Path
import re
import secrets
import tempfile
from typing import Any

# Letters, digits, '-', '_' and '.', not starting with '.': a folder name on every system.
_VALID_ID = re.compile(r"^[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}$")


def sessions_root() -> Path:
    """Return the folder that holds every session (``$ROS_HOME/pbd/sessions``)."""
    ros_home = os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return Path(ros_home) / "pbd" / "sessions"


def check_session_id(session_id: str) -> str:
    """Return ``session_id`` unchanged, or raise ValueError saying what is wrong with it."""
    if not _VALID_ID.match(session_id or ""):
        raise ValueError(f"bad session id {session_id!r}: use 1-100 letters, digits, "
                         "'-', '_' or '.', not starting with '.'")
    return session_id


def new_session_id() -> str:
    """Return a fresh session id: the UTC time and a random suffix (``20261217-051400-k3x9q2``)."""
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%d-%H%M%S")
    alphabet = "abcdefghijkmnpqrstuvwxyz23456789"
    return f"{stamp}-{''.join(secrets.choice(alphabet) for _ in range(6))}"


def session_dir(session_id: str, *, create: bool = True) -> Path:
    """Return the folder of session ``session_id`` (made, with its parents, if ``create``)."""
    folder = sessions_root() / check_session_id(session_id)
    if create:
        folder.mkdir(parents=True, exist_ok=True)
    return folder


def state_file(session_id: str, name: str) -> Path | None:
    """Return the path of state file ``name`` of a session, or None when ``session_id`` is ""."""
    if not session_id:
        return None
    return session_dir(session_id) / name


class StateFile:
    """
    One JSON document on disk, replaced atomically on every save.

    ``path`` None keeps the document in memory only (a node without a session).
    """

    def __init__(self, path: str | Path | None):
        self.path = Path(path) if path else None
        self._memory: dict | None = None

    def load(self) -> dict | None:
        """Return the saved document, or None when there is none (or it is unreadable)."""
        if self.path is None:
            return self._memory
        try:
            with open(self.path, encoding="utf-8") as handle:
                document = json.load(handle)
        except (OSError, ValueError):
            return None
        return document if isinstance(document, dict) else None

    def save(self, document: dict[str, Any]) -> None:
        """Write ``document`` (JSON-serialisable) so that a reader sees the old or the new."""
        if self.path is None:
            self._memory = json.loads(json.dumps(document))
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(prefix=f".{self.path.name}.", dir=self.path.parent)
        try:
            with os.fdopen(handle, "w", encoding="utf-8") as out:
                json.dump(document, out, indent=1, sort_keys=True)
                out.flush()
                os.fsync(out.fileno())
            os.replace(temporary, self.path)
        except BaseException:
            if os.path.exists(temporary):
                os.unlink(temporary)
            raise
