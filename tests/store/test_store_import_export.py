"""Examples to and from CSV and JSON Lines, the library to and from its JSON envelope."""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hitab.model as m
from hitab.errors import LibraryFormatError, StoreError
from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.model.jsonfmt import hfa_to_json, load_library, save_library
from hitab.store.project import LIBRARY_FORMAT_VERSION, Project
from hitab.teach.session import load_project_library


def recorded(project: Project) -> list[Example]:
    f1 = {"distance_to(ball)": 1.5, "angle": math.nan, "tick": 3.0}
    f2 = {"distance_to(ball)": math.inf, "other, with comma": -0.0}
    out = project.add_examples(
        [
            Example("seek", "start", "go", f1, agent=2, tick=7, episode=1),
            Example("seek", "go", "go", f1, kind=ExampleKind.DEFAULT),
        ]
    )
    out += project.add_examples(
        [
            Example("flee", "start", "run", f2, kind=ExampleKind.CORRECTION, lesson="patrol"),
            Example("flee", "run", "run", f2, kind=ExampleKind.DEFAULT, lesson="patrol"),
        ]
    )
    project.set_status([out[2].id, out[3].id], ExampleStatus.UNDONE)  # type: ignore[list-item]
    return project.examples(statuses=None)


def same(a: Example, b: Example) -> bool:
    """Equal in every field but id and pair; NaN equals NaN."""
    fa = {k: ("nan" if math.isnan(v) else v) for k, v in a.features.items()}
    fb = {k: ("nan" if math.isnan(v) else v) for k, v in b.features.items()}
    return fa == fb and (
        a.hfa,
        a.from_state,
        a.to_state,
        a.kind,
        a.agent,
        a.tick,
        a.episode,
        a.created,
        a.status,
    ) == (b.hfa, b.from_state, b.to_state, b.kind, b.agent, b.tick, b.episode, b.created, b.status) and (
        a.lesson == b.lesson)


@pytest.mark.parametrize("fmt", ["csv", "jsonl"])
def test_round_trip(tmp_path: Path, fmt: str) -> None:
    with Project.open(tmp_path / "a.hitab") as a, Project.open(tmp_path / "b.hitab") as b:
        originals = recorded(a)
        b.add_examples([Example("x", "s", "t", {})])  # so pair and example ids differ
        out = tmp_path / f"examples.{fmt}"
        assert a.export_examples(out, format=fmt) == 4  # type: ignore[arg-type]
        assert b.import_examples(out) == 4
        imported = b.examples(statuses=None)[1:]
        assert all(same(x, y) for x, y in zip(originals, imported, strict=True))
        assert "angle" in imported[0].features and math.isnan(imported[0].features["angle"])
        assert "angle" not in imported[2].features  # absent stays absent
        assert math.copysign(1, imported[2].features["other, with comma"]) == -1
        # Pairs are kept together under new pair ids.
        assert [e.pair for e in imported] == [2, 2, 3, 3]
        assert [e.id for e in imported] == [2, 3, 4, 5]


def test_export_one_hfa_and_statuses(tmp_path: Path) -> None:
    with Project.open(tmp_path / "a.hitab") as a:
        recorded(a)
        assert a.export_examples(tmp_path / "s.csv", format="csv", hfa="seek") == 2
        assert (
            a.export_examples(
                tmp_path / "f.jsonl", format="jsonl", hfa="flee", statuses=[ExampleStatus.ACTIVE]
            )
            == 0
        )
        assert (tmp_path / "f.jsonl").read_text() == ""
        header = (tmp_path / "s.csv").read_text().splitlines()[0]
        assert header == (
            "id,hfa,from_state,to_state,kind,agent,tick,episode,pair,created,status,lesson,"
            "feature:distance_to(ball),feature:angle,feature:tick"
        )
        with pytest.raises(ValueError, match="'csv' or 'jsonl'"):
            a.export_examples(tmp_path / "x", format="xml")  # type: ignore[arg-type]
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_a_hand_written_csv(tmp_path: Path) -> None:
    src = tmp_path / "hand.csv"
    src.write_text("\ufeffhfa,from_state,to_state,feature:x\r\nh,start,go,1\r\n\r\nh,go,go,\r\n")
    with Project.open(tmp_path / "p.hitab") as p:
        assert p.import_examples(src) == 2
        a, b = p.examples()
        assert a.features == {"x": 1.0} and b.features == {}
        assert a.kind is ExampleKind.DEMONSTRATION and a.status is ExampleStatus.ACTIVE
        assert a.pair != b.pair  # no pair column: each row is its own
        assert a.created > 0


