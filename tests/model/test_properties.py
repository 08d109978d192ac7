"""Property-based tests of the library and its JSON format."""

from __future__ import annotations

import contextlib
import copy
import json
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hitab.model as m
from hitab.errors import DefinitionError, LibraryFormatError

NAMES = [f"h{i}" for i in range(5)]
BEHAVIOURS = ["left", "right", "goto", "away", "idle", "done", "failed", "start", "fly", *NAMES]
TARGETS = ["a", "b", "home", "nearest(beacon)"]
FEATURES = [("done", ()), ("clock", ()), ("position", ()), ("at", ("T",)), ("distance_to", ("T",)), ("smell", ())]

bindings = st.dictionaries(
    st.sampled_from(["T", "U"]),
    st.one_of(st.sampled_from(TARGETS).map(m.Target), st.sampled_from(["P", "Q"]).map(m.Param)),
    max_size=2,
)
states = st.lists(
    st.builds(m.State, st.sampled_from(["s0", "s1", "s2", "s3"]), st.sampled_from(BEHAVIOURS), bindings),
    min_size=1, max_size=4,
)
feature_uses = st.lists(
    st.builds(lambda f, b: m.FeatureUse(f[0], b), st.sampled_from(FEATURES), bindings), max_size=3
)
conditions = st.one_of(
    st.sampled_from(["done", "clock", "at(a)", "position"]),
    st.tuples(st.sampled_from(["clock", "position", "distance_to(b)"]), st.sampled_from(["<", ">=", "=="]),
              st.integers(0, 9)),
)
rules = st.builds(
    m.Rules,
    st.lists(st.tuples(conditions, st.sampled_from(["start", "s0", "s1", "s2", "s9"])), max_size=3),
    otherwise=st.one_of(st.none(), st.sampled_from(["s0", "s1"])),
)


@st.composite
def hfas(draw: st.DrawFn) -> m.HFA:
    ss = draw(states)
    names = [s.name for s in ss]
    trans = draw(st.dictionaries(st.sampled_from([*names, "start", "s7"]), rules, max_size=3))
    return m.HFA(
        draw(st.sampled_from(NAMES)), tuple(ss), tuple(draw(feature_uses)),
        tuple(draw(st.lists(st.sampled_from(["P", "Q"]), max_size=2))), trans,
    )


def build(specs: list[m.HFA]) -> m.Library:
    lib = m.basics("line")
    for h in specs:
        with contextlib.suppress(DefinitionError):
            lib.add(h)
    return lib


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(hfas(), max_size=8))
def test_random_libraries_validate_or_raise_definition_error_and_have_no_cycle(specs: list[m.HFA]) -> None:
    lib = build(specs)  # anything but DefinitionError propagates and fails the test
    for name in lib.hfas:
        assert name not in lib.requires(name), f"{name} runs itself"
    assert lib.problems() == []


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(hfas(), max_size=8))
def test_accepted_libraries_round_trip_through_json_unchanged(specs: list[m.HFA]) -> None:
    lib = build(specs)
    doc = m.library_to_json(lib)
    text = json.dumps(doc)
    again = m.library_from_json(json.loads(text))
    assert m.library_to_json(again) == doc
    for name, h in lib.hfas.items():
        assert again.hfa(name) == h


def _example_doc() -> dict[str, Any]:
    path = Path(m.__file__).parent.parent / "examples" / "line.json"
    doc: dict[str, Any] = json.loads(path.read_text())
    return doc


def _paths(v: Any, path: str = "$") -> list[tuple[str, list[Any]]]:
    """Every location in a document: (JSON path, key path)."""
    out: list[tuple[str, list[Any]]] = []

    def walk(x: Any, p: str, keys: list[Any]) -> None:
        out.append((p, keys))
        if isinstance(x, dict):
            for k, y in x.items():
                walk(y, f"{p}.{k}", [*keys, k])
        elif isinstance(x, list):
            for i, y in enumerate(x):
                walk(y, f"{p}[{i}]", [*keys, i])

    walk(v, path, [])
    return out


junk = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 3), st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=5), st.sampled_from(["goto", "start", "done", "a", "T", "rules", "nearest(beacon)"]),
    st.lists(st.integers(), max_size=2), st.dictionaries(st.sampled_from(["kind", "x", "target"]), st.integers(), max_size=2),
)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_corrupted_documents_give_library_format_error_naming_the_place(data: st.DataObject) -> None:
    doc = _example_doc()
    locations = _paths(doc)
    path, keys = data.draw(st.sampled_from(locations[1:]))
    bad = copy.deepcopy(doc)
    parent = bad
    for k in keys[:-1]:
        parent = parent[k]
    action = data.draw(st.sampled_from(["replace", "delete", "add"]))
    last = keys[-1]
    if action == "replace":
        parent[last] = data.draw(junk)
    elif action == "delete":
        del parent[last]
    else:
        target = parent[last]
        if isinstance(target, dict):
            target[data.draw(st.sampled_from(["extra", "kind", "bind", "name"]))] = data.draw(junk)
        elif isinstance(target, list):
            target.append(data.draw(junk))
        else:
            parent[last] = [target]
    try:
        m.library_from_json(bad, file="lib.json")
    except LibraryFormatError as e:
        assert e.file == "lib.json" and str(e).startswith("lib.json: $")
        assert e.path.startswith("$")
        place = e.path.split("[")[0]
        touched = path.split("[")[0]
        # The error names where the corruption is, a place that encloses it, or (for a changed HFA)
        # another HFA of the library that the change broke.
        assert touched.startswith(place) or place.startswith(touched) or (
            place.startswith("$.behaviours.") and touched.startswith("$.behaviours.")
        ), (e.path, path)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 5000), st.binary(min_size=1, max_size=4))
def test_corrupted_bytes_give_library_format_error(tmp_path_factory: Any, at: int, junk_bytes: bytes) -> None:
    src = (Path(m.__file__).parent.parent / "examples" / "line.json").read_bytes()
    at = at % len(src)
    f = tmp_path_factory.mktemp("lib") / "lib.json"
    f.write_bytes(src[:at] + junk_bytes + src[at:])
    try:
        m.load_library(f)
    except LibraryFormatError as e:
        assert str(f) in str(e)
