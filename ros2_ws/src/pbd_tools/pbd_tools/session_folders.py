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

The learner also writes ``session.json`` (:data:`METADATA`: when the session was created
and last started, its task and strategy) when it starts; :func:`list_sessions` and
:func:`session_info` read it, and count the stored demonstrations of ``learner.sqlite3``
read-only, for ``pbd sessions``.

A launch file gives every launch a fresh id with ``$(command 'python3 -m pbd_tools.session_folders
new')``: the command prints :func:`new_session_id` with no newline, as the id itself.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import datetime
import json
import os
from pathlib import Path
import re
import secrets
import shutil
import sqlite3
import sys
import tempfile
from typing import Any

from .bounded import quote

METADATA = "session.json"          # written by the learner on start
LEARNER_STORE = "learner.sqlite3"  # the learner's demonstration store

# Letters, digits, '-', '_' and '.', not starting with '.': a folder name on every system.
_VALID_ID = re.compile(r"^[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}$")


def sessions_root() -> Path:
    """Return the folder that holds every session (``$ROS_HOME/pbd/sessions``)."""
    ros_home = os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return Path(ros_home) / "pbd" / "sessions"


def check_session_id(session_id: str) -> str:
    """Return ``session_id`` unchanged, or raise ValueError saying what is wrong with it."""
    if not _VALID_ID.match(session_id or ""):
        raise ValueError(f"bad session id {quote(session_id)}: use 1-100 letters, digits, "
                         "'-', '_' or '.', not starting with '.'")
    return session_id


def session_id_refusal(session_id: str) -> str | None:
    """Return why ``session_id`` is not a valid id ("" is valid: no session), or None."""
    if session_id == "":
        return None
    try:
        check_session_id(session_id)
    except ValueError as err:
        return str(err)
    return None


def foreign_session(own: str, named: str, what: str) -> str | None:
    """
    Return why ``what`` (a message naming session ``named``) is refused by session ``own``.

    None when it is not foreign: either names no session (``ros2 topic pub`` by hand, a
    node started without one). Two graphs in one namespace hear each other; every
    message that carries a session id is refused, with this reason, by the other's nodes.
    """
    if not own or not named or own == named:
        return None
    return f"{what} is of session {quote(named)}, not of this one ({own}): refused"


def request_refusal(own: str, named: str, what: str) -> str | None:
    """
    Return why a service request or action goal ``what`` naming ``named`` is refused, or None.

    As for a message (:func:`foreign_session`), a request of another session is refused
    and one naming none ("": a person's ``ros2 service call``) is taken; a ``session_id``
    that is no session id at all (too long, or not a folder name) is refused whatever the
    server's session, quoted in part only. ``pbd_tools.health.refused_request`` is the
    servers' check.
    """
    if bad := session_id_refusal(named):
        return f"{what} refused: {bad}"
    return foreign_session(own, named, what)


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
        """
        Write ``document`` (JSON-serialisable) so that a reader sees the old or the new.

        A temporary file renamed over the old one: atomic for every reader, and for a
        process killed at any moment (SIGKILL included), since what a process has written
        is the kernel's, not the process's. No fsync: it made each save 7-20 ms here (the
        world saves on every placement, the observer on every finish), and it guards only
        against a power cut or an OS crash, after which a file may come back old or
        unreadable, and an unreadable one is taken as no state (:meth:`load`). The same
        trade as the learner's store (``synchronous=NORMAL``, demonstration_store.py).
        """
        if self.path is None:
            self._memory = json.loads(json.dumps(document))
            return
        # one line, by json's C encoder (an indent takes the pure-Python one, ten times
        # slower on the world's state); `python3 -m json.tool` shows it
        _replace(self.path, json_line(document))

    def save_encoded(self, text: str) -> None:
        """
        Save a document given as its JSON text, as :meth:`save` does.

        For a node that keeps the JSON of the parts that do not change (the world's
        answers: most of its file, the same on every save). ``text`` must be a JSON
        object; it is not parsed to check, which would cost what the caller saves.
        """
        if self.path is None:
            self._memory = json.loads(text)
            return
        _replace(self.path, text)


def json_line(document) -> str:
    """Return ``document`` as one line of compact JSON with sorted keys (as files hold it)."""
    return json.dumps(document, sort_keys=True, separators=(",", ":"))


def _replace(path: Path, text: str) -> None:
    """Replace the file ``path`` with ``text`` atomically (a temporary file renamed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as out:
            out.write(text)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


class RecordLog:
    """
    The newest ``kept`` records (JSON objects) on disk, one line each, added by appending.

    A node that keeps a history (the observer's demonstrations) pays for one record per
    addition, where a :class:`StateFile` of the whole history would be rewritten every time
    (200 demonstrations are about 1 MB). Once the file holds ``2 * kept`` lines it is
    replaced, atomically, by its newest ``kept - 1`` before the next line is added: one
    rewrite per ``kept`` additions.

    Each line goes to the file in one ``write`` on an ``O_APPEND`` descriptor, without
    fsync (the trade of :meth:`StateFile.save`). A line that does not read as a JSON object
    (a write cut short by a power loss) is skipped; the next line starts on a line of its
    own. ``path`` None keeps the records in memory only.
    """

    def __init__(self, path: str | Path | None, kept: int):
        if kept < 1:
            raise ValueError(f"a RecordLog keeps at least one record, not {kept}")
        self.path = Path(path) if path else None
        self.kept = kept
        self._memory: list[dict] = []
        self._lines: int | None = None   # lines in the file, counted on the first append
        self._cut = False                # the file does not end with a newline

    def load(self) -> list[dict]:
        """Return the newest ``kept`` records, oldest first ([] when there is none)."""
        if self.path is None:
            return list(self._memory)
        records = self._read()
        self._lines = len(records)   # the first append need not read the file again
        return records[-self.kept:]

    def append(self, record: dict[str, Any]) -> None:
        """Add ``record`` (JSON-serialisable) as the newest one."""
        line = json_line(record)
        if self.path is None:
            self._memory.append(json.loads(line))
            del self._memory[:-self.kept]
            return
        if self._lines is None:
            self._lines = len(self._read(parse=False))
        if self._lines == 0:   # a new file: its folder may be new too
            self.path.parent.mkdir(parents=True, exist_ok=True)
        if self._lines >= 2 * self.kept:
            newest = self._read(parse=False, newest=self.kept - 1) if self.kept > 1 else []
            _replace(self.path, "".join(line + "\n" for line in newest))
            self._lines, self._cut = len(newest), False
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, (("\n" if self._cut else "") + line + "\n").encode("utf-8"))
        finally:
            os.close(fd)
        self._lines, self._cut = self._lines + 1, False

    def _read(self, parse: bool = True, newest: int | None = None) -> list:
        """
        Read the records in the file (noting whether its last line was cut short).

        ``newest`` keeps only the last so many. With ``parse`` False, the records' lines as
        text: a rewrite keeps them as they are. The file is read a line at a time and each
        line is parsed alone (to check it), so a rewrite holds its newest ``kept - 1``
        lines only; reading the whole file into parsed records raised the observer's
        memory for good by about 6 MB at its first rewrite, the allocator keeping what it
        had grown to (results/robustness/soak.md).
        """
        records: deque = deque(maxlen=newest)
        self._cut = False
        try:
            with open(self.path, encoding="utf-8") as handle:
                for line in handle:
                    self._cut = not line.endswith("\n")
                    line = line.rstrip("\n")
                    try:
                        record = json.loads(line)
                    except ValueError:
                        continue
                    if isinstance(record, dict):
                        records.append(record if parse else line)
        except OSError:
            return []
        return list(records)


# -- metadata and listing (pbd sessions) --------------------------------------------------

def _now() -> str:
    """Return the current UTC time as ISO 8601 text, to the second."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def record_start(session_id: str, **fields: str) -> dict:
    """
    Record in ``session.json`` that session ``session_id`` was started or changed.

    ``created`` is set the first time, ``last_used`` every time; ``fields`` (such as
    ``task`` and ``strategy``) replace the recorded values, an empty one is left out.
    Return the document as it was before (empty for a new session).
    """
    metadata = StateFile(session_dir(session_id) / METADATA)
    document = metadata.load() or {}
    previous = dict(document)
    now = _now()
    document.setdefault("created", now)
    document["last_used"] = now
    document["session"] = session_id
    document.update({key: value for key, value in fields.items() if value})
    metadata.save(document)
    return previous


def count_demonstrations(store: Path) -> int | None:
    """
    Return how many demonstrations the learner store ``store`` holds, reading it only.

    None when there is no readable store (no file, not a learner store).
    """
    if not store.is_file():
        return None
    try:
        # mode=ro: never creates, migrates or locks the file for writing (a running
        # learner may be writing it; SQLite's WAL lets a reader in at the same time).
        db = sqlite3.connect(f"{store.resolve().as_uri()}?mode=ro", uri=True, timeout=2.0)
        try:
            return int(db.execute("SELECT COUNT(*) FROM demonstrations").fetchone()[0])
        finally:
            db.close()
    except sqlite3.Error:
        return None


@dataclass(frozen=True)
class SessionInfo:
    """What ``pbd sessions`` shows of one session folder."""

    session_id: str
    path: Path
    created: str          # ISO 8601 UTC ("" when unknown)
    last_used: str        # ISO 8601 UTC: the last start, or the newest file if later
    task: str
    strategy: str
    demonstrations: int | None   # None: no readable learner store
    size: int             # bytes of every file in the folder

    def as_dict(self) -> dict:
        """Return the info as JSON-ready data (``path`` as text)."""
        return {"session": self.session_id, "path": str(self.path), "created": self.created,
                "last_used": self.last_used, "task": self.task, "strategy": self.strategy,
                "demonstrations": self.demonstrations, "size": self.size}


def _stamp(seconds: float) -> str:
    return datetime.datetime.fromtimestamp(seconds, datetime.timezone.utc).isoformat(
        timespec="seconds")


def _file_stats(folder: Path) -> list[tuple[Path, os.stat_result]]:
    """
    Return every file under ``folder`` with its stat.

    A file that goes while it is listed is left out: running nodes replace their state
    files through temporaries, and SQLite's journal files come and go.
    """
    stats = []
    for path in folder.rglob("*"):
        try:
            if path.is_file():
                stats.append((path, path.stat()))
        except FileNotFoundError:
            continue
    return stats


# SQLite's side files: a reader opening a store in WAL mode (``pbd sessions`` itself)
# makes and touches them, so their times tell of reading, not of use.
_SQLITE_SIDE_FILES = ("-wal", "-shm", "-journal")


def session_info(session_id: str) -> SessionInfo:
    """Return the :class:`SessionInfo` of a session; FileNotFoundError when there is none."""
    folder = session_dir(session_id, create=False)
    if not folder.is_dir():
        raise FileNotFoundError(f"no session {session_id!r} in {sessions_root()}")
    metadata = StateFile(folder / METADATA).load() or {}
    files = _file_stats(folder)
    stats = [s for _, s in files]
    used = [s.st_mtime for p, s in files if not p.name.endswith(_SQLITE_SIDE_FILES)]
    newest = max(used, default=folder.stat().st_mtime)
    # ISO 8601 UTC texts of one format compare in time order.
    last_used = max(str(metadata.get("last_used", "")), _stamp(newest))
    created = str(metadata.get("created", "")) or _stamp(folder.stat().st_mtime)
    return SessionInfo(session_id, folder, created, last_used, str(metadata.get("task", "")),
                       str(metadata.get("strategy", "")),
                       count_demonstrations(folder / LEARNER_STORE),
                       sum(s.st_size for s in stats))


def list_sessions() -> list[SessionInfo]:
    """Return every session under :func:`sessions_root`, the last used first."""
    root = sessions_root()
    if not root.is_dir():
        return []
    found = []
    for folder in root.iterdir():
        if folder.is_dir() and _VALID_ID.match(folder.name):
            try:
                found.append(session_info(folder.name))
            except FileNotFoundError:
                continue   # removed while listed
    return sorted(found, key=lambda s: (s.last_used, s.created, s.session_id), reverse=True)


def processes_using(folder: Path) -> list[int]:
    """
    Return the ids of the processes that have a file under ``folder`` open (Linux /proc).

    Processes this user may not inspect are not seen; without /proc the list is empty.
    """
    inside = str(folder.resolve()) + os.sep
    pids = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            fds = list((entry / "fd").iterdir())
        except OSError:
            continue   # gone, or not ours to look at
        if any(_link(fd).startswith(inside) for fd in fds):
            pids.append(int(entry.name))
    return sorted(pids)


def _link(fd: Path) -> str:
    """Return what an open file descriptor in /proc points to ("" once it is closed)."""
    try:
        return os.readlink(fd)
    except OSError:
        return ""


def remove_session(session_id: str, *, force: bool = False) -> Path:
    """
    Delete a session's folder and everything in it; return the folder.

    Refused (RuntimeError naming them) while processes have its files open, such as the
    learner of a running graph, unless ``force``.
    """
    folder = session_dir(session_id, create=False)
    if not folder.is_dir():
        raise FileNotFoundError(f"no session {session_id!r} in {sessions_root()}")
    users = processes_using(folder)
    if users and not force:
        raise RuntimeError(f"session {session_id!r} is in use by process(es) "
                           f"{', '.join(map(str, users))}: stop its graph first "
                           f"(or --force)")
    shutil.rmtree(folder)
    return folder


_AGE = re.compile(r"^(\d{1,6})([smhdw])$")
_AGE_SECONDS = {"s": 1, "m": 60, "h": 3600, "d": 86400, "w": 7 * 86400}


def parse_age(text: str) -> float:
    """Return the seconds of an age such as ``7d`` (s, m, h, d, w); ValueError if it is none."""
    match = _AGE.match(text.strip())
    if not match:
        raise ValueError(f"bad age {text[:40]!r}: use a number and a unit, such as 90m, "
                         "12h, 7d or 2w")
    return int(match.group(1)) * _AGE_SECONDS[match.group(2)]


@dataclass(frozen=True)
class Pruning:
    """What :func:`prune_sessions` removed (or would), and what it left because in use."""

    removed: list[SessionInfo]
    in_use: list[tuple[SessionInfo, list[int]]]   # each with the processes using it


def prune_sessions(*, keep: int | None = None, older_than: float | None = None,
                   dry_run: bool = False, now: float | None = None) -> Pruning:
    """
    Remove old sessions: all but the ``keep`` last used, and/or those unused for ``older_than`` s.

    With both, a session goes only when both say so. A session that processes have
    files open in (a running graph's) is never removed, and is returned as in use.
    ``dry_run`` removes nothing and returns what would go.
    """
    if keep is None and older_than is None:
        raise ValueError("say what to prune: a number of sessions to keep, or an age")
    if keep is not None and keep < 0:
        raise ValueError(f"the number of sessions to keep must be 0 or more, not {keep}")
    now = datetime.datetime.now(datetime.timezone.utc).timestamp() if now is None else now
    infos = list_sessions()   # the last used first
    chosen = []
    for rank, info in enumerate(infos):
        beyond = keep is None or rank >= keep
        old = older_than is None or _age(info.last_used, now) > older_than
        if beyond and old:
            chosen.append(info)
    removed, in_use = [], []
    for info in chosen:
        users = processes_using(info.path)
        if users:
            in_use.append((info, users))
            continue
        if not dry_run:
            shutil.rmtree(info.path, ignore_errors=True)
        removed.append(info)
    return Pruning(removed, in_use)


def _age(stamp: str, now: float) -> float:
    """Return the seconds from the ISO 8601 time ``stamp`` to ``now`` (0 for no stamp)."""
    try:
        return now - datetime.datetime.fromisoformat(stamp).timestamp()
    except ValueError:
        return 0.0


def main(argv: list[str] | None = None) -> int:
    """
    Run ``python3 -m pbd_tools.session_folders new``: print a fresh session id, no newline.

    No newline because launch's ``$(command ...)`` substitutes the output as it is.
    """
    argv = sys.argv[1:] if argv is None else argv
    if argv != ["new"]:
        print("usage: python3 -m pbd_tools.session_folders new", file=sys.stderr)
        return 2
    sys.stdout.write(new_session_id())
    return 0


if __name__ == "__main__":
    sys.exit(main())
