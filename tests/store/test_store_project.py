"""The Project API: library, learned functions, examples, statuses, undo order, digests, threads."""

from __future__ import annotations

import math
import sqlite3
import threading
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from hitab.errors import StoreError
from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.store import project as project_module
from hitab.store.project import APPLICATION_ID, SCHEMA_VERSION, Project

ACTIVE, UNDONE, DELETED = ExampleStatus.ACTIVE, ExampleStatus.UNDONE, ExampleStatus.DELETED


def pair(hfa: str, s: str, t: str, x: float, **kw: object) -> list[Example]:
    f = {"x": x, "missing": math.nan}
    return [
        Example(hfa, s, t, f, **kw),  # type: ignore[arg-type]
        Example(hfa, t, t, f, kind=ExampleKind.DEFAULT, **kw),  # type: ignore[arg-type]
    ]


@pytest.fixture
def project(tmp_path: Path) -> Iterator[Project]:
    with Project.open(tmp_path / "p.hitab") as p:
        yield p


def test_public_names() -> None:
    assert set(project_module.__all__) == {
        "APPLICATION_ID",
        "LIBRARY_FORMAT_VERSION",
        "SCHEMA_VERSION",
        "DefinitionVersion",
        "EpisodeRecord",
        "ExampleFormat",
        "Project",
        "StatusChange",
    }


def test_a_new_file_is_a_wal_hitab_project(tmp_path: Path) -> None:
    path = tmp_path / "new.hitab"
    with Project.open(path) as p:
        assert p.path == path and p.schema_version == SCHEMA_VERSION and not p.readonly
        db = p._file.db
        assert db is not None
        # Durability is the point: every commit is synced (FULL = 2), in WAL mode.
        assert db.execute("PRAGMA synchronous").fetchone()[0] == 2
        assert db.execute("PRAGMA foreign_keys").fetchone()[0] == 1
        assert db.execute("PRAGMA busy_timeout").fetchone()[0] == 5000
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    db.close()
    # Nothing but the project is left beside it (the file was built under a temporary name).
    assert [x.name for x in tmp_path.iterdir()] == ["new.hitab"]


def test_closed_project_refuses_calls(tmp_path: Path) -> None:
    p = Project.open(tmp_path / "p.hitab")
    p.close()
    p.close()
    with pytest.raises(StoreError, match="is closed"):
        p.count()
    assert "closed" in repr(p)


# --- library -------------------------------------------------------------------


def test_definitions_keep_every_version(project: Project) -> None:
    project.put_definition("seek", {"states": ["start"]})
    project.put_definition("seek", {"states": ["start", "go"]})
    project.put_definition("flee", {"states": []})
    assert project.get_definition("seek") == {"states": ["start", "go"]}
    assert list(project.definitions()) == ["flee", "seek"]
    project.delete_definition("seek")
    with pytest.raises(StoreError, match=r"no library definition named 'seek'; it has 'flee'"):
        project.get_definition("seek")
    assert list(project.definitions()) == ["flee"]
    history = project.definition_history("seek")
    assert [(v.version, v.doc) for v in history] == [
        (1, {"states": ["start"]}),
        (2, {"states": ["start", "go"]}),
        (3, None),
    ]
    project.put_definition("seek", {"states": ["again"]})  # back after a delete
    assert project.get_definition("seek") == {"states": ["again"]}
    assert project.definition_history("seek")[-1].version == 4
    with pytest.raises(StoreError, match="to delete"):
        project.delete_definition("nothing")


def test_definitions_must_be_json_objects(project: Project) -> None:
    with pytest.raises(ValueError, match="must be a JSON object"):
        project.put_definition("x", ["not", "an", "object"])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="cannot be stored as JSON"):
        project.put_definition("x", {"bad": math.nan})
    with pytest.raises(ValueError, match="non-empty string"):
        project.put_definition("", {})
    assert project.definitions() == {}


def test_learned_functions(project: Project) -> None:
    project.put_learned("h", "start", {"tree": 1}, examples_digest="a")
    project.put_learned("h", "go", {"tree": 2}, examples_digest="b")
    project.put_learned("h", "start", {"tree": 3}, examples_digest="c")
    project.put_learned("other", "start", {"tree": 4}, examples_digest="d")
    assert project.learned("h") == {"go": ({"tree": 2}, "b"), "start": ({"tree": 3}, "c")}
    project.clear_learned("h", "go")
    assert list(project.learned("h")) == ["start"]
    project.clear_learned("h")
    assert project.learned("h") == {}
    assert list(project.learned("other")) == ["start"]


def test_meta(project: Project) -> None:
    assert project.meta("scenario") is None
    project.set_meta("scenario", "line")
    project.set_meta("scenario", "soccer")
    assert project.meta("scenario") == "soccer"


# --- examples ------------------------------------------------------------------


