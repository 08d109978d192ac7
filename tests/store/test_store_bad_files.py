"""Every kind of bad file gives a clear StoreError and is left byte for byte as it was."""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import sqlite3
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from hitab.errors import StoreError
from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.store.project import APPLICATION_ID, SCHEMA_VERSION, Project


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def pair(i: int, width: int = 3) -> list[Example]:
    f = {f"f{k}": float(i * k) for k in range(width)}
    return [
        Example("h", "start", "go", f, tick=i),
        Example("h", "go", "go", f, kind=ExampleKind.DEFAULT, tick=i),
    ]


def make_project(path: Path, pairs: int = 5) -> None:
    with Project.create(path) as p:
        for i in range(pairs):
            p.add_examples(pair(i))
        p.put_definition("walk", {"states": ["start", "go"]})


def refused(path: Path, match: str, **kw: object) -> StoreError:
    """Opening ``path`` raises a StoreError matching ``match`` and leaves the file as it was."""
    before = sha(path)
    with pytest.raises(StoreError, match=match) as info:
        Project.open(path, **kw)  # type: ignore[arg-type]
    assert sha(path) == before, "the file changed"
    assert info.value.file == str(path)
    assert str(path) in str(info.value)
    return info.value


# --- not a hitab project --------------------------------------------------------


def test_random_bytes(tmp_path: Path) -> None:
    p = tmp_path / "noise.hitab"
    p.write_bytes(os.urandom(10_000))
    refused(p, r"not a hitab project \(it is not an SQLite database\)")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["noise.hitab"], "left side files"


def test_text_file(tmp_path: Path) -> None:
    p = tmp_path / "notes.txt"
    p.write_text("hfa,from_state,to_state\nh,start,go\n")
    err = refused(p, r"not a hitab project \(it is a text file\)")
    assert "give a new file name to create a project" in str(err)


def test_empty_file(tmp_path: Path) -> None:
    p = tmp_path / "empty.hitab"
    p.touch()
    refused(p, r"not a hitab project \(it is an empty file\)")
    refused(p, "empty file", readonly=True)


def test_empty_sqlite_database_made_by_something_else(tmp_path: Path) -> None:
    p = tmp_path / "other.db"
    db = sqlite3.connect(p)
    db.execute("VACUUM")  # writes a header: a valid, empty database
    db.close()
    assert p.stat().st_size > 0
    refused(p, r"not a hitab project \(it is an empty SQLite database\)")


@pytest.mark.parametrize("journal", ["delete", "wal"])
def test_sqlite_database_of_another_program(tmp_path: Path, journal: str) -> None:
    p = tmp_path / "other.db"
    db = sqlite3.connect(p)
    db.execute(f"PRAGMA journal_mode = {journal}")
    db.execute("CREATE TABLE examples (id INTEGER PRIMARY KEY, x TEXT)")
    db.execute("INSERT INTO examples (x) VALUES ('theirs')")
    db.commit()
    db.close()
    refused(p, r"not a hitab project \(it is an SQLite database made by another program\)")
    # Still theirs, unchanged in content and in journal mode.
    db = sqlite3.connect(p)
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == journal
    assert db.execute("SELECT x FROM examples").fetchall() == [("theirs",)]
    db.close()


def test_sqlite_database_of_another_application(tmp_path: Path) -> None:
    p = tmp_path / "other.db"
    db = sqlite3.connect(p)
    db.execute("PRAGMA application_id = 1234")
    db.execute("CREATE TABLE t (x)")
    db.commit()
    db.close()
    refused(p, r"another application, id 0x4d2")


def test_folder(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match="is a folder"):
        Project.open(tmp_path)


def test_missing_file_without_create(tmp_path: Path) -> None:
    p = tmp_path / "missing.hitab"
    with pytest.raises(StoreError, match="does not exist"):
        Project.open(p, create=False)
    with pytest.raises(StoreError, match="does not exist"):
        Project.open(p, readonly=True)
    assert not p.exists()