BAD_CSV = [
    ("hfa,from_state\nh,a\n", 1, "to_state", "missing column"),
    ("hfa,from_state,to_state,speed\n", 1, "speed", "unknown column"),
    ("hfa,from_state,to_state,hfa\n", 1, "hfa", "appears twice"),
    (
        "hfa,from_state,to_state,tick\nh,a,b,1\nh,a,b,1.5\n",
        3,
        "tick",
        "expected an integer, got '1.5'",
    ),
    (
        "hfa,from_state,to_state,feature:x\nh,a,b,1\nh,a,b,fast\n",
        3,
        "feature:x",
        "expected a number",
    ),
    ("hfa,from_state,to_state,kind\nh,a,b,guess\n", 2, "kind", "expected one of demonstration"),
    ("hfa,from_state,to_state,status\nh,a,b,gone\n", 2, "status", "expected one of active"),
    ("hfa,from_state,to_state\nh,,b\n", 2, "from_state", "non-empty string"),
    ("hfa,from_state,to_state\nh,a,b,c\n", 2, "row", "expected 3 cells"),
    ('hfa,from_state,to_state\nh,"a\nstill a,b\nh,a,b\n', 2, "", "not valid CSV"),
]


@pytest.mark.parametrize(("text", "line", "field", "problem"), BAD_CSV)
def test_bad_csv_names_file_line_and_field_and_writes_nothing(
    tmp_path: Path, text: str, line: int, field: str, problem: str
) -> None:
    src = tmp_path / "bad.csv"
    src.write_text(text)
    with Project.open(tmp_path / "p.hitab") as p:
        p.add_examples([Example("h", "a", "b", {})])
        with pytest.raises(StoreError) as info:
            p.import_examples(src)
        message = str(info.value)
        assert message.startswith(f"{src}: line {line}")
        assert f"field {field!r}" in message if field else True
        assert problem in message and "nothing was imported" in message
        assert p.count(statuses=None) == 1


BAD_JSONL = [
    ('{"hfa": "h", "from_state": "a"}\n', 1, "field 'to_state': missing"),
    ('{"hfa": "h", "from_state": "a", "to_state": "b"}\n[1]\n', 2, "field 'record'"),
    (
        '{"hfa": "h", "from_state": "a", "to_state": "b", "colour": 1}\n',
        1,
        "field 'colour': unknown field",
    ),
    (
        '{"hfa": "h", "from_state": "a", "to_state": "b", "features": {"x": "fast"}}\n',
        1,
        "field 'features.x'",
    ),
    ('{"hfa": "h", "from_state": "a", "to_state": "b", "tick": true}\n', 1, "field 'tick'"),
    ('{"hfa": "h", "from_state": "a", "to_state": "b", "tick": null}\n', 1, "field 'tick'"),
    (
        '{"hfa": "h", "from_state": "a", "to_state": "b"}\n\n{"hfa": \n',
        3,
        "column 9: not valid JSON",
    ),
]


@pytest.mark.parametrize(("text", "line", "problem"), BAD_JSONL)
def test_bad_jsonl_names_file_line_and_field_and_writes_nothing(
    tmp_path: Path, text: str, line: int, problem: str
) -> None:
    src = tmp_path / "bad.jsonl"
    src.write_text(text)
    with Project.open(tmp_path / "p.hitab") as p:
        with pytest.raises(StoreError) as info:
            p.import_examples(src)
        assert str(info.value).startswith(f"{src}: line {line}")
        assert problem in str(info.value)
        assert p.count(statuses=None) == 0


def test_import_file_problems(tmp_path: Path) -> None:
    with Project.open(tmp_path / "p.hitab") as p:
        with pytest.raises(StoreError, match="does not exist"):
            p.import_examples(tmp_path / "missing.csv")
        (tmp_path / "x.txt").write_text("hfa\n")
        with pytest.raises(StoreError, match="no known example format"):
            p.import_examples(tmp_path / "x.txt")
        (tmp_path / "e.csv").write_text("")
        with pytest.raises(StoreError, match="expected a header row"):
            p.import_examples(tmp_path / "e.csv")
        (tmp_path / "l1.csv").write_bytes(b"hfa,from_state,to_state\nh,\xff,b\n")
        with pytest.raises(StoreError, match="line 2: is not UTF-8"):
            p.import_examples(tmp_path / "l1.csv")
        (tmp_path / "explicit.data").write_text(
            '{"hfa": "h", "from_state": "a", "to_state": "b"}\n'
        )
        assert p.import_examples(tmp_path / "explicit.data", format="jsonl") == 1


