"""
Durable storage of the teaching session (SQLite, standard library only).

The learner node writes every demonstration it accepts, every question the robot asks
(so a question id is never given to another question), every answer of the instructor,
and every retraction or restoration, before it counts, so a
restarted learner replays the same record in the same order and rebuilds the same model.
Nothing is ever deleted but by :meth:`DemonstrationStore.clear` (a new session): a
retraction is a record of its own, so the audit trail survives and a replay gives the
same model. Demonstration ids are unique: storing an id twice is a no-op, which is what
makes a demonstration delivered twice count once.

The ``meta`` table keeps the node's counters: the last model revision published and what
that model was (:meth:`DemonstrationStore.model_revision`), so revisions never repeat
across restarts; :meth:`DemonstrationStore.clear` keeps it (a new session's revisions go
on counting).

Schema version 2 (``PRAGMA user_version``); a version-1 file (demonstrations without
blocks and places, answers as (feature, matters)) is migrated in place when opened, and
a file without ``meta`` gets it.
"""
from __future__ import annotations

from dataclasses import dataclass
import json
from pathlib import Path
import sqlite3
from typing import Iterator, Sequence

SCHEMA_VERSION = 2

_SCHEMA = """
CREATE TABLE IF NOT EXISTS demonstrations (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    demonstration_id TEXT NOT NULL UNIQUE,
    feature_names TEXT NOT NULL,   -- JSON list of str
    rows TEXT NOT NULL,            -- JSON list of lists of str
    labels TEXT NOT NULL,          -- JSON list of 0/1
    blocks TEXT,                   -- JSON list of str (each instance's block), or NULL
    places TEXT,                   -- JSON list of str (each instance's place), or NULL
    instructor TEXT NOT NULL DEFAULT '',
    scene_id TEXT NOT NULL DEFAULT ''
);
CREATE TABLE IF NOT EXISTS answers (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    after_demonstrations INTEGER NOT NULL,  -- how many demonstrations were stored then
    feature TEXT NOT NULL DEFAULT '',       -- a feature question's feature
    matters INTEGER,                        -- version 1 only
    kind TEXT NOT NULL DEFAULT 'feature',   -- 'feature' or 'placement'
    demonstration_id TEXT NOT NULL DEFAULT '',  -- a placement question's placement
    block_id TEXT NOT NULL DEFAULT '',
    answer TEXT NOT NULL DEFAULT '',        -- yes, no, mistake, intended, skip
    question_id TEXT NOT NULL DEFAULT ''
);
CREATE TABLE IF NOT EXISTS questions (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    question_id TEXT NOT NULL UNIQUE,
    kind TEXT NOT NULL,                     -- 'feature' or 'placement'
    feature TEXT NOT NULL DEFAULT '',
    demonstration_id TEXT NOT NULL DEFAULT '',
    block_id TEXT NOT NULL DEFAULT ''
);
CREATE TABLE IF NOT EXISTS retractions (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    demonstration_id TEXT NOT NULL,
    block_id TEXT NOT NULL DEFAULT '',      -- '' for the whole demonstration
    retracted INTEGER NOT NULL              -- 1 retracted, 0 restored
);
CREATE TABLE IF NOT EXISTS meta (
    key TEXT PRIMARY KEY,
    value TEXT NOT NULL                     -- JSON
)
"""


@dataclass(frozen=True)
class StoredDemonstration:
    demonstration_id: str
    feature_names: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    labels: tuple[int, ...]
    blocks: tuple[str, ...] | None = None
    places: tuple[str, ...] | None = None
    instructor: str = ""
    scene_id: str = ""


class AboutSubject:
    """
    What a question, or an answer to one, is about: its ``subject``.

    For the records with the fields ``kind`` ("feature" or "placement"), ``feature``,
    ``demonstration_id`` and ``block_id``: the question, its stored record, the answer.
    """

    @property
    def subject(self) -> tuple[str, ...]:
        """Return (feature,) for a feature question, (demonstration id, block id) else."""
        return ((self.feature,) if self.kind == "feature"
                else (self.demonstration_id, self.block_id))


@dataclass(frozen=True)
class StoredQuestion(AboutSubject):
    """A question the robot asked, under the id it was asked with."""

    question_id: str
    kind: str
    feature: str = ""
    demonstration_id: str = ""
    block_id: str = ""


