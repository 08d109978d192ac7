"""The project store: one SQLite file holding a project's library and every example.

Every example costs a real experiment, so the store is built so that none is
ever lost:

* each call that records examples is one transaction, committed with
  ``synchronous=FULL`` in WAL mode before the call returns, so an example a
  session has reported recorded survives the process being killed (tested),
  and a power cut as far as the disk honours fsync;
* nothing is destroyed: examples change only their status (triggers refuse
  ``DELETE`` and rewrites), every status change is logged with its time and
  reason, and every version of a library definition is kept;
* a file is recognised (SQLite header, ``application_id``, ``user_version``)
  before anything is written to it, so opening a file that is not a hitab
  project, or one from a newer hitab, leaves its bytes exactly as they were;
* every SQLite failure becomes a :class:`~hitab.errors.StoreError` naming the
  file and what to do, and the transaction it interrupted is rolled back.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import os
import secrets
import sqlite3
import threading
import time
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from types import TracebackType
from typing import Any, Literal, NamedTuple, TextIO

from hitab.errors import LibraryFormatError, StoreError
from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.store import _codec
from hitab.store._schema import APPLICATION_ID, SCHEMA_VERSION, migrate

__all__ = [
    "APPLICATION_ID",
    "LIBRARY_FORMAT_VERSION",
    "SCHEMA_VERSION",
    "DefinitionVersion",
    "ExampleFormat",
    "Project",
    "StatusChange",
]

LIBRARY_FORMAT_VERSION = 1
"""The ``version`` of the library JSON envelope this hitab writes and reads."""

ExampleFormat = Literal["csv", "jsonl"]
"""The file formats examples are exported to and imported from."""

_SUFFIXES: dict[str, ExampleFormat] = {".csv": "csv", ".jsonl": "jsonl", ".ndjson": "jsonl"}
_MAGIC = b"SQLite format 3\x00"
_EXAMPLE_COLUMNS = (
    "id, hfa, from_state, to_state, features, kind, agent, tick, episode, pair, created, status"
)
# SQLite builds before 3.32 allow 999 bound parameters per statement.
_CHUNK = 500


class DefinitionVersion(NamedTuple):
    """One saved version of a library definition; ``doc`` is None where it was deleted."""

    name: str
    version: int
    doc: dict[str, Any] | None
    saved: float


class StatusChange(NamedTuple):
    """One logged change of an example's status."""

    example: int
    old: ExampleStatus
    new: ExampleStatus
    changed: float
    reason: str


# --- turning SQLite failures into StoreErrors that say what to do ------------


def _why(exc: sqlite3.Error) -> str:
    """What an SQLite error means for the person holding the file, and what to do about it."""
    name = getattr(exc, "sqlite_errorname", "") or ""
    if name.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")):
        return (
            "the file is locked by another program (another hitab session, or a tool "
            "holding the database open); close it there and try again"
        )
    if name == "SQLITE_FULL":
        return (
            "the disk is full (or the file reached its size limit); free some space and try again"
        )
    if name.startswith("SQLITE_READONLY"):
        return (
            "the file cannot be written (it, or its folder, is read-only); make them "
            "writable, or open the project with readonly=True to read it"
        )
    if name.startswith(("SQLITE_CORRUPT", "SQLITE_NOTADB")):
        return (
            f"the file is damaged (SQLite says: {exc}); restore it from a backup, or "
            "rescue what is left with the sqlite3 tool's .recover command"
        )
    if name.startswith("SQLITE_CANTOPEN"):
        return (
            "the file cannot be opened (check that it and its folder exist and that "
            "you may read and write them)"
        )
    if name.startswith("SQLITE_IOERR"):
        return f"the disk reported an error ({name}: {exc}); check the disk and try again"
    return f"SQLite reported {name or type(exc).__name__}: {exc}"


def _not_hitab(path: Path, what: str) -> StoreError:
    return StoreError(
        f"is not a hitab project ({what}); hitab left it untouched. Open a project file "
        "made by hitab, or give a new file name to create a project",
        file=str(path),
    )


def _damaged(path: Path, detail: str) -> StoreError:
    return StoreError(
        f"is damaged ({detail}); hitab has not written to it. Restore it from a backup, "
        "or rescue what is left with the sqlite3 tool's .recover command",
        file=str(path),
    )


def _sniff(path: Path) -> None:
    """Refuse, by reading its first bytes only, a file that is not an SQLite database."""
    try:
        with open(path, "rb") as f:
            head = f.read(100)
    except IsADirectoryError:
        raise StoreError(
            "is a folder, not a hitab project file; give the path of the project file",
            file=str(path),
        ) from None
    except PermissionError:
        raise StoreError(
            "cannot be read (permission denied); make it readable and try again",
            file=str(path),
        ) from None
    except OSError as e:
        raise StoreError(f"cannot be read ({e.strerror})", file=str(path)) from e
    if not head:
        raise _not_hitab(path, "it is an empty file")
    if not head.startswith(_MAGIC):
        try:
            text = head.decode("utf-8")
        except UnicodeDecodeError:
            text = "\x00"
        raise _not_hitab(
            path, "it is a text file" if "\x00" not in text else "it is not an SQLite database"
        )
    if len(head) < 100:
        raise _damaged(path, "it is shorter than an SQLite header")


def _problems(rows: Sequence[tuple[str]]) -> list[str]:
    """The problems an SQLite check reported, one per line; empty when it said "ok"."""
    lines = [line for (text,) in rows for line in str(text).splitlines()]
    return [] if lines == ["ok"] else [x for x in lines if x and not x.startswith("***")]