def test_a_pair_shares_one_new_pair_id(project: Project) -> None:
    first = project.add_examples(pair("h", "start", "go", 1.0))
    second = project.add_examples(pair("h", "go", "stop", 2.0))
    assert [e.id for e in first + second] == [1, 2, 3, 4]
    assert [e.pair for e in first + second] == [1, 1, 2, 2]
    assert all(e.created > 0 for e in first)  # unknown times are stamped
    given = project.add_examples([Example("h", "a", "b", {}, pair=2, created=5.0)])
    assert given[0].pair == 2 and given[0].created == 5.0
    assert project.add_examples([]) == []


def test_examples_round_trip_exactly(project: Project) -> None:
    ex = Example(
        "h",
        "start",
        "go",
        {"x": 0.1, "nan": math.nan, "big": math.inf, "small": -math.inf, "np": np.float32(2.5)},
        kind=ExampleKind.CORRECTION,
        agent=np.int64(3),  # type: ignore[arg-type]
        tick=17,
        episode=2,
        created=1234.5,
    )
    [stored] = project.add_examples([ex])
    [back] = project.examples("h")
    assert back == stored == project.example(stored.id)  # type: ignore[arg-type]
    assert back.id == stored.id
    assert back.features["x"] == 0.1 and back.features["np"] == 2.5
    assert math.isnan(back.features["nan"])
    assert back.features["big"] == math.inf and back.features["small"] == -math.inf
    assert type(back.agent) is int and back.agent == 3
    assert back.kind is ExampleKind.CORRECTION


def test_bad_examples_are_refused_whole(project: Project) -> None:
    good = Example("h", "a", "b", {"x": 1.0})
    for bad, match in [
        (Example("", "a", "b", {}), "'hfa'"),
        (Example("h", "a", "b", {"x": "1"}), "expected a number"),  # type: ignore[dict-item]
        (Example("h", "a", "b", {}, tick=1.5), "'tick'"),  # type: ignore[arg-type]
        (Example("h", "a", "b", {}, created=math.nan), "'created'"),
        ("not an example", "expected an Example"),
    ]:
        with pytest.raises(ValueError, match=match):
            project.add_examples([good, bad])  # type: ignore[list-item]
    assert project.count(statuses=None) == 0


def test_filters(project: Project) -> None:
    project.add_examples(pair("h", "start", "go", 1.0))
    project.add_examples(pair("h", "go", "stop", 2.0))
    project.add_examples(pair("g", "start", "go", 3.0))
    assert len(project.examples()) == 6
    assert [e.id for e in project.examples("h", state="go")] == [2, 3]
    assert [e.id for e in project.examples(kinds=[ExampleKind.DEFAULT])] == [2, 4, 6]
    project.set_status([1, 2], UNDONE)
    assert project.count("h") == 2
    assert project.count("h", statuses=None) == 4
    assert project.count(statuses=[UNDONE, DELETED]) == 2
    assert project.examples(statuses=[]) == []
    assert [e.id for e in project.examples("h", statuses=[UNDONE])] == [1, 2]
    assert project.example(1).status is UNDONE
    with pytest.raises(StoreError, match="no example with id 99"):
        project.example(99)


def test_set_status_logs_every_change_and_is_all_or_nothing(project: Project) -> None:
    project.add_examples(pair("h", "start", "go", 1.0))
    project.set_status([1, 2], UNDONE, reason="undo")
    project.set_status([1], UNDONE, reason="again")  # no change, nothing logged
    project.set_status([1], ACTIVE, reason="redo")
    changes = project.status_history(1)
    assert [(c.old, c.new, c.reason) for c in changes] == [
        (ACTIVE, UNDONE, "undo"),
        (UNDONE, ACTIVE, "redo"),
    ]
    assert changes[0].changed <= changes[1].changed
    with pytest.raises(StoreError, match="no example with id 5; no status was changed"):
        project.set_status([2, 5], DELETED)
    assert project.example(2).status is UNDONE


def test_examples_are_never_destroyed(project: Project) -> None:
    project.add_examples(pair("h", "start", "go", 1.0))
    db = project._file.db
    assert db is not None
    with pytest.raises(sqlite3.IntegrityError, match="never deletes examples"):
        db.execute("DELETE FROM examples")
    with pytest.raises(sqlite3.IntegrityError, match="immutable"):
        db.execute("UPDATE examples SET to_state = 'x'")
    project.set_status([1], DELETED)
    with pytest.raises(sqlite3.IntegrityError, match="never deletes status history"):
        db.execute("DELETE FROM status_history")
    assert project.count(statuses=None) == 2