def test_create_refuses_an_existing_file(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    make_project(p)
    before = sha(p)
    with pytest.raises(StoreError, match="already exists"):
        Project.create(p)
    assert sha(p) == before
    text = tmp_path / "t.txt"
    text.write_text("mine")
    with pytest.raises(StoreError, match="already exists"):
        Project.create(text)
    assert text.read_text() == "mine"


# --- schema versions -----------------------------------------------------------


def test_newer_schema(tmp_path: Path) -> None:
    p = tmp_path / "future.hitab"
    make_project(p)
    db = sqlite3.connect(p)
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    db.commit()
    db.close()
    err = refused(
        p,
        rf"schema version {SCHEMA_VERSION + 1}, but this hitab supports versions up to "
        rf"{SCHEMA_VERSION}: upgrade hitab",
    )
    assert "left untouched" in str(err)
    refused(p, "upgrade hitab", readonly=True)


def test_hitab_id_without_schema(tmp_path: Path) -> None:
    p = tmp_path / "odd.hitab"
    db = sqlite3.connect(p)
    db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
    db.commit()
    db.close()
    refused(p, "no schema version")


# --- locks ------------------------------------------------------------------------

_HOLDER = """
import sqlite3, sys
db = sqlite3.connect(sys.argv[1], isolation_level=None)
if sys.argv[2] == "exclusive":
    # Keeps every other connection out, readers too, until this process ends.
    db.execute("PRAGMA locking_mode = EXCLUSIVE")
    db.execute("BEGIN EXCLUSIVE")
else:
    db.execute("BEGIN IMMEDIATE")  # holds the write lock; WAL readers still read
print("locked", flush=True)
sys.stdin.read()  # until the test closes our stdin
db.execute("ROLLBACK")
"""


@contextlib.contextmanager
def held(path: Path, how: str) -> Iterator[None]:
    """Another process holding a lock on ``path`` while the block runs."""
    proc = subprocess.Popen(
        [sys.executable, "-c", _HOLDER, str(path), how],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline() == "locked\n"
        yield
    finally:
        assert proc.stdin is not None
        proc.stdin.close()
        proc.wait(timeout=10)


def test_locked_exclusively_by_another_process(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    make_project(p)
    with held(p, "exclusive"):
        err = refused(p, "locked by another program", timeout=0.2)
        assert "close it there and try again" in str(err)
    with Project.open(p) as project:  # and once the other program is gone, all is there
        assert project.count() == 10


def test_write_lock_held_by_another_process(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    make_project(p)
    with Project.open(p, timeout=0.2) as project:
        with held(p, "write"):
            assert project.count() == 10  # WAL: reading goes on
            with pytest.raises(StoreError, match="nothing of it was saved: the file is locked"):
                project.add_examples(pair(99))
            with pytest.raises(StoreError, match="locked"):
                project.put_definition("x", {})
        assert project.count() == 10
        assert project.add_examples(pair(100))[0].id == 11  # works once the lock is gone


# --- read-only --------------------------------------------------------------------


@contextlib.contextmanager
def read_only(path: Path) -> Iterator[None]:
    """Make ``path`` unwritable even for root (mode bits, else the immutable attribute)."""
    mode = path.stat().st_mode
    path.chmod(0o444)
    immutable = False
    try:
        if os.access(path, os.W_OK):  # root ignores mode bits
            r = subprocess.run(["chattr", "+i", str(path)], capture_output=True)
            if r.returncode != 0 or os.access(path, os.W_OK):
                pytest.skip("cannot make a file read-only for this user")
            immutable = True
        yield
    finally:
        if immutable:
            subprocess.run(["chattr", "-i", str(path)], check=True)
        path.chmod(mode)


def test_read_only_file(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    make_project(p)
    with read_only(p):
        err = refused(p, "is read-only")
        assert "readonly=True" in str(err)
        before = sha(p)
        with Project.open(p, readonly=True) as project:
            assert project.count() == 10
            assert project.get_definition("walk") == {"states": ["start", "go"]}
            with pytest.raises(StoreError, match="opened read-only"):
                project.add_examples(pair(5))
        assert sha(p) == before


def test_read_only_folder(tmp_path: Path) -> None:
    """SQLite needs its -wal and -shm files beside the project: a read-only folder is refused
    for writing, and reading still works."""
    folder = tmp_path / "ro"
    folder.mkdir()
    p = folder / "p.hitab"
    make_project(p)
    before = sha(p)
    folder.chmod(0o555)
    immutable = False
    try:
        if os.access(folder, os.W_OK):  # root ignores mode bits
            r = subprocess.run(["chattr", "+i", str(folder)], capture_output=True)
            if r.returncode != 0 or os.access(folder, os.W_OK):
                pytest.skip("cannot make a folder read-only for this user")
            immutable = True
        err = refused(p, "is in a read-only folder")
        assert "readonly=True" in str(err)
        with Project.open(p, readonly=True) as project:
            assert project.count() == 10
        assert sha(p) == before
        assert sorted(x.name for x in folder.iterdir()) == ["p.hitab"]
    finally:
        if immutable:
            subprocess.run(["chattr", "-i", str(folder)], check=True)
        folder.chmod(0o755)


def test_read_only_project_refuses_every_write(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    make_project(p)
    before = sha(p)
    with Project.open(p, readonly=True) as project:
        assert project.readonly
        writes = [
            lambda: project.add_examples(pair(5)),
            lambda: project.set_status([1], ExampleStatus.UNDONE),
            lambda: project.put_definition("x", {}),
            lambda: project.delete_definition("walk"),
            lambda: project.put_learned("h", "start", {}, examples_digest="d"),
            lambda: project.clear_learned("h"),
            lambda: project.set_meta("k", "v"),
            lambda: project.import_examples(tmp_path / "none.csv", format="csv"),
        ]
        (tmp_path / "none.csv").write_text("hfa,from_state,to_state\nh,a,b\n")
        for write in writes:
            with pytest.raises(StoreError, match="was opened read-only"):
                write()
        assert len(project.examples()) == 10
    assert sha(p) == before


# --- full disk --------------------------------------------------------------------


def test_full_disk(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    make_project(p)
    before = sha(p)
    with Project.open(p) as project:
        earlier = project.examples(statuses=None)
        # SQLite's own size limit: the next page it needs is "disk full" (SQLITE_FULL).
        pages = project._file.db.execute("PRAGMA page_count").fetchone()[0]  # type: ignore[union-attr]
        project._file.db.execute(f"PRAGMA max_page_count = {pages}")  # type: ignore[union-attr]
        big = [ex for i in range(200) for ex in pair(1000 + i, width=50)]
        with pytest.raises(StoreError, match="nothing of it was saved: the disk is full") as info:
            project.add_examples(big)
        assert "free some space" in str(info.value)
        assert project.examples(statuses=None) == earlier, "earlier examples changed"
        assert project.count(statuses=None) == 10, "part of the failed batch is in the file"
        assert project.integrity_check() == []
        # Room again: recording goes on where it stopped.
        project._file.db.execute("PRAGMA max_page_count = 1073741823")  # type: ignore[union-attr]
        assert project.add_examples(pair(7))[0].id == 11
    with Project.open(p) as project:
        assert project.count() == 12
    assert sha(p) != before  # (the last pair was saved)


def test_full_disk_leaves_the_file_unchanged(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    make_project(p)
    before = sha(p)
    with Project.open(p) as project:
        pages = project._file.db.execute("PRAGMA page_count").fetchone()[0]  # type: ignore[union-attr]
        project._file.db.execute(f"PRAGMA max_page_count = {pages}")  # type: ignore[union-attr]
        with pytest.raises(StoreError, match="disk is full"):
            project.add_examples([ex for i in range(200) for ex in pair(i, width=50)])
    assert sha(p) == before


# --- damaged files ----------------------------------------------------------------


def _damage_pages(p: Path) -> None:
    data = bytearray(p.read_bytes())
    page = 4096
    assert len(data) >= 4 * page
    # Overwrite the middle of every page after the first with noise.
    rnd = bytes(range(256)) * 8
    for start in range(page, len(data), page):
        data[start + 100 : start + 100 + 2000] = rnd[:2000]
    p.write_bytes(bytes(data))


def test_damaged_pages(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    make_project(p, pairs=200)
    _damage_pages(p)
    err = refused(p, "is damaged")
    assert "restore it from a backup" in str(err).lower()
    assert "hitab has not written to it" in str(err)
    refused(p, "is damaged", readonly=True)


def test_truncated_file(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    make_project(p, pairs=200)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    refused(p, "is damaged")


def test_header_only_then_noise(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    p.write_bytes(b"SQLite format 3\x00" + bytes(range(256)) * 20)
    refused(p, "damaged")


def test_short_sqlite_header(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    p.write_bytes(b"SQLite format 3\x00\x10\x00")
    refused(p, "shorter than an SQLite header")


def test_damage_found_while_reading_is_a_store_error(tmp_path: Path) -> None:
    """Without the opening check, damage met later still gives a StoreError, not sqlite3's."""
    p = tmp_path / "p.hitab"
    make_project(p, pairs=200)
    _damage_pages(p)
    before = sha(p)
    try:
        project = Project.open(p, check=False)
    except StoreError as e:  # the damage may already show while opening
        assert "damaged" in str(e)
    else:
        with project, pytest.raises(StoreError, match="damaged"):
            project.examples(statuses=None)
    assert sha(p) == before


def test_nan_is_not_damage(tmp_path: Path) -> None:
    """(Guard against the codec mistaking a NaN for a broken row.)"""
    with Project.open(tmp_path / "p.hitab") as project:
        project.add_examples([Example("h", "a", "b", {"x": math.nan})])
        assert math.isnan(project.examples()[0].features["x"])