def _fsync_dir(folder: Path) -> None:
    """Make a new directory entry durable; a no-op where folders cannot be opened (Windows)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _write_atomically(path: Path, write: Callable[[TextIO], None], what: str) -> None:
    """Write a text file through a temporary sibling so a failure never leaves half a file."""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        raise StoreError(
            f"could not write {what} ({e.strerror or e}); nothing was written", file=str(path)
        ) from e
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
    _fsync_dir(path.parent)


def _read_text(path: Path, what: str) -> str:
    """A whole UTF-8 text file (a leading BOM, as spreadsheets write, is dropped)."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise StoreError(
            f"does not exist, so there is no {what} to import", file=str(path)
        ) from None
    except OSError as e:
        raise StoreError(f"cannot be read ({e.strerror or e})", file=str(path)) from e
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise StoreError(
            f"line {line}: is not UTF-8 text (byte {data[e.start]:#04x}); save it as UTF-8; "
            "nothing was imported",
            file=str(path),
        ) from None


def _write_definition(db: sqlite3.Connection, name: str, text: str, now: float) -> None:
    """Inside a write transaction: ``text`` becomes definition ``name``'s next version, kept in its history."""
    row = db.execute("SELECT version FROM definitions WHERE name = ?", (name,)).fetchone()
    version = 1 if row is None else int(row[0]) + 1
    db.execute(
        "INSERT INTO definitions (name, doc, updated, version, deleted) "
        "VALUES (?, ?, ?, ?, 0) ON CONFLICT (name) DO UPDATE SET doc = excluded.doc, "
        "updated = excluded.updated, version = excluded.version, deleted = 0",
        (name, text, now, version),
    )
    db.execute(
        "INSERT INTO definition_history (name, version, doc, saved) VALUES (?, ?, ?, ?)",
        (name, version, text, now),
    )


def _check_name(what: str, value: object) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"The {what} must be a non-empty string. Got {value!r} instead.")
    return value


def _doc_text(what: str, doc: object) -> str:
    """A library document as the JSON text stored for it; only JSON objects are accepted."""
    if not isinstance(doc, dict):
        raise ValueError(
            f"The {what} must be a JSON object (a dict). Got {type(doc).__name__} instead."
        )
    try:
        return json.dumps(doc, allow_nan=False, ensure_ascii=False, separators=(",", ":"))
    except (TypeError, ValueError) as e:
        raise ValueError(f"The {what} cannot be stored as JSON: {e}.") from e


