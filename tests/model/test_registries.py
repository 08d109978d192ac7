"""Registries that load themselves: a library file needs no import beyond hitab.model; names are taken once."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from hitab.errors import DefinitionError, WorldError
from hitab.model import hfa as hfa_module
from hitab.model import library as library_module
from hitab.model.hfa import Rules, register_transition_kind
from hitab.model.library import basics, register_basics
from hitab.model.world import line_basics

CHILD = textwrap.dedent(
    """
    import json, sys
    import hitab.model as m

    before = sorted(k for k in sys.modules if k.startswith(("hitab.world", "hitab.learn")))
    lib = m.load_library(sys.argv[1])
    print(json.dumps({
        "before": before,
        "basics": lib.basics,
        "order": lib.order(),
        "trees": {n: {s: [t.kind, t.describe()] for s, t in lib.hfa(n).transitions.items()} for n in lib.order()},
        "after": sorted(k for k in ("hitab.world.basics", "hitab.learn.trainer") if k in sys.modules),
    }))
    """
)


def test_hitab_model_alone_loads_an_arena_projects_exported_library_and_its_learned_trees(tmp_path: Path) -> None:
    from hitab.cli import main
    from hitab.store import Project
    from hitab.teach.demo import run_demo
    from hitab.teach.projectlib import project_library

    project = tmp_path / "servo.hitab"
    run_demo("servo", episodes=1, project=project)
    out = tmp_path / "lib.json"
    assert main(["export", str(project), str(out)]) == 0
    with Project.open(project, readonly=True) as p:
        lib = project_library(p)
        trees = {n: {s: [t.kind, t.describe()] for s, t in lib.hfa(n).transitions.items()} for n in lib.order()}
    assert trees["servo"] and all(kind == "learned" for per in trees.values() for kind, _ in per.values())

    r = subprocess.run([sys.executable, "-c", CHILD, str(out)], capture_output=True, text=True, timeout=120,
                       check=False, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert got["before"] == []  # nothing of hitab.world or hitab.learn was imported to begin with
    assert got["basics"] == "arena" and got["order"] == ["approach_ball", "servo"]
    assert got["trees"] == trees  # the same learned trees, rule for rule
    assert got["after"] == ["hitab.learn.trainer", "hitab.world.basics"]  # found by name when the file asked


def test_a_name_is_registered_once_unless_replaced(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(library_module, "_BASICS", library_module._BASICS.copy())
    monkeypatch.setattr(hfa_module, "_KINDS", hfa_module._KINDS.copy())

    def other() -> library_module.Library:
        return line_basics()

    register_basics("line", line_basics)  # the same factory again: a module imported twice
    with pytest.raises(DefinitionError, match=r"basics named 'line' is already registered.*replace=True"):
        register_basics("line", other)
    register_basics("line", other, replace=True)
    assert basics("line").basics == "line"

    with pytest.raises(DefinitionError, match="transition kind named 'rules' is already registered"):
        register_transition_kind("rules", lambda doc: Rules([], "start"))
    register_transition_kind("rules", Rules.from_json, replace=True)


def test_scenarios_are_registered_once_unless_replaced(monkeypatch: pytest.MonkeyPatch) -> None:
    from hitab.scenarios import registry as scenarios
    from hitab.scenarios.servo import ServoScenario

    monkeypatch.setattr(scenarios, "_SCENARIOS", scenarios._SCENARIOS.copy())
    with pytest.raises(WorldError, match="scenario named 'servo' is already registered"):
        scenarios.register_scenario("servo", lambda: ServoScenario())
    scenarios.register_scenario("servo", ServoScenario, replace=True)
    assert scenarios.scenario("servo").name == "servo"


def test_unknown_names_list_what_is_known() -> None:
    with pytest.raises(DefinitionError, match=r"unknown basics 'chess'; known: \[.*'arena'.*'line'"):
        basics("chess")
    with pytest.raises(DefinitionError, match=r"unknown transition kind 'oracle'; known: \[.*'learned'.*'rules'"):
        hfa_module.transition_from_json({"kind": "oracle"})
