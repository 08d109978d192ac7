"""Names with one definition stay with it: read from the source, not re-listed, sliced or compared as strings.

The flag behaviours' names are ``hitab.model.behaviours``' (``FLAG_BEHAVIOURS``,
``RAISING_FLAGS``, ``FLAG_RAISED_BY``); a commanded child's wrapper name is made
and taken apart by ``hitab.team.command.run_name`` and ``commanded``; a mode is a
``Mode``; the default classifier is ``hitab.learn.classifiers.DEFAULT_CLASSIFIER``,
and an HFA's chosen classifier lives in the project's ``classifiers`` table.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

import hitab
from hitab.learn.classifiers import DEFAULT_CLASSIFIER, ClassifierChoice, classifier_names
from hitab.model.behaviours import FLAG_BEHAVIOURS, FLAG_RAISED_BY, RAISING_FLAGS, Flag
from hitab.team.command import RUN_PREFIX, commanded, is_wrapper, run_name

SRC = Path(hitab.__file__).parent
FLAG_NAMES = set(FLAG_BEHAVIOURS)


def _trees() -> Iterator[tuple[str, ast.AST]]:
    for f in sorted(SRC.rglob("*.py")):
        yield str(f.relative_to(SRC)), ast.parse(f.read_text(encoding="utf-8"))


def _strings(nodes: list[ast.expr | None]) -> list[str] | None:
    """The values of a literal's elements if every one is a string constant."""
    out = []
    for n in nodes:
        if not (isinstance(n, ast.Constant) and isinstance(n.value, str)):
            return None
        out.append(n.value)
    return out


def test_the_flag_behaviours_are_listed_once() -> None:
    relisted = []
    for rel, tree in _trees():
        if rel == "model/behaviours.py":
            continue
        for node in ast.walk(tree):
            items = (_strings(list(node.elts)) if isinstance(node, ast.Tuple | ast.List | ast.Set)
                     else _strings(list(node.keys)) if isinstance(node, ast.Dict) else None)
            if items and len(set(items)) >= 2 and set(items) <= FLAG_NAMES:
                relisted.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
    assert relisted == [], "flag names re-listed; use FLAG_BEHAVIOURS / RAISING_FLAGS / FLAG_RAISED_BY:\n" + "\n".join(
        relisted)


def test_wrapper_names_are_made_and_read_by_the_team_command_module() -> None:
    sliced = []
    for rel, tree in _trees():
        if rel == "team/command.py":
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Name) and node.id in ("RUN_PREFIX", "_RUN_PREFIX"):
                sliced.append(f"{rel}:{node.lineno}: {node.id}")
    assert sliced == [], "use run_name(behaviour) and commanded(name):\n" + "\n".join(sliced)


def test_modes_are_compared_as_modes() -> None:
    as_strings = []
    for rel, tree in _trees():
        for node in ast.walk(tree):
            if isinstance(node, ast.Compare):
                for side in (node.left, *node.comparators):
                    if (isinstance(side, ast.Attribute) and side.attr == "value"
                            and isinstance(side.value, ast.Attribute) and side.value.attr == "mode"):
                        as_strings.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
    assert as_strings == [], "compare the Mode itself (s.mode is Mode.TESTING):\n" + "\n".join(as_strings)


def test_the_default_classifier_and_the_old_meta_key_have_one_place() -> None:
    found = []
    for rel, tree in _trees():
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                for d in [*node.args.defaults, *node.args.kw_defaults]:
                    if isinstance(d, ast.Constant) and d.value == DEFAULT_CLASSIFIER.name:
                        found.append(f"{rel}:{node.lineno}: {node.name}(... = {d.value!r})")
            if (isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value.startswith("classifier:")
                    and rel not in ("store/_schema.py", "store/_settings.py")):
                found.append(f"{rel}:{node.lineno}: {node.value!r}")
            if isinstance(node, ast.JoinedStr) and ast.unparse(node).startswith("f'classifier:"):
                found.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
    assert found == [], "\n".join(found)


def test_the_definitions_themselves() -> None:
    assert list(FLAG_BEHAVIOURS) == ["start", "done", "failed"]
    assert FLAG_RAISED_BY == {"done": Flag.DONE, "failed": Flag.FAILED} and RAISING_FLAGS == ("done", "failed")
    for b in ("fetch", "goto", "x_y"):
        assert commanded(run_name(b)) == b and is_wrapper(run_name(b)) and run_name(b).startswith(RUN_PREFIX)
        assert commanded(b) is None and not is_wrapper(b)
    assert ClassifierChoice("c45") == DEFAULT_CLASSIFIER and DEFAULT_CLASSIFIER.name == classifier_names()[0]
    assert DEFAULT_CLASSIFIER.history == 0 and ClassifierChoice("hmm").history == 4
    with pytest.raises(ValueError, match=r"Unknown classifier 'nosuch'; known classifiers: c45, "):
        ClassifierChoice("nosuch")