def test_undo_and_redo_work_as_a_stack(project: Project) -> None:
    a = project.add_examples(pair("h", "start", "go", 1.0))
    b = project.add_examples(pair("h", "go", "stop", 2.0))
    project.add_examples(pair("other", "start", "go", 3.0))
    assert project.last_pair("h") == b
    for undo in (b, a):  # undo B, then A
        project.set_status([e.id for e in project.last_pair("h")], UNDONE)  # type: ignore[misc]
        assert [e.id for e in project.last_pair("h", status=UNDONE)] == [e.id for e in undo]
    assert project.last_pair("h") == []
    redo = project.last_pair("h", status=UNDONE)  # redo brings back A first
    assert [e.id for e in redo] == [e.id for e in a]
    project.set_status([e.id for e in redo], ACTIVE)  # type: ignore[misc]
    assert [e.id for e in project.last_pair("h")] == [e.id for e in a]
    assert [e.id for e in project.last_pair("h", status=UNDONE)] == [e.id for e in b]


def test_digest_changes_exactly_when_a_states_examples_change(project: Project) -> None:
    empty = project.digest("h", "start")
    project.add_examples(pair("h", "start", "go", 1.0))
    d_start, d_go = project.digest("h", "start"), project.digest("h", "go")
    assert d_start != empty
    project.add_examples(pair("h", "stop", "go", 2.0))  # a new pair whose default is from "go"
    assert project.digest("h", "start") == d_start
    assert project.digest("h", "go") != d_go
    project.set_status([1], UNDONE)
    assert project.digest("h", "start") == empty
    project.set_status([1], ACTIVE)
    assert project.digest("h", "start") == d_start  # stable: same examples, same digest
    assert project.digest("other", "start") == empty


def test_every_recorded_example_is_in_the_file_at_once(tmp_path: Path) -> None:
    """add_examples has committed when it returns: another connection sees the rows."""
    path = tmp_path / "p.hitab"
    with Project.open(path) as project:
        ids = [e.id for e in project.add_examples(pair("h", "a", "b", 1.0))]
        other = sqlite3.connect(path)
        assert [r[0] for r in other.execute("SELECT id FROM examples")] == ids
        other.close()


def test_one_project_shared_by_threads(project: Project) -> None:
    errors: list[BaseException] = []

    def record(n: int) -> None:
        try:
            for i in range(25):
                project.add_examples(pair(f"h{n}", "start", "go", float(i)))
                project.count()
                project.last_pair(f"h{n}")
        except BaseException as e:
            errors.append(e)

    threads = [threading.Thread(target=record, args=(n,)) for n in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    every = project.examples(statuses=None)
    assert len(every) == 8 * 25 * 2
    by_pair: dict[int | None, set[str]] = {}
    for e in every:
        by_pair.setdefault(e.pair, set()).add(e.hfa)
    assert len(by_pair) == 200 and all(len(h) == 1 for h in by_pair.values())


def test_two_projects_on_one_file(tmp_path: Path) -> None:
    """Two sessions on one file (e.g. two processes) see each other's commits."""
    path = tmp_path / "p.hitab"
    with Project.open(path) as one, Project.open(path) as two:
        one.add_examples(pair("h", "a", "b", 1.0))
        two.add_examples(pair("h", "a", "b", 2.0))
        assert [e.pair for e in one.examples()] == [1, 1, 2, 2]
        assert one.integrity_check() == []


def test_each_hfa_has_one_classifier_choice(project: Project) -> None:
    assert project.classifier("h") is None and project.classifiers() == {}
    project.set_classifier("h", "knn")
    project.set_classifier("g", "c45")
    project.set_classifier("h", "oc1")
    assert project.classifier("h") == "oc1" and project.classifiers() == {"g": "c45", "h": "oc1"}
    with pytest.raises(ValueError, match="classifier name must be a non-empty string"):
        project.set_classifier("h", "")
    # The choice has one place: the meta key older files used for it is refused.
    with pytest.raises(ValueError, match=r"not a meta value: call set_classifier\(hfa, name\)"):
        project.set_meta("classifier:h", "svm")
    assert project.classifier("h") == "oc1"


def test_project_methods_are_its_parts_methods(project: Project) -> None:
    """Composed from parts, Project keeps one public face: every method documented, with its signature."""
    import inspect

    public = sorted(n for n in dir(Project) if not n.startswith("_"))
    assert public == sorted([
        "active_digest", "active_ids", "add_examples", "add_ticks", "begin_episode", "classifier", "classifiers",
        "clear_learned", "close", "count", "create", "definition_history", "definitions", "delete_definition",
        "digest", "end_episode", "episode_ids", "example", "examples", "examples_by_id", "export_examples",
        "get_definition", "import_examples", "integrity_check", "last_pair", "learned", "learned_digests", "meta",
        "open", "path", "put_definition", "put_learned", "put_learning", "readonly", "recorded_episode",
        "schema_version", "set_classifier", "set_meta", "set_status", "status_history", "transaction",
    ])
    for name in public:
        attr = getattr(project, name)
        if callable(attr):
            assert attr.__doc__, f"Project.{name} has no docstring"
            inspect.signature(attr)
    assert list(inspect.signature(project.examples).parameters) == ["hfa", "state", "statuses", "kinds"]
    assert list(inspect.signature(Project.set_status).parameters) == ["self", "ids", "status", "reason"]
