"""The open project file every part of a project shares: its connection, its lock, and its one transaction.

:meth:`ProjectFile.transaction` is the single place where a project takes its
lock, refuses a closed or read-only file, begins, commits and rolls back, and
turns SQLite's failures into StoreErrors that say what to do. Each part of a
``Project`` (its settings, library, examples, example files, episodes) owns one
group of tables and reaches the database only through it.
"""

from __future__ import annotations

import contextlib
import json
import sqlite3
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from hitab.errors import StoreError
from hitab.store._files import damaged, reported_problems, why
from hitab.store._schema import SCHEMA_VERSION

__all__ = ["ProjectFile", "check_name", "doc_text"]


def check_name(what: str, value: object) -> str:
    """``value`` if it is a non-empty string; a ValueError naming ``what`` otherwise."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"The {what} must be a non-empty string. Got {value!r} instead.")
    return value


def doc_text(what: str, doc: object) -> str:
    """A library document as the JSON text stored for it; only JSON objects are accepted."""
    if not isinstance(doc, dict):
        raise ValueError(
            f"The {what} must be a JSON object (a dict). Got {type(doc).__name__} instead."
        )
    try:
        return json.dumps(doc, allow_nan=False, ensure_ascii=False, separators=(",", ":"))
    except (TypeError, ValueError) as e:
        raise ValueError(f"The {what} cannot be stored as JSON: {e}.") from e


class ProjectFile:
    """One open, recognised project file: the connection and the transactions every part goes through."""

    path: Path
    """The project file, as given."""
    schema_version: int
    """The file's schema version (after opening, always :data:`SCHEMA_VERSION`)."""
    readonly: bool
    """Whether this file refuses to write."""

    def __init__(self, path: Path, db: sqlite3.Connection, *, readonly: bool) -> None:
        self.path = path
        self.readonly = readonly
        self.schema_version = SCHEMA_VERSION
        self.db: sqlite3.Connection | None = db
        """The connection; None once closed."""
        self._lock = threading.RLock()
        self._grouped = 0
        """How deep inside ``grouped()`` blocks the lock's holder is."""

    def close(self) -> None:
        """Close the file; later transactions raise StoreError. Closing twice is harmless."""
        with self._lock:
            if self.db is not None:
                self.db.close()
                self.db = None

    def describe(self) -> str:
        return "closed" if self.db is None else ("read-only" if self.readonly else "open")

    @contextlib.contextmanager
    def transaction(self, action: str, *, write: bool) -> Iterator[sqlite3.Connection]:
        """One transaction under the project's lock; SQLite errors become StoreErrors.

        A write transaction begins IMMEDIATE (takes the write lock first, so it
        cannot fail half-way for want of it) and is committed before the
        block's caller returns; on any error it is rolled back. ``action`` says
        what the block does, for errors ("record 2 example(s)").
        """
        with self._lock:
            db = self.db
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
            if self._grouped:
                # Inside ``grouped()``: part of the one transaction it began and will end.
                yield db
                return
            try:
                db.execute("BEGIN IMMEDIATE" if write else "BEGIN")
                yield db
                db.execute("COMMIT")
            except BaseException as exc:
                if db.in_transaction:
                    with contextlib.suppress(sqlite3.Error):
                        db.execute("ROLLBACK")
                if isinstance(exc, UnicodeDecodeError):
                    # Text that is not UTF-8 where hitab wrote UTF-8: a damaged page.
                    raise damaged(self.path, f"unreadable text while hitab tried to {action}") from exc
                if isinstance(exc, sqlite3.Error):
                    if write:
                        raise StoreError(
                            f"could not {action}, and nothing of it was saved: {why(exc)}",
                            file=str(self.path),
                        ) from exc
                    raise StoreError(
                        f"could not {action}: {why(exc)}", file=str(self.path)
                    ) from exc
                raise

    @contextlib.contextmanager
    def grouped(self, action: str) -> Iterator[None]:
        """Make every transaction inside the block part of one write transaction (``Project.transaction``)."""
        with self.transaction(action, write=True):
            self._grouped += 1
            try:
                yield
            finally:
                self._grouped -= 1

    def write(self, action: str) -> contextlib.AbstractContextManager[sqlite3.Connection]:
        return self.transaction(action, write=True)

    def read(self, action: str) -> contextlib.AbstractContextManager[sqlite3.Connection]:
        return self.transaction(action, write=False)

    def integrity_check(self) -> list[str]:
        """SQLite's full ``integrity_check`` of the file: the problems found, empty if none."""
        with self.read("check the file") as db:
            return reported_problems(db.execute("PRAGMA integrity_check").fetchall())

    def load_doc(self, text: str, what: str) -> dict[str, Any]:
        """A stored JSON object; a damaged-file StoreError if it is not one."""
        try:
            doc = json.loads(text)
        except ValueError as e:
            raise damaged(self.path, f"the stored {what} is not JSON: {e}") from e
        if not isinstance(doc, dict):
            raise damaged(self.path, f"the stored {what} is not a JSON object")
        return doc
