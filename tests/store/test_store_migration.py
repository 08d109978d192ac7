"""Older project files are migrated to the current schema in one transaction, losing nothing."""

from __future__ import annotations

import hashlib
import json
import sqlite3
from pathlib import Path

import pytest

from hitab.errors import StoreError
from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.store import _files, _schema
from hitab.store.project import APPLICATION_ID, SCHEMA_VERSION, Project

# Schema version 1 exactly as hitab wrote it, frozen here on purpose: the test
# must not follow later edits of the migrations.
V1 = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE definitions (name TEXT PRIMARY KEY, doc TEXT NOT NULL, updated REAL NOT NULL);
CREATE TABLE examples (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    hfa TEXT NOT NULL, from_state TEXT NOT NULL, to_state TEXT NOT NULL,
    features TEXT NOT NULL, kind TEXT NOT NULL,
    agent INTEGER NOT NULL, tick INTEGER NOT NULL, episode INTEGER NOT NULL,
    pair INTEGER NOT NULL, created REAL NOT NULL, status TEXT NOT NULL
);
CREATE INDEX examples_by_state ON examples (hfa, from_state);
"""


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def make_v1(path: Path) -> None:
    """A version-1 project with a scenario, two definitions and three pairs, one undone."""
    db = sqlite3.connect(path, isolation_level=None)
    db.execute("PRAGMA journal_mode = WAL")
    db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
    db.executescript(V1)
    db.execute("INSERT INTO meta VALUES ('scenario', 'line')")
    db.execute("INSERT INTO definitions VALUES ('seek', ?, 100.0)", (json.dumps({"v": 1}),))
    db.execute("INSERT INTO definitions VALUES ('flee', ?, 101.0)", (json.dumps({"v": 2}),))
    rows = []
    for p in range(1, 4):
        status = "undone" if p == 3 else "active"
        f = json.dumps({"x": float(p), "gap": None})
        rows += [
            ("h", "start", "go", f, "demonstration", 0, p, 0, p, 1000.0 + p, status),
            ("h", "go", "go", f, "default", 0, p, 0, p, 1000.0 + p, status),
        ]
    db.executemany(
        "INSERT INTO examples (hfa, from_state, to_state, features, kind, agent, tick, episode,"
        " pair, created, status) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        rows,
    )
    db.execute("PRAGMA user_version = 1")
    db.close()


def test_version_1_is_migrated_to_current(tmp_path: Path) -> None:
    p = tmp_path / "old.hitab"
    make_v1(p)
    with Project.open(p) as project:
        assert project.schema_version == SCHEMA_VERSION
        assert project.meta("scenario") == "line"
        assert project.definitions() == {"flee": {"v": 2}, "seek": {"v": 1}}
        assert [v.version for v in project.definition_history("seek")] == [1]
        every = project.examples(statuses=None)
        assert [e.id for e in every] == [1, 2, 3, 4, 5, 6]
        assert [e.pair for e in every] == [1, 1, 2, 2, 3, 3]
        assert every[0].kind is ExampleKind.DEMONSTRATION and every[1].is_default
        assert [e.status for e in every].count(ExampleStatus.UNDONE) == 2
        assert every[0].created == 1001.0 and every[0].features["x"] == 1.0
        assert project.count() == 4
        # The old examples take part in undo/redo like new ones.
        assert [e.id for e in project.last_pair("h")] == [3, 4]
        assert [e.id for e in project.last_pair("h", status=ExampleStatus.UNDONE)] == [5, 6]
        new = project.add_examples([Example("h", "start", "go", {"x": 9.0})])
        assert new[0].id == 7 and new[0].pair == 4
        assert project.integrity_check() == []
    db = sqlite3.connect(p)
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    applied = db.execute("SELECT version, applied FROM migrations ORDER BY version").fetchall()
    assert [v for v, _ in applied] == list(range(1, SCHEMA_VERSION + 1))
    assert applied[0][1] == 0.0 and applied[-1][1] > 0  # version 1's time is unknown
    # The new safeguards hold for migrated files too.
    with pytest.raises(sqlite3.IntegrityError, match="never deletes examples"):
        db.execute("DELETE FROM examples WHERE id = 1")
    db.close()


def test_migrated_and_new_files_have_the_same_schema(tmp_path: Path) -> None:
    old, new = tmp_path / "old.hitab", tmp_path / "new.hitab"
    make_v1(old)
    Project.open(old).close()
    Project.create(new).close()

    def schema(path: Path) -> dict[str, object]:
        """Tables' columns, indexes' columns and triggers: the structure, not the SQL's spacing."""
        db = sqlite3.connect(path)
        try:
            out: dict[str, object] = {}
            for kind, name in db.execute("SELECT type, name FROM sqlite_master ORDER BY name"):
                if kind == "table":
                    out[name] = db.execute(f"PRAGMA table_info({name})").fetchall()
                elif kind == "index":
                    out[name] = db.execute(f"PRAGMA index_info({name})").fetchall()
                else:
                    out[name] = kind
            return out
        finally:
            db.close()

    assert schema(old) == schema(new)


