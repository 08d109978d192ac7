"""The project file's schema, one migration per version, applied inside one transaction.

A new project is made by migrating an empty database from version 0, so the
path every old file takes to the current version is the path every new file
takes too: there is no separate "create the latest tables" code that could
drift away from the migrations.

Each migration is a list of SQL statements rather than one script because
``sqlite3.Connection.executescript`` commits before it runs, which would break
the one-transaction guarantee.
"""

from __future__ import annotations

import sqlite3
import time
from collections.abc import Callable, Sequence

__all__ = ["APPLICATION_ID", "MIGRATIONS", "SCHEMA_VERSION", "migrate"]

APPLICATION_ID = 0x48695442
"""``PRAGMA application_id`` of every hitab project: the bytes ``HiTB``.

It is what tells a hitab project from any other SQLite file."""

_V1: Sequence[str] = (
    # Version 1: the library and the examples.
    """CREATE TABLE meta (
        key TEXT PRIMARY KEY,
        value TEXT NOT NULL
    )""",
    """CREATE TABLE definitions (
        name TEXT PRIMARY KEY,
        doc TEXT NOT NULL,
        updated REAL NOT NULL
    )""",
    """CREATE TABLE examples (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        hfa TEXT NOT NULL,
        from_state TEXT NOT NULL,
        to_state TEXT NOT NULL,
        features TEXT NOT NULL,
        kind TEXT NOT NULL,
        agent INTEGER NOT NULL,
        tick INTEGER NOT NULL,
        episode INTEGER NOT NULL,
        pair INTEGER NOT NULL,
        created REAL NOT NULL,
        status TEXT NOT NULL
    )""",
    "CREATE INDEX examples_by_state ON examples (hfa, from_state)",
)

_V2: Sequence[str] = (
    # Version 2: nothing is destroyed by accident. Definitions keep every
    # version and are deleted softly, example status changes are logged,
    # learned functions get their own table, and triggers refuse the
    # statements that would destroy an example or a history row.
    "ALTER TABLE definitions ADD COLUMN version INTEGER NOT NULL DEFAULT 1",
    "ALTER TABLE definitions ADD COLUMN deleted INTEGER NOT NULL DEFAULT 0",
    """CREATE TABLE definition_history (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        name TEXT NOT NULL,
        version INTEGER NOT NULL,
        doc TEXT,
        saved REAL NOT NULL,
        UNIQUE (name, version)
    )""",
    # Version 1 kept only the current document of each definition: that is
    # the first version history knows of.
    """INSERT INTO definition_history (name, version, doc, saved)
       SELECT name, 1, doc, updated FROM definitions ORDER BY name""",
    """CREATE TABLE learned (
        hfa TEXT NOT NULL,
        state TEXT NOT NULL,
        doc TEXT NOT NULL,
        examples_digest TEXT NOT NULL,
        updated REAL NOT NULL,
        PRIMARY KEY (hfa, state)
    )""",
    # seq orders "when did this example get its status": recording and every
    # status change take the next number, so undo and redo work as a stack.
    "ALTER TABLE examples ADD COLUMN seq INTEGER NOT NULL DEFAULT 0",
    "UPDATE examples SET seq = id",
    "CREATE INDEX examples_by_status ON examples (hfa, status, seq)",
    "CREATE INDEX examples_by_pair ON examples (pair)",
    "CREATE INDEX examples_by_seq ON examples (seq)",
    """CREATE TABLE status_history (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        example INTEGER NOT NULL REFERENCES examples (id),
        old_status TEXT NOT NULL,
        new_status TEXT NOT NULL,
        changed REAL NOT NULL,
        reason TEXT NOT NULL
    )""",
    "CREATE INDEX status_history_by_example ON status_history (example)",
    """CREATE TRIGGER examples_never_deleted BEFORE DELETE ON examples
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes examples: set their status instead'); END""",
    """CREATE TRIGGER examples_immutable
       BEFORE UPDATE OF id, hfa, from_state, to_state, features, kind, agent, tick,
                        episode, pair, created ON examples
       BEGIN SELECT RAISE(ABORT, 'hitab examples are immutable: only their status changes'); END""",
    """CREATE TRIGGER definition_history_kept BEFORE DELETE ON definition_history
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes library history'); END""",
    """CREATE TRIGGER definition_history_immutable BEFORE UPDATE ON definition_history
       BEGIN SELECT RAISE(ABORT, 'hitab never rewrites library history'); END""",
    """CREATE TRIGGER status_history_kept BEFORE DELETE ON status_history
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes status history'); END""",
    """CREATE TRIGGER status_history_immutable BEFORE UPDATE ON status_history
       BEGIN SELECT RAISE(ABORT, 'hitab never rewrites status history'); END""",
    # Which migrations ran when: provenance for the file itself.
    """CREATE TABLE migrations (
        version INTEGER PRIMARY KEY,
        applied REAL NOT NULL
    )""",
)

