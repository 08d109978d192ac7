"""The library refuses what would break it, with errors that name the HFA, the state and the problem."""

from __future__ import annotations

import pytest

import hitab.model as m
from hitab.errors import DefinitionError


@pytest.fixture
def lib() -> m.Library:
    lib = m.basics("line")
    lib.add(m.HFA("fetch", [m.State("go", "goto", {"T": m.Param("T")}), m.State("done")], ["done"], parameters=("T",)))
    return lib


def test_unknown_behaviour_names_hfa_and_state(lib: m.Library) -> None:
    with pytest.raises(DefinitionError, match=r"HFA 'h', state 's': unknown behaviour 'fly'") as e:
        lib.add(m.HFA("h", [m.State("s", "fly")]))
    assert e.value.hfa == "h" and e.value.state == "s"


def test_duplicate_state_names(lib: m.Library) -> None:
    with pytest.raises(DefinitionError, match=r"state 'x': duplicate state name"):
        lib.add(m.HFA("h", [m.State("x", "left"), m.State("x", "right")]))


def test_unbound_and_unknown_parameters(lib: m.Library) -> None:
    with pytest.raises(DefinitionError, match=r"state 'g': behaviour 'goto' needs parameters \['T'\] bound"):
        lib.add(m.HFA("h", [m.State("g", "goto")]))
    with pytest.raises(DefinitionError, match=r"has no parameters \['U'\]"):
        lib.add(m.HFA("h", [m.State("g", "goto", {"T": "a", "U": "b"})]))
    with pytest.raises(DefinitionError, match=r"binds 'T' to 'Z', which is not a parameter of the HFA"):
        lib.add(m.HFA("h", [m.State("g", "goto", {"T": m.Param("Z")})]))
    with pytest.raises(DefinitionError, match=r"feature 'distance_to' needs parameters \['T'\] bound"):
        lib.add(m.HFA("h", [m.State("l", "left")], [m.FeatureUse("distance_to")]))


def test_unknown_feature_and_duplicate_columns(lib: m.Library) -> None:
    with pytest.raises(DefinitionError, match="unknown feature 'smell'"):
        lib.add(m.HFA("h", [m.State("l", "left")], ["smell"]))
    with pytest.raises(DefinitionError, match=r"feature 'at\(a\)' is listed twice"):
        lib.add(m.HFA("h", [m.State("l", "left")], [m.FeatureUse("at", {"T": "a"}), m.FeatureUse("at", {"T": "a"})]))


def test_recursion_directly_and_through_others(lib: m.Library) -> None:
    with pytest.raises(DefinitionError, match="cannot run itself"):
        lib.add(m.HFA("selfish", [m.State("me", "selfish")]))
    lib.add(m.HFA("outer", [m.State("f", "fetch", {"T": "a"})]))
    # Redefining fetch to run outer would make fetch run itself through outer.
    with pytest.raises(DefinitionError, match=r"HFA 'fetch', state 'o': running 'outer' here would make 'fetch' run itself"):
        lib.add(m.HFA("fetch", [m.State("o", "outer")], parameters=("T",)))
    assert lib.hfa("fetch").state_names == ("start", "go", "done")  # unchanged


def test_transitions_checked_against_states_and_features(lib: m.Library) -> None:
    with pytest.raises(DefinitionError, match=r"state 'l': its transitions lead to unknown states \['nowhere'\]"):
        lib.add(m.HFA("h", [m.State("l", "left")], ["done"], transitions={"l": m.Rules([("done", "nowhere")])}))
    with pytest.raises(DefinitionError, match=r"read features \['clock'\] the HFA does not have"):
        lib.add(m.HFA("h", [m.State("l", "left")], ["done"], transitions={"l": m.Rules([("clock", "start")])}))
    with pytest.raises(DefinitionError, match="flag state"):
        lib.add(m.HFA("h", [m.State("done")], ["done"], transitions={"done": m.Rules([], otherwise="start")}))


def test_removing_or_changing_what_others_use(lib: m.Library) -> None:
    lib.add(m.HFA("outer", [m.State("f", "fetch", {"T": "a"})]))
    with pytest.raises(DefinitionError, match=r"cannot remove 'fetch': it is used by \['outer'\]"):
        lib.remove("fetch")
    with pytest.raises(DefinitionError, match=r"HFA 'outer', state 'f': changing 'fetch' to take parameters \['T', 'U'\]"):
        lib.add(m.HFA("fetch", [m.State("go", "goto", {"T": m.Param("T")})], parameters=("T", "U")))
    # A compatible change (same parameters, different states) is accepted.
    lib.add(m.HFA("fetch", [m.State("go", "goto", {"T": m.Param("T")})], parameters=("T",)))
    lib.add(m.HFA("uses_at", [m.State("l", "left")], [m.FeatureUse("at", {"T": "a"})]))
    with pytest.raises(DefinitionError, match=r"feature 'at' is used by \['uses_at'\]"):
        lib.add_feature(m.Feature("at", m.FeatureKind.CONTINUOUS, ("T",)))
    assert lib.feature("at").kind is m.FeatureKind.BOOLEAN
    lib.remove("outer")
    lib.remove("fetch")
    assert "fetch" not in lib


def test_what_uses_what(lib: m.Library) -> None:
    lib.add(m.HFA("outer", [m.State("f", "fetch", {"T": "a"}), m.State("r", "right")], ["clock"]))
    assert lib.uses("outer") == {"start", "fetch", "right", "clock"}
    assert lib.used_by("fetch") == {"outer"} and lib.used_by("goto") == {"fetch"}
    assert lib.requires("outer") == {"fetch"} and lib.depth("outer") == 2
    assert lib.order() == ["fetch", "outer"]


def test_feature_kinds_are_checked() -> None:
    with pytest.raises(DefinitionError, match="toroidal and needs a positive 'period'"):
        m.Feature("angle", m.FeatureKind.TOROIDAL)
    with pytest.raises(DefinitionError, match="categorical and needs its 'values'"):
        m.Feature("colour", m.FeatureKind.CATEGORICAL)
    assert m.Feature("colour", "categorical", values=("red", "blue")).kind is m.FeatureKind.CATEGORICAL