def test_a_failing_migration_leaves_version_1_untouched(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    p = tmp_path / "old.hitab"
    make_v1(p)
    before = sha(p)
    broken = [*_schema.MIGRATIONS[2], "INSERT INTO no_such_table VALUES (1)"]
    monkeypatch.setitem(_schema.MIGRATIONS, 2, broken)
    with pytest.raises(
        StoreError, match=rf"could not be upgraded from schema version 1 to {SCHEMA_VERSION} .* left at version 1"
    ):
        Project.open(p)
    assert sha(p) == before
    db = sqlite3.connect(p)
    assert db.execute("PRAGMA user_version").fetchone()[0] == 1
    tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    assert "status_history" not in tables  # the first statements were rolled back too
    assert db.execute("SELECT count(*) FROM examples").fetchone()[0] == 6
    db.close()
    monkeypatch.undo()
    with Project.open(p) as project:  # and the real migration still works afterwards
        assert project.count(statuses=None) == 6


def test_an_upgrade_that_finds_the_work_done_does_nothing(tmp_path: Path) -> None:
    """Two processes may both read version 1; the one that gets the write lock second
    reads the version again under the lock and finds the file already upgraded."""
    p = tmp_path / "old.hitab"
    make_v1(p)
    first, second = Project.open(p, check=False), None
    try:
        # The second process, having read version 1 before the first upgraded:
        db = sqlite3.connect(p, isolation_level=None)
        _files.upgrade(p, db)
        db.close()
        second = Project.open(p)
        assert second.count(statuses=None) == first.count(statuses=None) == 6
    finally:
        first.close()
        if second is not None:
            second.close()


def test_read_only_opening_does_not_migrate(tmp_path: Path) -> None:
    p = tmp_path / "old.hitab"
    make_v1(p)
    before = sha(p)
    with pytest.raises(StoreError, match="open it once without readonly=True to upgrade it"):
        Project.open(p, readonly=True)
    assert sha(p) == before


def test_every_version_has_a_migration() -> None:
    assert sorted(_schema.MIGRATIONS) == list(range(1, SCHEMA_VERSION + 1))


V3_DUMP = Path(__file__).with_name("data") / "project-v3.sql"


def make_v3(path: Path) -> None:
    """The schema-3 project of ``data/project-v3.sql``: three HFAs, two with a classifier chosen."""
    db = sqlite3.connect(path, isolation_level=None)
    db.execute("PRAGMA journal_mode = WAL")
    db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
    db.executescript(V3_DUMP.read_text())
    db.execute("PRAGMA user_version = 3")
    db.close()


def test_version_3_classifier_choices_move_to_their_own_table(tmp_path: Path) -> None:
    p = tmp_path / "v3.hitab"
    make_v3(p)
    db = sqlite3.connect(p)
    assert db.execute("SELECT key, value FROM meta WHERE key LIKE 'classifier:%' ORDER BY key").fetchall() == [
        ("classifier:bounce", "knn"), ("classifier:drift", "oc1")]
    db.close()
    with Project.open(p) as project:
        assert project.schema_version == SCHEMA_VERSION
        assert project.classifier("bounce") == "knn" and project.classifier("drift") == "oc1"
        assert project.classifier("plain") is None
        assert project.classifiers() == {"bounce": "knn", "drift": "oc1"}
        assert project.meta("classifier:bounce") is None and project.meta("basics") == "line"
        assert project.count(statuses=None) == 8
    db = sqlite3.connect(p)
    assert db.execute("SELECT key FROM meta ORDER BY key").fetchall() == [("basics",)]
    db.close()


def test_a_migrated_session_learns_each_hfa_with_its_choice(tmp_path: Path) -> None:
    import hitab.model as m
    from hitab.teach import Session

    p = tmp_path / "v3.hitab"
    make_v3(p)
    with Session(Project.open(p), m.LineWorld(1, start=[5.0])) as s:
        assert [s.classifier_for(h) for h in ("bounce", "drift", "plain")] == ["knn", "oc1", "c45"]
        # What was learned under schema 3 is what the carried choices learn: nothing to relearn.
        report = s.learn("bounce")
        assert report.learned == [] and sorted(report.unchanged) == ["left", "right", "start"]
        assert s.learn("drift").learned == []


def test_only_keys_hitab_wrote_are_carried(tmp_path: Path) -> None:
    p = tmp_path / "v3.hitab"
    make_v3(p)
    db = sqlite3.connect(p, isolation_level=None)
    # Case matters, and a key with no HFA after the colon names no HFA.
    db.executemany("INSERT INTO meta VALUES (?, ?)", [("Classifier:bounce", "svm"), ("classifier:", "svm"),
                                                      ("classifierXbounce", "svm")])
    db.close()
    with Project.open(p) as project:
        assert project.classifiers() == {"bounce": "knn", "drift": "oc1"}
        assert [project.meta(k) for k in ("Classifier:bounce", "classifier:", "classifierXbounce")] == ["svm"] * 3


def test_migrated_version_3_and_new_files_have_the_same_schema(tmp_path: Path) -> None:
    old, new = tmp_path / "old.hitab", tmp_path / "new.hitab"
    make_v3(old)
    Project.open(old).close()
    Project.create(new).close()

    def structure(path: Path) -> list[tuple[str, str, object]]:
        db = sqlite3.connect(path)
        try:
            rows = db.execute("SELECT type, name FROM sqlite_master ORDER BY name").fetchall()
            return [(k, n, db.execute(f"PRAGMA {'table_info' if k == 'table' else 'index_info'}({n})").fetchall()
                     if k in ("table", "index") else None) for k, n in rows]
        finally:
            db.close()

    assert structure(old) == structure(new)


def test_examples_of_a_version_4_file_have_no_lesson_and_new_ones_keep_theirs(tmp_path: Path) -> None:
    """Version 5 records which lesson a correction in a sub-HFA came from; older examples are their own HFA's."""
    p = tmp_path / "v4.hitab"
    make_v1(p)
    db = sqlite3.connect(p, isolation_level=None)
    db.execute("BEGIN IMMEDIATE")
    for version in (2, 3, 4):  # the file as hitab wrote version 4, before lessons were recorded
        step = _schema.MIGRATIONS[version]
        assert not callable(step)
        for statement in step:
            db.execute(statement)
    db.execute("INSERT INTO migrations (version, applied) VALUES (1, 0), (2, 0), (3, 0), (4, 0)")
    db.execute("PRAGMA user_version = 4")
    db.execute("COMMIT")
    assert "lesson" not in [r[1] for r in db.execute("PRAGMA table_info(examples)")]
    db.close()
    with Project.open(p) as project:
        assert project.schema_version == SCHEMA_VERSION >= 5
        old = project.examples(statuses=None)
        assert len(old) == 6 and {e.lesson for e in old} == {None} and {e.taught_in for e in old} == {"h"}
        # A correction of sub-HFA "g" made while "h" was tested: stored in g, from h's lesson.
        pair = project.add_examples([
            Example("g", "start", "go", {"x": 1.0}, ExampleKind.CORRECTION, lesson="h"),
            Example("g", "go", "go", {"x": 1.0}, ExampleKind.DEFAULT, lesson="h"),
        ])
        mine = project.add_examples([Example("g", "start", "go", {"x": 2.0}, lesson="g")])
        assert [e.lesson for e in project.examples("g")] == ["h", "h", None]  # its own lesson is stored as none
        assert mine[0].lesson is None and mine[0].taught_in == "g"
        # Undo in h's lesson takes back the pair that went to g; in g's own lesson, g's own example.
        assert [e.id for e in project.last_pair("h", lesson=True)] == [e.id for e in pair]
        assert [e.id for e in project.last_pair("h")] == [3, 4]
        assert [e.id for e in project.last_pair("g", lesson=True)] == [mine[0].id]
    db = sqlite3.connect(p)
    with pytest.raises(sqlite3.DatabaseError, match="immutable"):
        db.execute("UPDATE examples SET lesson = 'other' WHERE id = 1")
    assert db.execute("SELECT version FROM migrations ORDER BY version").fetchall()[-1] == (SCHEMA_VERSION,)
    db.close()