# --- library ---------------------------------------------------------------------
# The library's JSON files have one reader and writer, hitab.model.jsonfmt; the store holds the definitions.


def test_library_round_trip(tmp_path: Path) -> None:
    out = tmp_path / "lib.json"
    lib = m.basics("line")
    lib.add(m.HFA("seek", [m.State("go", "goto", {"T": "a"})], ["done"]))
    lib.add(m.HFA("flee", [m.State("back", "away", {"T": m.Param("T")})], parameters=("T",)))
    with Project.open(tmp_path / "a.hitab") as a:
        for name in lib.order():
            a.put_definition(name, hfa_to_json(lib.hfa(name)))
        a.put_definition("gone", {})
        a.delete_definition("gone")
        save_library(load_project_library(a, m.basics("line")), out)
    doc = json.loads(out.read_text())
    assert doc["hitab"] == "library" and doc["version"] == LIBRARY_FORMAT_VERSION == 1
    assert doc["behaviours"] == {n: hfa_to_json(lib.hfa(n)) for n in ("seek", "flee")}
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]  # no temporary file left behind
    with Project.open(tmp_path / "b.hitab") as b:
        back = load_library(out, base=m.basics("line"))
        assert b.definitions() == {}  # reading a library file writes nothing; the caller saves
        assert {n: back.hfa(n) for n in back.order()} == {n: lib.hfa(n) for n in lib.order()}


BAD_LIBRARIES = [
    ("{not json", "$", "not valid JSON"),
    ("[]", "$", "expected an object"),
    ('{"hitab": "examples", "version": 1, "behaviours": {}}', "$.hitab", 'expected "library"'),
    ('{"hitab": "library", "version": "1", "behaviours": {}}', "$.version", "expected an integer"),
    ('{"hitab": "library", "version": 7, "behaviours": {}}', "$.version", "upgrade hitab"),
    ('{"hitab": "library", "version": 1}', "$", "missing field 'behaviours'"),
    ('{"hitab": "library", "version": 1, "behaviours": {"a": 3}}', "$.behaviours.a", "expected an object"),
]


@pytest.mark.parametrize(("text", "where", "problem"), BAD_LIBRARIES)
def test_bad_library_envelopes(tmp_path: Path, text: str, where: str, problem: str) -> None:
    src = tmp_path / "lib.json"
    src.write_text(text)
    with pytest.raises(LibraryFormatError) as info:
        load_library(src, base=m.basics("line"))
    assert info.value.file == str(src) and info.value.path == where
    assert problem in str(info.value)
    with pytest.raises(LibraryFormatError, match="no such file"):
        load_library(tmp_path / "missing.json")


# --- any feature values survive every route ---------------------------------------

_names = st.text(min_size=1, max_size=12)
_values = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(features=st.dictionaries(_names, _values, max_size=6), state=_names)
def test_any_features_round_trip_through_store_csv_and_jsonl(
    tmp_path_factory: pytest.TempPathFactory, features: dict[str, float], state: str
) -> None:
    d = tmp_path_factory.mktemp("rt")

    def key(fs: dict[str, float]) -> dict[str, object]:
        # NaN != NaN, and -0.0 == 0.0: compare the exact bits instead.
        return {k: struct.pack("<d", v) if not math.isnan(v) else "nan" for k, v in fs.items()}

    with Project.open(d / "a.hitab") as a, Project.open(d / "b.hitab") as b:
        a.add_examples([Example("h", state, "go", features)])
        [stored] = a.examples()
        assert key(dict(stored.features)) == key(features) and stored.from_state == state
        for fmt in ("csv", "jsonl"):
            a.export_examples(d / f"e.{fmt}", format=fmt)  # type: ignore[arg-type]
            b.import_examples(d / f"e.{fmt}")
        for back in b.examples():
            assert key(dict(back.features)) == key(features) and back.from_state == state