class Project:
    """One hitab project: a SQLite file with the library and every example.

    Open one with :meth:`open` (which creates a missing file) or
    :meth:`create`; use it as a context manager or call :meth:`close`. One
    Project may be shared by threads (the web server's): every call holds
    the project's lock.
    """

    path: Path
    """The project file, as given."""
    schema_version: int
    """The file's schema version (after opening, always :data:`SCHEMA_VERSION`)."""
    readonly: bool
    """Whether this Project refuses to write."""

    def __init__(self, path: Path, db: sqlite3.Connection, *, readonly: bool) -> None:
        """Wrap an open, recognised connection; call :meth:`open` or :meth:`create` instead."""
        self.path = path
        self.readonly = readonly
        self.schema_version = SCHEMA_VERSION
        self._db: sqlite3.Connection | None = db
        self._lock = threading.RLock()

    # --- opening and closing ------------------------------------------------

    @classmethod
    def open(
        cls,
        path: str | os.PathLike[str],
        *,
        create: bool = True,
        readonly: bool = False,
        timeout: float = 5.0,
        check: bool = True,
    ) -> Project:
        """Open the project at ``path``, creating it first if it is missing and ``create``.

        ``timeout`` is how many seconds to wait for another program's lock
        before giving up with a StoreError. ``check`` runs SQLite's
        ``quick_check`` so a damaged file is refused at once rather than
        halfway through a session. An older schema is migrated (in one
        transaction) unless ``readonly``.
        """
        p = Path(path)
        if not p.exists():
            if readonly or not create:
                raise StoreError(
                    "does not exist; check the path, or open it with create=True "
                    "(and not readonly) to make a new project",
                    file=str(p),
                )
            # Another process may create it at the same moment: then open theirs.
            with contextlib.suppress(FileExistsError):
                cls._build(p)
        return cls._open_existing(p, readonly=readonly, timeout=timeout, check=check)

    @classmethod
    def create(cls, path: str | os.PathLike[str], *, timeout: float = 5.0) -> Project:
        """Create a new, empty project at ``path``; a StoreError if something is already there."""
        p = Path(path)
        exists = StoreError(
            "already exists; open it with Project.open, or choose a new file name",
            file=str(p),
        )
        if p.exists():
            raise exists
        try:
            cls._build(p)
        except FileExistsError:
            raise exists from None
        return cls._open_existing(p, readonly=False, timeout=timeout, check=False)

    @staticmethod
    def _build(path: Path) -> None:
        """Make a complete new project file at ``path`` or nothing at all.

        The file is built under a temporary name beside ``path`` and then
        hard-linked into place, which fails rather than overwrite a file that
        appeared meanwhile; so ``path`` never names half a project.
        """
        folder = path.parent
        if not folder.is_dir():
            raise StoreError(
                f"cannot be created: the folder {str(folder)!r} does not exist", file=str(path)
            )
        tmp = folder / f".{path.name}.{secrets.token_hex(4)}.creating"
        try:
            # os.open with a mode honours the umask, unlike tempfile's 0600.
            os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
        except OSError as e:
            raise StoreError(
                f"cannot be created in {str(folder)!r} ({e.strerror or e})", file=str(path)
            ) from e
        try:
            db = sqlite3.connect(tmp, isolation_level=None)
            try:
                db.execute("PRAGMA synchronous = FULL")
                db.execute("BEGIN IMMEDIATE")
                db.execute(f"PRAGMA application_id = {APPLICATION_ID:d}")
                migrate(db, 0)
                db.execute("COMMIT")
            finally:
                db.close()
            try:
                os.link(tmp, path)
            except FileExistsError:
                raise
            except OSError:
                # A filesystem without hard links: a small race remains.
                if path.exists():
                    raise FileExistsError(str(path)) from None
                os.replace(tmp, path)
            _fsync_dir(folder)
        except sqlite3.Error as e:
            raise StoreError(f"cannot be created: {_why(e)}", file=str(path)) from e
        except FileExistsError:
            raise
        except OSError as e:
            raise StoreError(f"cannot be created ({e.strerror or e})", file=str(path)) from e
        finally:
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)

    @classmethod
    def _open_existing(cls, p: Path, *, readonly: bool, timeout: float, check: bool) -> Project:
        _sniff(p)
        if not readonly and not os.access(p, os.W_OK):
            raise StoreError(
                "is read-only; make it writable (for example chmod u+w), or open it with "
                "readonly=True to read it",
                file=str(p),
            )
        if not readonly and not os.access(p.absolute().parent, os.W_OK):
            raise StoreError(
                f"is in a read-only folder, where SQLite cannot make the {p.name}-wal and "
                f"{p.name}-shm files it writes through; make the folder writable, or open "
                "the project with readonly=True to read it",
                file=str(p),
            )
        uri = p.absolute().as_uri() + ("?mode=ro" if readonly else "?mode=rw")
        try:
            db = sqlite3.connect(
                uri, uri=True, timeout=timeout, isolation_level=None, check_same_thread=False
            )
        except sqlite3.Error as e:
            raise StoreError(f"cannot be opened: {_why(e)}", file=str(p)) from e
        try:
            try:
                version = cls._recognise(p, db)
            except sqlite3.Error as e:
                wal = p.with_name(p.name + "-wal")
                if not (readonly and e.sqlite_errorname == "SQLITE_CANTOPEN" and not wal.exists()):
                    raise
                # A read-only folder where SQLite cannot make its shared-memory
                # file: with no write-ahead log there is no writer either, so
                # reading the file as immutable is safe.
                db.close()
                db = sqlite3.connect(
                    uri + "&immutable=1",
                    uri=True,
                    timeout=timeout,
                    isolation_level=None,
                    check_same_thread=False,
                )
                version = cls._recognise(p, db)
            if version < SCHEMA_VERSION and readonly:
                raise StoreError(
                    f"has schema version {version}, older than the version {SCHEMA_VERSION} "
                    "this hitab uses; open it once without readonly=True to upgrade it "
                    "(the upgrade is one transaction and keeps every example)",
                    file=str(p),
                )
            if check:
                problems = _problems(db.execute("PRAGMA quick_check(10)").fetchall())
                if problems:
                    more = " …" if len(problems) > 3 else ""
                    raise _damaged(p, "SQLite's check found: " + "; ".join(problems[:3]) + more)
            # From here on the file is known to be ours, so writing is allowed.
            db.execute("PRAGMA foreign_keys = ON")
            if not readonly:
                # Where WAL is impossible (no shared memory, e.g. some network
                # filesystems) SQLite keeps its rollback journal: still durable.
                db.execute("PRAGMA journal_mode = WAL").fetchone()
                db.execute("PRAGMA synchronous = FULL")
                if version < SCHEMA_VERSION:
                    cls._upgrade(p, db)
        except sqlite3.Error as e:
            db.close()
            name = e.sqlite_errorname or ""
            if name.startswith(("SQLITE_CORRUPT", "SQLITE_NOTADB")):
                raise _damaged(p, f"SQLite says: {e}") from e
            raise StoreError(f"cannot be opened: {_why(e)}", file=str(p)) from e
        except BaseException:
            db.close()
            raise
        return cls(p, db, readonly=readonly)

    @staticmethod
    def _upgrade(p: Path, db: sqlite3.Connection) -> None:
        """Migrate an older file to the current schema in one transaction, or leave it as it was."""
        db.execute("BEGIN IMMEDIATE")
        try:
            # Read again under the write lock: another process may have just
            # upgraded the same file.
            version = int(db.execute("PRAGMA user_version").fetchone()[0])
            if version < SCHEMA_VERSION:
                migrate(db, version)
            db.execute("COMMIT")
        except BaseException as exc:
            if db.in_transaction:
                with contextlib.suppress(sqlite3.Error):
                    db.execute("ROLLBACK")
            if isinstance(exc, sqlite3.Error) and not exc.sqlite_errorname.startswith(
                ("SQLITE_BUSY", "SQLITE_LOCKED", "SQLITE_CORRUPT", "SQLITE_NOTADB")
            ):
                raise StoreError(
                    f"could not be upgraded from schema version {version} to {SCHEMA_VERSION} "
                    f"({_why(exc)}); it was left at version {version}, with every example",
                    file=str(p),
                ) from exc
            raise

    @staticmethod
    def _recognise(p: Path, db: sqlite3.Connection) -> int:
        """The file's schema version, or a StoreError if it is not a hitab project we can open.

        Only reads: nothing may be written before the file is known to be ours.
        """
        app_id = db.execute("PRAGMA application_id").fetchone()[0]
        version = db.execute("PRAGMA user_version").fetchone()[0]
        if app_id != APPLICATION_ID:
            if app_id != 0:
                raise _not_hitab(
                    p, f"it is an SQLite database of another application, id {app_id:#x}"
                )
            tables = db.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
            raise _not_hitab(
                p,
                "it is an SQLite database made by another program"
                if tables
                else "it is an empty SQLite database",
            )
        if version > SCHEMA_VERSION:
            raise StoreError(
                f"has project schema version {version}, but this hitab supports versions "
                f"up to {SCHEMA_VERSION}: upgrade hitab to open it (the file was left untouched)",
                file=str(p),
            )
        if version < 1:
            raise _damaged(p, "it is marked as a hitab project but has no schema version")
        return int(version)

    def close(self) -> None:
        """Close the file; later calls raise StoreError. Closing twice is harmless."""
        with self._lock:
            if self._db is not None:
                self._db.close()
                self._db = None

    def __enter__(self) -> Project:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._db is None else ("read-only" if self.readonly else "open")
        return f"<Project {str(self.path)!r} {state}>"

    # --- transactions -------------------------------------------------------

    @contextlib.contextmanager
    def _transaction(self, action: str, *, write: bool) -> Iterator[sqlite3.Connection]:
        """One transaction under the project's lock; SQLite errors become StoreErrors.

        A write transaction begins IMMEDIATE (takes the write lock first, so it
        cannot fail half-way for want of it) and is committed before the
        block's caller returns; on any error it is rolled back.
        """
        with self._lock:
            db = self._db
            if db is None:
                raise StoreError(
                    f"is closed, so hitab cannot {action}; open it again", file=str(self.path)
                )
            if write and self.readonly:
                raise StoreError(
                    f"was opened read-only, so hitab cannot {action}; open it with "
                    "readonly=False to change it",
                    file=str(self.path),
                )
            try:
                db.execute("BEGIN IMMEDIATE" if write else "BEGIN")
                yield db
                db.execute("COMMIT")
            except BaseException as exc:
                if db.in_transaction:
                    with contextlib.suppress(sqlite3.Error):
                        db.execute("ROLLBACK")
                if isinstance(exc, sqlite3.Error):
                    if write:
                        raise StoreError(
                            f"could not {action}, and nothing of it was saved: {_why(exc)}",
                            file=str(self.path),
                        ) from exc
                    raise StoreError(
                        f"could not {action}: {_why(exc)}", file=str(self.path)
                    ) from exc
                raise

    def _write(self, action: str) -> contextlib.AbstractContextManager[sqlite3.Connection]:
        return self._transaction(action, write=True)

    def _read(self, action: str) -> contextlib.AbstractContextManager[sqlite3.Connection]:
        return self._transaction(action, write=False)

    def integrity_check(self) -> list[str]:
        """SQLite's full ``integrity_check`` of the file: the problems found, empty if none."""
        with self._read("check the file") as db:
            return _problems(db.execute("PRAGMA integrity_check").fetchall())

    # --- meta ---------------------------------------------------------------

    def meta(self, key: str) -> str | None:
        """The project's value for ``key`` (e.g. its scenario name), or None."""
        with self._read(f"read {key!r}") as db:
            row = db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else str(row[0])

    def set_meta(self, key: str, value: str) -> None:
        """Set the project's value for ``key``."""
        _check_name("meta key", key)
        if not isinstance(value, str):
            raise ValueError(f"Meta values must be strings. Got {type(value).__name__} instead.")
        with self._write(f"set {key!r}") as db:
            db.execute(
                "INSERT INTO meta (key, value) VALUES (?, ?) "
                "ON CONFLICT (key) DO UPDATE SET value = excluded.value",
                (key, value),
            )

    # --- library ------------------------------------------------------------

    def put_definition(self, name: str, doc: dict[str, Any]) -> None:
        """Save ``doc`` as the library definition ``name``; earlier versions stay in history."""
        _check_name("definition name", name)
        text = _doc_text(f"definition {name!r}", doc)
        now = time.time()
        with self._write(f"save definition {name!r}") as db:
            _write_definition(db, name, text, now)

    def get_definition(self, name: str) -> dict[str, Any]:
        """The current definition ``name``; StoreError if the library has none."""
        with self._read(f"read definition {name!r}") as db:
            row = db.execute(
                "SELECT doc FROM definitions WHERE name = ? AND deleted = 0", (name,)
            ).fetchone()
            if row is None:
                known = [
                    r[0]
                    for r in db.execute(
                        "SELECT name FROM definitions WHERE deleted = 0 ORDER BY name LIMIT 20"
                    )
                ]
        if row is None:
            raise StoreError(
                f"has no library definition named {name!r}; it has "
                + (", ".join(repr(k) for k in known) if known else "none"),
                file=str(self.path),
            )
        return self._load_doc(row[0], f"definition {name!r}")

    def definitions(self) -> dict[str, dict[str, Any]]:
        """Every current library definition, by name (sorted)."""
        with self._read("read the library") as db:
            rows = db.execute(
                "SELECT name, doc FROM definitions WHERE deleted = 0 ORDER BY name"
            ).fetchall()
        return {name: self._load_doc(doc, f"definition {name!r}") for name, doc in rows}

    def delete_definition(self, name: str) -> None:
        """Remove ``name`` from the library; its versions stay in history."""
        now = time.time()
        with self._write(f"delete definition {name!r}") as db:
            row = db.execute(
                "SELECT version FROM definitions WHERE name = ? AND deleted = 0", (name,)
            ).fetchone()
            if row is None:
                raise StoreError(
                    f"has no library definition named {name!r} to delete", file=str(self.path)
                )
            version = int(row[0]) + 1
            db.execute(
                "UPDATE definitions SET deleted = 1, version = ?, updated = ? WHERE name = ?",
                (version, now, name),
            )
            db.execute(
                "INSERT INTO definition_history (name, version, doc, saved) VALUES (?, ?, NULL, ?)",
                (name, version, now),
            )

    def definition_history(self, name: str) -> list[DefinitionVersion]:
        """Every saved version of definition ``name``, oldest first (deletions have no doc)."""
        with self._read(f"read the history of {name!r}") as db:
            rows = db.execute(
                "SELECT version, doc, saved FROM definition_history WHERE name = ? ORDER BY version",
                (name,),
            ).fetchall()
        return [
            DefinitionVersion(
                name, v, None if doc is None else self._load_doc(doc, f"definition {name!r}"), saved
            )
            for v, doc, saved in rows
        ]

    def put_learned(
        self, hfa: str, state: str, doc: dict[str, Any], *, examples_digest: str
    ) -> None:
        """Save the learned transition function of ``state`` in ``hfa``, with the digest it was learned from."""
        _check_name("HFA name", hfa)
        _check_name("state name", state)
        _check_name("examples digest", examples_digest)
        text = _doc_text(f"learned function of {hfa}.{state}", doc)
        with self._write(f"save the learned function of {hfa}.{state}") as db:
            db.execute(
                "INSERT INTO learned (hfa, state, doc, examples_digest, updated) VALUES (?, ?, ?, ?, ?) "
                "ON CONFLICT (hfa, state) DO UPDATE SET doc = excluded.doc, "
                "examples_digest = excluded.examples_digest, updated = excluded.updated",
                (hfa, state, text, examples_digest, time.time()),
            )

    def put_learning(
        self,
        hfa: str,
        functions: Mapping[str, tuple[dict[str, Any], str]],
        definition: dict[str, Any] | None = None,
    ) -> None:
        """Save several learned functions (state → (doc, examples digest)) and the HFA's new definition at once.

        One transaction: after a relearn either every new function and the
        definition that uses them are saved, or none is.
        """
        _check_name("HFA name", hfa)
        rows = []
        for state, (doc, digest) in functions.items():
            _check_name("state name", state)
            _check_name("examples digest", digest)
            rows.append((hfa, state, _doc_text(f"learned function of {hfa}.{state}", doc), digest))
        text = None if definition is None else _doc_text(f"definition {hfa!r}", definition)
        now = time.time()
        with self._write(f"save what was learned for {hfa!r}") as db:
            db.executemany(
                "INSERT INTO learned (hfa, state, doc, examples_digest, updated) VALUES (?, ?, ?, ?, ?) "
                "ON CONFLICT (hfa, state) DO UPDATE SET doc = excluded.doc, "
                "examples_digest = excluded.examples_digest, updated = excluded.updated",
                [(*r, now) for r in rows],
            )
            if text is not None:
                _write_definition(db, hfa, text, now)

    def learned_digests(self, hfa: str) -> dict[str, str]:
        """state → the examples digest its learned function was built from (without reading the functions)."""
        with self._read(f"read the learned functions of {hfa!r}") as db:
            rows = db.execute(
                "SELECT state, examples_digest FROM learned WHERE hfa = ? ORDER BY state", (hfa,)
            ).fetchall()
        return {str(state): str(digest) for state, digest in rows}

    def learned(self, hfa: str) -> dict[str, tuple[dict[str, Any], str]]:
        """The learned functions of ``hfa``: state → (doc, the examples digest it was learned from)."""
        with self._read(f"read the learned functions of {hfa!r}") as db:
            rows = db.execute(
                "SELECT state, doc, examples_digest FROM learned WHERE hfa = ? ORDER BY state",
                (hfa,),
            ).fetchall()
        return {
            state: (self._load_doc(doc, f"learned function of {hfa}.{state}"), digest)
            for state, doc, digest in rows
        }

    def clear_learned(self, hfa: str, state: str | None = None) -> None:
        """Forget the learned function of one state of ``hfa``, or of all its states.

        Learned functions are rebuilt from the examples, which stay, so this
        destroys nothing that cannot be recomputed.
        """
        with self._write(f"clear the learned functions of {hfa!r}") as db:
            if state is None:
                db.execute("DELETE FROM learned WHERE hfa = ?", (hfa,))
            else:
                db.execute("DELETE FROM learned WHERE hfa = ? AND state = ?", (hfa, state))

    def _load_doc(self, text: str, what: str) -> dict[str, Any]:
        try:
            doc = json.loads(text)
        except ValueError as e:
            raise _damaged(self.path, f"the stored {what} is not JSON: {e}") from e
        if not isinstance(doc, dict):
            raise _damaged(self.path, f"the stored {what} is not a JSON object")
        return doc

    # --- examples -----------------------------------------------------------

    def add_examples(self, examples: Sequence[Example]) -> list[Example]:
        """Record ``examples`` in one transaction, durably committed before returning.

        Returns them with their ids. Those with ``pair=None`` all get one new
        pair id together (a transition and its default share a pair); the
        others keep theirs. An example whose ``created`` is 0 (unknown) is
        stamped with the time it was recorded.
        """
        checked = []
        for i, ex in enumerate(examples):
            try:
                checked.append(_codec.check_example(ex))
            except _codec.RowError as e:
                raise ValueError(f"Example {i} cannot be stored: {e}.") from None
        if not checked:
            return []
        now = time.time()
        with self._write(f"record {len(checked)} example(s)") as db:
            if any(ex.pair is None for ex in checked):
                new_pair = self._next(db, "pair")
                checked = [
                    ex if ex.pair is not None else replace(ex, pair=new_pair) for ex in checked
                ]
            return self._insert(db, checked, now)

    @staticmethod
    def _next(db: sqlite3.Connection, column: Literal["pair", "seq"]) -> int:
        """The next unused pair id or status sequence number (both indexed, so this is cheap)."""
        return int(db.execute(f"SELECT COALESCE(MAX({column}), 0) + 1 FROM examples").fetchone()[0])

    def _insert(self, db: sqlite3.Connection, examples: list[Example], now: float) -> list[Example]:
        seq = self._next(db, "seq")
        out = []
        for ex in examples:
            created = ex.created or now
            cur = db.execute(
                "INSERT INTO examples (hfa, from_state, to_state, features, kind, agent, tick, "
                "episode, pair, created, status, seq) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    ex.hfa,
                    ex.from_state,
                    ex.to_state,
                    _codec.encode_features(ex.features),
                    ex.kind.value,
                    ex.agent,
                    ex.tick,
                    ex.episode,
                    ex.pair,
                    created,
                    ex.status.value,
                    seq,
                ),
            )
            out.append(replace(ex, created=created, id=cur.lastrowid))
        return out

    def _row(self, row: Sequence[Any]) -> Example:
        (
            id_,
            hfa,
            from_state,
            to_state,
            features,
            kind,
            agent,
            tick,
            episode,
            pair,
            created,
            status,
        ) = row
        try:
            return Example(
                hfa=hfa,
                from_state=from_state,
                to_state=to_state,
                features=_codec.decode_features(features),
                kind=ExampleKind(kind),
                agent=agent,
                tick=tick,
                episode=episode,
                pair=pair,
                created=created,
                status=ExampleStatus(status),
                id=id_,
            )
        except (ValueError, AttributeError, _codec.RowError) as e:
            raise _damaged(self.path, f"example {id_} cannot be read: {e}") from e

    def examples(
        self,
        hfa: str | None = None,
        *,
        state: str | None = None,
        statuses: Collection[ExampleStatus] | None = (ExampleStatus.ACTIVE,),
        kinds: Collection[ExampleKind] | None = None,
    ) -> list[Example]:
        """The examples of ``hfa`` (all HFAs if None) whose from-state is ``state``, ordered by id.

        ``statuses`` and ``kinds`` restrict them; None means any.
        """
        where, args = self._where(hfa, state, statuses, kinds)
        with self._read("read examples") as db:
            rows = db.execute(
                f"SELECT {_EXAMPLE_COLUMNS} FROM examples{where} ORDER BY id", args
            ).fetchall()
        return [self._row(r) for r in rows]

    @staticmethod
    def _where(
        hfa: str | None,
        state: str | None,
        statuses: Collection[ExampleStatus] | None,
        kinds: Collection[ExampleKind] | None,
    ) -> tuple[str, list[Any]]:
        terms: list[str] = []
        args: list[Any] = []
        if hfa is not None:
            terms.append("hfa = ?")
            args.append(hfa)
        if state is not None:
            terms.append("from_state = ?")
            args.append(state)
        for column, values, enum in (
            ("status", statuses, ExampleStatus),
            ("kind", kinds, ExampleKind),
        ):
            if values is None:
                continue
            names = sorted({enum(v).value for v in values})
            if not names:
                terms.append("0")
            else:
                terms.append(f"{column} IN ({', '.join('?' * len(names))})")
                args.extend(names)
        return ((" WHERE " + " AND ".join(terms)) if terms else ""), args

    def example(self, id: int) -> Example:
        """The example with this id, whatever its status; StoreError if there is none."""
        with self._read(f"read example {id}") as db:
            row = db.execute(
                f"SELECT {_EXAMPLE_COLUMNS} FROM examples WHERE id = ?", (id,)
            ).fetchone()
        if row is None:
            raise StoreError(f"has no example with id {id}", file=str(self.path))
        return self._row(row)

    def count(
        self,
        hfa: str | None = None,
        statuses: Collection[ExampleStatus] | None = (ExampleStatus.ACTIVE,),
    ) -> int:
        """How many examples of ``hfa`` (all HFAs if None) have one of ``statuses`` (None: any)."""
        where, args = self._where(hfa, None, statuses, None)
        with self._read("count examples") as db:
            return int(db.execute(f"SELECT count(*) FROM examples{where}", args).fetchone()[0])

    def set_status(self, ids: Iterable[int], status: ExampleStatus, *, reason: str = "") -> None:
        """Give the examples ``ids`` this status, logging each change with its time and reason.

        All or nothing: if any id is unknown, no status changes.
        """
        wanted = list(dict.fromkeys(int(i) for i in ids))
        status = ExampleStatus(status)
        if not isinstance(reason, str):
            raise ValueError(f"The reason must be a string. Got {type(reason).__name__} instead.")
        if not wanted:
            return
        now = time.time()
        with self._write(f"mark {len(wanted)} example(s) {status.value}") as db:
            current: dict[int, str] = {}
            for start in range(0, len(wanted), _CHUNK):
                chunk = wanted[start : start + _CHUNK]
                current.update(
                    db.execute(
                        f"SELECT id, status FROM examples WHERE id IN ({', '.join('?' * len(chunk))})",
                        chunk,
                    ).fetchall()
                )
            missing = [i for i in wanted if i not in current]
            if missing:
                raise StoreError(
                    f"has no example with id {', '.join(map(str, missing[:10]))}"
                    f"{' …' if len(missing) > 10 else ''}; no status was changed",
                    file=str(self.path),
                )
            changing = [i for i in wanted if current[i] != status.value]
            if not changing:
                return
            seq = self._next(db, "seq")
            db.executemany(
                "UPDATE examples SET status = ?, seq = ? WHERE id = ?",
                [(status.value, seq, i) for i in changing],
            )
            db.executemany(
                "INSERT INTO status_history (example, old_status, new_status, changed, reason) "
                "VALUES (?, ?, ?, ?, ?)",
                [(i, current[i], status.value, now, reason) for i in changing],
            )

    def status_history(self, id: int) -> list[StatusChange]:
        """Every logged status change of example ``id``, oldest first."""
        with self._read(f"read the status history of example {id}") as db:
            rows = db.execute(
                "SELECT example, old_status, new_status, changed, reason FROM status_history "
                "WHERE example = ? ORDER BY id",
                (id,),
            ).fetchall()
        return [StatusChange(e, ExampleStatus(o), ExampleStatus(n), c, r) for e, o, n, c, r in rows]

    def last_pair(self, hfa: str, *, status: ExampleStatus = ExampleStatus.ACTIVE) -> list[Example]:
        """For undo and redo: the examples of the pair of ``hfa`` that most recently got ``status``.

        "Most recently" counts both recording and status changes, so undoing
        pairs and redoing them works as a stack: after undoing B then A,
        ``last_pair(hfa, status=UNDONE)`` is A. Empty if no example has that status.
        """
        status = ExampleStatus(status)
        with self._read("find the last pair") as db:
            row = db.execute(
                "SELECT pair FROM examples WHERE hfa = ? AND status = ? ORDER BY seq DESC, id DESC LIMIT 1",
                (hfa, status.value),
            ).fetchone()
            if row is None:
                return []
            rows = db.execute(
                f"SELECT {_EXAMPLE_COLUMNS} FROM examples WHERE pair = ? AND hfa = ? AND status = ? "
                "ORDER BY id",
                (row[0], hfa, status.value),
            ).fetchall()
        return [self._row(r) for r in rows]

    def active_ids(self, hfa: str, from_state: str) -> list[int]:
        """The ids of the active examples of ``hfa`` whose from-state is ``from_state``, ascending."""
        with self._read(f"list the examples of {hfa}.{from_state}") as db:
            rows = db.execute(
                "SELECT id FROM examples WHERE hfa = ? AND from_state = ? AND status = ? ORDER BY id",
                (hfa, from_state, ExampleStatus.ACTIVE.value),
            ).fetchall()
        return [int(r[0]) for r in rows]

    def examples_by_id(self, ids: Sequence[int]) -> list[Example]:
        """The examples with these ids (any status), in the order given; StoreError if one is missing."""
        wanted = [int(i) for i in ids]
        found: dict[int, Example] = {}
        with self._read("read examples by id") as db:
            for start in range(0, len(wanted), _CHUNK):
                chunk = wanted[start : start + _CHUNK]
                for row in db.execute(
                    f"SELECT {_EXAMPLE_COLUMNS} FROM examples WHERE id IN ({', '.join('?' * len(chunk))})", chunk
                ):
                    e = self._row(row)
                    assert e.id is not None
                    found[e.id] = e
        missing = [i for i in wanted if i not in found]
        if missing:
            raise StoreError(f"has no example with id {', '.join(map(str, missing[:10]))}", file=str(self.path))
        return [found[i] for i in wanted]

    def digest(self, hfa: str, from_state: str) -> str:
        """A stable hash of the active examples of ``hfa`` whose from-state is ``from_state``.

        It changes exactly when that set changes (examples are immutable, so
        their ids and statuses say it all); the learner relearns only states
        whose digest differs from the one their learned function was built from.
        """
        with self._read(f"digest the examples of {hfa}.{from_state}") as db:
            rows = db.execute(
                "SELECT id, status FROM examples WHERE hfa = ? AND from_state = ? AND status = ? "
                "ORDER BY id",
                (hfa, from_state, ExampleStatus.ACTIVE.value),
            ).fetchall()
        h = hashlib.sha256()
        for id_, status in rows:
            h.update(f"{id_}:{status}\n".encode())
        return h.hexdigest()

    # --- import and export --------------------------------------------------

    def export_examples(
        self,
        path: str | os.PathLike[str],
        *,
        format: ExampleFormat,
        hfa: str | None = None,
        statuses: Collection[ExampleStatus] | None = None,
    ) -> int:
        """Write the examples of ``hfa`` (all if None) with any of ``statuses`` (None: all) to a file.

        Returns how many were written. CSV has one ``feature:<name>`` column
        per feature, empty where an example has none; JSON Lines has one
        object per example with missing values as null. The file appears
        whole or not at all.
        """
        if format not in ("csv", "jsonl"):
            raise ValueError(f"The format must be 'csv' or 'jsonl'. Got {format!r} instead.")
        out = Path(path)
        rows = self.examples(hfa, statuses=statuses)

        def write(f: TextIO) -> None:
            if format == "csv":
                names = _codec.feature_order(rows)
                # The default "\r\n" ending also makes the writer quote a lone "\r"
                # in a name, which a "\n" ending would leave bare (and break the row).
                w = csv.writer(f)
                w.writerow(_codec.csv_header(names))
                w.writerows(_codec.csv_row(ex, names) for ex in rows)
            else:
                for ex in rows:
                    f.write(_codec.jsonl_record(ex) + "\n")

        _write_atomically(out, write, f"{len(rows)} examples")
        return len(rows)

    def import_examples(
        self, path: str | os.PathLike[str], *, format: ExampleFormat | None = None
    ) -> int:
        """Add every example in a CSV or JSON Lines file, in one transaction; returns how many.

        The format comes from the suffix (.csv, .jsonl, .ndjson) when None.
        Every row is checked first, and the first bad one is reported with
        file, line and field before anything is written. Imported examples get
        new ids; examples that shared a pair in the file share a new pair here.
        """
        src = Path(path)
        fmt = format or _SUFFIXES.get(src.suffix.lower())
        if fmt not in ("csv", "jsonl"):
            raise StoreError(
                f"has no known example format (suffix {src.suffix!r}); name it .csv or .jsonl, "
                "or pass format='csv' or format='jsonl'",
                file=str(src),
            )
        text = _read_text(src, "examples")
        parsed = self._parse_csv(src, text) if fmt == "csv" else self._parse_jsonl(src, text)
        if not parsed:
            return 0
        now = time.time()
        with self._write(f"import {len(parsed)} examples from {str(src)!r}") as db:
            # Pair ids belong to the file they came from: map each to a new one here.
            next_pair = self._next(db, "pair")
            pairs: dict[int, int] = {}
            fresh = []
            for ex in parsed:
                if ex.pair is None:
                    new = next_pair
                    next_pair += 1
                elif ex.pair in pairs:
                    new = pairs[ex.pair]
                else:
                    new = pairs[ex.pair] = next_pair
                    next_pair += 1
                fresh.append(replace(ex, pair=new, id=None))
            self._insert(db, fresh, now)
        return len(fresh)

    @staticmethod
    def _bad_row(src: Path, line: int, e: _codec.RowError) -> StoreError:
        return StoreError(
            f"line {line}, field {e.field!r}: {e.problem}; nothing was imported", file=str(src)
        )

    def _parse_jsonl(self, src: Path, text: str) -> list[Example]:
        out = []
        for number, line in _codec.lines(text):
            try:
                obj = json.loads(line)
            except ValueError as e:
                msg = getattr(e, "msg", str(e))
                col = getattr(e, "colno", None)
                raise StoreError(
                    f"line {number}{f', column {col}' if col else ''}: not valid JSON ({msg}); "
                    "nothing was imported",
                    file=str(src),
                ) from None
            try:
                out.append(_codec.parse_jsonl_record(obj))
            except _codec.RowError as e:
                raise self._bad_row(src, number, e) from None
        return out

    def _parse_csv(self, src: Path, text: str) -> list[Example]:
        reader = csv.reader(io.StringIO(text, newline=""), strict=True)
        header: list[str] | None = None
        out = []
        while True:
            start = reader.line_num + 1
            try:
                cells = next(reader)
            except StopIteration:
                break
            except csv.Error as e:
                raise StoreError(
                    f"line {start}: not valid CSV ({e}); nothing was imported", file=str(src)
                ) from None
            if not cells or (len(cells) == 1 and not cells[0].strip()):
                continue  # blank line
            try:
                if header is None:
                    _codec.check_csv_header(cells)
                    header = cells
                else:
                    out.append(_codec.parse_csv_row(header, cells))
            except _codec.RowError as e:
                raise self._bad_row(src, start, e) from None
        if header is None:
            raise StoreError(
                "is empty: expected a header row naming the columns (hfa, from_state, to_state, …)",
                file=str(src),
            )
        return out

    def export_library(self, path: str | os.PathLike[str]) -> None:
        """Write the library as hitab's library JSON: ``{"hitab": "library", "version": 1, "behaviours": {…}}``."""
        out = Path(path)
        envelope = {
            "hitab": "library",
            "version": LIBRARY_FORMAT_VERSION,
            "behaviours": self.definitions(),
        }
        text = json.dumps(envelope, indent=2, ensure_ascii=False, allow_nan=False) + "\n"

        def write(f: TextIO) -> None:
            f.write(text)

        _write_atomically(out, write, "the library")

    def import_library(self, path: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
        """The definitions in a library JSON file, by name, after checking its envelope.

        Only the envelope is checked (a LibraryFormatError names the JSON path
        of a problem); the caller validates each definition and saves it with
        :meth:`put_definition`. Nothing is written here.
        """
        src = Path(path)
        text = _read_text(src, "library")
        file = str(src)
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as e:
            raise LibraryFormatError(
                f"not valid JSON ({e.msg} at line {e.lineno}, column {e.colno})", file=file
            ) from None
        if not isinstance(doc, dict):
            raise LibraryFormatError(
                f'expected a JSON object with "hitab": "library", got {type(doc).__name__}',
                file=file,
            )
        if doc.get("hitab") != "library":
            raise LibraryFormatError(
                f'expected "library" (this is not a hitab library file), got {doc.get("hitab")!r}',
                path="$.hitab",
                file=file,
            )
        version = doc.get("version")
        if isinstance(version, bool) or not isinstance(version, int) or version < 1:
            raise LibraryFormatError(
                f"expected a positive integer, got {version!r}", path="$.version", file=file
            )
        if version > LIBRARY_FORMAT_VERSION:
            raise LibraryFormatError(
                f"the file has library format version {version}, but this hitab reads versions "
                f"up to {LIBRARY_FORMAT_VERSION}: upgrade hitab",
                path="$.version",
                file=file,
            )
        behaviours = doc.get("behaviours")
        if not isinstance(behaviours, dict):
            raise LibraryFormatError(
                f"expected a JSON object of definitions by name, got {type(behaviours).__name__}",
                path="$.behaviours",
                file=file,
            )
        for name, definition in behaviours.items():
            if not name:
                raise LibraryFormatError(
                    "definition names must be non-empty", path="$.behaviours", file=file
                )
            if not isinstance(definition, dict):
                raise LibraryFormatError(
                    f"expected a JSON object, got {type(definition).__name__}",
                    path=f"$.behaviours[{json.dumps(name)}]",
                    file=file,
                )
        return behaviours
