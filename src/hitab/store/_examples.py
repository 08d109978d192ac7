"""A project's examples: recording, reading, counting, status changes (nothing is ever destroyed)."""

from __future__ import annotations

import hashlib
import sqlite3
import time
from collections.abc import Collection, Iterable, Sequence
from dataclasses import replace
from typing import Any, Literal, NamedTuple

from hitab.errors import StoreError
from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.store import _codec
from hitab.store._core import ProjectFile
from hitab.store._files import damaged

__all__ = ["ExampleTables", "StatusChange", "active_digest"]

_EXAMPLE_COLUMNS = (
    "id, hfa, from_state, to_state, features, kind, agent, tick, episode, pair, created, status, lesson"
)
# SQLite builds before 3.32 allow 999 bound parameters per statement.
_CHUNK = 500


class StatusChange(NamedTuple):
    """One logged change of an example's status."""

    example: int
    old: ExampleStatus
    new: ExampleStatus
    changed: float
    reason: str


def active_digest(ids: Iterable[int]) -> str:
    """The digest of a state's active examples (see ``Project.digest``) from their ids, in id order."""
    h = hashlib.sha256()
    for id_ in ids:
        h.update(f"{id_}:{ExampleStatus.ACTIVE.value}\n".encode())
    return h.hexdigest()


class ExampleTables:
    """The tables ``examples`` and ``status_history`` of one project file."""

    def __init__(self, file: ProjectFile) -> None:
        self._file = file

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
        with self._file.write(f"record {len(checked)} example(s)") as db:
            if any(ex.pair is None for ex in checked):
                new_pair = self.next_number(db, "pair")
                checked = [
                    ex if ex.pair is not None else replace(ex, pair=new_pair) for ex in checked
                ]
            return self.insert(db, checked, now)

    @staticmethod
    def next_number(db: sqlite3.Connection, column: Literal["pair", "seq"]) -> int:
        """The next unused pair id or status sequence number (both indexed, so this is cheap)."""
        return int(db.execute(f"SELECT COALESCE(MAX({column}), 0) + 1 FROM examples").fetchone()[0])

    def insert(self, db: sqlite3.Connection, examples: list[Example], now: float) -> list[Example]:
        """Inside a write transaction: store checked examples (their pairs set), stamped with ``now`` if unknown."""
        seq = self.next_number(db, "seq")
        out = []
        for ex in examples:
            created = ex.created or now
            cur = db.execute(
                "INSERT INTO examples (hfa, from_state, to_state, features, kind, agent, tick, "
                "episode, pair, created, status, seq, lesson) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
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
                    ex.lesson,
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
            lesson,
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
                lesson=lesson,
            )
        except (ValueError, AttributeError, _codec.RowError) as e:
            raise damaged(self._file.path, f"example {id_} cannot be read: {e}") from e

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
        with self._file.read("read examples") as db:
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
        with self._file.read(f"read example {id}") as db:
            row = db.execute(
                f"SELECT {_EXAMPLE_COLUMNS} FROM examples WHERE id = ?", (id,)
            ).fetchone()
        if row is None:
            raise StoreError(f"has no example with id {id}", file=str(self._file.path))
        return self._row(row)

    def count(
        self,
        hfa: str | None = None,
        statuses: Collection[ExampleStatus] | None = (ExampleStatus.ACTIVE,),
    ) -> int:
        """How many examples of ``hfa`` (all HFAs if None) have one of ``statuses`` (None: any)."""
        where, args = self._where(hfa, None, statuses, None)
        with self._file.read("count examples") as db:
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
        with self._file.write(f"mark {len(wanted)} example(s) {status.value}") as db:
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
                    file=str(self._file.path),
                )
            changing = [i for i in wanted if current[i] != status.value]
            if not changing:
                return
            seq = self.next_number(db, "seq")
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
        with self._file.read(f"read the status history of example {id}") as db:
            rows = db.execute(
                "SELECT example, old_status, new_status, changed, reason FROM status_history "
                "WHERE example = ? ORDER BY id",
                (id,),
            ).fetchall()
        return [StatusChange(e, ExampleStatus(o), ExampleStatus(n), c, r) for e, o, n, c, r in rows]

    def last_pair(self, hfa: str, *, status: ExampleStatus = ExampleStatus.ACTIVE,
                  lesson: bool = False) -> list[Example]:
        """For undo and redo: the examples of the pair of ``hfa`` that most recently got ``status``.

        "Most recently" counts both recording and status changes, so undoing
        pairs and redoing them works as a stack: after undoing B then A,
        ``last_pair(hfa, status=UNDONE)`` is A. Empty if no example has that status.
        With ``lesson``, the pair is the last recorded in ``hfa``'s lesson,
        whichever HFA it went to: ``hfa``'s own, or one of a sub-HFA at fault
        corrected while ``hfa`` was tested.
        """
        status = ExampleStatus(status)
        mine = "((hfa = ? AND lesson IS NULL) OR lesson = ?)" if lesson else "hfa = ?"
        who = (hfa, hfa) if lesson else (hfa,)
        with self._file.read("find the last pair") as db:
            row = db.execute(
                f"SELECT pair FROM examples WHERE {mine} AND status = ? ORDER BY seq DESC, id DESC LIMIT 1",
                (*who, status.value),
            ).fetchone()
            if row is None:
                return []
            rows = db.execute(
                f"SELECT {_EXAMPLE_COLUMNS} FROM examples WHERE pair = ? AND {mine} AND status = ? "
                "ORDER BY id",
                (row[0], *who, status.value),
            ).fetchall()
        return [self._row(r) for r in rows]

    def active_ids(self, hfa: str, from_state: str) -> list[int]:
        """The ids of the active examples of ``hfa`` whose from-state is ``from_state``, ascending."""
        with self._file.read(f"list the examples of {hfa}.{from_state}") as db:
            rows = db.execute(
                "SELECT id FROM examples WHERE hfa = ? AND from_state = ? AND status = ? ORDER BY id",
                (hfa, from_state, ExampleStatus.ACTIVE.value),
            ).fetchall()
        return [int(r[0]) for r in rows]

    def examples_by_id(self, ids: Sequence[int]) -> list[Example]:
        """The examples with these ids (any status), in the order given; StoreError if one is missing."""
        wanted = [int(i) for i in ids]
        found: dict[int, Example] = {}
        with self._file.read("read examples by id") as db:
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
            raise StoreError(f"has no example with id {', '.join(map(str, missing[:10]))}", file=str(self._file.path))
        return [found[i] for i in wanted]

    def digest(self, hfa: str, from_state: str) -> str:
        """A stable hash of the active examples of ``hfa`` whose from-state is ``from_state``.

        It changes exactly when that set changes (examples are immutable, so
        their ids and statuses say it all); the learner relearns only states
        whose digest differs from the one their learned function was built from.
        """
        return active_digest(self.active_ids(hfa, from_state))

