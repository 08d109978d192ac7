"""A project's library: its HFA definitions with every saved version, and their learned transition functions."""

from __future__ import annotations

import sqlite3
import time
from collections.abc import Mapping
from typing import Any, NamedTuple

from hitab.errors import StoreError
from hitab.store._core import ProjectFile, check_name, doc_text

__all__ = ["DefinitionVersion", "LibraryTables"]


class DefinitionVersion(NamedTuple):
    """One saved version of a library definition; ``doc`` is None where it was deleted."""

    name: str
    version: int
    doc: dict[str, Any] | None
    saved: float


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


class LibraryTables:
    """The tables ``definitions``, ``definition_history`` and ``learned`` of one project file."""

    def __init__(self, file: ProjectFile) -> None:
        self._file = file

    def put_definition(self, name: str, doc: dict[str, Any]) -> None:
        """Save ``doc`` as the library definition ``name``; earlier versions stay in history."""
        check_name("definition name", name)
        text = doc_text(f"definition {name!r}", doc)
        now = time.time()
        with self._file.write(f"save definition {name!r}") as db:
            _write_definition(db, name, text, now)

    def get_definition(self, name: str) -> dict[str, Any]:
        """The current definition ``name``; StoreError if the library has none."""
        with self._file.read(f"read definition {name!r}") as db:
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
                file=str(self._file.path),
            )
        return self._file.load_doc(row[0], f"definition {name!r}")

    def definitions(self) -> dict[str, dict[str, Any]]:
        """Every current library definition, by name (sorted)."""
        with self._file.read("read the library") as db:
            rows = db.execute(
                "SELECT name, doc FROM definitions WHERE deleted = 0 ORDER BY name"
            ).fetchall()
        return {name: self._file.load_doc(doc, f"definition {name!r}") for name, doc in rows}

    def delete_definition(self, name: str) -> None:
        """Remove ``name`` from the library; its versions stay in history."""
        now = time.time()
        with self._file.write(f"delete definition {name!r}") as db:
            row = db.execute(
                "SELECT version FROM definitions WHERE name = ? AND deleted = 0", (name,)
            ).fetchone()
            if row is None:
                raise StoreError(
                    f"has no library definition named {name!r} to delete", file=str(self._file.path)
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
        with self._file.read(f"read the history of {name!r}") as db:
            rows = db.execute(
                "SELECT version, doc, saved FROM definition_history WHERE name = ? ORDER BY version",
                (name,),
            ).fetchall()
        return [
            DefinitionVersion(
                name, v, None if doc is None else self._file.load_doc(doc, f"definition {name!r}"), saved
            )
            for v, doc, saved in rows
        ]

    def put_learned(
        self, hfa: str, state: str, doc: dict[str, Any], *, examples_digest: str
    ) -> None:
        """Save the learned transition function of ``state`` in ``hfa``, with the digest it was learned from."""
        check_name("HFA name", hfa)
        check_name("state name", state)
        check_name("examples digest", examples_digest)
        text = doc_text(f"learned function of {hfa}.{state}", doc)
        with self._file.write(f"save the learned function of {hfa}.{state}") as db:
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
        check_name("HFA name", hfa)
        rows = []
        for state, (doc, digest) in functions.items():
            check_name("state name", state)
            check_name("examples digest", digest)
            rows.append((hfa, state, doc_text(f"learned function of {hfa}.{state}", doc), digest))
        text = None if definition is None else doc_text(f"definition {hfa!r}", definition)
        now = time.time()
        with self._file.write(f"save what was learned for {hfa!r}") as db:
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
        with self._file.read(f"read the learned functions of {hfa!r}") as db:
            rows = db.execute(
                "SELECT state, examples_digest FROM learned WHERE hfa = ? ORDER BY state", (hfa,)
            ).fetchall()
        return {str(state): str(digest) for state, digest in rows}

    def learned(self, hfa: str) -> dict[str, tuple[dict[str, Any], str]]:
        """The learned functions of ``hfa``: state → (doc, the examples digest it was learned from)."""
        with self._file.read(f"read the learned functions of {hfa!r}") as db:
            rows = db.execute(
                "SELECT state, doc, examples_digest FROM learned WHERE hfa = ? ORDER BY state",
                (hfa,),
            ).fetchall()
        return {
            state: (self._file.load_doc(doc, f"learned function of {hfa}.{state}"), digest)
            for state, doc, digest in rows
        }

    def clear_learned(self, hfa: str, state: str | None = None) -> None:
        """Forget the learned function of one state of ``hfa``, or of all its states.

        Learned functions are rebuilt from the examples, which stay, so this
        destroys nothing that cannot be recomputed.
        """
        with self._file.write(f"clear the learned functions of {hfa!r}") as db:
            if state is None:
                db.execute("DELETE FROM learned WHERE hfa = ?", (hfa,))
            else:
                db.execute("DELETE FROM learned WHERE hfa = ? AND state = ?", (hfa, state))