_V3: Sequence[str] = (
    # Version 3: whole demonstration episodes, every tick of the trained HFA
    # (its features and the state chosen for that tick), not only the
    # transitions; recorded by a session or imported from a dataset. Like
    # examples, they are never deleted and a tick is never rewritten.
    """CREATE TABLE episodes (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        hfa TEXT NOT NULL,
        agent INTEGER NOT NULL,
        level INTEGER NOT NULL,
        episode INTEGER NOT NULL,
        seed INTEGER,
        columns TEXT NOT NULL,
        states TEXT NOT NULL,
        source TEXT NOT NULL,
        started REAL NOT NULL,
        ended REAL,
        final TEXT
    )""",
    "CREATE INDEX episodes_by_hfa ON episodes (hfa, id)",
    """CREATE TABLE episode_ticks (
        episode INTEGER NOT NULL REFERENCES episodes (id),
        tick INTEGER NOT NULL,
        mode TEXT NOT NULL,
        state TEXT NOT NULL,
        features TEXT NOT NULL,
        PRIMARY KEY (episode, tick)
    )""",
    """CREATE TRIGGER episodes_never_deleted BEFORE DELETE ON episodes
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes recorded episodes'); END""",
    """CREATE TRIGGER episodes_immutable
       BEFORE UPDATE OF id, hfa, agent, level, episode, seed, columns, states, source, started ON episodes
       BEGIN SELECT RAISE(ABORT, 'hitab recorded episodes are immutable: only their end is written'); END""",
    """CREATE TRIGGER episode_ticks_never_deleted BEFORE DELETE ON episode_ticks
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes recorded ticks'); END""",
    """CREATE TRIGGER episode_ticks_immutable BEFORE UPDATE ON episode_ticks
       BEGIN SELECT RAISE(ABORT, 'hitab never rewrites recorded ticks'); END""",
)

_V4: Sequence[str] = (
    # Version 4: which classifier learns each HFA gets a table of its own.
    # Before, it was a meta value under the key "classifier:<HFA>"; those
    # values are carried over and their keys leave meta, so the choice has
    # one place.
    """CREATE TABLE classifiers (
        hfa TEXT PRIMARY KEY,
        classifier TEXT NOT NULL
    )""",
    # substr, not LIKE: LIKE ignores case and reads "_" as a wildcard.
    """INSERT INTO classifiers (hfa, classifier)
       SELECT substr(key, 12), value FROM meta
       WHERE substr(key, 1, 11) = 'classifier:' AND length(key) > 11 ORDER BY key""",
    "DELETE FROM meta WHERE substr(key, 1, 11) = 'classifier:' AND length(key) > 11",
)

_V5: Sequence[str] = (
    # Version 5: which lesson an example was recorded in, when it is not its
    # own HFA's: a correction made in a sub-HFA at fault while its parent was
    # tested. NULL for every example before (each was recorded in its own
    # HFA's lesson). It is as immutable as the rest of the example.
    "ALTER TABLE examples ADD COLUMN lesson TEXT",
    "CREATE INDEX examples_by_lesson ON examples (lesson, status, seq)",
    "DROP TRIGGER examples_immutable",
    """CREATE TRIGGER examples_immutable
       BEFORE UPDATE OF id, hfa, from_state, to_state, features, kind, agent, tick,
                        episode, pair, created, lesson ON examples
       BEGIN SELECT RAISE(ABORT, 'hitab examples are immutable: only their status changes'); END""",
)

Migration = Sequence[str] | Callable[[sqlite3.Connection], None]

MIGRATIONS: dict[int, Migration] = {1: _V1, 2: _V2, 3: _V3, 4: _V4, 5: _V5}
"""``MIGRATIONS[n]`` turns a version ``n - 1`` file into a version ``n`` file."""

SCHEMA_VERSION = max(MIGRATIONS)
"""The schema version this hitab writes; files up to this version can be opened."""


def migrate(db: sqlite3.Connection, from_version: int) -> None:
    """Bring ``db`` from ``from_version`` to ``SCHEMA_VERSION``; the caller owns the transaction.

    The caller has begun a write transaction and commits it afterwards, so a
    crash or an error part-way leaves the file at its old version, untouched.
    """
    if not db.in_transaction:
        raise RuntimeError("migrate() must run inside the caller's write transaction")
    now = time.time()
    for version in range(from_version + 1, SCHEMA_VERSION + 1):
        step = MIGRATIONS[version]
        if callable(step):
            step(db)
        else:
            for statement in step:
                db.execute(statement)
    applied = [(v, now) for v in range(from_version + 1, SCHEMA_VERSION + 1)]
    if from_version < 2:
        # The migrations table is new: the versions that ran before it
        # existed are recorded with their time unknown (0).
        applied = [(v, 0.0) for v in range(1, from_version + 1)] + applied
    db.executemany("INSERT INTO migrations (version, applied) VALUES (?, ?)", applied)
    # PRAGMA values cannot be bound as parameters; this one is an int we own.
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION:d}")
