"""Durable storage of accepted demonstrations (SQLite, standard library only).

The learner node writes every demonstration it accepts (and every answer of the
instructor to a feature question), so a restarted learner replays the same
demonstrations and answers in the same order and rebuilds the same model. Demonstration ids are unique: storing an id twice is a no-op, which is what
makes a demonstration delivered twice count once.
"""
from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

_SCHEMA = """
CREATE TABLE IF NOT EXISTS demonstrations (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    demonstration_id TEXT NOT NULL UNIQUE,
    feature_names TEXT NOT NULL,   -- JSON list of str
    rows TEXT NOT NULL,            -- JSON list of lists of str
    labels TEXT NOT NULL           -- JSON list of 0/1
);
CREATE TABLE IF NOT EXISTS answers (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    after_demonstrations INTEGER NOT NULL,  -- how many demonstrations were stored then
    feature TEXT NOT NULL,
    matters INTEGER NOT NULL                -- 1: the feature matters, 0: it does not
)
"""


@dataclass(frozen=True)
class StoredDemonstration:
    demonstration_id: str
    feature_names: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    labels: tuple[int, ...]


class DemonstrationStore:
    """Append-only, de-duplicating store of demonstrations.

    ``path`` is a file name, or ``":memory:"`` for a store that lives as long as the
    object (no persistence).
    """

    def __init__(self, path: str | Path = ":memory:"):
        self.path = str(path)
        if self.path != ":memory:":
            Path(self.path).expanduser().parent.mkdir(parents=True, exist_ok=True)
            self.path = str(Path(self.path).expanduser())
        # isolation_level=None: autocommit; each add() is one durable transaction.
        self._db = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False)
        self._db.execute("PRAGMA journal_mode=WAL" if self.path != ":memory:" else "PRAGMA journal_mode=MEMORY")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.executescript(_SCHEMA)

    def __contains__(self, demonstration_id: str) -> bool:
        cur = self._db.execute("SELECT 1 FROM demonstrations WHERE demonstration_id = ?",
                               (demonstration_id,))
        return cur.fetchone() is not None

    def __len__(self) -> int:
        return self._db.execute("SELECT COUNT(*) FROM demonstrations").fetchone()[0]

    def add(self, demonstration_id: str, feature_names: Sequence[str],
            rows: Sequence[Sequence[str]], labels: Sequence[int]) -> bool:
        """Store a demonstration; return False (and store nothing) if its id is known."""
        cur = self._db.execute(
            "INSERT OR IGNORE INTO demonstrations "
            "(demonstration_id, feature_names, rows, labels) VALUES (?, ?, ?, ?)",
            (demonstration_id, json.dumps(list(feature_names)),
             json.dumps([list(map(str, r)) for r in rows]), json.dumps([int(v) for v in labels])))
        return cur.rowcount == 1

    def __iter__(self) -> Iterator[StoredDemonstration]:
        """Every stored demonstration, in the order it was accepted."""
        cur = self._db.execute(
            "SELECT demonstration_id, feature_names, rows, labels FROM demonstrations ORDER BY seq")
        for demo_id, names, rows, labels in cur.fetchall():
            yield StoredDemonstration(demo_id, tuple(json.loads(names)),
                                      tuple(tuple(r) for r in json.loads(rows)),
                                      tuple(json.loads(labels)))

    def add_answer(self, feature: str, matters: bool) -> None:
        """Store the instructor's answer about ``feature``, after the demonstrations so far."""
        self._db.execute("INSERT INTO answers (after_demonstrations, feature, matters) "
                         "VALUES (?, ?, ?)", (len(self), feature, int(bool(matters))))

    def answers(self) -> list[tuple[int, str, bool]]:
        """(demonstrations stored before it, feature, matters) of every answer, in order."""
        cur = self._db.execute(
            "SELECT after_demonstrations, feature, matters FROM answers ORDER BY seq")
        return [(n, f, bool(m)) for n, f, m in cur.fetchall()]

    def clear(self) -> None:
        """Forget every demonstration and answer (a new teaching session)."""
        self._db.execute("DELETE FROM demonstrations")
        self._db.execute("DELETE FROM answers")

    def close(self) -> None:
        self._db.close()