@dataclass(frozen=True)
class StoredAnswer(AboutSubject):
    """An answer: after how many stored demonstrations, to which question, and what."""

    after_demonstrations: int
    question_id: str
    kind: str                 # "feature" or "placement"
    answer: str               # yes, no (feature); mistake, intended (placement); skip
    feature: str = ""
    demonstration_id: str = ""
    block_id: str = ""


@dataclass(frozen=True)
class StoredRetraction:
    demonstration_id: str
    block_id: str             # "" for the whole demonstration
    retracted: bool           # False: restored


class DemonstrationStore:
    """
    Append-only, de-duplicating store of a teaching session.

    ``path`` is a file name, or ``":memory:"`` for a store that lives as long as the
    object (no persistence).
    """

    def __init__(self, path: str | Path = ":memory:"):
        self.path = str(path)
        if self.path != ":memory:":
            Path(self.path).expanduser().parent.mkdir(parents=True, exist_ok=True)
            self.path = str(Path(self.path).expanduser())
        # isolation_level=None: autocommit; each write is its own transaction.
        self._db = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False)
        self._db.execute("PRAGMA journal_mode=WAL" if self.path != ":memory:"
                         else "PRAGMA journal_mode=MEMORY")
        # NORMAL, not FULL: no fsync per write (FULL's ~2 ms were most of the learner's
        # step, results/speed/graph.md). In WAL mode this loses nothing when the learner
        # process dies (SIGKILL included); sqlite.org's PRAGMA synchronous documentation:
        # "WAL mode is always consistent with synchronous=NORMAL, but WAL mode does lose
        # durability. A transaction committed in WAL mode with synchronous=NORMAL might
        # roll back following a power loss or system crash. Transactions are durable
        # across application crashes regardless of the synchronous setting or journal
        # mode." So only a power cut or OS crash may drop the last writes, never corrupt.
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._migrate()

    def _migrate(self) -> None:
        """Create the tables, or bring a version-1 file up to version 2."""
        version = self._db.execute("PRAGMA user_version").fetchone()[0]
        old = {r[0] for r in self._db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if version < SCHEMA_VERSION and "demonstrations" in old:
            columns = {r[1] for r in self._db.execute("PRAGMA table_info(demonstrations)")}
            for name, kind in (("blocks", "TEXT"), ("places", "TEXT"),
                               ("instructor", "TEXT NOT NULL DEFAULT ''"),
                               ("scene_id", "TEXT NOT NULL DEFAULT ''")):
                if name not in columns:
                    self._db.execute(f"ALTER TABLE demonstrations ADD COLUMN {name} {kind}")
        if version < SCHEMA_VERSION and "answers" in old:
            columns = {r[1] for r in self._db.execute("PRAGMA table_info(answers)")}
            for name, kind in (("kind", "TEXT NOT NULL DEFAULT 'feature'"),
                               ("demonstration_id", "TEXT NOT NULL DEFAULT ''"),
                               ("block_id", "TEXT NOT NULL DEFAULT ''"),
                               ("answer", "TEXT NOT NULL DEFAULT ''"),
                               ("question_id", "TEXT NOT NULL DEFAULT ''")):
                if name not in columns:
                    self._db.execute(f"ALTER TABLE answers ADD COLUMN {name} {kind}")
            self._db.execute("UPDATE answers SET answer = CASE matters WHEN 1 THEN 'yes' "
                             "ELSE 'no' END WHERE answer = ''")
        self._db.executescript(_SCHEMA)
        self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    # ------------------------------------------------------------------ demonstrations
    def __contains__(self, demonstration_id: str) -> bool:
        cur = self._db.execute("SELECT 1 FROM demonstrations WHERE demonstration_id = ?",
                               (demonstration_id,))
        return cur.fetchone() is not None

    def __len__(self) -> int:
        return self._db.execute("SELECT COUNT(*) FROM demonstrations").fetchone()[0]

    def add(self, demonstration_id: str, feature_names: Sequence[str],
            rows: Sequence[Sequence[str]], labels: Sequence[int], *,
            blocks: Sequence[str] | None = None, places: Sequence[str] | None = None,
            instructor: str = "", scene_id: str = "") -> bool:
        """Store a demonstration; return False (and store nothing) if its id is known."""
        cur = self._db.execute(
            "INSERT OR IGNORE INTO demonstrations (demonstration_id, feature_names, rows, "
            "labels, blocks, places, instructor, scene_id) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
            (demonstration_id, json.dumps(list(feature_names)),
             json.dumps([list(map(str, r)) for r in rows]), json.dumps([int(v) for v in labels]),
             None if blocks is None else json.dumps(list(map(str, blocks))),
             None if places is None else json.dumps(list(map(str, places))),
             instructor, scene_id))
        return cur.rowcount == 1

    def __iter__(self) -> Iterator[StoredDemonstration]:
        """
        Every stored demonstration, in the order it was accepted.

        Read from the cursor as iterated, not fetched all at once: the store keeps every
        retracted demonstration too, so holding the whole store's JSON made the peak
        memory of every replay grow with it (the learner's RSS over the soak). Do not
        write to the store while iterating it.
        """
        yield from map(_demonstration, self._db.execute(
            f"SELECT {_DEMONSTRATION_COLUMNS} FROM demonstrations ORDER BY seq"))

    def outlines(self) -> Iterator[StoredDemonstration]:
        """
        Every stored demonstration, as iterating the store gives it, without rows.

        The feature names and the rows are empty: what is left says who placed which block
        where, which is what a history needs. The rows are most of a demonstration's JSON.
        The learner's history, published after every update, read them all to use none:
        21 ms a history with 400 stored, against 11.5 ms without them (in-process).
        """
        yield from map(_demonstration, self._db.execute(
            f"SELECT {_OUTLINE_COLUMNS} FROM demonstrations ORDER BY seq"))

    def ids(self) -> list[str]:
        """Every stored demonstration's id, in the order it was accepted (no rows read)."""
        cur = self._db.execute("SELECT demonstration_id FROM demonstrations ORDER BY seq")
        return [row[0] for row in cur]

    def first(self) -> StoredDemonstration | None:
        """Return the earliest accepted demonstration (None when none is stored)."""
        row = self._db.execute(f"SELECT {_DEMONSTRATION_COLUMNS} FROM demonstrations "
                               "ORDER BY seq LIMIT 1").fetchone()
        return None if row is None else _demonstration(row)

    def demonstration_of_scene(self, scene_id: str) -> str | None:
        """Return the id of the stored demonstration of scene ``scene_id`` (None: none)."""
        row = self._db.execute("SELECT demonstration_id FROM demonstrations WHERE scene_id = ? "
                               "ORDER BY seq LIMIT 1", (scene_id,)).fetchone()
        return None if row is None else row[0]

    def get(self, demonstration_id: str) -> StoredDemonstration | None:
        """Return the demonstration stored under ``demonstration_id`` (None if unknown)."""
        row = self._db.execute(f"SELECT {_DEMONSTRATION_COLUMNS} FROM demonstrations "
                               "WHERE demonstration_id = ?", (demonstration_id,)).fetchone()
        return None if row is None else _demonstration(row)

    # ------------------------------------------------------------------ answers
    def add_answer(self, question_id: str, kind: str, answer: str, *, feature: str = "",
                   demonstration_id: str = "", block_id: str = "") -> StoredAnswer:
        """Store an answer, after the demonstrations so far; return it."""
        record = StoredAnswer(len(self), question_id, kind, answer, feature,
                              demonstration_id, block_id)
        # matters: kept filled, a version-1 file declares it NOT NULL
        self._db.execute(
            "INSERT INTO answers (after_demonstrations, question_id, kind, answer, feature, "
            "demonstration_id, block_id, matters) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
            (record.after_demonstrations, question_id, kind, answer, feature,
             demonstration_id, block_id, int(answer == "yes")))
        return record

    def answers(self) -> list[StoredAnswer]:
        """Every answer, in order."""
        cur = self._db.execute(
            "SELECT after_demonstrations, question_id, kind, answer, feature, demonstration_id, "
            "block_id FROM answers ORDER BY seq")
        return [StoredAnswer(*row) for row in cur.fetchall()]

    # ------------------------------------------------------------------ questions
    def add_question(self, kind: str, *, feature: str = "", demonstration_id: str = "",
                     block_id: str = "") -> StoredQuestion:
        """Record a question the robot asks under the next id, ``question-NNN``."""
        n = self._db.execute("SELECT COUNT(*) FROM questions").fetchone()[0]
        record = StoredQuestion(f"question-{n + 1:03d}", kind, feature, demonstration_id,
                                block_id)
        self._db.execute("INSERT INTO questions (question_id, kind, feature, demonstration_id, "
                         "block_id) VALUES (?, ?, ?, ?, ?)",
                         (record.question_id, kind, feature, demonstration_id, block_id))
        return record

    def questions(self) -> list[StoredQuestion]:
        """Every question asked, in order."""
        cur = self._db.execute("SELECT question_id, kind, feature, demonstration_id, block_id "
                               "FROM questions ORDER BY seq")
        return [StoredQuestion(*row) for row in cur.fetchall()]

    # ------------------------------------------------------------------ retractions
    def add_retraction(self, demonstration_id: str, block_id: str, retracted: bool) -> None:
        """
        Record that a demonstration or one placement of it was retracted, or restored.

        ``block_id`` "" stands for the whole demonstration.
        """
        self._db.execute("INSERT INTO retractions (demonstration_id, block_id, retracted) "
                         "VALUES (?, ?, ?)", (demonstration_id, block_id, int(retracted)))

    def retractions(self) -> list[StoredRetraction]:
        """Every retraction and restoration, in order (the audit trail)."""
        cur = self._db.execute("SELECT demonstration_id, block_id, retracted FROM retractions "
                               "ORDER BY seq")
        return [StoredRetraction(d, b, bool(r)) for d, b, r in cur.fetchall()]

    def retracted(self) -> set[tuple[str, str]]:
        """Return what is retracted now: (demonstration id, block id or "") pairs."""
        now: dict[tuple[str, str], bool] = {}
        for r in self.retractions():
            now[(r.demonstration_id, r.block_id)] = r.retracted
        return {key for key, on in now.items() if on}

    # ------------------------------------------------------------------ model revisions
    def model_revision(self) -> tuple[int, object]:
        """Return the last model revision published and the model's fingerprint (0, None)."""
        row = self._db.execute("SELECT value FROM meta WHERE key = 'model_revision'").fetchone()
        if row is None:
            return 0, None
        saved = json.loads(row[0])
        return int(saved["revision"]), saved.get("fingerprint")

    def set_model_revision(self, revision: int, fingerprint: object) -> None:
        """Record that model ``revision`` is published (``fingerprint``: JSON data)."""
        self._db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES ('model_revision', ?)",
                         (json.dumps({"revision": int(revision), "fingerprint": fingerprint}),))

    def clear(self) -> None:
        """Forget everything (a new teaching session)."""
        for table in ("demonstrations", "questions", "answers", "retractions"):
            self._db.execute(f"DELETE FROM {table}")

    def close(self) -> None:
        self._db.close()


# What _demonstration reads, in its order.
_DEMONSTRATION_COLUMNS = ("demonstration_id, feature_names, rows, labels, blocks, places, "
                          "instructor, scene_id")
# The same with empty lists read in place of the feature names and the rows.
_OUTLINE_COLUMNS = _DEMONSTRATION_COLUMNS.replace("feature_names, rows", "'[]', '[]'")


def _demonstration(row: tuple) -> StoredDemonstration:
    """Build a demonstration from its stored row (the columns _DEMONSTRATION_COLUMNS names)."""
    demo_id, names, rows, labels, blocks, places, instructor, scene = row
    return StoredDemonstration(
        demo_id, tuple(json.loads(names)), tuple(tuple(r) for r in json.loads(rows)),
        tuple(json.loads(labels)), None if blocks is None else tuple(json.loads(blocks)),
        None if places is None else tuple(json.loads(places)), instructor, scene)


def without_retracted(d, retracted: set[tuple[str, str]]):
    """
    (rows, labels, blocks, places) of ``d`` without its retracted placements.

    ``d`` is a stored or a received demonstration (anything with ``demonstration_id``,
    ``rows``, ``labels``, ``blocks`` and ``places``); ``retracted`` holds (demonstration
    id, block id) pairs, block id "" for a whole demonstration. None when nothing of it
    is left. The learner's replay (:mod:`pbd_learner.learning_session`) and the proposer's mirror
    of it (:mod:`pbd_sim.nodes.learned_demonstrations`) both leave out what this leaves
    out. Here, not in the session, so that the proposer needs no strategy imports.
    """
    if (d.demonstration_id, "") in retracted:
        return None
    keep = [i for i in range(len(d.rows))
            if d.blocks is None or (d.demonstration_id, d.blocks[i]) not in retracted]
    if not keep:
        return None
    pick = lambda seq: None if seq is None else [seq[i] for i in keep]  # noqa: E731
    return [d.rows[i] for i in keep], [d.labels[i] for i in keep], pick(d.blocks), pick(d.places)
